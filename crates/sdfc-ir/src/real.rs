//! The numbers a formula is written over, so that one definition of a primitive, a warp or a
//! blend gives both its value in f64 and its expression.
//!
//! A formula written once as `fn f<R: Real>(a: &[R], p: [R; 3]) -> R` is, at `R = f64`, the
//! evaluators' formula (monomorphised, inlined, with the branches of [`Real::if_lt`] taken
//! lazily), and at `R = Sym` the same operations recorded in an [`Exprs`] arena: the scene as one
//! expression of the point (`crate::as_expr`), which exports and derivatives read. Both compute the
//! same IEEE operations in the same order, so the expression's value is the evaluator's.

use crate::expr::{Binary, ExprId, Exprs, Ternary, Unary};
use std::cell::RefCell;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number a formula can be written over: f64, or [`Sym`].
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The constant `v`, of the same kind as `self` (a symbol's constant is in its arena).
    fn lit(self, v: f64) -> Self;
    /// The value, where it is known without a point: always for f64, for a symbol when it folded
    /// to a constant.
    fn known(self) -> Option<f64>;
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn floor(self) -> Self;
    /// To the nearest whole number, half to even (WGSL's `round`).
    fn round(self) -> Self;
    fn acos(self) -> Self;
    /// The natural logarithm.
    fn ln(self) -> Self;
    fn powf(self, e: Self) -> Self;
    /// The whole number of times a loop runs, as `self as u32` truncates: a formula with a loop
    /// unrolls it this many times. A symbol whose value varies at run time cannot be unrolled; it
    /// records why (`what` names the loop) in its arena and gives 0.
    fn count(self, what: &str) -> u32;
    /// `self` radians, from degrees.
    fn to_radians(self) -> Self;
    /// `atan2(self, x)`.
    fn atan2(self, x: Self) -> Self;
    fn max(self, b: Self) -> Self;
    fn min(self, b: Self) -> Self;
    /// -1, 0 or 1.
    fn sign(self) -> Self;
    /// `then()` where `self < b`, else `otherwise()`, for several values at once. For f64 only
    /// the branch taken is computed; a symbol computes both unless the comparison folds.
    fn if_lt_all<const N: usize>(self, b: Self, then: impl FnOnce() -> [Self; N], otherwise: impl FnOnce() -> [Self; N]) -> [Self; N];

    /// `then()` where `self < b`, else `otherwise()`.
    fn if_lt(self, b: Self, then: impl FnOnce() -> Self, otherwise: impl FnOnce() -> Self) -> Self {
        let [v] = self.if_lt_all(b, || [then()], || [otherwise()]);
        v
    }
    /// `then()` where `self < 0`, else `otherwise()`.
    fn if_neg(self, then: impl FnOnce() -> Self, otherwise: impl FnOnce() -> Self) -> Self {
        self.if_lt(self.lit(0.0), then, otherwise)
    }

    /// WGSL's `clamp`: `min(max(x, lo), hi)`, total where `lo > hi`.
    fn clamp(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
    fn max_f(self, b: f64) -> Self {
        self.max(self.lit(b))
    }
    fn min_f(self, b: f64) -> Self {
        self.min(self.lit(b))
    }
    /// `c - self`.
    fn from_f(self, c: f64) -> Self {
        self.lit(c) - self
    }
}

impl Real for f64 {
    #[inline(always)]
    fn lit(self, v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn known(self) -> Option<f64> {
        Some(self)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn sin(self) -> f64 {
        f64::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> f64 {
        f64::cos(self)
    }
    #[inline(always)]
    fn floor(self) -> f64 {
        f64::floor(self)
    }
    #[inline(always)]
    fn round(self) -> f64 {
        f64::round_ties_even(self)
    }
    #[inline(always)]
    fn acos(self) -> f64 {
        f64::acos(self)
    }
    #[inline(always)]
    fn ln(self) -> f64 {
        f64::ln(self)
    }
    #[inline(always)]
    fn powf(self, e: f64) -> f64 {
        f64::powf(self, e)
    }
    #[inline(always)]
    fn count(self, _: &str) -> u32 {
        self as u32
    }
    #[inline(always)]
    fn to_radians(self) -> f64 {
        f64::to_radians(self)
    }
    #[inline(always)]
    fn atan2(self, x: f64) -> f64 {
        f64::atan2(self, x)
    }
    #[inline(always)]
    fn max(self, b: f64) -> f64 {
        f64::max(self, b)
    }
    #[inline(always)]
    fn min(self, b: f64) -> f64 {
        f64::min(self, b)
    }
    #[inline(always)]
    fn sign(self) -> f64 {
        if self > 0.0 {
            1.0
        } else if self < 0.0 {
            -1.0
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn if_lt_all<const N: usize>(self, b: f64, then: impl FnOnce() -> [f64; N], otherwise: impl FnOnce() -> [f64; N]) -> [f64; N] {
        if self < b { then() } else { otherwise() }
    }
}

/// The arena symbols record their operations in, and the first thing a formula could not
/// write as an expression (a loop's count that varies at run time).
#[derive(Default)]
pub struct SymArena {
    pub exprs: RefCell<Exprs>,
    pub unexpressible: RefCell<Option<String>>,
}

impl SymArena {
    pub fn new(exprs: Exprs) -> SymArena {
        SymArena { exprs: RefCell::new(exprs), unexpressible: RefCell::new(None) }
    }
    pub fn sym(&self, id: ExprId) -> Sym<'_> {
        Sym { arena: self, id }
    }
    pub fn constant(&self, v: f64) -> Sym<'_> {
        let id = self.exprs.borrow_mut().constant(v);
        self.sym(id)
    }
}

/// A value of a formula recorded as an expression in an arena.
#[derive(Clone, Copy)]
pub struct Sym<'a> {
    pub arena: &'a SymArena,
    pub id: ExprId,
}

impl<'a> Sym<'a> {
    fn with(self, id: ExprId) -> Sym<'a> {
        Sym { arena: self.arena, id }
    }
    fn unary(self, op: Unary) -> Sym<'a> {
        let id = self.arena.exprs.borrow_mut().unary(op, self.id);
        self.with(id)
    }
    fn binary(self, op: Binary, b: Sym<'a>) -> Sym<'a> {
        let id = self.arena.exprs.borrow_mut().binary(op, self.id, b.id);
        self.with(id)
    }
    fn binary_f(self, op: Binary, b: f64) -> Sym<'a> {
        let b = self.lit(b);
        self.binary(op, b)
    }
}

macro_rules! sym_ops {
    ($($tr:ident $f:ident $op:ident),*) => {$(
        impl<'a> $tr for Sym<'a> {
            type Output = Sym<'a>;
            fn $f(self, b: Sym<'a>) -> Sym<'a> {
                self.binary(Binary::$op, b)
            }
        }
        impl<'a> $tr<f64> for Sym<'a> {
            type Output = Sym<'a>;
            fn $f(self, b: f64) -> Sym<'a> {
                self.binary_f(Binary::$op, b)
            }
        }
    )*};
}
sym_ops!(Add add Add, Sub sub Sub, Mul mul Mul, Div div Div);

impl<'a> Neg for Sym<'a> {
    type Output = Sym<'a>;
    fn neg(self) -> Sym<'a> {
        self.unary(Unary::Neg)
    }
}

