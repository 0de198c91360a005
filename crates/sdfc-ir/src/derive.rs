//! Derivatives of expressions: the partial derivatives of one expression with respect to some
//! of its leaves (the point's coordinates, `param`s), written as expressions in the same arena,
//! so that every evaluator that runs expressions (the tree, the tapes, WGSL) runs them too.
//!
//! The derivative is accumulated in reverse over the DAG (each node's adjoint is the sum of
//! what its users pass down), so one pass gives the partials with respect to every leaf asked
//! for at once, in expressions that share the value's own subexpressions; it is forward-mode
//! dual numbers' result written once as a program instead of carried at every evaluation. Each
//! operation's rule is in [`partials`], one arm per operation, and since every primitive's,
//! warp's and blend's formula is written in these operations (`crate::real`), their
//! derivatives follow from their one definition.
//!
//! Where an operation is not differentiable the derivative is one-sided, by these rules:
//! `min(a, b)` follows `b` where `b < a` and `a` otherwise (a tie takes `a`, the first
//! operand), `max` likewise with `b > a`; a selection follows the branch taken; `abs` at 0, `sign`, `floor`, `ceil`,
//! `round`, `step` and `fract`'s jumps have derivative 0 (`fract` is 1 between them); `sqrt` at 0
//! has derivative 0; `clamp` follows the bound it is held at. `noise` and `worley` are
//! differentiated by central differences of the function itself ([`NOISE_STEP`]).
//!
//! Invariant: where the expression is differentiable, each partial's value is the derivative of
//! the expression's value (to rounding); adjoints only flow into subexpressions that depend on
//! a leaf asked for.

use crate::expr::{Binary, ExprId, Exprs, Ternary, Unary};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

/// The step of the central differences of `noise` and `worley` in their argument (2⁻²⁰): both
/// are smooth within a cell (noise's fade is quintic; worley away from the planes where its
/// nearest point changes), where the error is of order step² plus the f64 rounding of the
/// difference, below 1e-9; a step this small straddles worley's creases only that close to them.
pub const NOISE_STEP: f64 = 1.0 / 1_048_576.0;

/// The partial derivatives of `root` with respect to each of `wrt` (leaves of the arena:
/// `Expr::Point`, `Expr::Param`, `Expr::Time`), in `wrt`'s order; 0 for a leaf `root` does
/// not depend on.
pub fn gradient(exprs: &mut Exprs, root: ExprId, wrt: &[ExprId]) -> Vec<ExprId> {
    gradient_with_noise_step(exprs, root, wrt, NOISE_STEP)
}

/// [`gradient`] with `noise` and `worley` differenced over `noise_step` instead of
/// [`NOISE_STEP`]: a program run in f32 (WGSL) needs a step far above the argument's rounding.
pub fn gradient_with_noise_step(exprs: &mut Exprs, root: ExprId, wrt: &[ExprId], noise_step: f64) -> Vec<ExprId> {
    let order = exprs.post_order(&[root], |_| true);
    let mut depends: HashSet<ExprId> = wrt.iter().copied().collect();
    for &e in &order {
        if exprs.operands(e).any(|o| depends.contains(&o)) {
            depends.insert(e);
        }
    }
    let zero = exprs.constant(0.0);
    let mut adjoint: HashMap<ExprId, ExprId> = HashMap::default();
    adjoint.insert(root, exprs.constant(1.0));
    for &e in order.iter().rev() {
        if !depends.contains(&e) || wrt.contains(&e) {
            continue;
        }
        let Some(&g) = adjoint.get(&e) else { continue };
        if exprs.as_const(g) == Some(0.0) {
            continue;
        }
        for (operand, d) in partials(exprs, e, g, noise_step, &|o| depends.contains(&o)) {
            let sum = match adjoint.get(&operand) {
                Some(&s) => exprs.add(s, d),
                None => d,
            };
            adjoint.insert(operand, sum);
        }
    }
    wrt.iter().map(|w| adjoint.get(w).copied().unwrap_or(zero)).collect()
}

