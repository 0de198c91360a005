//! `sierpinski(size = 1, iterations = 8)`: the folding Sierpinski tetrahedron (formula from the
//! conformance README).

use super::*;
use crate::params::{Domain, ParamSpec};

/// The tetrahedron of size 1.
#[inline(always)]
fn unit(p: P3, iterations: u32) -> f64 {
    let [mut x, mut y, mut z] = p;
    for _ in 0..iterations {
        if x + y < 0.0 {
            (x, y) = (-y, -x);
        }
        if x + z < 0.0 {
            (x, z) = (-z, -x);
        }
        if y + z < 0.0 {
            (y, z) = (-z, -y);
        }
        x = 2.0 * x - 1.0;
        y = 2.0 * y - 1.0;
        z = 2.0 * z - 1.0;
    }
    let m = (-x - y - z).max(x + y - z).max(x - y + z).max(-x + y + z);
    (m - 1.0) / 3f64.sqrt() * 2f64.powi(-(iterations as i32))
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
    eval: |a, p| a[0] * unit(p.map(|c| c / a[0]), a[1] as u32),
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
