//! The blends of combinations (contract §6), one file each, and the registry every other part
//! of sdfc reads: the union formula in f64, its WGSL helper, how much it widens bounds and how it
//! changes the Lipschitz bound. Intersection and difference are unions of negated operands, for
//! every blend alike. The elaborator's named arguments, the evaluators, the emitter, the bounds,
//! the Lipschitz tracking, hover and the book's table read them; to add a blend, add a file and
//! its name to the `blends!` list below.

use crate::interval::Interval;
pub(crate) use crate::real::{Real, Sym};

/// A blend's union over symbols: `a`, `b`, `k` and the second argument.
pub type UnionExpr = for<'a> fn(Sym<'a>, Sym<'a>, Sym<'a>, Sym<'a>) -> Sym<'a>;

/// The combinations of a block (contract §6), hard or with a blend.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CombineOp {
    Union,
    Intersection,
    /// The first child minus each of the others.
    Difference,
}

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
    /// The same formula as an expression (`crate::real`): both are one generic function.
    pub union_expr: UnionExpr,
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
        BLENDS[self.0 as usize]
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

macro_rules! blends {
    ($($m:ident),* $(,)?) => {
        $(pub mod $m;)*
        /// Every blend, in the order of the book's table.
        pub static BLENDS: &[&BlendDef] = &[$(&$m::DEF),*];

        /// A blended union at the first `m` of `N` lanes, `a` and `b` negated first and the
        /// result after as `signs` says (intersection and difference are unions of negated
        /// operands). The dispatch is static, so each formula is inlined into its loop.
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
            let mut index = 0usize;
            $(
                if kind.0 as usize == index {
                    for i in 0..m.min(N) {
                        out[i] = so * ($m::DEF.union)(sa * a[i], sb * b[i], k, second);
                    }
                    return;
                }
                index += 1;
            )*
            unreachable!("blend kind {index} is not in the registry");
        }
    };
}

blends!(smooth, chamfer, round, stairs);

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

/// Whether a combination's material comes from child `b` (distance `db`) rather than from what
/// came before it (`da`): the nearer surface for a union, the farther for an intersection, and
/// never for the subtracted shapes of a difference.
#[inline]
pub fn picks_child(op: CombineOp, da: f64, db: f64) -> bool {
    match op {
        CombineOp::Union => db < da,
        CombineOp::Intersection => db > da,
        CombineOp::Difference => false,
    }
}

/// One step of a combination's left fold: `a ∘ b`, hard or with a blend and its arguments.
/// Intersection and difference are unions of negated operands (contract §6).
#[inline]
pub fn combine(op: CombineOp, blend: Option<(BlendKind, f64, f64)>, a: f64, b: f64) -> f64 {
    combine_by(op, a, b, |a, b| match blend {
        None => a.min(b),
        Some((kind, k, second)) => (kind.def().union)(a, b, k, second),
    })
}

/// [`combine`] over any [`Real`], the union (hard or blended) given.
#[inline]
pub fn combine_by<R: Real>(op: CombineOp, a: R, b: R, union: impl FnOnce(R, R) -> R) -> R {
    match op {
        CombineOp::Union => union(a, b),
        CombineOp::Intersection => -union(-a, -b),
        CombineOp::Difference => -union(-a, b),
    }
}

/// Every blend's expression is its union, at widths and step counts on both sides of the
/// formulas' branches.
#[cfg(test)]
mod expression_tests {
    use super::*;
    use crate::expr::EvalEnv;
    use crate::real::SymArena;

    #[test]
    fn every_blend_is_its_expression() {
        for b in BLENDS {
            for (k, n) in [(0.3, 3.0), (0.0, 2.0), (-0.2, 4.0), (0.4, 0.5)] {
                let arena = SymArena::default();
                let [x, y] = [0, 1].map(|i| {
                    let id = arena.exprs.borrow_mut().point(i);
                    arena.sym(id)
                });
                let e = (b.union_expr)(x, y, arena.constant(k), arena.constant(n)).id;
                let exprs = arena.exprs.borrow();
                for i in 0..400 {
                    let f = i as f64;
                    let (da, db) = ((f * 0.7).sin() * 1.3, (f * 1.1).cos() * 0.9);
                    let got = exprs.eval(e, &EvalEnv { point: [da, db, 0.0], time: 0.0, params: &[] });
                    assert_eq!(got, (b.union)(da, db, k, n), "{} at {da}, {db}, k {k}, n {n}", b.name);
                }
            }
        }
    }
}
