//! The expression tape: one expression of the point (a `field`'s or a profile's body, a
//! displacement) lowered for one frame to a flat program of scalar operations over registers,
//! as fidget's VM does, and shortened over a region of space by interval arithmetic.
//!
//! Over a box of points, [`ExprTape::interval`] bounds every value of the program
//! (`sdfc_ir::interval`'s arithmetic) and notes, for each `min` and `max`, whether one side is
//! below (or above) the other everywhere in the box; [`ExprTape::simplify`] then drops the side
//! that cannot matter there and everything only it used. Inside the box the shortened tape
//! computes the same operations on the same values as the whole one, so its results are the
//! same (to rounding where two sides' bounds touch). [`ExprTape::grid`] evaluates a grid of
//! points this way, tile by tile, fidget's and MPR's scheme.
//!
//! A tape may have several results (an expression and its partial derivatives, which share
//! most of their values): [`ExprTape::new_many`] and [`ExprTape::eval_many`].
//!
//! Invariant: the program is in SSA form, each value after its operands, and its results are
//! listed by index, the first the one that intervals bound; [`Code`], the registers it runs in,
//! is derived from it and never edited.

use rayon::prelude::*;
use sdfc_ir::expr::{Binary, EvalEnv, Expr, ExprId, Exprs, Ternary, Unary, apply_binary, apply_ternary, apply_unary};
use sdfc_ir::interval::{self, Interval};

/// Points evaluated together.
pub const EXPR_LANES: usize = 64;
type Lanes = [f64; EXPR_LANES];

/// One value of the program; operands are indices of earlier values.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Value {
    Const(f64),
    /// Coordinate 0, 1 or 2 of the point.
    Input(u8),
    Unary(Unary, u32),
    Binary(Binary, u32, u32),
    Ternary(Ternary, u32, u32, u32),
}

/// What interval arithmetic over a box found of one `min` or `max`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    /// Either side may be the result somewhere in the box.
    Both,
    /// The first operand is the result everywhere in the box.
    First,
    /// The second operand is.
    Second,
}

/// One frame's expression of the point, ready to evaluate and to shorten.
#[derive(Clone, Debug)]
pub struct ExprTape {
    values: Vec<Value>,
    /// The values that are results, by index.
    outputs: Vec<u32>,
    code: Code,
}

/// The program in registers: constants and the point's coordinates in registers of their own,
/// each operation's result in a register freed after its operands' last use.
#[derive(Clone, Debug)]
struct Code {
    ops: Vec<Op>,
    registers: usize,
    consts: Vec<(u32, f64)>,
    inputs: Vec<(u8, u32)>,
    /// The results' registers.
    outs: Vec<u32>,
}

#[derive(Clone, Copy, Debug)]
enum Op {
    Unary(Unary, u32, u32),
    Binary(Binary, u32, u32, u32),
    Ternary(Ternary, u32, u32, u32, u32),
}

/// One thread's working memory for evaluating tapes.
#[derive(Default)]
pub struct ExprScratch {
    registers: Vec<Lanes>,
    intervals: Vec<Interval>,
    choices: Vec<Choice>,
}

impl ExprTape {
    /// The tape of `root` with `time` and `params` known: everything that does not depend on
    /// the point folded to a constant.
    pub fn new(exprs: &Exprs, root: ExprId, time: f64, params: &[f64]) -> ExprTape {
        let uses_point = point_dependence(exprs, root);
        let env = EvalEnv { point: [0.0; 3], time, params };
        let order = exprs.post_order(&[root], |e| uses_point.contains(&e));
        ExprTape::lower(exprs, &order, &|e| uses_point.contains(&e), &|e| exprs.eval(e, &env))
    }

