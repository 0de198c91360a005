//! `smooth: k`: the quadratic polynomial smooth minimum of width `k` (contract §6).

use super::*;

pub const DEF: BlendDef = BlendDef {
    name: "smooth",
    second: None,
    summary: "The quadratic polynomial smooth minimum of width `k`.",
    union: |a, b, k, _| smooth_union(a, b, k),
    union_expr: |a, b, k, n| smooth_union_of(a, b, k, n),
    wgsl: "fn sdfc_smooth_union(a: f32, b: f32, k: f32) -> f32 {
    if (k <= 0.0) {
        return min(a, b);
    }
    let h = clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
    return mix(b, a, h) - k * h * (1.0 - h);
}
",
    lipschitz: 1.0,
    widen: |k| k.magnitude(),
};

#[inline]
pub fn smooth_union(a: f64, b: f64, k: f64) -> f64 {
    smooth_union_of(a, b, k, 0.0)
}

#[inline(always)]
fn smooth_union_of<R: Real>(a: R, b: R, k: R, _: R) -> R {
    k.lit(0.0).if_lt(
        k,
        || {
            let h = ((b - a) * 0.5 / k + 0.5).max_f(0.0).min_f(1.0);
            b + (a - b) * h - k * h * h.from_f(1.0)
        },
        || a.min(b),
    )
}
