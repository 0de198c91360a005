//! `box_frame(size, thickness)`: the twelve edges of a box.

use super::*;
use crate::params::{Domain, ParamSpec};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    let b = [a[0] / 2.0, a[1] / 2.0, a[2] / 2.0];
    let e = a[3] / 2.0;
    let p = [p[0].abs() - b[0], p[1].abs() - b[1], p[2].abs() - b[2]];
    let q = [(p[0] + e).abs() - e, (p[1] + e).abs() - e, (p[2] + e).abs() - e];
    let part = |x: R, y: R, z: R| math::len([x.max_f(0.0), y.max_f(0.0), z.max_f(0.0)]) + x.max(y.max(z)).min_f(0.0);
    part(p[0], q[1], q[2]).min(part(q[0], p[1], q[2])).min(part(q[0], q[1], p[2]))
}

pub const DEF: PrimDef = PrimDef {
    name: "box_frame",
    summary: "The twelve edges of a box: bars of square cross-section `thickness`, flush with the outer `size`.",
    params: &[ParamSpec::vec3("size").domain(Domain::NonNegative), ParamSpec::num("thickness").domain(Domain::NonNegative)],
    exactness: Exactness::ExactOutside,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| Aabb::symmetric([mag(&a[0]) / 2.0, mag(&a[1]) / 2.0, mag(&a[2]) / 2.0]),
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_box_frame(p: vec3<f32>, size: vec3<f32>, thickness: f32) -> f32 {
    let e = thickness * 0.5;
    let b = abs(p) - size * 0.5;
    let q = abs(b + vec3<f32>(e)) - vec3<f32>(e);
    let x = length(max(vec3<f32>(b.x, q.y, q.z), vec3<f32>(0.0))) + min(max(b.x, max(q.y, q.z)), 0.0);
    let y = length(max(vec3<f32>(q.x, b.y, q.z), vec3<f32>(0.0))) + min(max(q.x, max(b.y, q.z)), 0.0);
    let z = length(max(vec3<f32>(q.x, q.y, b.z), vec3<f32>(0.0))) + min(max(q.x, max(q.y, b.z)), 0.0);
    return min(min(x, y), z);
}
",
    cullable: true,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};
