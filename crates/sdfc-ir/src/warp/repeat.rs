//! `.repeat(spacing, count: n)`: copies on each axis whose spacing is positive, without end or
//! `n` of them centred on the origin (contract §7). A count of 0 on an axis (the default) means
//! copies without end there.

use super::*;
use crate::params::Default;

pub const DEF: WarpDef = WarpDef {
    name: "repeat",
    summary: "Copies on each axis whose spacing is positive: without end, or `count` copies centred on the origin (0: without end).",
    params: &[ParamSpec::vec3("spacing"), ParamSpec { default: Default::Vec3([0.0; 3]), ..ParamSpec::vec3("count") }.constant()],
    lifts_profile: false,
    exact: true,
    check: |a| match a[3..].iter().flatten().find(|n| n.fract() != 0.0 || **n < 0.0) {
        Some(_) => {
            Err(ArgProblem { param: 1, message: "repeat counts must be whole numbers: at least 1, or 0 for copies without end".into() })
        }
        None => Ok(()),
    },
    // No axis repeats: every spacing ≤ 0, or one copy.
    identity: |a| (0..3).all(|i| a[i].is_some_and(|s| s <= 0.0) || a[i + 3] == Some(1.0)),
    // Exact as long as the shape fits in its cell (`lipschitz.rs`).
    lipschitz: isometry,
    bounds,
    value_box: |a, c| Some(bounds(a, c)),
    keeps_symmetry: false,
    scale_free: false,
    map: map::<f64>,
    rest: None,
    map_expr: |a, p| map(a, p),
    rest_expr: None,
    wgsl: "fn sdfc_warp_repeat(p: vec3<f32>, spacing: vec3<f32>, count: vec3<f32>) -> vec3<f32> {
    let h = (count - 1.0) * 0.5;
    let counted = p - spacing * (clamp(round(p / spacing + h), vec3<f32>(0.0), count - 1.0) - h);
    let endless = p - spacing * round(p / spacing);
    return select(p, select(endless, counted, count >= vec3<f32>(1.0)), spacing > vec3<f32>(0.0));
}
",
    example: "box([0.6, 0.8, 0.5]).repeat([1.5, 1.4, 0], count: [3, 2, 1])",
};

/// One axis: a spacing ≤ 0 (possible at run time) does not repeat.
#[inline]
pub fn axis<R: Real>(x: R, s: R, n: R) -> R {
    s.lit(0.0).if_lt(
        s,
        || {
            n.if_lt(
                n.lit(1.0),
                || x - s * (x / s).round(),
                || {
                    let h = (n - 1.0) / 2.0;
                    let cell = (x / s + h).round().max_f(0.0).min(n - 1.0) - h;
                    x - s * cell
                },
            )
        },
        || x,
    )
}

fn bounds(a: &[Interval], c: &Aabb) -> Aabb {
    let mut o = *c;
    for i in 0..3 {
        let (s, n) = (a[i], a[i + 3]);
        if s.hi <= 0.0 {
            continue;
        }
        if n.lo >= 1.0 && n.hi.is_finite() {
            let ext = s.magnitude() * (n.hi - 1.0) / 2.0;
            o.min[i] -= ext;
            o.max[i] += ext;
        } else {
            o.min[i] = f64::NEG_INFINITY;
            o.max[i] = f64::INFINITY;
        }
    }
    o
}

#[inline(always)]
fn map<R: Real>(a: &[R], p: [R; 3]) -> [R; 3] {
    std::array::from_fn(|i| axis(p[i], a[i], a[i + 3]))
}
