//! `octahedron(radius)`: `|x| + |y| + |z| = radius`.

use super::*;
use crate::params::{Domain, ParamSpec};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    let s = a[0];
    let p = p.map(|c| c.abs());
    let m = p[0] + p[1] + p[2] - s;
    let near = |q: [R; 3]| {
        let k = ((q[2] - q[1] + s) * 0.5).max_f(0.0).min(s);
        math::len([q[0], q[1] - s + k, q[2] - k])
    };
    (p[0] * 3.0).if_lt(
        m,
        || near(p),
        || {
            (p[1] * 3.0).if_lt(
                m,
                || near([p[1], p[2], p[0]]),
                || (p[2] * 3.0).if_lt(m, || near([p[2], p[0], p[1]]), || m * 0.577_350_269_189_625_8),
            )
        },
    )
}

pub const DEF: PrimDef = PrimDef {
    name: "octahedron",
    summary: "The regular octahedron `|x| + |y| + |z| = radius`.",
    params: &[ParamSpec::num("radius").domain(Domain::NonNegative)],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| Aabb::symmetric([mag(&a[0]); 3]),
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_octahedron(p: vec3<f32>, radius: f32) -> f32 {
    let a = abs(p);
    let m = a.x + a.y + a.z - radius;
    var q: vec3<f32>;
    if (3.0 * a.x < m) {
        q = a;
    } else if (3.0 * a.y < m) {
        q = a.yzx;
    } else if (3.0 * a.z < m) {
        q = a.zxy;
    } else {
        return m * 0.57735027;
    }
    let k = clamp(0.5 * (q.z - q.y + radius), 0.0, radius);
    return length(vec3<f32>(q.x, q.y - radius + k, q.z - k));
}
",
    cullable: true,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};