    /// The tape of several expressions of the point at once, their shared values computed once:
    /// [`Self::eval_many`] gives each `roots`' value, in order.
    pub fn new_many(exprs: &Exprs, roots: &[ExprId], time: f64, params: &[f64]) -> ExprTape {
        assert!(!roots.is_empty(), "a tape has a result");
        let mut uses_point = rustc_hash::FxHashSet::default();
        for &r in roots {
            uses_point.extend(point_dependence(exprs, r));
        }
        let env = EvalEnv { point: [0.0; 3], time, params };
        let order = exprs.post_order(roots, |e| uses_point.contains(&e));
        let (values, index) = lower_values(exprs, &order, &|e| uses_point.contains(&e), &|e| exprs.eval(e, &env));
        let outputs = roots.iter().map(|r| index[r]).collect();
        ExprTape::of_values(values, outputs)
    }

    /// The tape of an expression given as its `order` (`Exprs::post_order` of its root, not
    /// expanded past what does not depend on the point: the root last), which subexpressions
    /// depend on the point, and the values of those that do not (the scene tape's builder knows
    /// all three).
    pub fn lower(exprs: &Exprs, order: &[ExprId], uses_point: &dyn Fn(ExprId) -> bool, value: &dyn Fn(ExprId) -> f64) -> ExprTape {
        let (values, _) = lower_values(exprs, order, uses_point, value);
        let last = values.len() as u32 - 1;
        ExprTape::of_values(values, vec![last])
    }

    fn of_values(values: Vec<Value>, outputs: Vec<u32>) -> ExprTape {
        let code = Code::of(&values, &outputs);
        ExprTape { values, outputs, code }
    }

    /// The number of results.
    pub fn outputs(&self) -> usize {
        self.outputs.len()
    }

    /// The number of values of the program: what simplification shortens.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The registers [`Self::eval`] needs.
    pub fn registers(&self) -> usize {
        self.code.registers
    }

    /// The values at up to [`EXPR_LANES`] points, given by coordinates, into `out`.
    pub fn eval(&self, scratch: &mut ExprScratch, x: &[f64], y: &[f64], z: &[f64], out: &mut [f64]) {
        let n = out.len();
        assert!(n <= EXPR_LANES && x.len() >= n && y.len() >= n && z.len() >= n);
        if scratch.registers.len() < self.code.registers {
            scratch.registers.resize(self.code.registers, [0.0; EXPR_LANES]);
        }
        let regs = &mut scratch.registers[..self.code.registers];
        for &(a, r) in &self.code.inputs {
            let src = [x, y, z][a as usize];
            regs[r as usize][..n].copy_from_slice(&src[..n]);
        }
        for &(r, c) in &self.code.consts {
            regs[r as usize][..n].fill(c);
        }
        self.code.run(regs, n.next_multiple_of(8).min(EXPR_LANES));
        out.copy_from_slice(&regs[self.code.outs[0] as usize][..n]);
    }

    /// Every result at `points`: `out[k]` holds result `k`'s values, one per point, in order
    /// (each of length `points.len()`).
    pub fn eval_many(&self, scratch: &mut ExprScratch, points: &[[f64; 3]], out: &mut [Vec<f64>]) {
        assert_eq!(out.len(), self.outputs.len());
        if scratch.registers.len() < self.code.registers {
            scratch.registers.resize(self.code.registers, [0.0; EXPR_LANES]);
        }
        for o in out.iter_mut() {
            o.resize(points.len(), 0.0);
        }
        for (c, pts) in points.chunks(EXPR_LANES).enumerate() {
            let n = pts.len();
            let regs = &mut scratch.registers[..self.code.registers];
            for &(a, r) in &self.code.inputs {
                for (k, p) in pts.iter().enumerate() {
                    regs[r as usize][k] = p[a as usize];
                }
            }
            for &(r, v) in &self.code.consts {
                regs[r as usize][..n].fill(v);
            }
            self.code.run(regs, n.next_multiple_of(8).min(EXPR_LANES));
            for (o, &r) in out.iter_mut().zip(&self.code.outs) {
                o[c * EXPR_LANES..c * EXPR_LANES + n].copy_from_slice(&regs[r as usize][..n]);
            }
        }
    }

