//! `stairs: k`: `steps` stairs of total size `k` along the seam (contract §6).

use super::*;

pub const DEF: BlendDef = BlendDef {
    name: "stairs",
    second: Some(("steps", 4.0)),
    summary: "`steps` stairs of total size `k` along the seam.",
    union: stairs_union,
    union_expr: |a, b, k, n| stairs_union_of(a, b, k, n),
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
    stairs_union_of(a, b, r, n)
}

#[inline(always)]
fn stairs_union_of<R: Real>(a: R, b: R, r: R, n: R) -> R {
    let steps = || {
        let s = r / n;
        let u = b - r;
        let m = (u - a + s) - s * 2.0 * ((u - a + s) / (s * 2.0)).floor();
        a.min(b).min((u + a + (m - s).abs()) * 0.5)
    };
    // No steps where the width is not positive or there is less than one step.
    r.lit(0.0).if_lt(r, || n.if_lt(n.lit(1.0), || a.min(b), steps), || a.min(b))
}
