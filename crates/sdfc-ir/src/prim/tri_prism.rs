//! `tri_prism(radius, height)`: a triangular prism on the Y axis.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "tri_prism",
    summary: "A triangular prism on the Y axis: an equilateral triangle with `radius` from the centre to a side, one corner towards +Z.",
    params: &[ParamSpec::num("radius").domain(Domain::NonNegative), ParamSpec::num("height").domain(Domain::NonNegative)],
    exactness: Exactness::Bound,
    lipschitz: 1.0,
    symmetric: [true, true, false],
    bounds: |a| {
        let r = mag(&a[0]);
        let h = mag(&a[1]) / 2.0;
        Aabb { min: [-(3f64.sqrt()) * r, -h, -r], max: [3f64.sqrt() * r, h, 2.0 * r] }
    },
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_tri_prism(p: vec3<f32>, radius: f32, height: f32) -> f32 {
    return max(abs(p.y) - height * 0.5, max(abs(p.x) * 0.8660254 + p.z * 0.5, -p.z) - radius);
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
    let k = 3f64.sqrt() / 2.0;
    (p[1].abs() - a[1] / 2.0).max((p[0].abs() * k + p[2] * 0.5).max(-p[2]) - a[0])
}
