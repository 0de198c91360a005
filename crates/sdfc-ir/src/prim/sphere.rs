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
    eval: |a, p| math::len(p) - a[0],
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
