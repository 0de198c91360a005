//! `sierpinski(size = 1, iterations = 8)`: the folding Sierpinski tetrahedron (formula from the
//! conformance README).

use super::*;
use crate::params::{Domain, ParamSpec};

/// The tetrahedron of size 1.
#[inline(always)]
fn unit<R: Real>(p: [R; 3], iterations: u32) -> R {
    let [mut x, mut y, mut z] = p;
    for _ in 0..iterations {
        // Each fold reflects the point across a plane through the origin where it is behind it.
        let s = x + y;
        (x, y) = (s.if_neg(|| -y, || x), s.if_neg(|| -x, || y));
        let s = x + z;
        (x, z) = (s.if_neg(|| -z, || x), s.if_neg(|| -x, || z));
        let s = y + z;
        (y, z) = (s.if_neg(|| -z, || y), s.if_neg(|| -y, || z));
        x = x * 2.0 - 1.0;
        y = y * 2.0 - 1.0;
        z = z * 2.0 - 1.0;
    }
    let m = (-x - y - z).max(x + y - z).max(x - y + z).max(-x + y + z);
    (m - 1.0) / 3f64.sqrt() * 2f64.powi(-(iterations as i32))
}

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    a[0] * unit(p.map(|c| c / a[0]), a[1].count("sierpinski's iterations"))
}

pub const DEF: PrimDef = PrimDef {
    name: "sierpinski",
    summary: "The folding tetrahedron fractal with vertices (1,1,1), (−1,−1,1), (1,−1,−1), (−1,1,−1) × `size`.",
    // The formula works on the fractal scaled to size 1.
    params: &[ParamSpec::num("size").default(1.0).domain(Domain::Positive), ParamSpec::int("iterations").default(8.0)],
    exactness: Exactness::Bound,
    lipschitz: 1.0,
    symmetric: [false; 3],
    bounds: |a| Aabb::symmetric([mag(&a[0]); 3]),
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_sierpinski(p: vec3<f32>, size: f32, iterations: i32) -> f32 {
    var z = p / size;
    for (var i = 0; i < iterations; i = i + 1) {
        if (z.x + z.y < 0.0) {
            z = vec3<f32>(-z.y, -z.x, z.z);
        }
        if (z.x + z.z < 0.0) {
            z = vec3<f32>(-z.z, z.y, -z.x);
        }
        if (z.y + z.z < 0.0) {
            z = vec3<f32>(z.x, -z.z, -z.y);
        }
        z = 2.0 * z - vec3<f32>(1.0);
    }
    let m = max(max(-z.x - z.y - z.z, z.x + z.y - z.z), max(z.x - z.y + z.z, -z.x + z.y + z.z));
    return size * (m - 1.0) * 0.57735027 * exp2(-f32(iterations));
}
",
    cullable: false,
    homogeneous: false,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};
