//! Scalar expressions of the scene IR, in an arena with typed handles.
//!
//! Everything numeric in a scene (a radius, a matrix entry, a `field` body) is a scalar expression.
//! Vectors are arrays of handles, expanded component by component during elaboration. The builder
//! folds as it builds: an operation on constants is computed at once, in f64 (contract §1), so a
//! handle is a constant exactly when nothing it depends on varies at run time (`time`, a `param`,
//! or the point `p`).
//!
//! Invariant: no `Unary`/`Binary`/`Ternary` node has only `Const` operands.

use rustc_hash::FxHashMap as HashMap;

/// Handle of an expression in [`Exprs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ExprId(pub u32);

/// Three scalars: a vector of the language.
pub type V3 = [ExprId; 3];

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Unary {
    Neg,
    Abs,
    Sign,
    Floor,
    Ceil,
    Fract,
    Sqrt,
    Exp,
    Log,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Radians,
    Degrees,
    Round,
}

impl Unary {
    pub const ALL: [Unary; 18] = [
        Unary::Neg,
        Unary::Abs,
        Unary::Sign,
        Unary::Floor,
        Unary::Ceil,
        Unary::Fract,
        Unary::Sqrt,
        Unary::Exp,
        Unary::Log,
        Unary::Sin,
        Unary::Cos,
        Unary::Tan,
        Unary::Asin,
        Unary::Acos,
        Unary::Atan,
        Unary::Radians,
        Unary::Degrees,
        Unary::Round,
    ];
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Binary {
    Add,
    Sub,
    Mul,
    Div,
    /// Floored modulo, like GLSL `mod`: `a - b * floor(a / b)`.
    Mod,
    Min,
    Max,
    Pow,
    Atan2,
    Step,
}

impl Binary {
    pub const ALL: [Binary; 10] = [
        Binary::Add,
        Binary::Sub,
        Binary::Mul,
        Binary::Div,
        Binary::Mod,
        Binary::Min,
        Binary::Max,
        Binary::Pow,
        Binary::Atan2,
        Binary::Step,
    ];
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Ternary {
    Clamp,
    Mix,
    Smoothstep,
    /// `noise([a, b, c])` (`noise.rs`).
    Noise,
    /// `worley([a, b, c])` (`noise.rs`).
    Worley,
    /// `b` where `a < 0`, else `c` (a NaN `a` gives `c`): the branches of formulas written over
    /// [`crate::real::Real`]; not a function of the language.
    Select,
}

impl Ternary {
    pub const ALL: [Ternary; 6] = [Ternary::Clamp, Ternary::Mix, Ternary::Smoothstep, Ternary::Noise, Ternary::Worley, Ternary::Select];
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Expr {
    Const(f64),
    /// The `time` uniform, in seconds.
    Time,
    /// The `param` with this index in [`crate::Scene::params`].
    Param(u32),
    /// Component 0, 1 or 2 of the point `p` of the enclosing `field` or `.displace`.
    Point(u8),
    Unary(Unary, ExprId),
    Binary(Binary, ExprId, ExprId),
    Ternary(Ternary, ExprId, ExprId, ExprId),
}

/// Hashable key for hash-consing (f64 by bits).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Key {
    Const(u64),
    Time,
    Param(u32),
    Point(u8),
    Unary(Unary, ExprId),
    Binary(Binary, ExprId, ExprId),
    Ternary(Ternary, ExprId, ExprId, ExprId),
}

/// The expression arena. Structurally equal expressions share one handle.
#[derive(Clone, Debug, Default)]
pub struct Exprs {
    nodes: Vec<Expr>,
    dedup: HashMap<KeyWrap, ExprId>,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct KeyWrap(Key);
impl std::fmt::Debug for KeyWrap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("key")
    }
}

impl Exprs {
    pub fn get(&self, id: ExprId) -> Expr {
        self.nodes[id.0 as usize]
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    fn intern(&mut self, e: Expr) -> ExprId {
        let key = KeyWrap(match e {
            Expr::Const(v) => Key::Const(v.to_bits()),
            Expr::Time => Key::Time,
            Expr::Param(i) => Key::Param(i),
            Expr::Point(i) => Key::Point(i),
            Expr::Unary(o, a) => Key::Unary(o, a),
            Expr::Binary(o, a, b) => Key::Binary(o, a, b),
            Expr::Ternary(o, a, b, c) => Key::Ternary(o, a, b, c),
        });
        if let Some(&id) = self.dedup.get(&key) {
            return id;
        }
        let id = ExprId(self.nodes.len() as u32);
        self.nodes.push(e);
        self.dedup.insert(key, id);
        id
    }

    pub fn constant(&mut self, v: f64) -> ExprId {
        self.intern(Expr::Const(v))
    }

    pub fn time(&mut self) -> ExprId {
        self.intern(Expr::Time)
    }

    pub fn param(&mut self, index: u32) -> ExprId {
        self.intern(Expr::Param(index))
    }

    pub fn point(&mut self, axis: u8) -> ExprId {
        self.intern(Expr::Point(axis))
    }

    /// The value of a constant expression.
    pub fn as_const(&self, id: ExprId) -> Option<f64> {
        match self.get(id) {
            Expr::Const(v) => Some(v),
            _ => None,
        }
    }

    pub fn unary(&mut self, op: Unary, a: ExprId) -> ExprId {
        if let Some(x) = self.as_const(a) {
            return self.constant(apply_unary(op, x));
        }
        self.intern(Expr::Unary(op, a))
    }

    pub fn binary(&mut self, op: Binary, a: ExprId, b: ExprId) -> ExprId {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(apply_binary(op, x, y)),
            // Identities that keep run-time expressions small; all are exact in IEEE arithmetic
            // for finite operands.
            (Some(x), None) if x == 0.0 && op == Binary::Add => return b,
            (None, Some(y)) if y == 0.0 && matches!(op, Binary::Add | Binary::Sub) => return a,
            (Some(x), None) if x == 1.0 && op == Binary::Mul => return b,
            (None, Some(y)) if y == 1.0 && matches!(op, Binary::Mul | Binary::Div) => return a,
            _ => {}
        }
        self.intern(Expr::Binary(op, a, b))
    }

