//! Intervals of scalar expressions over every run-time input: what a radius, a rate or a matrix
//! entry can be while the program runs, from its constants and the ranges of its `param`s.
//!
//! Invariant: for every assignment of the inputs (`time` any real, each param in its range, the
//! point anywhere), the expression's value lies in its interval (NaN aside). Unknown is
//! `(-∞, ∞)`. The arithmetic (`unary`, `binary`, `ternary`) is defined once here; the CPU's
//! pruned evaluation over regions (`sdfc-eval`'s `expr_tape`) uses it with the point's box.

use crate::expr::{Binary, Expr, ExprId, Exprs, Ternary, Unary};
use crate::params::Param;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub const ANY: Interval = Interval { lo: f64::NEG_INFINITY, hi: f64::INFINITY };

    pub fn point(x: f64) -> Interval {
        Interval { lo: x, hi: x }
    }

    pub fn new(a: f64, b: f64) -> Interval {
        if a.is_nan() || b.is_nan() { Interval::ANY } else { Interval { lo: a.min(b), hi: a.max(b) } }
    }

    /// The largest `|x|` in the interval.
    pub fn magnitude(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    fn hull(xs: [f64; 4]) -> Interval {
        if xs.iter().any(|x| x.is_nan()) {
            return Interval::ANY;
        }
        Interval { lo: xs.iter().copied().fold(f64::INFINITY, f64::min), hi: xs.iter().copied().fold(f64::NEG_INFINITY, f64::max) }
    }
}

/// The interval of `e` over all run-time inputs (the point anywhere).
pub fn of(exprs: &Exprs, params: &[Param], e: ExprId) -> Interval {
    // Iteratively over the DAG, each subexpression once.
    let mut done: rustc_hash::FxHashMap<ExprId, Interval> = Default::default();
    for x in exprs.post_order(&[e], |_| true) {
        let i = |o: ExprId| done[&o];
        let v = match exprs.get(x) {
            Expr::Const(c) => Interval::point(c),
            Expr::Param(k) => params.get(k as usize).map_or(Interval::ANY, |p| Interval::new(p.min, p.max)),
            Expr::Time | Expr::Point(_) => Interval::ANY,
            Expr::Unary(op, a) => unary(op, i(a)),
            Expr::Binary(op, a, b) if a == b => square_or(op, i(a)),
            Expr::Binary(op, a, b) => binary(op, i(a), i(b)),
            Expr::Ternary(op, a, b, c) => ternary(op, i(a), i(b), i(c)),
        };
        done.insert(x, v);
    }
    done[&e]
}

/// `op(x, x)`: as [`binary`], tighter for a square, which is never negative.
pub fn square_or(op: Binary, x: Interval) -> Interval {
    match op {
        Binary::Mul => {
            let (l, h) = (x.lo * x.lo, x.hi * x.hi);
            if l.is_nan() || h.is_nan() {
                Interval::ANY
            } else if x.lo >= 0.0 || x.hi <= 0.0 {
                Interval { lo: l.min(h), hi: l.max(h) }
            } else {
                Interval { lo: 0.0, hi: l.max(h) }
            }
        }
        _ => binary(op, x, x),
    }
}

/// The interval of `op(a)` for every value of `a` in its interval.
pub fn unary(op: Unary, a: Interval) -> Interval {
    match op {
        Unary::Neg => Interval { lo: -a.hi, hi: -a.lo },
        Unary::Abs => {
            if a.lo >= 0.0 {
                a
            } else if a.hi <= 0.0 {
                Interval { lo: -a.hi, hi: -a.lo }
            } else {
                Interval { lo: 0.0, hi: a.magnitude() }
            }
        }
        Unary::Sin | Unary::Cos => Interval { lo: -1.0, hi: 1.0 },
        Unary::Sign => Interval { lo: -1.0, hi: 1.0 },
        Unary::Fract => Interval { lo: 0.0, hi: 1.0 },
        Unary::Radians => Interval::new(a.lo.to_radians(), a.hi.to_radians()),
        Unary::Degrees => Interval::new(a.lo.to_degrees(), a.hi.to_degrees()),
        Unary::Floor => Interval::new(a.lo.floor(), a.hi.floor()),
        Unary::Ceil => Interval::new(a.lo.ceil(), a.hi.ceil()),
        Unary::Round => Interval::new(a.lo.round(), a.hi.round()),
        Unary::Sqrt if a.lo >= 0.0 => Interval::new(a.lo.sqrt(), a.hi.sqrt()),
        Unary::Exp => Interval::new(a.lo.exp(), a.hi.exp()),
        Unary::Atan => Interval::new(a.lo.atan(), a.hi.atan()),
        _ => Interval::ANY,
    }
}

/// The interval of `op(a, b)` for every pair of values in `a` and `b`.
pub fn binary(op: Binary, a: Interval, b: Interval) -> Interval {
    match op {
        Binary::Add => Interval::new(a.lo + b.lo, a.hi + b.hi),
        Binary::Sub => Interval::new(a.lo - b.hi, a.hi - b.lo),
        Binary::Mul => Interval::hull([a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi]),
        Binary::Div if b.lo > 0.0 || b.hi < 0.0 => Interval::hull([a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi]),
        Binary::Min => Interval::new(a.lo.min(b.lo), a.hi.min(b.hi)),
        Binary::Max => Interval::new(a.lo.max(b.lo), a.hi.max(b.hi)),
        Binary::Step => Interval { lo: 0.0, hi: 1.0 },
        Binary::Atan2 => Interval { lo: -std::f64::consts::PI, hi: std::f64::consts::PI },
        _ => Interval::ANY,
    }
}

/// The interval of `op(a, b, c)` for every triple of values in `a`, `b` and `c`.
pub fn ternary(op: Ternary, a: Interval, b: Interval, c: Interval) -> Interval {
    match op {
        // min(max(x, lo), hi)
        Ternary::Clamp => Interval::new(a.lo.max(b.lo).min(c.lo), a.hi.max(b.hi).min(c.hi)),
        Ternary::Smoothstep => Interval { lo: 0.0, hi: 1.0 },
        Ternary::Mix => Interval::ANY,
        Ternary::Noise => Interval { lo: -crate::noise::NOISE_BOUND, hi: crate::noise::NOISE_BOUND },
        Ternary::Worley => Interval { lo: 0.0, hi: crate::noise::WORLEY_BOUND },
        Ternary::Select if a.hi < 0.0 => b,
        Ternary::Select if a.lo >= 0.0 => c,
        Ternary::Select => Interval::new(b.lo.min(c.lo), b.hi.max(c.hi)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sdfc_syntax::Span;

    #[test]
    fn intervals_hold_their_expressions() {
        let mut ex = Exprs::default();
        let params = vec![Param { name: "w".into(), default: 0.5, min: -1.0, max: 2.0, span: Span::default() }];
        let w = ex.param(0);
        let three = ex.constant(3.0);
        let m = ex.mul(w, three);
        let a = ex.unary(Unary::Abs, m);
        let n = ex.neg(a);
        assert_eq!(of(&ex, &params, m), Interval { lo: -3.0, hi: 6.0 });
        assert_eq!(of(&ex, &params, a), Interval { lo: 0.0, hi: 6.0 });
        assert_eq!(of(&ex, &params, n), Interval { lo: -6.0, hi: 0.0 });
        let t = ex.time();
        let s = ex.unary(Unary::Sin, t);
        assert_eq!(of(&ex, &params, s), Interval { lo: -1.0, hi: 1.0 });
        let d = ex.div(s, w);
        assert_eq!(of(&ex, &params, d), Interval::ANY);
    }
}
