//! `box(size, radius = 0)`: a box of full extents `size`, its edges rounded by `radius`.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "box",
    summary: "A box of full extents `size` (a vector, or a number for a cube); `radius` rounds the edges and keeps the outer size.",
    params: &[ParamSpec::vec3("size").domain(Domain::NonNegative), ParamSpec::num("radius").default(0.0).domain(Domain::NonNegative)],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| Aabb::symmetric([mag(&a[0]) / 2.0, mag(&a[1]) / 2.0, mag(&a[2]) / 2.0]),
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_box(p: vec3<f32>, size: vec3<f32>, radius: f32) -> f32 {
    let q = abs(p) - size * 0.5 + vec3<f32>(radius);
    return length(max(q, vec3<f32>(0.0))) + min(max(q.x, max(q.y, q.z)), 0.0) - radius;
}
",
    cullable: true,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    math::sd_box(p, [a[0] / 2.0, a[1] / 2.0, a[2] / 2.0], a[3])
}