    /// The value's interval over the box `region` (one interval per coordinate), and in
    /// `scratch` the choice of every `min` and `max` there.
    pub fn interval(&self, scratch: &mut ExprScratch, region: [Interval; 3]) -> Interval {
        let iv = &mut scratch.intervals;
        iv.clear();
        scratch.choices.clear();
        scratch.choices.resize(self.values.len(), Choice::Both);
        for (k, v) in self.values.iter().enumerate() {
            let i = match *v {
                Value::Const(c) => Interval::point(c),
                Value::Input(a) => region[a as usize],
                Value::Unary(op, a) => interval::unary(op, iv[a as usize]),
                Value::Binary(op, a, b) if a == b => interval::square_or(op, iv[a as usize]),
                Value::Binary(op, a, b) => {
                    let (x, y) = (iv[a as usize], iv[b as usize]);
                    scratch.choices[k] = match op {
                        Binary::Min if x.hi < y.lo => Choice::First,
                        Binary::Min if y.hi < x.lo => Choice::Second,
                        Binary::Max if x.lo > y.hi => Choice::First,
                        Binary::Max if y.lo > x.hi => Choice::Second,
                        _ => Choice::Both,
                    };
                    match scratch.choices[k] {
                        Choice::First => x,
                        Choice::Second => y,
                        Choice::Both => interval::binary(op, x, y),
                    }
                }
                Value::Ternary(op, a, b, c) => interval::ternary(op, iv[a as usize], iv[b as usize], iv[c as usize]),
            };
            iv.push(i);
        }
        iv[self.outputs[0] as usize]
    }

    /// The tape with the sides of `min` and `max` that [`Self::interval`] left in `scratch` as
    /// unable to matter dropped, and what only they used; `None` when nothing was dropped.
    pub fn simplify(&self, scratch: &ExprScratch) -> Option<ExprTape> {
        let choices = &scratch.choices;
        if !choices.iter().any(|&c| c != Choice::Both) {
            return None;
        }
        let n = self.values.len();
        // What each value is, once the chosen sides stand for their `min` or `max`.
        let mut alias: Vec<u32> = (0..n as u32).collect();
        for k in 0..n {
            if let Value::Binary(_, a, b) = self.values[k] {
                alias[k] = match choices[k] {
                    Choice::First => alias[a as usize],
                    Choice::Second => alias[b as usize],
                    Choice::Both => k as u32,
                };
            }
        }
        let mut live = vec![false; n];
        for &o in &self.outputs {
            live[alias[o as usize] as usize] = true;
        }
        for k in (0..n).rev() {
            if live[k] && alias[k] == k as u32 {
                for o in operands(&self.values[k]) {
                    live[alias[o as usize] as usize] = true;
                }
            }
        }
        let mut new_index = vec![u32::MAX; n];
        let mut values = Vec::with_capacity(n);
        for k in 0..n {
            if !live[k] || alias[k] != k as u32 {
                continue;
            }
            let m = |o: u32| new_index[alias[o as usize] as usize];
            let v = match self.values[k] {
                v @ (Value::Const(_) | Value::Input(_)) => v,
                Value::Unary(op, a) => Value::Unary(op, m(a)),
                Value::Binary(op, a, b) => Value::Binary(op, m(a), m(b)),
                Value::Ternary(op, a, b, c) => Value::Ternary(op, m(a), m(b), m(c)),
            };
            new_index[k] = values.len() as u32;
            values.push(v);
        }
        let outputs = self.outputs.iter().map(|&o| new_index[alias[o as usize] as usize]).collect();
        Some(ExprTape::of_values(values, outputs))
    }

