//! `capsule(radius, height)`: a segment on the Y axis swept by a ball.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "capsule",
    summary: "The segment from y = −height/2 to y = +height/2, swept by a ball of `radius`.",
    params: &[ParamSpec::num("radius").domain(Domain::NonNegative), ParamSpec::num("height").domain(Domain::NonNegative)],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| Aabb::symmetric([mag(&a[0]), mag(&a[1]) / 2.0 + mag(&a[0]), mag(&a[0])]),
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_capsule(p: vec3<f32>, radius: f32, height: f32) -> f32 {
    let h = height * 0.5;
    return length(vec3<f32>(p.x, p.y - clamp(p.y, -h, h), p.z)) - radius;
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
    let h = a[1] / 2.0;
    math::len([p[0], p[1] - math::clamp(p[1], -h, h), p[2]]) - a[0]
}
