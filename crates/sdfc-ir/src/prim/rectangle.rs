//! `rectangle(size, radius = 0)`: a profile (contract §5b), full extents `size`, corners rounded
//! by `radius` keeping the outer size.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "rectangle",
    summary: "A profile: the rectangle of full extents `size` centred on the origin, its corners rounded by `radius` (the outer size kept).",
    params: &[ParamSpec::vec2("size").domain(Domain::NonNegative), ParamSpec::num("radius").default(0.0).domain(Domain::NonNegative)],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| {
        let (x, y) = (mag(&a[0]) / 2.0, mag(&a[1]) / 2.0);
        Aabb::profile([-x, -y], [x, y])
    },
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: |a| match (a[0], a[1], a[2]) {
        (Some(x), Some(y), Some(r)) if r > x.min(y) / 2.0 => Err(ArgProblem {
            param: 1,
            message: format!("a rectangle's radius must be at most half its smaller side ({}), found {r}", x.min(y) / 2.0),
        }),
        _ => Ok(()),
    },
    wgsl: "fn sdfc_rectangle(p: vec3<f32>, size: vec2<f32>, radius: f32) -> f32 {
    let w = abs(p.xy) - size * 0.5 + radius;
    return length(max(w, vec2<f32>(0.0))) + min(max(w.x, w.y), 0.0) - radius;
}
",
    cullable: false,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: true,
};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    let r = a[2];
    let w = [p[0].abs() - a[0] / 2.0 + r, p[1].abs() - a[1] / 2.0 + r];
    math::len2(w[0].max_f(0.0), w[1].max_f(0.0)) + w[0].max(w[1]).min_f(0.0) - r
}
