//! `chamfer: k`: a 45° chamfer of size `k` along the seam (contract §6).

use super::*;

pub const DEF: BlendDef = BlendDef {
    name: "chamfer",
    second: None,
    summary: "A 45° chamfer of size `k` along the seam.",
    union: |a, b, k, _| chamfer_union(a, b, k),
    union_expr: |a, b, k, n| chamfer_union_of(a, b, k, n),
    wgsl: "fn sdfc_chamfer_union(a: f32, b: f32, k: f32) -> f32 {
    return min(min(a, b), (a + b - k) * 0.70710678);
}
",
    // (a + b - k) √½ can change √2 times faster than its operands.
    lipschitz: std::f64::consts::SQRT_2,
    widen: |k| k.magnitude(),
};

#[inline]
pub fn chamfer_union(a: f64, b: f64, k: f64) -> f64 {
    chamfer_union_of(a, b, k, 0.0)
}

#[inline(always)]
fn chamfer_union_of<R: Real>(a: R, b: R, k: R, _: R) -> R {
    a.min(b).min((a + b - k) * 0.5f64.sqrt())
}
