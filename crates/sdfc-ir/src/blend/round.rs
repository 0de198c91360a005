//! `round: k`: a circular fillet of radius `k` along the seam (contract §6).

use super::*;

pub const DEF: BlendDef = BlendDef {
    name: "round",
    second: None,
    summary: "A circular fillet of radius `k` along the seam.",
    union: |a, b, k, _| round_union(a, b, k),
    union_expr: |a, b, k, n| round_union_of(a, b, k, n),
    wgsl: "fn sdfc_round_union(a: f32, b: f32, k: f32) -> f32 {
    return max(k, min(a, b)) - length(max(vec2<f32>(k - a, k - b), vec2<f32>(0.0)));
}
",
    lipschitz: std::f64::consts::SQRT_2,
    widen: |k| k.magnitude(),
};

#[inline]
pub fn round_union(a: f64, b: f64, k: f64) -> f64 {
    round_union_of(a, b, k, 0.0)
}

#[inline(always)]
fn round_union_of<R: Real>(a: R, b: R, k: R, _: R) -> R {
    let u = [(k - a).max_f(0.0), (k - b).max_f(0.0)];
    k.max(a.min(b)) - (u[0] * u[0] + u[1] * u[1]).sqrt()
}