/// `a · b`, 0 where either is the constant 0 (an adjoint of 0 stops there).
fn mul(x: &mut Exprs, a: ExprId, b: ExprId) -> ExprId {
    if x.as_const(a) == Some(0.0) || x.as_const(b) == Some(0.0) {
        return x.constant(0.0);
    }
    x.mul(a, b)
}

/// `g` where `s < 0`, else `h` ([`Ternary::Select`]).
fn select(x: &mut Exprs, s: ExprId, g: ExprId, h: ExprId) -> ExprId {
    if g == h {
        return g;
    }
    x.ternary(Ternary::Select, s, g, h)
}

/// What the adjoint `g` of expression `e` passes to each of its operands that `needs` says
/// depends on a leaf: `(operand, g · ∂e/∂operand)`.
fn partials(x: &mut Exprs, e: ExprId, g: ExprId, noise_step: f64, needs: &dyn Fn(ExprId) -> bool) -> Vec<(ExprId, ExprId)> {
    use crate::expr::Expr;
    let zero = x.constant(0.0);
    let mut out = Vec::with_capacity(3);
    match x.get(e) {
        Expr::Const(_) | Expr::Time | Expr::Param(_) | Expr::Point(_) => {}
        Expr::Unary(op, a) => {
            let d = match op {
                Unary::Neg => x.neg(g),
                Unary::Abs => {
                    let s = x.unary(Unary::Sign, a);
                    mul(x, g, s)
                }
                Unary::Sign | Unary::Floor | Unary::Ceil | Unary::Round => zero,
                Unary::Radians => {
                    let k = x.constant(std::f64::consts::PI / 180.0);
                    mul(x, g, k)
                }
                Unary::Degrees => {
                    let k = x.constant(180.0 / std::f64::consts::PI);
                    mul(x, g, k)
                }
                Unary::Fract => g,
                Unary::Sqrt => {
                    // g / (2 √a) where √a > 0, else 0.
                    let half = x.constant(0.5);
                    let h = mul(x, g, half);
                    let q = x.div(h, e);
                    let s = x.neg(e);
                    select(x, s, q, zero)
                }
                Unary::Exp => mul(x, g, e),
                Unary::Log => x.div(g, a),
                Unary::Sin => {
                    let c = x.unary(Unary::Cos, a);
                    mul(x, g, c)
                }
                Unary::Cos => {
                    let s = x.unary(Unary::Sin, a);
                    let m = mul(x, g, s);
                    x.neg(m)
                }
                Unary::Tan => {
                    let y2 = x.mul(e, e);
                    let one = x.constant(1.0);
                    let s = x.add(one, y2);
                    mul(x, g, s)
                }
                Unary::Asin | Unary::Acos => {
                    let one = x.constant(1.0);
                    let a2 = x.mul(a, a);
                    let r = x.sub(one, a2);
                    let r = x.unary(Unary::Sqrt, r);
                    let q = x.div(g, r);
                    if op == Unary::Asin { q } else { x.neg(q) }
                }
                Unary::Atan => {
                    let one = x.constant(1.0);
                    let a2 = x.mul(a, a);
                    let r = x.add(one, a2);
                    x.div(g, r)
                }
            };
            out.push((a, d));
        }
        Expr::Binary(op, a, b) => {
            let (da, db) = match op {
                Binary::Add => (g, g),
                Binary::Sub => (g, x.neg(g)),
                Binary::Mul => (mul(x, g, b), mul(x, g, a)),
                Binary::Div => {
                    let da = x.div(g, b);
                    let q = x.div(e, b);
                    let m = mul(x, g, q);
                    (da, x.neg(m))
                }
                Binary::Mod => {
                    let q = x.div(a, b);
                    let f = x.unary(Unary::Floor, q);
                    let m = mul(x, g, f);
                    (g, x.neg(m))
                }
                Binary::Min | Binary::Max => {
                    // `b` is the result where b < a (min) or a < b (max); a tie follows `a`.
                    let s = if op == Binary::Min { x.sub(b, a) } else { x.sub(a, b) };
                    (select(x, s, zero, g), select(x, s, g, zero))
                }
                Binary::Pow => {
                    let da = if needs(a) {
                        let one = x.constant(1.0);
                        let b1 = x.sub(b, one);
                        let p = x.binary(Binary::Pow, a, b1);
                        let k = mul(x, b, p);
                        mul(x, g, k)
                    } else {
                        zero
                    };
                    let db = if needs(b) {
                        // e · ln a where a > 0, else 0.
                        let l = x.unary(Unary::Log, a);
                        let k = mul(x, e, l);
                        let k = mul(x, g, k);
                        let s = x.neg(a);
                        select(x, s, k, zero)
                    } else {
                        zero
                    };
                    (da, db)
                }
                Binary::Atan2 => {
                    // atan2(a, b): ∂a = b / (a² + b²), ∂b = −a / (a² + b²).
                    let a2 = x.mul(a, a);
                    let b2 = x.mul(b, b);
                    let r = x.add(a2, b2);
                    let gr = x.div(g, r);
                    let m = mul(x, gr, a);
                    (mul(x, gr, b), x.neg(m))
                }
                Binary::Step => (zero, zero),
            };
            out.push((a, da));
            out.push((b, db));
        }
        Expr::Ternary(op, a, b, c) => match op {
            Ternary::Clamp => {
                // min(max(a, b), c): `c` where max(a, b) > c, else `b` where b > a, else `a`.
                let m = x.binary(Binary::Max, a, b);
                let over = x.sub(c, m);
                let under = x.sub(a, b);
                let to_max = select(x, over, zero, g);
                out.push((c, select(x, over, g, zero)));
                out.push((b, select(x, under, to_max, zero)));
                out.push((a, select(x, under, zero, to_max)));
            }
            Ternary::Mix => {
                // a + (b − a)·c.
                let one = x.constant(1.0);
                let rest = x.sub(one, c);
                out.push((a, mul(x, g, rest)));
                out.push((b, mul(x, g, c)));
                let ba = x.sub(b, a);
                out.push((c, mul(x, g, ba)));
            }
            Ternary::Smoothstep => {
                // t = clamp((c − a) / (b − a), 0, 1), e = t²(3 − 2t): de/dt = 6t(1 − t), which
                // is 0 where t is held at 0 or 1.
                let (zero_c, one) = (x.constant(0.0), x.constant(1.0));
                let w = x.sub(b, a);
                let ca = x.sub(c, a);
                let t = x.div(ca, w);
                let t = x.ternary(Ternary::Clamp, t, zero_c, one);
                let six = x.constant(6.0);
                let rest = x.sub(one, t);
                let k = x.mul(t, rest);
                let k = x.mul(six, k);
                let k = x.div(k, w);
                let gk = mul(x, g, k);
                out.push((c, gk));
                // ∂t/∂a = (t − 1) / w, ∂t/∂b = −t / w.
                let ta = x.sub(t, one);
                out.push((a, mul(x, gk, ta)));
                let tb = x.neg(t);
                out.push((b, mul(x, gk, tb)));
            }
            Ternary::Noise | Ternary::Worley => {
                let args = [a, b, c];
                let h = x.constant(noise_step);
                let inv = x.constant(0.5 / noise_step);
                for k in 0..3 {
                    if !needs(args[k]) {
                        continue;
                    }
                    let mut hi = args;
                    let mut lo = args;
                    hi[k] = x.add(args[k], h);
                    lo[k] = x.sub(args[k], h);
                    let fh = x.ternary(op, hi[0], hi[1], hi[2]);
                    let fl = x.ternary(op, lo[0], lo[1], lo[2]);
                    let df = x.sub(fh, fl);
                    let df = x.mul(df, inv);
                    out.push((args[k], mul(x, g, df)));
                }
            }
            Ternary::Select => {
                out.push((b, select(x, a, g, zero)));
                out.push((c, select(x, a, zero, g)));
            }
        },
    }
    out.retain(|&(o, d)| needs(o) && x.as_const(d) != Some(0.0));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::EvalEnv;

    /// Central differences of `e` in leaf `k` of `leaves` at `at`, and whether the function is
    /// smooth there (its one-sided differences agree).
    fn central(x: &Exprs, e: ExprId, params: &[f64], k: usize) -> Option<f64> {
        let f = |d: f64| {
            let mut q = params.to_vec();
            q[k] += d;
            x.eval(e, &EvalEnv { point: [0.0; 3], time: 0.0, params: &q })
        };
        let h = 1e-5;
        let (lo, mid, hi) = (f(-h), f(0.0), f(h));
        let (back, fwd) = ((mid - lo) / h, (hi - mid) / h);
        let tol = 1e-4 * (1.0 + back.abs().max(fwd.abs()));
        ((back - fwd).abs() < tol && mid.is_finite()).then_some((hi - lo) / (2.0 * h))
    }

    /// Every operation's derivative, in each operand, is its central difference wherever the
    /// operation is smooth, at points spread over its domain.
    #[test]
    fn every_operation_has_its_derivative() {
        let mut rng = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
        };
        let mut checked = 0;
        let mut ops: Vec<Box<dyn Fn(&mut Exprs, [ExprId; 3]) -> ExprId>> = vec![];
        for op in Unary::ALL {
            ops.push(Box::new(move |x, a| x.unary(op, a[0])));
        }
        for op in Binary::ALL {
            ops.push(Box::new(move |x, a| x.binary(op, a[0], a[1])));
        }
        for op in Ternary::ALL {
            ops.push(Box::new(move |x, a| x.ternary(op, a[0], a[1], a[2])));
        }
        for (n, make) in ops.iter().enumerate() {
            let mut x = Exprs::default();
            let leaves = [0, 1, 2].map(|i| x.param(i));
            let e = make(&mut x, leaves);
            let grad = gradient(&mut x, e, &leaves);
            let mut smooth = 0;
            for _ in 0..200 {
                let params = [next(), next(), next()];
                for k in 0..3 {
                    let Some(want) = central(&x, e, &params, k) else { continue };
                    let got = x.eval(grad[k], &EvalEnv { point: [0.0; 3], time: 0.0, params: &params });
                    assert!(
                        (got - want).abs() <= 1e-4 * (1.0 + want.abs()),
                        "operation {n} ({:?}), operand {k} at {params:?}: {got} against {want}",
                        x.get(e)
                    );
                    smooth += 1;
                }
            }
            assert!(smooth > 50, "operation {n} ({:?}) was smooth at only {smooth} samples", x.get(e));
            checked += 1;
        }
        assert_eq!(checked, Unary::ALL.len() + Binary::ALL.len() + Ternary::ALL.len());
    }

    /// The partials share the value's subexpressions, and a leaf not used has partial 0.
    #[test]
    fn partials_of_a_dag() {
        let mut x = Exprs::default();
        let [a, b, c] = [0, 1, 2].map(|i| x.param(i));
        // (a·b)² + sin(a·b)
        let ab = x.mul(a, b);
        let sq = x.mul(ab, ab);
        let s = x.unary(Unary::Sin, ab);
        let e = x.add(sq, s);
        let g = gradient(&mut x, e, &[a, b, c]);
        let env = EvalEnv { point: [0.0; 3], time: 0.0, params: &[0.7, -1.3, 5.0] };
        let v = 0.7 * -1.3;
        let want = 2.0 * v + f64::cos(v);
        assert!((x.eval(g[0], &env) - want * -1.3).abs() < 1e-12);
        assert!((x.eval(g[1], &env) - want * 0.7).abs() < 1e-12);
        assert_eq!(x.as_const(g[2]), Some(0.0));
    }
}
