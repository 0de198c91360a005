//! `torus(major, minor)`: a ring in the XZ plane around the Y axis.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "torus",
    summary: "A ring in the XZ plane around the Y axis: a tube of radius `minor` around a circle of radius `major`.",
    params: &[ParamSpec::num("major").domain(Domain::NonNegative), ParamSpec::num("minor").domain(Domain::NonNegative)],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| {
        let (r, t) = (mag(&a[0]), mag(&a[1]));
        Aabb::symmetric([r + t, t, r + t])
    },
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_torus(p: vec3<f32>, major: f32, minor: f32) -> f32 {
    return length(vec2<f32>(length(p.xz) - major, p.y)) - minor;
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
    math::len2(math::len2(p[0], p[2]) - a[0], p[1]) - a[1]
}
