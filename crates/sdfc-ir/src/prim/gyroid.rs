//! `gyroid(scale = 1, thickness = 0.1)`: the infinite gyroid sheet.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "gyroid",
    summary: "The infinite sheet `|g| ≤ thickness`, `g = sin x cos y + sin y cos z + sin z cos x` at `scale · p` (intersect it with a bounded shape).",
    // The distance is divided by the scale.
    params: &[ParamSpec::num("scale").default(1.0).domain(Domain::Positive), ParamSpec::num("thickness").default(0.1)],
    exactness: Exactness::Bound,
    // |∇g| ≤ √6, so (|g| - t) / (s √3) changes at most √2 per unit.
    lipschitz: std::f64::consts::SQRT_2,
    symmetric: [false; 3],
    bounds: |_| Aabb::INFINITE,
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_gyroid(p: vec3<f32>, scale: f32, thickness: f32) -> f32 {
    let q = p * scale;
    let g = sin(q.x) * cos(q.y) + sin(q.y) * cos(q.z) + sin(q.z) * cos(q.x);
    return (abs(g) - thickness) / (scale * 1.7320508);
}
",
    cullable: false,
    homogeneous: false,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    let s = a[0];
    let q = p.map(|c| c * s);
    let g = q[0].sin() * q[1].cos() + q[1].sin() * q[2].cos() + q[2].sin() * q[0].cos();
    (g.abs() - a[1]) / (s * 3f64.sqrt())
}
