//! `cylinder(radius, height)`: a capped cylinder, axis Y.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "cylinder",
    summary: "A capped cylinder on the Y axis.",
    params: &[ParamSpec::num("radius").domain(Domain::NonNegative), ParamSpec::num("height").domain(Domain::NonNegative)],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| Aabb::symmetric([mag(&a[0]), mag(&a[1]) / 2.0, mag(&a[0])]),
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_cylinder(p: vec3<f32>, radius: f32, height: f32) -> f32 {
    let d = vec2<f32>(length(p.xz) - radius, abs(p.y) - height * 0.5);
    return min(max(d.x, d.y), 0.0) + length(max(d, vec2<f32>(0.0)));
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
    let d = [math::len2(p[0], p[2]) - a[0], p[1].abs() - a[1] / 2.0];
    d[0].max(d[1]).min_f(0.0) + math::len2(d[0].max_f(0.0), d[1].max_f(0.0))
}
