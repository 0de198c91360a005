//! `link(length, major, minor)`: a chain link in the XY plane.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "link",
    summary: "A chain link: a tube of radius `minor` around two half-circles of radius `major` in the XY plane, centred at y = ±length/2 and joined by straight segments.",
    params: &[
        ParamSpec::num("length").domain(Domain::NonNegative),
        ParamSpec::num("major").domain(Domain::NonNegative),
        ParamSpec::num("minor").domain(Domain::NonNegative),
    ],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| {
        let (l, r, t) = (mag(&a[0]), mag(&a[1]), mag(&a[2]));
        Aabb::symmetric([r + t, l / 2.0 + r + t, t])
    },
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_link(p: vec3<f32>, len: f32, major: f32, minor: f32) -> f32 {
    // `length` would shadow the built-in.
    let q = vec2<f32>(p.x, max(abs(p.y) - len * 0.5, 0.0));
    return length(vec2<f32>(length(q) - major, p.z)) - minor;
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
    let qy = (p[1].abs() - a[0] / 2.0).max_f(0.0);
    math::len2(math::len2(p[0], qy) - a[1], p[2]) - a[2]
}