    pub fn ternary(&mut self, op: Ternary, a: ExprId, b: ExprId, c: ExprId) -> ExprId {
        if let (Some(x), Some(y), Some(z)) = (self.as_const(a), self.as_const(b), self.as_const(c)) {
            return self.constant(apply_ternary(op, x, y, z));
        }
        if op == Ternary::Select
            && let Some(x) = self.as_const(a)
        {
            return if x < 0.0 { b } else { c };
        }
        self.intern(Expr::Ternary(op, a, b, c))
    }

    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Add, a, b)
    }
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Sub, a, b)
    }
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Mul, a, b)
    }
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Div, a, b)
    }
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.unary(Unary::Neg, a)
    }

    /// Product of two row-major 3×3 matrices of expressions (folded when constant).
    pub fn mat3_mul(&mut self, a: &[ExprId; 9], b: &[ExprId; 9]) -> [ExprId; 9] {
        let zero = self.constant(0.0);
        let mut out = [zero; 9];
        for r in 0..3 {
            for c in 0..3 {
                let mut acc = zero;
                for k in 0..3 {
                    let m = self.mul(a[r * 3 + k], b[k * 3 + c]);
                    acc = self.add(acc, m);
                }
                out[r * 3 + c] = acc;
            }
        }
        out
    }

    /// The operands of an expression.
    pub fn operands(&self, id: ExprId) -> impl Iterator<Item = ExprId> {
        let (n, ops) = match self.get(id) {
            Expr::Unary(_, a) => (1, [a, a, a]),
            Expr::Binary(_, a, b) => (2, [a, b, b]),
            Expr::Ternary(_, a, b, c) => (3, [a, b, c]),
            _ => (0, [id; 3]),
        };
        ops.into_iter().take(n)
    }

    /// The subexpressions of `roots`, each once and after its operands: the order in which a DAG
    /// is evaluated without recursion (a chain of `let`s is as deep as it is long) and without
    /// unfolding it into a tree (which a DAG of shared values makes exponentially large). The
    /// operands of an expression that `expand` refuses are not visited; the expression itself is.
    pub fn post_order(&self, roots: &[ExprId], mut expand: impl FnMut(ExprId) -> bool) -> Vec<ExprId> {
        let mut seen = rustc_hash::FxHashSet::default();
        let mut order = vec![];
        let mut stack: Vec<(ExprId, bool)> = roots.iter().rev().map(|&r| (r, false)).collect();
        while let Some((e, operands_done)) = stack.pop() {
            if operands_done {
                order.push(e);
                continue;
            }
            if !seen.insert(e) {
                continue;
            }
            stack.push((e, true));
            if expand(e) {
                let ops: Vec<ExprId> = self.operands(e).collect();
                stack.extend(ops.into_iter().rev().filter(|o| !seen.contains(o)).map(|o| (o, false)));
            }
        }
        order
    }

    /// True when the expression depends on the point `p`.
    pub fn uses_point(&self, id: ExprId) -> bool {
        // As `eval`: recursion for the small expressions, each node once for a big one.
        let mut budget = RECURSION_BUDGET;
        self.uses_point_small(id, &mut budget)
            .unwrap_or_else(|| self.post_order(&[id], |_| true).into_iter().any(|e| matches!(self.get(e), Expr::Point(_))))
    }

    fn uses_point_small(&self, id: ExprId, budget: &mut u32) -> Option<bool> {
        *budget = budget.checked_sub(1)?;
        Some(match self.get(id) {
            Expr::Point(_) => true,
            Expr::Const(_) | Expr::Time | Expr::Param(_) => false,
            _ => {
                for o in self.operands(id) {
                    if self.uses_point_small(o, budget)? {
                        return Some(true);
                    }
                }
                false
            }
        })
    }

    /// Evaluates in f64 with the given run-time inputs.
    pub fn eval(&self, id: ExprId, env: &EvalEnv<'_>) -> f64 {
        // Recursion is fastest for the small expressions that are most of a scene's; a big
        // expression, whose tree may unfold a DAG exponentially, is evaluated once per node.
        let mut budget = RECURSION_BUDGET;
        match self.eval_small(id, env, &mut budget) {
            Some(v) => v,
            None => self.eval_shared(id, env),
        }
    }

    fn eval_small(&self, id: ExprId, env: &EvalEnv<'_>, budget: &mut u32) -> Option<f64> {
        *budget = budget.checked_sub(1)?;
        Some(match self.get(id) {
            Expr::Const(v) => v,
            Expr::Time => env.time,
            Expr::Param(i) => env.params.get(i as usize).copied().unwrap_or(0.0),
            Expr::Point(i) => env.point[i as usize],
            Expr::Unary(op, a) => apply_unary(op, self.eval_small(a, env, budget)?),
            Expr::Binary(op, a, b) => apply_binary(op, self.eval_small(a, env, budget)?, self.eval_small(b, env, budget)?),
            Expr::Ternary(op, a, b, c) => {
                let (x, y) = (self.eval_small(a, env, budget)?, self.eval_small(b, env, budget)?);
                apply_ternary(op, x, y, self.eval_small(c, env, budget)?)
            }
        })
    }

    /// [`Self::eval`] of `root` at each of `points` with the same `time` and `params`: the DAG
    /// ordered once, then each point a pass over it.
    pub fn eval_at(&self, root: ExprId, time: f64, params: &[f64], points: &[[f64; 3]]) -> Vec<f64> {
        let order = self.post_order(&[root], |_| true);
        let index: HashMap<ExprId, usize> = order.iter().enumerate().map(|(k, &e)| (e, k)).collect();
        let ops: Vec<(Expr, [usize; 3])> = order
            .iter()
            .map(|&e| {
                let mut o = [0; 3];
                for (k, x) in self.operands(e).enumerate() {
                    o[k] = index[&x];
                }
                (self.get(e), o)
            })
            .collect();
        // Points in batches, each operation once per batch: its match is paid once, and its
        // loop over the batch vectorises.
        const BATCH: usize = 32;
        let mut v = vec![[0.0; BATCH]; ops.len()];
        let mut out = Vec::with_capacity(points.len());
        for chunk in points.chunks(BATCH) {
            let n = chunk.len();
            for (k, (e, [a, b, c])) in ops.iter().enumerate() {
                let (done, rest) = v.split_at_mut(k);
                let o = &mut rest[0];
                match *e {
                    Expr::Const(x) => o.fill(x),
                    Expr::Time => o.fill(time),
                    Expr::Param(i) => o.fill(params.get(i as usize).copied().unwrap_or(0.0)),
                    Expr::Point(i) => (0..n).for_each(|l| o[l] = chunk[l][i as usize]),
                    Expr::Unary(op, _) => (0..BATCH).for_each(|l| o[l] = apply_unary(op, done[*a][l])),
                    Expr::Binary(op, ..) => (0..BATCH).for_each(|l| o[l] = apply_binary(op, done[*a][l], done[*b][l])),
                    Expr::Ternary(op, ..) => (0..BATCH).for_each(|l| o[l] = apply_ternary(op, done[*a][l], done[*b][l], done[*c][l])),
                }
            }
            out.extend_from_slice(&v[ops.len() - 1][..n]);
        }
        out
    }

    /// [`Self::eval`] of a big expression: every subexpression once, in the arena's order
    /// (operands before their users), over a per-thread table that a stamp clears.
    fn eval_shared(&self, id: ExprId, env: &EvalEnv<'_>) -> f64 {
        SHARED.with_borrow_mut(|t| {
            let n = self.nodes.len();
            if t.stamp.len() < n {
                t.stamp.resize(n, 0);
                t.value.resize(n, 0.0);
            }
            t.now = t.now.wrapping_add(1);
            if t.now == 0 {
                t.stamp.iter_mut().for_each(|s| *s = 0);
                t.now = 1;
            }
            let now = t.now;
            let mut stack = std::mem::take(&mut t.stack);
            stack.push((id, false));
            while let Some((e, operands_done)) = stack.pop() {
                let i = e.0 as usize;
                if t.stamp[i] == now {
                    continue;
                }
                let v = |o: ExprId| t.value[o.0 as usize];
                let value = match self.get(e) {
                    Expr::Const(v) => v,
                    Expr::Time => env.time,
                    Expr::Param(p) => env.params.get(p as usize).copied().unwrap_or(0.0),
                    Expr::Point(p) => env.point[p as usize],
                    _ if !operands_done => {
                        stack.push((e, true));
                        for o in self.operands(e) {
                            if t.stamp[o.0 as usize] != now {
                                stack.push((o, false));
                            }
                        }
                        continue;
                    }
                    Expr::Unary(op, a) => apply_unary(op, v(a)),
                    Expr::Binary(op, a, b) => apply_binary(op, v(a), v(b)),
                    Expr::Ternary(op, a, b, c) => apply_ternary(op, v(a), v(b), v(c)),
                };
                t.value[i] = value;
                t.stamp[i] = now;
            }
            t.stack = stack;
            t.value[id.0 as usize]
        })
    }
}

