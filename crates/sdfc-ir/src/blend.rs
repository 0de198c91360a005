//! The blends of combinations (contract §6), one definition each: the union formula in f64, its
//! WGSL helper, how much it widens bounds and how it changes the Lipschitz bound. Intersection
//! and difference are unions of negated operands, for every blend alike.

use crate::interval::Interval;

/// Every blend's union is at most `min(a, b)` (a blend only adds material at the seam): the
/// analysis relies on it for value boxes of blended intersections and differences, and a test
/// checks it for each blend.
pub struct BlendDef {
    /// The named argument that selects it: `union(smooth: k)`.
    pub name: &'static str,
    /// Its second argument, if it has one (`stairs: r, steps: n`), and the default.
    pub second: Option<(&'static str, f64)>,
    pub summary: &'static str,
    /// The blended union of `a` and `b` with arguments `k` (and the second).
    pub union: fn(f64, f64, f64, f64) -> f64,
    /// `fn sdfc_<name>_union(a: f32, b: f32, k: f32[, n: f32]) -> f32`.
    pub wgsl: &'static str,
    /// The blend's factor on the Lipschitz bound of its operands.
    pub lipschitz: f64,
    /// How far the blend may grow a union beyond its operands, from the interval of `k`.
    pub widen: fn(Interval) -> f64,
}

/// Handle of a blend: its index in [`BLENDS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BlendKind(pub u8);

impl BlendKind {
    pub fn def(self) -> &'static BlendDef {
        &BLENDS[self.0 as usize]
    }
    pub fn by_name(name: &str) -> Option<BlendKind> {
        BLENDS.iter().position(|b| b.name == name).map(|i| BlendKind(i as u8))
    }
}

impl BlendDef {
    pub fn helper(&self) -> String {
        format!("sdfc_{}_union", self.name)
    }
}

#[inline]
pub fn smooth_union(a: f64, b: f64, k: f64) -> f64 {
    if k <= 0.0 {
        return a.min(b);
    }
    let h = (0.5 + 0.5 * (b - a) / k).clamp(0.0, 1.0);
    b + (a - b) * h - k * h * (1.0 - h)
}

#[inline]
pub fn chamfer_union(a: f64, b: f64, k: f64) -> f64 {
    a.min(b).min((a + b - k) * 0.5f64.sqrt())
}

#[inline]
pub fn round_union(a: f64, b: f64, k: f64) -> f64 {
    let u = [(k - a).max(0.0), (k - b).max(0.0)];
    k.max(a.min(b)) - (u[0] * u[0] + u[1] * u[1]).sqrt()
}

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

pub static BLENDS: &[BlendDef] = &[
    BlendDef {
        name: "smooth",
        second: None,
        summary: "The quadratic polynomial smooth minimum of width `k`.",
        union: |a, b, k, _| smooth_union(a, b, k),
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
    },
    BlendDef {
        name: "chamfer",
        second: None,
        summary: "A 45° chamfer of size `k` along the seam.",
        union: |a, b, k, _| chamfer_union(a, b, k),
        wgsl: "fn sdfc_chamfer_union(a: f32, b: f32, k: f32) -> f32 {
    return min(min(a, b), (a + b - k) * 0.70710678);
}
",
        // (a + b - k) √½ can change √2 times faster than its operands.
        lipschitz: std::f64::consts::SQRT_2,
        widen: |k| k.magnitude(),
    },
    BlendDef {
        name: "round",
        second: None,
        summary: "A circular fillet of radius `k` along the seam.",
        union: |a, b, k, _| round_union(a, b, k),
        wgsl: "fn sdfc_round_union(a: f32, b: f32, k: f32) -> f32 {
    return max(k, min(a, b)) - length(max(vec2<f32>(k - a, k - b), vec2<f32>(0.0)));
}
",
        lipschitz: std::f64::consts::SQRT_2,
        widen: |k| k.magnitude(),
    },
    BlendDef {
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
    },
];

/// A blended union at the first `m` of `N` lanes, `a` and `b` negated first and the result
/// after as `flip` says (intersection and difference are unions of negated operands). The
/// dispatch is static, so the formula is inlined into its loop.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn union_lanes<const N: usize>(
    kind: BlendKind,
    signs: (f64, f64, f64),
    k: f64,
    second: f64,
    m: usize,
    a: &[f64; N],
    b: &[f64; N],
    out: &mut [f64; N],
) {
    let (sa, sb, so) = signs;
    macro_rules! lanes {
        ($f:expr) => {
            for i in 0..m.min(N) {
                out[i] = so * $f(sa * a[i], sb * b[i]);
            }
        };
    }
    match BLENDS[kind.0 as usize].name {
        "smooth" => lanes!(|x, y| smooth_union(x, y, k)),
        "chamfer" => lanes!(|x, y| chamfer_union(x, y, k)),
        "round" => lanes!(|x, y| round_union(x, y, k)),
        "stairs" => lanes!(|x, y| stairs_union(x, y, k, second)),
        _ => lanes!(|x, y| (BLENDS[kind.0 as usize].union)(x, y, k, second)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The property `BlendDef` documents: a blended union never exceeds the hard one.
    #[test]
    fn every_blended_union_is_at_most_the_hard_union() {
        for b in BLENDS {
            for i in 0..4000 {
                let f = |j: u32| ((i * 7 + j * 13) as f64 * 0.618_033_988_7).fract();
                let (a, c, k, n) = (f(1) * 4.0 - 2.0, f(2) * 4.0 - 2.0, f(3) * 0.8, (f(4) * 6.0).floor());
                let u = (b.union)(a, c, k, n);
                assert!(u <= a.min(c) + 1e-12, "{}: union({a}, {c}, k {k}, n {n}) = {u} > min", b.name);
            }
        }
    }
}