    /// The values at `points` (any number, in any order) into `out`: in runs of consecutive
    /// points, each run's box bounded by interval arithmetic and the run evaluated with the
    /// tape shortened there ([`POINT_RUNS`], from the longest), so that points given in an
    /// order that keeps neighbours together (the pixels of an image, row by row) are
    /// evaluated by short tapes.
    pub fn eval_points(&self, scratch: &mut ExprScratch, points: &[[f64; 3]], out: &mut [f64]) {
        assert_eq!(points.len(), out.len());
        self.eval_run(scratch, points, out, 0);
    }

    fn eval_run(&self, scratch: &mut ExprScratch, points: &[[f64; 3]], out: &mut [f64], level: usize) {
        if level == POINT_RUNS.len() {
            let (mut x, mut y, mut z) = ([0.0; EXPR_LANES], [0.0; EXPR_LANES], [0.0; EXPR_LANES]);
            for (pts, o) in points.chunks(EXPR_LANES).zip(out.chunks_mut(EXPR_LANES)) {
                for (k, p) in pts.iter().enumerate() {
                    (x[k], y[k], z[k]) = (p[0], p[1], p[2]);
                }
                self.eval(scratch, &x, &y, &z, o);
            }
            return;
        }
        for (pts, o) in points.chunks(POINT_RUNS[level]).zip(out.chunks_mut(POINT_RUNS[level])) {
            let mut region = [Interval { lo: f64::INFINITY, hi: f64::NEG_INFINITY }; 3];
            for p in pts {
                for a in 0..3 {
                    region[a] = Interval { lo: region[a].lo.min(p[a]), hi: region[a].hi.max(p[a]) };
                }
            }
            // A NaN coordinate leaves its axis unbounded.
            for (a, r) in region.iter_mut().enumerate() {
                if pts.iter().any(|p| p[a].is_nan()) {
                    *r = Interval::ANY;
                }
            }
            self.interval(scratch, region);
            match self.simplify(scratch) {
                Some(shorter) => shorter.eval_run(scratch, pts, o, level + 1),
                None => self.eval_run(scratch, pts, o, level + 1),
            }
        }
    }

    /// The values at the centres of a `width × height` grid of cells, row by row: cell `(i, j)`
    /// is centred at `origin + (i + ½)·du + (j + ½)·dv`, with `du` and `dv` along axes. Tiles
    /// of cells are bounded by interval arithmetic and evaluated with the tape shortened there;
    /// with `signs_only`, a tile whose interval has one sign is filled with the end of it
    /// nearest zero instead (the sign is exact, the value is not a distance).
    pub fn grid(&self, origin: [f64; 3], du: [f64; 3], dv: [f64; 3], width: usize, height: usize, signs_only: bool) -> Vec<f64> {
        let mut out = vec![0.0; width * height];
        let g = Grid { origin, du, dv, width, signs_only };
        let tiles_x = width.div_ceil(TILES[0]);
        out.par_chunks_mut(width * TILES[0]).enumerate().for_each_init(ExprScratch::default, |scratch, (ty, rows)| {
            for tx in 0..tiles_x {
                let (i0, j0) = (tx * TILES[0], ty * TILES[0]);
                let w = TILES[0].min(width - i0);
                let h = TILES[0].min(height - j0);
                g.tile(self, scratch, rows, j0, [i0, j0, w, h], 0);
            }
        });
        out
    }
}

/// The lengths of the runs of points [`ExprTape::eval_points`] bounds, from the longest.
const POINT_RUNS: [usize; 2] = [4096, 512];

/// The sizes of the tiles [`ExprTape::grid`] bounds, from the largest.
const TILES: [usize; 2] = [128, 32];

struct Grid {
    origin: [f64; 3],
    du: [f64; 3],
    dv: [f64; 3],
    width: usize,
    signs_only: bool,
}

impl Grid {
    /// The point at the centre of cell `(i, j)`, for fractional `i` and `j` too.
    fn at(&self, i: f64, j: f64) -> [f64; 3] {
        std::array::from_fn(|a| self.origin[a] + i * self.du[a] + j * self.dv[a])
    }

