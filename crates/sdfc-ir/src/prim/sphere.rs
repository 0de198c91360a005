//! `sphere(radius)`: a ball.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "sphere",
    summary: "A ball of `radius`.",
    params: &[ParamSpec::num("radius").domain(Domain::NonNegative)],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| Aabb::symmetric([mag(&a[0]); 3]),
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_sphere(p: vec3<f32>, radius: f32) -> f32 {
    return length(p) - radius;
}
",
    cullable: true,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: Some(|a| a[0]),
    half_space: false,
    profile: false,
};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    math::len(p) - a[0]
}
