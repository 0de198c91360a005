//! `segment(a, b, thickness)`: a profile (contract §5b), a bar with round ends along a segment.

use super::*;
use crate::params::{Domain, ParamSpec};

pub const DEF: PrimDef = PrimDef {
    name: "segment",
    summary: "A profile: a bar of width `thickness` with round ends along the segment from `a` to `b`.",
    params: &[ParamSpec::vec2("a"), ParamSpec::vec2("b"), ParamSpec::num("thickness").domain(Domain::NonNegative)],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [false; 3],
    bounds: |a| {
        let t = mag(&a[4]) / 2.0;
        let (x0, x1) = (a[0].lo.min(a[2].lo), a[0].hi.max(a[2].hi));
        let (y0, y1) = (a[1].lo.min(a[3].lo), a[1].hi.max(a[3].hi));
        Aabb::profile([x0 - t, y0 - t], [x1 + t, y1 + t])
    },
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_segment(p: vec3<f32>, a: vec2<f32>, b: vec2<f32>, thickness: f32) -> f32 {
    let pa = p.xy - a;
    let ba = b - a;
    let h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-30), 0.0, 1.0);
    return length(pa - ba * h) - thickness * 0.5;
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
    let (pa, ba) = ([p[0] - a[0], p[1] - a[1]], [a[2] - a[0], a[3] - a[1]]);
    // A segment of no length is its end point: `h` is 0 where the contract's quotient is 0/0.
    let h = ((pa[0] * ba[0] + pa[1] * ba[1]) / (ba[0] * ba[0] + ba[1] * ba[1]).max_f(1e-30)).max_f(0.0).min_f(1.0);
    math::len2(pa[0] - ba[0] * h, pa[1] - ba[1] * h) - a[4] / 2.0
}