    /// Tile `[i0, j0, w, h]` (cells) at level `level` of [`TILES`], written into `rows`, the
    /// rows of the grid from row `row0` on.
    fn tile(&self, tape: &ExprTape, scratch: &mut ExprScratch, rows: &mut [f64], row0: usize, t: [usize; 4], level: usize) {
        let [i0, j0, w, h] = t;
        let (a, b) = (self.at(i0 as f64 + 0.5, j0 as f64 + 0.5), self.at((i0 + w) as f64 - 0.5, (j0 + h) as f64 - 0.5));
        let region: [Interval; 3] = std::array::from_fn(|k| Interval::new(a[k], b[k]));
        let whole = tape.interval(scratch, region);
        if self.signs_only && (whole.lo > 0.0 || whole.hi < 0.0) {
            let v = if whole.lo > 0.0 { whole.lo } else { whole.hi };
            for j in j0..j0 + h {
                rows[(j - row0) * self.width + i0..][..w].fill(v);
            }
            return;
        }
        let shorter = tape.simplify(scratch);
        let tape = shorter.as_ref().unwrap_or(tape);
        if level + 1 < TILES.len() {
            let s = TILES[level + 1];
            for sj in (j0..j0 + h).step_by(s) {
                for si in (i0..i0 + w).step_by(s) {
                    let sub = [si, sj, s.min(i0 + w - si), s.min(j0 + h - sj)];
                    self.tile(tape, scratch, rows, row0, sub, level + 1);
                }
            }
            return;
        }
        // The cells of the smallest tile, a row's run at a time, in batches.
        let (mut x, mut y, mut z) = ([0.0; EXPR_LANES], [0.0; EXPR_LANES], [0.0; EXPR_LANES]);
        let mut d = [0.0; EXPR_LANES];
        for j in j0..j0 + h {
            let row = &mut rows[(j - row0) * self.width + i0..][..w];
            for (c, out) in row.chunks_mut(EXPR_LANES).enumerate() {
                for (k, _) in out.iter().enumerate() {
                    let p = self.at((i0 + c * EXPR_LANES + k) as f64 + 0.5, j as f64 + 0.5);
                    (x[k], y[k], z[k]) = (p[0], p[1], p[2]);
                }
                let n = out.len();
                tape.eval(scratch, &x, &y, &z, &mut d[..n]);
                out.copy_from_slice(&d[..n]);
            }
        }
    }
}

fn operands(v: &Value) -> impl Iterator<Item = u32> {
    let (n, o) = match *v {
        Value::Unary(_, a) => (1, [a, a, a]),
        Value::Binary(_, a, b) => (2, [a, b, b]),
        Value::Ternary(_, a, b, c) => (3, [a, b, c]),
        Value::Const(_) | Value::Input(_) => (0, [0; 3]),
    };
    o.into_iter().take(n)
}

/// The subexpressions of `root` that depend on the point.
fn point_dependence(exprs: &Exprs, root: ExprId) -> rustc_hash::FxHashSet<ExprId> {
    let mut uses = rustc_hash::FxHashSet::default();
    for e in exprs.post_order(&[root], |_| true) {
        if matches!(exprs.get(e), Expr::Point(_)) || exprs.operands(e).any(|o| uses.contains(&o)) {
            uses.insert(e);
        }
    }
    uses
}

