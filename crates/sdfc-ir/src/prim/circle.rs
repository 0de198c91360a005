//! `circle(radius)`: a profile (contract §5b), the disc of `radius` about the origin of its plane.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "circle",
    summary: "A profile: the disc of `radius` about the origin of the plane (lift it with `.extrude` or `.revolve`).",
    params: &[ParamSpec::num("radius").domain(Domain::NonNegative)],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| Aabb::profile([-mag(&a[0]), -mag(&a[0])], [mag(&a[0]), mag(&a[0])]),
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_circle(p: vec3<f32>, radius: f32) -> f32 {
    return length(p.xy) - radius;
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
    math::len2(p[0], p[1]) - a[0]
}