/// Nodes an expression may visit by recursion before [`Exprs::eval`] evaluates it as a DAG.
const RECURSION_BUDGET: u32 = 256;

/// The table of [`Exprs::eval_shared`]: a value per arena node, valid where its stamp is `now`.
#[derive(Default)]
struct SharedTable {
    now: u32,
    stamp: Vec<u32>,
    value: Vec<f64>,
    stack: Vec<(ExprId, bool)>,
}

thread_local! {
    static SHARED: std::cell::RefCell<SharedTable> = std::cell::RefCell::new(SharedTable::default());
}

/// Run-time inputs for evaluation: the point of the enclosing field, `time`, and param values.
#[derive(Clone, Copy, Debug)]
pub struct EvalEnv<'a> {
    pub point: [f64; 3],
    pub time: f64,
    pub params: &'a [f64],
}

#[inline]
pub fn apply_unary(op: Unary, x: f64) -> f64 {
    match op {
        Unary::Neg => -x,
        Unary::Abs => x.abs(),
        Unary::Sign => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
        Unary::Floor => x.floor(),
        Unary::Ceil => x.ceil(),
        Unary::Fract => x - x.floor(),
        Unary::Sqrt => x.sqrt(),
        Unary::Exp => x.exp(),
        Unary::Log => x.ln(),
        Unary::Sin => x.sin(),
        Unary::Cos => x.cos(),
        Unary::Tan => x.tan(),
        Unary::Asin => x.asin(),
        Unary::Acos => x.acos(),
        Unary::Atan => x.atan(),
        Unary::Radians => x.to_radians(),
        Unary::Degrees => x.to_degrees(),
        // WGSL's `round` rounds half to even.
        Unary::Round => x.round_ties_even(),
    }
}