/// The values of an expression given as its `order` (see [`ExprTape::lower`]), and each
/// expression's value index.
fn lower_values(
    exprs: &Exprs,
    order: &[ExprId],
    uses_point: &dyn Fn(ExprId) -> bool,
    value: &dyn Fn(ExprId) -> f64,
) -> (Vec<Value>, rustc_hash::FxHashMap<ExprId, u32>) {
    let mut index: rustc_hash::FxHashMap<ExprId, u32> = Default::default();
    let mut values = Vec::with_capacity(order.len());
    for &e in order {
        let v = if !uses_point(e) {
            Value::Const(value(e))
        } else {
            let i = |o: ExprId| index[&o];
            match exprs.get(e) {
                Expr::Point(a) => Value::Input(a),
                Expr::Unary(op, a) => Value::Unary(op, i(a)),
                Expr::Binary(op, a, b) => Value::Binary(op, i(a), i(b)),
                Expr::Ternary(op, a, b, c) => Value::Ternary(op, i(a), i(b), i(c)),
                Expr::Const(_) | Expr::Time | Expr::Param(_) => unreachable!("these do not depend on the point"),
            }
        };
        index.insert(e, values.len() as u32);
        values.push(v);
    }
    (values, index)
}

impl Code {
    fn of(values: &[Value], outputs: &[u32]) -> Code {
        let n = values.len();
        let mut last_use = vec![0usize; n];
        for (k, v) in values.iter().enumerate() {
            for o in operands(v) {
                last_use[o as usize] = k;
            }
        }
        for &o in outputs {
            last_use[o as usize] = usize::MAX;
        }
        let mut reg = vec![0u32; n];
        let (mut consts, mut inputs, mut ops) = (vec![], vec![], Vec::with_capacity(n));
        let mut registers = 0u32;
        let mut fresh = || {
            registers += 1;
            registers - 1
        };
        // Constants and the coordinates first, in registers no operation writes.
        for (k, v) in values.iter().enumerate() {
            match *v {
                Value::Const(c) => {
                    reg[k] = fresh();
                    consts.push((reg[k], c));
                }
                Value::Input(a) => {
                    reg[k] = fresh();
                    inputs.push((a, reg[k]));
                }
                _ => {}
            }
        }
        let mut free: Vec<u32> = vec![];
        for (k, v) in values.iter().enumerate() {
            if matches!(v, Value::Const(_) | Value::Input(_)) {
                continue;
            }
            // The result's register is taken while the operands are still held, so that no
            // operation writes a register it reads.
            let out = free.pop().unwrap_or_else(&mut fresh);
            reg[k] = out;
            let r = |o: u32| reg[o as usize];
            ops.push(match *v {
                Value::Unary(op, a) => Op::Unary(op, r(a), out),
                Value::Binary(op, a, b) => Op::Binary(op, r(a), r(b), out),
                Value::Ternary(op, a, b, c) => Op::Ternary(op, r(a), r(b), r(c), out),
                Value::Const(_) | Value::Input(_) => unreachable!("skipped above"),
            });
            let mut seen = [u32::MAX; 3];
            for (s, o) in operands(v).enumerate() {
                let fixed = matches!(values[o as usize], Value::Const(_) | Value::Input(_));
                if last_use[o as usize] == k && !fixed && !seen.contains(&o) {
                    free.push(reg[o as usize]);
                }
                seen[s] = o;
            }
        }
        drop(fresh);
        Code { ops, registers: registers as usize, consts, inputs, outs: outputs.iter().map(|&o| reg[o as usize]).collect() }
    }

