//! `ellipsoid(radii)`: an ellipsoid with semi-axes `radii`.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "ellipsoid",
    summary: "An ellipsoid with semi-axes `radii`.",
    // The formula divides by each radius.
    params: &[ParamSpec::vec3("radii").domain(Domain::Positive)],
    exactness: Exactness::Bound,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| Aabb::symmetric([mag(&a[0]), mag(&a[1]), mag(&a[2])]),
    // A 1-Lipschitz bound (IQ's k0 (k0 - 1) / k1 is not): |∇ |p / r|| ≤ 1 / min(r).
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_ellipsoid(p: vec3<f32>, radii: vec3<f32>) -> f32 {
    return (length(p / radii) - 1.0) * min(radii.x, min(radii.y, radii.z));
}
",
    cullable: false,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    (math::len([p[0] / a[0], p[1] / a[1], p[2] / a[2]]) - 1.0) * a[0].min(a[1]).min(a[2])
}
