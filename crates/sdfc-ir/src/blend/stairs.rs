//! `stairs: k`: `steps` stairs of total size `k` along the seam (contract §6).

use super::*;

pub const DEF: BlendDef = BlendDef {
    name: "stairs",
    second: Some(("steps", 4.0)),
    summary: "`steps` stairs of total size `k` along the seam.",
    union: stairs_union,
    wgsl: "fn sdfc_stairs_union(a: f32, b: f32, k: f32, n: f32) -> f32 {
    if (k <= 0.0 || n < 1.0) {
        return min(a, b);
    }
    let s = k / n;
    let u = b - k;
    let x = u - a + s;
    let m = x - 2.0 * s * floor(x / (2.0 * s));
    return min(min(a, b), 0.5 * (u + a + abs(m - s)));
}
",
    lipschitz: 1.0,
    widen: |k| k.magnitude(),
};

/// hg_sdf's `fOpUnionStairs`.
#[inline]
pub fn stairs_union(a: f64, b: f64, r: f64, n: f64) -> f64 {
    if r <= 0.0 || n < 1.0 {
        return a.min(b);
    }
    let s = r / n;
    let u = b - r;
    let m = (u - a + s) - 2.0 * s * ((u - a + s) / (2.0 * s)).floor();
    a.min(b).min(0.5 * (u + a + (m - s).abs()))
}