    fn run(&self, regs: &mut [Lanes], m: usize) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F, checked just above.
                return unsafe { self.run_avx512(regs, m) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, checked just above.
                return unsafe { self.run_avx2(regs, m) };
            }
        }
        self.run_any(regs, m)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn run_avx512(&self, regs: &mut [Lanes], m: usize) {
        self.run_any(regs, m)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2(&self, regs: &mut [Lanes], m: usize) {
        self.run_any(regs, m)
    }

    #[inline(always)]
    fn run_any(&self, regs: &mut [Lanes], m: usize) {
        assert!(self.registers <= regs.len());
        let base = regs.as_mut_ptr();
        // SAFETY: every register is below `self.registers` ≤ `regs.len()` (`Code::of` numbers
        // them), and no operation's result register is one of its operands' (`Code::of` takes
        // it while they are held), so the `&mut` never aliases a `&`.
        let r = |i: u32| -> &Lanes { unsafe { &*base.add(i as usize) } };
        let w = |i: u32| -> &mut Lanes { unsafe { &mut *base.add(i as usize) } };
        for op in &self.ops {
            match *op {
                Op::Unary(op, a, out) => {
                    let (a, o) = (r(a), w(out));
                    macro_rules! each {
                        ($($u:ident),*) => {
                            match op {
                                $(Unary::$u => for k in 0..m { o[k] = apply_unary(Unary::$u, a[k]); },)*
                            }
                        };
                    }
                    each!(Neg, Abs, Sign, Floor, Ceil, Fract, Sqrt, Exp, Log, Sin, Cos, Tan, Asin, Acos, Atan, Radians, Degrees, Round);
                }
                Op::Binary(op, a, b, out) => {
                    let (a, b, o) = (r(a), r(b), w(out));
                    macro_rules! each {
                        ($($u:ident),*) => {
                            match op {
                                $(Binary::$u => for k in 0..m { o[k] = apply_binary(Binary::$u, a[k], b[k]); },)*
                            }
                        };
                    }
                    each!(Add, Sub, Mul, Div, Mod, Min, Max, Pow, Atan2, Step);
                }
                Op::Ternary(op, a, b, c, out) => {
                    let (a, b, c, o) = (r(a), r(b), r(c), w(out));
                    for k in 0..m {
                        o[k] = apply_ternary(op, a[k], b[k], c[k]);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A field of shared values with many `min`s and `max`s, as Prospero is: circles around
    /// points of the plane, combined.
    fn circles(seed: u64, n: usize) -> (Exprs, ExprId) {
        let mut ex = Exprs::default();
        let mut s = seed;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let (x, y) = (ex.point(0), ex.point(1));
        let mut values: Vec<ExprId> = vec![];
        for i in 0..n {
            let (cx, cy, r) = (ex.constant(next() * 2.0 - 1.0), ex.constant(next() * 2.0 - 1.0), ex.constant(next() * 0.2));
            let (dx, dy) = (ex.sub(x, cx), ex.sub(y, cy));
            let (dx2, dy2) = (ex.mul(dx, dx), ex.mul(dy, dy));
            let s2 = ex.add(dx2, dy2);
            let len = ex.unary(Unary::Sqrt, s2);
            let c = ex.sub(len, r);
            let v = match (i, (next() * 3.0) as u32) {
                (0, _) => c,
                (_, 0) => ex.binary(Binary::Max, values[i - 1], c),
                (_, 1) => {
                    let nc = ex.neg(c);
                    ex.binary(Binary::Max, values[i - 1], nc)
                }
                _ => {
                    let back = values[((next() * i as f64) as usize).min(i - 1)];
                    let m = ex.binary(Binary::Min, values[i - 1], c);
                    ex.binary(Binary::Min, m, back)
                }
            };
            values.push(v);
        }
        (ex, *values.last().unwrap())
    }

    fn direct(tape: &ExprTape, p: [f64; 3]) -> f64 {
        let mut s = ExprScratch::default();
        let mut out = [0.0];
        tape.eval(&mut s, &[p[0]], &[p[1]], &[p[2]], &mut out);
        out[0]
    }

    /// The tape computes what the tree evaluator of the expression computes.
    #[test]
    fn the_tape_agrees_with_the_expression() {
        let (ex, root) = circles(3, 200);
        let tape = ExprTape::new(&ex, root, 0.0, &[]);
        for k in 0..500 {
            let p = [(k as f64 * 0.37).sin(), (k as f64 * 0.73).cos(), 0.0];
            let want = ex.eval(root, &EvalEnv { point: p, time: 0.0, params: &[] });
            assert_eq!(direct(&tape, p), want, "at {p:?}");
        }
    }

    proptest! {
        /// Over any box, the shortened tape agrees with the whole one at every point of the box,
        /// the interval holds every value, and the tape is no longer.
        #[test]
        fn shortened_tapes_agree_inside_their_boxes(seed in 0u64..1000, cx in -1.0f64..1.0, cy in -1.0f64..1.0, r in 0.001f64..0.5) {
            let (ex, root) = circles(seed, 120);
            let tape = ExprTape::new(&ex, root, 0.0, &[]);
            let mut s = ExprScratch::default();
            let iv = tape.interval(&mut s, [Interval::new(cx - r, cx + r), Interval::new(cy - r, cy + r), Interval::point(0.0)]);
            let short = tape.simplify(&s);
            let short = short.as_ref().unwrap_or(&tape);
            prop_assert!(short.len() <= tape.len());
            for k in 0..40 {
                let t = k as f64 / 39.0;
                let p = [cx - r + 2.0 * r * t, cy + r - 2.0 * r * (t * 7.0).fract(), 0.0];
                let (a, b) = (direct(&tape, p), direct(short, p));
                prop_assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b} at {p:?}");
                prop_assert!(iv.lo - 1e-12 <= a && a <= iv.hi + 1e-12, "{a} outside {iv:?}");
            }
        }
    }

    /// Points evaluated in runs agree with the whole tape, in any order, NaN included.
    #[test]
    fn points_in_runs_agree_with_the_whole_tape() {
        let (ex, root) = circles(5, 300);
        let tape = ExprTape::new(&ex, root, 0.0, &[]);
        let mut pts: Vec<[f64; 3]> = (0..9000).map(|k| [((k % 100) as f64) / 50.0 - 1.0, ((k / 100) as f64) / 45.0 - 1.0, 0.0]).collect();
        pts.extend((0..3000).map(|k| [(k as f64 * 0.731).sin(), (k as f64 * 0.377).cos(), 0.0]));
        pts.push([f64::NAN, 0.0, 0.0]);
        let mut out = vec![0.0; pts.len()];
        tape.eval_points(&mut ExprScratch::default(), &pts, &mut out);
        for (p, d) in pts.iter().zip(&out) {
            let want = direct(&tape, *p);
            assert!((d - want).abs() <= 1e-12 * want.abs().max(1.0) || (d.is_nan() && want.is_nan()), "{d} vs {want} at {p:?}");
        }
    }

    /// The grid agrees with the whole tape at every cell; with `signs_only`, in sign.
    #[test]
    fn grids_agree_with_the_whole_tape() {
        let (ex, root) = circles(11, 300);
        let tape = ExprTape::new(&ex, root, 0.0, &[]);
        let (w, h) = (150, 70);
        let (origin, du, dv) = ([-1.0, 1.0, 0.0], [2.0 / w as f64, 0.0, 0.0], [0.0, -2.0 / h as f64, 0.0]);
        let exact = tape.grid(origin, du, dv, w, h, false);
        let signs = tape.grid(origin, du, dv, w, h, true);
        for j in 0..h {
            for i in 0..w {
                let p: [f64; 3] = std::array::from_fn(|a| origin[a] + (i as f64 + 0.5) * du[a] + (j as f64 + 0.5) * dv[a]);
                let want = direct(&tape, p);
                let (e, s) = (exact[j * w + i], signs[j * w + i]);
                assert!((e - want).abs() <= 1e-12 * want.abs().max(1.0), "cell ({i}, {j}): {e} vs {want}");
                assert_eq!(s > 0.0, want > 0.0, "cell ({i}, {j}): sign of {s} vs {want}");
            }
        }
        let mut s = ExprScratch::default();
        tape.interval(&mut s, [Interval::new(0.0, 0.05), Interval::new(0.0, 0.05), Interval::point(0.0)]);
        let short = tape.simplify(&s).expect("a small box drops branches");
        assert!(short.len() * 4 < tape.len(), "{} of {}", short.len(), tape.len());
    }
}