impl<'a> Real for Sym<'a> {
    fn lit(self, v: f64) -> Sym<'a> {
        let id = self.arena.exprs.borrow_mut().constant(v);
        self.with(id)
    }
    fn known(self) -> Option<f64> {
        self.arena.exprs.borrow().as_const(self.id)
    }
    fn abs(self) -> Sym<'a> {
        self.unary(Unary::Abs)
    }
    fn sqrt(self) -> Sym<'a> {
        self.unary(Unary::Sqrt)
    }
    fn sin(self) -> Sym<'a> {
        self.unary(Unary::Sin)
    }
    fn cos(self) -> Sym<'a> {
        self.unary(Unary::Cos)
    }
    fn floor(self) -> Sym<'a> {
        self.unary(Unary::Floor)
    }
    fn round(self) -> Sym<'a> {
        self.unary(Unary::Round)
    }
    fn acos(self) -> Sym<'a> {
        self.unary(Unary::Acos)
    }
    fn ln(self) -> Sym<'a> {
        self.unary(Unary::Log)
    }
    fn powf(self, e: Sym<'a>) -> Sym<'a> {
        self.binary(Binary::Pow, e)
    }
    fn count(self, what: &str) -> u32 {
        match self.known() {
            Some(v) => v as u32,
            None => {
                self.arena.unexpressible.borrow_mut().get_or_insert_with(|| format!("{what} varies at run time"));
                0
            }
        }
    }
    fn to_radians(self) -> Sym<'a> {
        self.unary(Unary::Radians)
    }
    fn atan2(self, x: Sym<'a>) -> Sym<'a> {
        self.binary(Binary::Atan2, x)
    }
    fn max(self, b: Sym<'a>) -> Sym<'a> {
        self.binary(Binary::Max, b)
    }
    fn min(self, b: Sym<'a>) -> Sym<'a> {
        self.binary(Binary::Min, b)
    }
    fn sign(self) -> Sym<'a> {
        self.unary(Unary::Sign)
    }
    fn if_lt_all<const N: usize>(
        self,
        b: Sym<'a>,
        then: impl FnOnce() -> [Sym<'a>; N],
        otherwise: impl FnOnce() -> [Sym<'a>; N],
    ) -> [Sym<'a>; N] {
        // `self < b` exactly when `self - b < 0`: an IEEE difference keeps the sign of the exact
        // one, equal values give +0, and the NaN of ∞ - ∞ is false as the comparison is.
        let s = self - b;
        match s.known() {
            Some(v) if v < 0.0 => then(),
            Some(_) => otherwise(),
            None => {
                let (t, o) = (then(), otherwise());
                std::array::from_fn(|i| {
                    let id = self.arena.exprs.borrow_mut().ternary(Ternary::Select, s.id, t[i].id, o[i].id);
                    self.with(id)
                })
            }
        }
    }
}

/// Helpers of formulas, generic over [`Real`].
pub mod math {
    use super::Real;

    /// The length of a 3-vector, in glam's order: `sqrt(x·x + y·y + z·z)`.
    #[inline(always)]
    pub fn len<R: Real>(p: [R; 3]) -> R {
        (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
    }
    #[inline(always)]
    pub fn len2<R: Real>(x: R, y: R) -> R {
        (x * x + y * y).sqrt()
    }
    /// `transpose(R) · p` for a row-major `R`.
    #[inline(always)]
    pub fn rotate_transposed<R: Real>(m: &[R], p: [R; 3]) -> [R; 3] {
        [m[0] * p[0] + m[3] * p[1] + m[6] * p[2], m[1] * p[0] + m[4] * p[1] + m[7] * p[2], m[2] * p[0] + m[5] * p[1] + m[8] * p[2]]
    }
    /// `.extrude(h)` (contract §5b): the profile's distance `d` at `p.xy`, cut to `|z| ≤ h / 2`.
    #[inline(always)]
    pub fn extrude<R: Real>(d: R, z: R, h: R) -> R {
        let w = [d, z.abs() - h / 2.0];
        let (x, y) = (w[0].max_f(0.0), w[1].max_f(0.0));
        w[0].max(w[1]).min_f(0.0) + (x * x + y * y).sqrt()
    }
    /// Box of half extents `b` with edges rounded by `r` (outer size kept).
    #[inline(always)]
    pub fn sd_box<R: Real>(p: [R; 3], b: [R; 3], r: R) -> R {
        let q = [p[0].abs() - b[0] + r, p[1].abs() - b[1] + r, p[2].abs() - b[2] + r];
        len(q.map(|c| c.max_f(0.0))) + q[0].max(q[1]).max(q[2]).min_f(0.0) - r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::EvalEnv;

    /// A formula with a branch gives the same value at f64 and as an expression.
    #[test]
    fn a_formula_is_the_same_over_both_kinds() {
        fn f<R: Real>(p: [R; 3]) -> R {
            let d = math::len(p) - 1.0;
            p[0].if_lt(p[1], || d * 2.0, || d.abs().max(p[2]).sqrt())
        }
        let arena = SymArena::default();
        let pt = [0, 1, 2].map(|i| {
            let id = arena.exprs.borrow_mut().point(i);
            arena.sym(id)
        });
        let e = f(pt).id;
        for k in 0..50 {
            let x = k as f64 * 0.37 - 9.0;
            let p = [x.sin() * 2.0, x.cos() * 1.5, x * 0.1];
            let v = arena.exprs.borrow().eval(e, &EvalEnv { point: p, time: 0.0, params: &[] });
            assert_eq!(v.to_bits(), f(p).to_bits(), "at {p:?}");
        }
    }
}
