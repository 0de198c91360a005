//! Intervals of scalar expressions over every run-time input: what a radius, a rate or a matrix
//! entry can be while the program runs, from its constants and the ranges of its `param`s.
//!
//! Invariant: for every assignment of the inputs (`time` any real, each param in its range, the
//! point anywhere), the expression's value lies in its interval (NaN aside). Unknown is
//! `(-∞, ∞)`.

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

/// The interval of `e` over all run-time inputs.
pub fn of(exprs: &Exprs, params: &[Param], e: ExprId) -> Interval {
    let i = |x| of(exprs, params, x);
    match exprs.get(e) {
        Expr::Const(c) => Interval::point(c),
        Expr::Param(k) => params.get(k as usize).map_or(Interval::ANY, |p| Interval::new(p.min, p.max)),
        Expr::Time | Expr::Point(_) => Interval::ANY,
        Expr::Unary(op, a) => {
            let a = i(a);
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
        Expr::Binary(op, a, b) => {
            let (a, b) = (i(a), i(b));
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
        Expr::Ternary(Ternary::Clamp, x, lo, hi) => {
            let (x, lo, hi) = (i(x), i(lo), i(hi));
            // min(max(x, lo), hi)
            Interval::new(x.lo.max(lo.lo).min(hi.lo), x.hi.max(lo.hi).min(hi.hi))
        }
        Expr::Ternary(Ternary::Smoothstep, ..) => Interval { lo: 0.0, hi: 1.0 },
        Expr::Ternary(Ternary::Mix, ..) => Interval::ANY,
        Expr::Ternary(Ternary::Noise, ..) => Interval { lo: -crate::noise::NOISE_BOUND, hi: crate::noise::NOISE_BOUND },
        Expr::Ternary(Ternary::Worley, ..) => Interval { lo: 0.0, hi: crate::noise::WORLEY_BOUND },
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