#[inline]
pub fn apply_binary(op: Binary, a: f64, b: f64) -> f64 {
    match op {
        Binary::Add => a + b,
        Binary::Sub => a - b,
        Binary::Mul => a * b,
        Binary::Div => a / b,
        Binary::Mod => a - b * (a / b).floor(),
        Binary::Min => a.min(b),
        Binary::Max => a.max(b),
        Binary::Pow => a.powf(b),
        Binary::Atan2 => a.atan2(b),
        Binary::Step => {
            if b < a {
                0.0
            } else {
                1.0
            }
        }
    }
}

#[inline]
pub fn apply_ternary(op: Ternary, a: f64, b: f64, c: f64) -> f64 {
    match op {
        Ternary::Clamp => a.max(b).min(c),
        Ternary::Mix => a + (b - a) * c,
        Ternary::Smoothstep => {
            let t = ((c - a) / (b - a)).clamp(0.0, 1.0);
            t * t * (3.0 - 2.0 * t)
        }
        Ternary::Noise => crate::noise::noise([a, b, c]),
        Ternary::Worley => crate::noise::worley([a, b, c]),
        Ternary::Select => {
            if a < 0.0 {
                b
            } else {
                c
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_in_f64() {
        let mut e = Exprs::default();
        let three = e.constant(3.0);
        let tenth3 = e.constant(0.3);
        let q = e.div(three, tenth3);
        let f = e.unary(Unary::Floor, q);
        assert_eq!(e.as_const(f), Some(10.0));
        let m7 = e.constant(-7.0);
        let m = e.binary(Binary::Mod, m7, three);
        assert_eq!(e.as_const(m), Some(2.0));
    }

    #[test]
    fn run_time_values_stay_symbolic() {
        let mut e = Exprs::default();
        let t = e.time();
        let two = e.constant(2.0);
        let x = e.mul(t, two);
        assert_eq!(e.as_const(x), None);
        let env = EvalEnv { point: [0.0; 3], time: 1.5, params: &[] };
        assert_eq!(e.eval(x, &env), 3.0);
    }
}
