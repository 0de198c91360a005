//! The tape: a scene specialised for one frame (its `time` and params known) and lowered to a
//! flat program over registers, in evaluation order, as fidget's VM does. Every
//! point-independent value is folded to a constant once per frame, every rotation is a matrix,
//! every child is in evaluation order; only the point's coordinates and what depends on them
//! are computed per point.
//!
//! A register holds one value for each of [`LANES`] points (structure of arrays), and every
//! instruction is a loop over the lanes, so the compiler vectorises the simple ones; a
//! primitive's formula is called through its registry's static dispatch
//! ([`crate::prim::eval_lanes`]), inlined into its loop.
//!
//! Invariant: for every point, [`Tape::eval`] computes the same operations on the same values as
//! the tree evaluator ([`super::tree`]) in the same order, so the two agree to rounding (the
//! tests hold them within 1e-12): the transforms, blends and primitives call the same functions.
//! Culled unions read their grids when the tape is built for tracing, as the tree evaluator does
//! with [`super::Evaluator::grids`].

use super::tree::{combine, elongate, extrude, picks_child, repeat, repeat_count, repeat_polar, revolve, rotate_transposed};
use crate::blend::BlendKind;
use crate::expr::{Expr, ExprId, apply_binary, apply_ternary, apply_unary};
use crate::expr::{Binary, Ternary, Unary};
use crate::prim::{self, MAX_SCALARS, PrimKind};
use crate::analysis::SceneInfo;
use crate::bounds::Aabb;
use crate::scene::*;

/// Points evaluated together: each register holds one value per lane.
pub const LANES: usize = 32;
/// The largest tape built; past it (shapes shared very many times), the tree evaluator is used.
pub const MAX_OPS: usize = 4_000_000;
/// Children of a hard union per leaf of its hierarchy of boxes.
const UNION_GROUP: usize = 3;

type Lane = [f64; LANES];
type Reg = u32;
type P = [Reg; 3];

/// Why a scene has no tape.
#[derive(Clone, Debug, PartialEq)]
pub enum TapeError {
    /// The tape would be longer than [`MAX_OPS`].
    TooLarge,
}

#[derive(Clone, Debug)]
enum Op {
    Const { c: f64, out: Reg },
    Copy { a: Reg, out: Reg },
    Translate { p: P, v: [f64; 3], out: P },
    /// `transpose(m) · (p - t)`, `m` row-major.
    Rigid { p: P, m: [f64; 9], t: [f64; 3], out: P },
    /// `p / s` on each axis.
    Divide { p: P, s: [f64; 3], out: P },
    Mirror { p: P, axes: [bool; 3], out: P },
    Repeat { p: P, s: [Option<f64>; 3], out: P },
    RepeatCount { p: P, s: [Option<f64>; 3], n: [f64; 3], out: P },
    Polar { p: P, n: f64, out: P },
    Twist { p: P, k: f64, out: P },
    Bend { p: P, k: f64, out: P },
    /// `[length(p.xz) - offset, p.y, 0]`.
    Revolve { p: P, offset: f64, out: P },
    /// The point the child is evaluated at, and the correction term added after.
    Elongate { p: P, v: [f64; 3], out: P, corr: Reg },
    Prim { kind: PrimKind, args: [f64; MAX_SCALARS], n: u8, p: P, out: Reg },
    Combine { op: CombineOp, blend: Option<(BlendKind, f64, f64)>, a: Reg, b: Reg, out: Reg },
    /// `s · a`.
    Scale { a: Reg, s: f64, out: Reg },
    Add { a: Reg, b: Reg, out: Reg },
    /// `a - c`.
    SubConst { a: Reg, c: f64, out: Reg },
    /// `|a| - t`.
    Onion { a: Reg, t: f64, out: Reg },
    /// The profile's distance `a` cut to `|z| ≤ h / 2`.
    Extrude { a: Reg, z: Reg, h: f64, out: Reg },
    Unary { op: Unary, a: Reg, out: Reg },
    Binary { op: Binary, a: Reg, b: Reg, out: Reg },
    Ternary { op: Ternary, a: Reg, b: Reg, c: Reg, out: Reg },
    /// A culled union read through its grid.
    Culled { grid: u32, p: P, out: Reg },
    /// A combination step that also keeps the material of the surface that wins.
    CombineHit { op: CombineOp, blend: Option<(BlendKind, f64, f64)>, a: Reg, ma: Reg, b: Reg, mb: Reg, out: Reg, mout: Reg },
    /// A culled union through its grid, with the material of the nearest listed child.
    CulledHit { grid: u32, p: P, out: Reg, mout: Reg },
    /// The box around the batch's points in `p` (its first `n` lanes), into box slot `slot`.
    PointsBox { p: P, slot: u32 },
    /// Jump to `to` when the box `lo..hi` is apart from the points' box in `slot` by at least
    /// the largest `acc`: the union child that follows (with a value box) cannot lower `acc`.
    SkipIfFar { slot: u32, lo: [f64; 3], hi: [f64; 3], acc: Reg, to: u32 },
    /// `acc = min(acc, b)`: a hard union's fold, in place, so that a skipped child leaves it.
    MinInto { acc: Reg, b: Reg },
    /// The same with the material of the nearer surface.
    MinHitInto { acc: Reg, macc: Reg, b: Reg, mb: Reg },
}

/// A culled union's child as a record: a primitive with constant scalars at `m · (p - t)`.
#[derive(Clone, Debug)]
struct Record {
    eval: fn(&[f64], [f64; 3]) -> f64,
    args: [f64; MAX_SCALARS],
    n: usize,
    m: [f64; 9],
    t: [f64; 3],
    material: f64,
}

impl Record {
    /// The record's distance at `p`: its primitive at `m · (p - t)`.
    fn distance(&self, p: [f64; 3]) -> f64 {
        let q = [p[0] - self.t[0], p[1] - self.t[1], p[2] - self.t[2]];
        let r = &self.m;
        let q = [0, 1, 2].map(|i| r[3 * i] * q[0] + r[3 * i + 1] * q[1] + r[3 * i + 2] * q[2]);
        (self.eval)(&self.args[..self.n], q)
    }
}

/// A culled union's child as its record holds it: a primitive, or a group's blended fold.
#[derive(Clone, Debug)]
enum Tabled {
    Prim(Record),
    Group { blend: (BlendKind, f64, f64), members: Vec<Record> },
}

impl Tabled {
    fn new(r: &crate::opt::cull::CullRecord) -> Tabled {
        use crate::opt::cull::CullRecord;
        let record = |r: &crate::opt::cull::PrimRecord| {
            let mut args = [0.0; MAX_SCALARS];
            args[..r.args.len()].copy_from_slice(&r.args);
            Record { eval: r.kind.def().eval, args, n: r.kind.def().scalars(), m: r.m, t: r.t, material: r.material.0 as f64 }
        };
        match r {
            CullRecord::Prim(r) => Tabled::Prim(record(r)),
            CullRecord::Group { blend, k, second, members } => Tabled::Group { blend: (*blend, *k, *second), members: members.iter().map(record).collect() },
        }
    }

    #[inline]
    fn distance(&self, p: [f64; 3]) -> f64 {
        match self {
            Tabled::Prim(r) => r.distance(p),
            Tabled::Group { blend, members } => {
                members[1..].iter().fold(members[0].distance(p), |d, m| super::tree::combine(CombineOp::Union, Some(*blend), d, m.distance(p)))
            }
        }
    }

    /// The distance and material, as the tree evaluator's hit folds them.
    fn hit(&self, p: [f64; 3]) -> (f64, f64) {
        match self {
            Tabled::Prim(r) => (r.distance(p), r.material),
            Tabled::Group { blend, members } => members[1..].iter().fold((members[0].distance(p), members[0].material), |(d, mat), m| {
                let dm = m.distance(p);
                (super::tree::combine(CombineOp::Union, Some(*blend), d, dm), if dm < d { m.material } else { mat })
            }),
        }
    }
}

#[derive(Clone, Debug)]
struct Grid {
    grid: CullGrid,
    /// The lists this tape reads.
    lists: Grids,
    /// Whether this is the culled union camera rays march ([`SceneInfo::march_culled`]): in a
    /// camera tape, it reads the tile's list ([`Scratch::set_listed`]) where one is set.
    screen: bool,
    records: Vec<Tabled>,
}

/// A scene's distance for one frame, as a flat program.
#[derive(Clone, Debug)]
pub struct Tape {
    ops: Vec<Op>,
    registers: usize,
    /// Box slots of `PointsBox`.
    boxes: usize,
    result: Reg,
    /// The register of the material id, in a hit tape.
    material: Option<Reg>,
    grids: Vec<Grid>,
}

/// Registers for evaluating one tape on one thread.
pub struct Scratch {
    regs: Vec<Lane>,
    boxes: Vec<([f64; 3], [f64; 3])>,
    /// The children of the camera rays' culled union that the points' tile of pixels can meet
    /// ([`crate::screen`]), in a camera tape.
    listed: Option<crate::screen::TileList>,
}

impl Scratch {
    /// From now on, the culled union camera rays march evaluates only these children (the
    /// list of the tile of pixels whose rays the points are on), or its grid with `None`.
    pub fn set_listed(&mut self, list: Option<crate::screen::TileList>) {
        self.listed = list;
    }
}

struct Builder<'s> {
    scene: &'s Scene,
    info: &'s SceneInfo,
    /// Every expression's value this frame (where it does not depend on the point).
    values: Vec<f64>,
    uses_point: Vec<bool>,
    grids_on: Grids,
    ops: Vec<Op>,
    free: Vec<Reg>,
    registers: usize,
    boxes: usize,
    grids: Vec<Grid>,
}

impl Tape {
    /// The tape of `scene` at `time` with `params`. With `grids` on, culled unions read those
    /// lists of their grids (for tracing: the value is then a lower bound away from surfaces);
    /// with [`Grids::Off`], they are the unions they stand for, and the tape computes the
    /// contract's distance.
    pub fn new(scene: &Scene, info: &SceneInfo, time: f64, params: &[f64], grids: Grids) -> Result<Tape, TapeError> {
        Tape::build(scene, info, time, params, grids, false, None)
    }

    /// The hard union of some nodes only (the tracer's rest, [`crate::analysis::PlaneSplit`]);
    /// `+∞` for none.
    pub fn new_union(scene: &Scene, info: &SceneInfo, time: f64, params: &[f64], grids: Grids, children: &[NodeId]) -> Result<Tape, TapeError> {
        Tape::build(scene, info, time, params, grids, false, Some(children))
    }

    /// A tape that also computes the material of the nearest surface, as the tree evaluator's
    /// [`super::Evaluator::hit`] does: for shading, once per pixel.
    pub fn new_hit(scene: &Scene, info: &SceneInfo, time: f64, params: &[f64], grids: Grids) -> Result<Tape, TapeError> {
        Tape::build(scene, info, time, params, grids, true, None)
    }

    fn build(scene: &Scene, info: &SceneInfo, time: f64, params: &[f64], grids: Grids, hit: bool, union: Option<&[NodeId]>) -> Result<Tape, TapeError> {
        let n = scene.exprs.len();
        let mut values = vec![0.0; n];
        let mut uses_point = vec![false; n];
        // The arena is in construction order: operands come before the expressions using them.
        for i in 0..n {
            let (v, u) = match scene.exprs.get(ExprId(i as u32)) {
                Expr::Const(c) => (c, false),
                Expr::Time => (time, false),
                Expr::Param(k) => (params.get(k as usize).copied().unwrap_or(0.0), false),
                Expr::Point(_) => (0.0, true),
                Expr::Unary(op, a) => (apply_unary(op, values[a.0 as usize]), uses_point[a.0 as usize]),
                Expr::Binary(op, a, b) => {
                    (apply_binary(op, values[a.0 as usize], values[b.0 as usize]), uses_point[a.0 as usize] || uses_point[b.0 as usize])
                }
                Expr::Ternary(op, a, b, c) => (
                    apply_ternary(op, values[a.0 as usize], values[b.0 as usize], values[c.0 as usize]),
                    uses_point[a.0 as usize] || uses_point[b.0 as usize] || uses_point[c.0 as usize],
                ),
            };
            values[i] = v;
            uses_point[i] = u;
        }
        let mut b = Builder { scene, info, values, uses_point, grids_on: grids, ops: vec![], free: vec![], registers: 3, boxes: 0, grids: vec![] };
        let (result, material) = match union {
            Some([]) => {
                let out = b.alloc();
                b.push(Op::Const { c: f64::INFINITY, out })?;
                (out, None)
            }
            Some(children) => (b.fold(CombineOp::Union, None, children, [0, 1, 2])?, None),
            None if hit => {
                let (d, m) = b.node_hit(scene.root, [0, 1, 2])?;
                (d, Some(m))
            }
            None => (b.node(scene.root, [0, 1, 2])?, None),
        };
        Ok(Tape { ops: b.ops, registers: b.registers, boxes: b.boxes, result, material, grids: b.grids })
    }

    /// Instructions in the tape.
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    pub fn scratch(&self) -> Scratch {
        Scratch { regs: vec![[0.0; LANES]; self.registers], boxes: vec![([0.0; 3], [0.0; 3]); self.boxes], listed: None }
    }

    /// The distance at each of `points` into `out` (the same length), [`LANES`] at a time.
    pub fn eval(&self, scratch: &mut Scratch, points: &[[f64; 3]], out: &mut [f64]) {
        assert_eq!(points.len(), out.len());
        for (pts, out) in points.chunks(LANES).zip(out.chunks_mut(LANES)) {
            for (k, p) in pts.iter().enumerate() {
                scratch.regs[0][k] = p[0];
                scratch.regs[1][k] = p[1];
                scratch.regs[2][k] = p[2];
            }
            let d = self.run(scratch, pts.len());
            out.copy_from_slice(&d[..pts.len()]);
        }
    }

    /// The distance and the material of the nearest surface at each of `points` (a hit tape).
    pub fn eval_hit(&self, scratch: &mut Scratch, points: &[[f64; 3]], out: &mut [(f64, MaterialId)]) {
        assert_eq!(points.len(), out.len());
        let m = self.material.expect("a hit tape (`Tape::new_hit`)");
        for (pts, out) in points.chunks(LANES).zip(out.chunks_mut(LANES)) {
            for (k, p) in pts.iter().enumerate() {
                scratch.regs[0][k] = p[0];
                scratch.regs[1][k] = p[1];
                scratch.regs[2][k] = p[2];
            }
            self.run(scratch, pts.len());
            for (k, o) in out.iter_mut().enumerate() {
                *o = (scratch.regs[self.result as usize][k], MaterialId(scratch.regs[m as usize][k] as u32));
            }
        }
    }

    /// Runs the tape over the points already in registers 0, 1 and 2 (the first `n` lanes
    /// matter; the others compute values nobody reads). Compiled three times: for the baseline
    /// CPU and, chosen at run time, with AVX2 or AVX-512 (wider vectors, the same IEEE operations
    /// and results: no FMA is enabled, so nothing is fused).
    fn run<'a>(&self, scratch: &'a mut Scratch, n: usize) -> &'a Lane {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F, checked just above.
                return unsafe { self.run_avx512(scratch, n) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, checked just above.
                return unsafe { self.run_avx2(scratch, n) };
            }
        }
        self.run_any(scratch, n)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn run_avx512<'a>(&self, scratch: &'a mut Scratch, n: usize) -> &'a Lane {
        self.run_any(scratch, n)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2<'a>(&self, scratch: &'a mut Scratch, n: usize) -> &'a Lane {
        self.run_any(scratch, n)
    }

    #[inline(always)]
    fn run_any<'a>(&self, scratch: &'a mut Scratch, n: usize) -> &'a Lane {
        debug_assert!(scratch.regs.len() >= self.registers);
        // The lanes computed: the `n` that matter, rounded up to a whole vector of the widest
        // SIMD units, so that loops vectorise without a remainder and a batch with few points
        // (rays still marching when the others are done) costs little.
        let m = n.next_multiple_of(8).min(LANES);
        let base_boxes = scratch.boxes.as_mut_ptr();
        // SAFETY: box slots are below `self.boxes` = `scratch.boxes.len()`; one is used at a time.
        let scratch_boxes = |base: *mut ([f64; 3], [f64; 3]), slot: u32| -> &mut [([f64; 3], [f64; 3])] {
            unsafe { std::slice::from_raw_parts_mut(base.add(slot as usize), 1) }
        };
        let listed = scratch.listed.as_ref();
        let base = scratch.regs.as_mut_ptr();
        // SAFETY: every register index is below `self.registers` ≤ `scratch.regs.len()` (the
        // builder allocates them), and no instruction's output register is one of its inputs
        // (the builder allocates outputs while the inputs are live), so a `&mut` to an output
        // never aliases a `&` to an input.
        let r = |i: Reg| -> &Lane { unsafe { &*base.add(i as usize) } };
        let w = |i: Reg| -> &mut Lane { unsafe { &mut *base.add(i as usize) } };
        let mut pc = 0;
        while pc < self.ops.len() {
            let op = &self.ops[pc];
            pc += 1;
            match op {
                Op::Const { c, out } => w(*out)[..m].fill(*c),
                Op::Copy { a, out } => w(*out)[..m].copy_from_slice(&r(*a)[..m]),
                Op::Translate { p, v, out } => {
                    for i in 0..3 {
                        let (a, o) = (r(p[i]), w(out[i]));
                        for k in 0..m {
                            o[k] = a[k] - v[i];
                        }
                    }
                }
                Op::Rigid { p, m: rot, t, out } => {
                    let (x, y, z) = (r(p[0]), r(p[1]), r(p[2]));
                    let (ox, oy, oz) = (w(out[0]), w(out[1]), w(out[2]));
                    for k in 0..m {
                        let q = rotate_transposed(rot, [x[k] - t[0], y[k] - t[1], z[k] - t[2]]);
                        ox[k] = q[0];
                        oy[k] = q[1];
                        oz[k] = q[2];
                    }
                }
                Op::Divide { p, s, out } => {
                    for i in 0..3 {
                        let (a, o) = (r(p[i]), w(out[i]));
                        for k in 0..m {
                            o[k] = a[k] / s[i];
                        }
                    }
                }
                Op::Mirror { p, axes, out } => {
                    for i in 0..3 {
                        let (a, o) = (r(p[i]), w(out[i]));
                        if axes[i] {
                            for k in 0..m {
                                o[k] = a[k].abs();
                            }
                        } else {
                            o[..m].copy_from_slice(&a[..m]);
                        }
                    }
                }
                Op::Repeat { p, s, out } => {
                    for i in 0..3 {
                        let (a, o) = (r(p[i]), w(out[i]));
                        match s[i] {
                            Some(s) => {
                                for k in 0..m {
                                    o[k] = repeat(a[k], s);
                                }
                            }
                            None => o[..m].copy_from_slice(&a[..m]),
                        }
                    }
                }
                Op::RepeatCount { p, s, n, out } => {
                    for i in 0..3 {
                        let (a, o) = (r(p[i]), w(out[i]));
                        match s[i] {
                            Some(s) => {
                                for k in 0..m {
                                    o[k] = repeat_count(a[k], s, n[i]);
                                }
                            }
                            None => o[..m].copy_from_slice(&a[..m]),
                        }
                    }
                }
                Op::Polar { p, n, out } => {
                    let (x, y, z) = (r(p[0]), r(p[1]), r(p[2]));
                    let (ox, oy, oz) = (w(out[0]), w(out[1]), w(out[2]));
                    for k in 0..m {
                        let q = repeat_polar([x[k], y[k], z[k]], *n);
                        ox[k] = q[0];
                        oy[k] = q[1];
                        oz[k] = q[2];
                    }
                }
                Op::Twist { p, k: rate, out } => {
                    let (x, y, z) = (r(p[0]), r(p[1]), r(p[2]));
                    let (ox, oy, oz) = (w(out[0]), w(out[1]), w(out[2]));
                    for k in 0..m {
                        let (s, c) = (rate * y[k]).to_radians().sin_cos();
                        ox[k] = c * x[k] - s * z[k];
                        oy[k] = y[k];
                        oz[k] = s * x[k] + c * z[k];
                    }
                }
                Op::Revolve { p, offset, out } => {
                    let (x, y, z) = (r(p[0]), r(p[1]), r(p[2]));
                    let (ox, oy, oz) = (w(out[0]), w(out[1]), w(out[2]));
                    for k in 0..m {
                        let q = revolve([x[k], y[k], z[k]], *offset);
                        ox[k] = q[0];
                        oy[k] = q[1];
                        oz[k] = q[2];
                    }
                }
                Op::Bend { p, k: rate, out } => {
                    let (x, y, z) = (r(p[0]), r(p[1]), r(p[2]));
                    let (ox, oy, oz) = (w(out[0]), w(out[1]), w(out[2]));
                    for k in 0..m {
                        let (s, c) = (rate * x[k]).to_radians().sin_cos();
                        ox[k] = c * x[k] - s * y[k];
                        oy[k] = s * x[k] + c * y[k];
                        oz[k] = z[k];
                    }
                }
                Op::Elongate { p, v, out, corr } => {
                    let (x, y, z) = (r(p[0]), r(p[1]), r(p[2]));
                    let (ox, oy, oz, oc) = (w(out[0]), w(out[1]), w(out[2]), w(*corr));
                    for k in 0..m {
                        let (q, c) = elongate([x[k], y[k], z[k]], *v);
                        ox[k] = q[0];
                        oy[k] = q[1];
                        oz[k] = q[2];
                        oc[k] = c;
                    }
                }
                Op::Prim { kind, args, n: count, p, out } => prim::eval_lanes(*kind, &args[..*count as usize], m, r(p[0]), r(p[1]), r(p[2]), w(*out)),
                Op::Combine { op, blend, a, b, out } => {
                    let (a, b, o) = (r(*a), r(*b), w(*out));
                    match (op, blend) {
                        // The hard cases are plain min/max, so that they vectorise.
                        (CombineOp::Union, None) => {
                            for k in 0..m {
                                o[k] = a[k].min(b[k]);
                            }
                        }
                        (CombineOp::Intersection, None) => {
                            for k in 0..m {
                                o[k] = -((-a[k]).min(-b[k]));
                            }
                        }
                        (_, Some((kind, kk, second))) => {
                            // `combine`'s negations: ±1 multiplies are exact.
                            let signs = match op {
                                CombineOp::Union => (1.0, 1.0, 1.0),
                                CombineOp::Intersection => (-1.0, -1.0, -1.0),
                                CombineOp::Difference => (-1.0, 1.0, -1.0),
                            };
                            crate::blend::union_lanes(*kind, signs, *kk, *second, m, a, b, o);
                        }
                        _ => {
                            for k in 0..m {
                                o[k] = combine(*op, *blend, a[k], b[k]);
                            }
                        }
                    }
                }
                Op::Scale { a, s, out } => {
                    let (a, o) = (r(*a), w(*out));
                    for k in 0..m {
                        o[k] = s * a[k];
                    }
                }
                Op::Add { a, b, out } => {
                    let (a, b, o) = (r(*a), r(*b), w(*out));
                    for k in 0..m {
                        o[k] = a[k] + b[k];
                    }
                }
                Op::SubConst { a, c, out } => {
                    let (a, o) = (r(*a), w(*out));
                    for k in 0..m {
                        o[k] = a[k] - c;
                    }
                }
                Op::Onion { a, t, out } => {
                    let (a, o) = (r(*a), w(*out));
                    for k in 0..m {
                        o[k] = a[k].abs() - t;
                    }
                }
                Op::Extrude { a, z, h, out } => {
                    let (a, z, o) = (r(*a), r(*z), w(*out));
                    for k in 0..m {
                        o[k] = extrude(a[k], z[k], *h);
                    }
                }
                Op::Unary { op, a, out } => {
                    let (a, o) = (r(*a), w(*out));
                    // One loop per operation, so that each vectorises (or calls libm directly).
                    macro_rules! each {
                        ($($u:ident),*) => {
                            match op {
                                $(Unary::$u => for k in 0..m { o[k] = apply_unary(Unary::$u, a[k]); },)*
                            }
                        };
                    }
                    each!(Neg, Abs, Sign, Floor, Ceil, Fract, Sqrt, Exp, Log, Sin, Cos, Tan, Asin, Acos, Atan, Radians, Degrees, Round);
                }
                Op::Binary { op, a, b, out } => {
                    let (a, b, o) = (r(*a), r(*b), w(*out));
                    macro_rules! each {
                        ($($u:ident),*) => {
                            match op {
                                $(Binary::$u => for k in 0..m { o[k] = apply_binary(Binary::$u, a[k], b[k]); },)*
                            }
                        };
                    }
                    each!(Add, Sub, Mul, Div, Mod, Min, Max, Pow, Atan2, Step);
                }
                Op::Ternary { op, a, b, c, out } => {
                    let (a, b, c, o) = (r(*a), r(*b), r(*c), w(*out));
                    for k in 0..m {
                        o[k] = apply_ternary(*op, a[k], b[k], c[k]);
                    }
                }
                Op::Culled { grid, p, out } => {
                    let g = &self.grids[*grid as usize];
                    let (x, y, z, o) = (r(p[0]), r(p[1]), r(p[2]), w(*out));
                    match listed.filter(|_| g.screen && g.lists == Grids::Camera) {
                        Some(list) => {
                            for k in 0..n {
                                let p = [x[k], y[k], z[k]];
                                o[k] = list.min_distance(p, |i| g.records[i as usize].distance(p));
                            }
                        }
                        None => {
                            for k in 0..n {
                                o[k] = culled_hit(g, [x[k], y[k], z[k]]).0;
                            }
                        }
                    }
                }
                Op::CulledHit { grid, p, out, mout } => {
                    let g = &self.grids[*grid as usize];
                    let (x, y, z, o, om) = (r(p[0]), r(p[1]), r(p[2]), w(*out), w(*mout));
                    for k in 0..n {
                        (o[k], om[k]) = culled_hit(g, [x[k], y[k], z[k]]);
                    }
                }
                Op::PointsBox { p, slot } => {
                    let mut b = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                    for i in 0..3 {
                        let a = r(p[i]);
                        for &v in &a[..n] {
                            b.0[i] = b.0[i].min(v);
                            b.1[i] = b.1[i].max(v);
                        }
                    }
                    scratch_boxes(base_boxes, *slot)[0] = b;
                }
                Op::SkipIfFar { slot, lo, hi, acc, to } => {
                    let (plo, phi) = scratch_boxes(base_boxes, *slot)[0];
                    // Every point is outside the child's box (where its value is at least the
                    // box's distance), at least `gap` from it.
                    let gap2: f64 = (0..3).map(|i| (lo[i] - phi[i]).max(plo[i] - hi[i]).max(0.0).powi(2)).sum();
                    if gap2 > 0.0 {
                        let a = r(*acc);
                        let most = a[..n].iter().fold(f64::NEG_INFINITY, |x, &y| x.max(y));
                        // The child cannot lower the union's value anywhere in the batch.
                        if most <= 0.0 || gap2 >= most * most {
                            pc = *to as usize;
                        }
                    }
                }
                Op::MinInto { acc, b } => {
                    let (b, a) = (r(*b), w(*acc));
                    for k in 0..m {
                        a[k] = a[k].min(b[k]);
                    }
                }
                Op::MinHitInto { acc, macc, b, mb } => {
                    let (b, mb, a, ma) = (r(*b), r(*mb), w(*acc), w(*macc));
                    for k in 0..m {
                        if b[k] < a[k] {
                            ma[k] = mb[k];
                        }
                        a[k] = a[k].min(b[k]);
                    }
                }
                Op::CombineHit { op, blend, a, ma, b, mb, out, mout } => {
                    let (a, ma, b, mb, o, om) = (r(*a), r(*ma), r(*b), r(*mb), w(*out), w(*mout));
                    for k in 0..m {
                        om[k] = if picks_child(*op, a[k], b[k]) { mb[k] } else { ma[k] };
                        o[k] = combine(*op, *blend, a[k], b[k]);
                    }
                }
            }
        }
        r(self.result)
    }
}

/// A culled union at one point, as the tree evaluator computes it with grids: the distance, and
/// the material of the nearest listed child closer than the stand-in (0 with none).
fn culled_hit(g: &Grid, p: [f64; 3]) -> (f64, f64) {
    match g.grid.locate(p, g.lists) {
        Err(d) => (d, 0.0),
        Ok((cell, stand_in)) => g.grid.listed(cell, g.lists).iter().fold((stand_in, 0.0), |(d, m), &i| {
            let (dc, mc) = g.records[i as usize].hit(p);
            if dc < d { (dc, mc) } else { (d, m) }
        }),
    }
}

impl Builder<'_> {
    fn alloc(&mut self) -> Reg {
        self.free.pop().unwrap_or_else(|| {
            self.registers += 1;
            (self.registers - 1) as Reg
        })
    }

    fn alloc3(&mut self) -> P {
        [self.alloc(), self.alloc(), self.alloc()]
    }

    fn release(&mut self, r: Reg) {
        self.free.push(r);
    }

    fn push(&mut self, op: Op) -> Result<(), TapeError> {
        if self.ops.len() >= MAX_OPS {
            return Err(TapeError::TooLarge);
        }
        self.ops.push(op);
        Ok(())
    }

    fn v(&self, e: ExprId) -> f64 {
        self.values[e.0 as usize]
    }

    fn v3(&self, v: &V3) -> [f64; 3] {
        v.map(|e| self.v(e))
    }

    /// The distance of node `id` at the point in `p` (registers the caller keeps), in a register
    /// the caller owns.
    fn node(&mut self, id: NodeId, p: P) -> Result<Reg, TapeError> {
        let scene = self.scene;
        Ok(match &scene.node(id).kind {
            NodeKind::Empty => {
                let out = self.alloc();
                self.push(Op::Const { c: f64::INFINITY, out })?;
                out
            }
            NodeKind::Prim(prim) => {
                let mut args = [0.0; MAX_SCALARS];
                for (a, &e) in args.iter_mut().zip(&prim.args) {
                    *a = self.v(e);
                }
                let out = self.alloc();
                self.push(Op::Prim { kind: prim.kind, args, n: prim.args.len() as u8, p, out })?;
                out
            }
            NodeKind::Combine { op, blend, children } => {
                let blend = match blend {
                    Blend::Hard => None,
                    Blend::Soft { kind, k, second } => Some((*kind, self.v(*k), self.v(*second))),
                };
                self.fold(*op, blend, children, p)?
            }
            NodeKind::Culled { children, grid } if self.grids_on.on() => {
                let grid = self.grid(id, p, children, grid);
                let out = self.alloc();
                self.push(Op::Culled { grid, p, out })?;
                out
            }
            NodeKind::Culled { children, .. } => self.fold(CombineOp::Union, None, children, p)?,
            NodeKind::Transform { transform, child } => self.transform(transform, *child, p, false)?.0,
            kind @ (NodeKind::Round { child, .. } | NodeKind::Onion { child, .. } | NodeKind::Extrude { child, .. } | NodeKind::Displace { child, .. }) => {
                let d = self.node(*child, p)?;
                self.modify(kind, d, p)?
            }
            NodeKind::Field { expr, .. } => self.expr(*expr, p)?,
            NodeKind::Material { child, .. } => self.node(*child, p)?,
        })
    }

    /// A culled union's grid and records, for its instruction.
    fn grid(&mut self, node: NodeId, p: P, children: &[NodeId], grid: &CullGrid) -> u32 {
        let records = children
            .iter()
            .map(|&c| Tabled::new(&crate::opt::cull::cull_record(self.scene, c).expect("the cull pass culls only tabled children")))
            .collect();
        self.grids.push(Grid { grid: grid.clone(), lists: self.grids_on, screen: self.info.march_culled == Some(node) && p == [0, 1, 2], records });
        self.grids.len() as u32 - 1
    }

    /// The distance and material of node `id` at `p`, as the tree evaluator's `node_hit`.
    fn node_hit(&mut self, id: NodeId, p: P) -> Result<(Reg, Reg), TapeError> {
        let scene = self.scene;
        let constant = |b: &mut Self, c: f64| -> Result<Reg, TapeError> {
            let out = b.alloc();
            b.push(Op::Const { c, out })?;
            Ok(out)
        };
        Ok(match &scene.node(id).kind {
            NodeKind::Material { material, child } => (self.node(*child, p)?, constant(self, material.0 as f64)?),
            NodeKind::Combine { op, blend, children } => {
                let blend = match blend {
                    Blend::Hard => None,
                    Blend::Soft { kind, k, second } => Some((*kind, self.v(*k), self.v(*second))),
                };
                let hard_union = *op == CombineOp::Union && blend.is_none();
                let slot = if hard_union { self.points_box(children, p)? } else { None };
                let (mut d, mut m) = self.node_hit(children[0], p)?;
                if hard_union {
                    for &c in &children[1..] {
                        let skip = self.skip_start(c, slot, d)?;
                        let (b, mb) = self.node_hit(c, p)?;
                        self.push(Op::MinHitInto { acc: d, macc: m, b, mb })?;
                        self.release(b);
                        self.release(mb);
                        self.skip_end(skip);
                    }
                    return Ok((d, m));
                }
                for &c in &children[1..] {
                    let (b, mb) = self.node_hit(c, p)?;
                    let (out, mout) = (self.alloc(), self.alloc());
                    // (`picks_child` keeps the first child's material for a difference.)
                    self.push(Op::CombineHit { op: *op, blend, a: d, ma: m, b, mb, out, mout })?;
                    for r in [d, m, b, mb] {
                        self.release(r);
                    }
                    (d, m) = (out, mout);
                }
                (d, m)
            }
            NodeKind::Culled { children, grid } if self.grids_on.on() => {
                let grid = self.grid(id, p, children, grid);
                let (out, mout) = (self.alloc(), self.alloc());
                self.push(Op::CulledHit { grid, p, out, mout })?;
                (out, mout)
            }
            NodeKind::Culled { children, .. } => {
                // The nearest child, from +∞ and the default material (as the tree folds it).
                let (mut d, mut m) = (constant(self, f64::INFINITY)?, constant(self, 0.0)?);
                for &c in children {
                    let (b, mb) = self.node_hit(c, p)?;
                    let (out, mout) = (self.alloc(), self.alloc());
                    self.push(Op::CombineHit { op: CombineOp::Union, blend: None, a: d, ma: m, b, mb, out, mout })?;
                    for r in [d, m, b, mb] {
                        self.release(r);
                    }
                    (d, m) = (out, mout);
                }
                (d, m)
            }
            NodeKind::Transform { transform, child } => {
                let (d, m) = self.transform(transform, *child, p, true)?;
                (d, m.expect("a hit transform gives a material"))
            }
            kind @ (NodeKind::Round { child, .. } | NodeKind::Onion { child, .. } | NodeKind::Extrude { child, .. } | NodeKind::Displace { child, .. }) => {
                let (d, m) = self.node_hit(*child, p)?;
                (self.modify(kind, d, p)?, m)
            }
            _ => (self.node(id, p)?, constant(self, 0.0)?),
        })
    }

    /// The box a union child can be skipped by, if it has one (a child holding a grid does
    /// not, when the tape reads grids: its stand-in distances are below its box's).
    fn skip_box(&self, c: NodeId) -> Option<Aabb> {
        let i = c.0 as usize;
        if self.grids_on.on() && self.info.has_grid[i] { None } else { self.info.value_boxes[i] }
    }

    /// A box slot holding the box around the union's points, when some child can be skipped.
    fn points_box(&mut self, children: &[NodeId], p: P) -> Result<Option<u32>, TapeError> {
        if !children[1..].iter().any(|&c| self.skip_box(c).is_some()) {
            return Ok(None);
        }
        let slot = self.boxes as u32;
        self.boxes += 1;
        self.push(Op::PointsBox { p, slot })?;
        Ok(Some(slot))
    }

    /// `SkipIfFar` before a union child, patched to jump past it once its code is emitted.
    fn skip_start(&mut self, c: NodeId, slot: Option<u32>, acc: Reg) -> Result<Option<usize>, TapeError> {
        let (Some(b), Some(slot)) = (self.skip_box(c), slot) else { return Ok(None) };
        self.push(Op::SkipIfFar { slot, lo: b.min, hi: b.max, acc, to: 0 })?;
        Ok(Some(self.ops.len() - 1))
    }

    fn skip_end(&mut self, at: Option<usize>) {
        if let Some(at) = at {
            let end = self.ops.len() as u32;
            if let Op::SkipIfFar { to, .. } = &mut self.ops[at] {
                *to = end;
            }
        }
    }

    /// A hard union's fold, in place, each child with a value box skipped where its box is
    /// farther than the value so far (which it could then not lower).
    ///
    /// The children with value boxes are grouped into a hierarchy of boxes (split at the median
    /// of the longest axis, [`UNION_GROUP`] children to a leaf), each group skipped as a whole
    /// where its box is far: a batch far from most of a union tests a few boxes, not each child.
    /// `min` is exact, so the order of the fold does not change the value.
    fn hard_union(&mut self, children: &[NodeId], p: P) -> Result<Reg, TapeError> {
        let slot = self.points_box(children, p)?;
        let acc = self.node(children[0], p)?;
        let mut boxed = vec![];
        for &c in &children[1..] {
            match (slot, self.skip_box(c)) {
                (Some(_), Some(b)) => boxed.push((c, b)),
                _ => {
                    let b = self.node(c, p)?;
                    self.push(Op::MinInto { acc, b })?;
                    self.release(b);
                }
            }
        }
        if let Some(slot) = slot {
            self.union_group(&mut boxed, slot, acc, p)?;
        }
        Ok(acc)
    }

    fn union_group(&mut self, items: &mut [(NodeId, Aabb)], slot: u32, acc: Reg, p: P) -> Result<(), TapeError> {
        if items.len() <= UNION_GROUP {
            for &(c, b) in items.iter() {
                self.push(Op::SkipIfFar { slot, lo: b.min, hi: b.max, acc, to: 0 })?;
                let at = self.ops.len() - 1;
                let d = self.node(c, p)?;
                self.push(Op::MinInto { acc, b: d })?;
                self.release(d);
                self.skip_end(Some(at));
            }
            return Ok(());
        }
        let hull = items.iter().fold(Aabb::EMPTY, |h, (_, b)| h.union(b));
        self.push(Op::SkipIfFar { slot, lo: hull.min, hi: hull.max, acc, to: 0 })?;
        let at = self.ops.len() - 1;
        let axis = (0..3).max_by(|&a, &b| (hull.max[a] - hull.min[a]).total_cmp(&(hull.max[b] - hull.min[b]))).unwrap_or(0);
        items.sort_by(|x, y| (x.1.min[axis] + x.1.max[axis]).total_cmp(&(y.1.min[axis] + y.1.max[axis])));
        let (left, right) = items.split_at_mut(items.len() / 2);
        self.union_group(left, slot, acc, p)?;
        self.union_group(right, slot, acc, p)?;
        self.skip_end(Some(at));
        Ok(())
    }

    /// A combination's left fold over its children.
    fn fold(&mut self, op: CombineOp, blend: Option<(BlendKind, f64, f64)>, children: &[NodeId], p: P) -> Result<Reg, TapeError> {
        if op == CombineOp::Union && blend.is_none() {
            return self.hard_union(children, p);
        }
        let mut d = self.node(children[0], p)?;
        for &c in &children[1..] {
            let b = self.node(c, p)?;
            let out = self.alloc();
            self.push(Op::Combine { op, blend, a: d, b, out })?;
            self.release(d);
            self.release(b);
            d = out;
        }
        Ok(d)
    }

    /// The point a transform's child is evaluated at, into `q`; returns the factor the child's
    /// distance is multiplied by and the register of the term added after, where it has them.
    fn point_op(&mut self, t: &Transform, p: P, q: P) -> Result<(Option<f64>, Option<Reg>), TapeError> {
        let mut corr = None;
        let mut scale = None;
        match t {
            Transform::Translate(v) => self.push(Op::Translate { p, v: self.v3(v), out: q })?,
            Transform::Rotate(m) => self.push(Op::Rigid { p, m: m.map(|e| self.v(e)), t: [0.0; 3], out: q })?,
            Transform::Rigid { rotation, translation } => {
                self.push(Op::Rigid { p, m: rotation.map(|e| self.v(e)), t: self.v3(translation), out: q })?
            }
            Transform::Scale(s) => {
                let s = self.v(*s);
                scale = Some(s);
                self.push(Op::Divide { p, s: [s; 3], out: q })?
            }
            Transform::ScaleVec(v) => {
                let s = self.v3(v);
                scale = Some(s[0].min(s[1]).min(s[2]));
                self.push(Op::Divide { p, s, out: q })?
            }
            Transform::Mirror(axes) => self.push(Op::Mirror { p, axes: *axes, out: q })?,
            Transform::Repeat(s) => self.push(Op::Repeat { p, s: s.map(|s| s.map(|e| self.v(e))), out: q })?,
            Transform::RepeatCount { spacing, count } => {
                self.push(Op::RepeatCount { p, s: spacing.map(|s| s.map(|e| self.v(e))), n: self.v3(count), out: q })?
            }
            Transform::RepeatPolar(n) => self.push(Op::Polar { p, n: self.v(*n), out: q })?,
            Transform::Twist(k) => self.push(Op::Twist { p, k: self.v(*k), out: q })?,
            Transform::Bend(k) => self.push(Op::Bend { p, k: self.v(*k), out: q })?,
            Transform::Revolve(o) => self.push(Op::Revolve { p, offset: self.v(*o), out: q })?,
            Transform::Elongate(v) => {
                let c = self.alloc();
                corr = Some(c);
                self.push(Op::Elongate { p, v: self.v3(v), out: q, corr: c })?
            }
        }
        Ok((scale, corr))
    }

    /// `scale · d + corr`, releasing `d` and `corr`.
    fn post_transform(&mut self, mut d: Reg, scale: Option<f64>, corr: Option<Reg>) -> Result<Reg, TapeError> {
        if let Some(s) = scale {
            let out = self.alloc();
            self.push(Op::Scale { a: d, s, out })?;
            self.release(d);
            d = out;
        }
        if let Some(c) = corr {
            let out = self.alloc();
            self.push(Op::Add { a: d, b: c, out })?;
            self.release(d);
            self.release(c);
            d = out;
        }
        Ok(d)
    }

    /// A transform node: its child's distance at the transformed point (and the child's
    /// material, with `hit`).
    fn transform(&mut self, t: &Transform, child: NodeId, p: P, hit: bool) -> Result<(Reg, Option<Reg>), TapeError> {
        let q = self.alloc3();
        let (scale, corr) = self.point_op(t, p, q)?;
        let (d, m) = if hit {
            let (d, m) = self.node_hit(child, q)?;
            (d, Some(m))
        } else {
            (self.node(child, q)?, None)
        };
        for r in q {
            self.release(r);
        }
        Ok((self.post_transform(d, scale, corr)?, m))
    }

    /// What `.round`, `.onion` and `.displace` make of their child's distance `d` (released).
    fn modify(&mut self, kind: &NodeKind, d: Reg, p: P) -> Result<Reg, TapeError> {
        let out = match kind {
            NodeKind::Round { radius, .. } => {
                let out = self.alloc();
                self.push(Op::SubConst { a: d, c: self.v(*radius), out })?;
                out
            }
            NodeKind::Onion { thickness, .. } => {
                let out = self.alloc();
                self.push(Op::Onion { a: d, t: self.v(*thickness), out })?;
                out
            }
            NodeKind::Extrude { height, .. } => {
                let out = self.alloc();
                self.push(Op::Extrude { a: d, z: p[2], h: self.v(*height), out })?;
                out
            }
            NodeKind::Displace { expr, .. } => {
                let e = self.expr(*expr, p)?;
                let out = self.alloc();
                self.push(Op::Add { a: d, b: e, out })?;
                self.release(e);
                out
            }
            _ => unreachable!("only modifiers modify a distance"),
        };
        self.release(d);
        Ok(out)
    }

    /// An expression of the point in `p` (a `field` or a displacement), its point-independent
    /// parts folded; shared subexpressions are computed once.
    fn expr(&mut self, root: ExprId, p: P) -> Result<Reg, TapeError> {
        // Uses of each subexpression that depends on the point, so that its register is released
        // after its last use.
        let exprs = &self.scene.exprs;
        let mut uses: std::collections::HashMap<ExprId, u32> = Default::default();
        let mut stack = vec![root];
        while let Some(e) = stack.pop() {
            let first = !uses.contains_key(&e);
            *uses.entry(e).or_insert(0) += 1;
            if first && self.uses_point[e.0 as usize] {
                match exprs.get(e) {
                    Expr::Unary(_, a) => stack.push(a),
                    Expr::Binary(_, a, b) => stack.extend([a, b]),
                    Expr::Ternary(_, a, b, c) => stack.extend([a, b, c]),
                    _ => {}
                }
            }
        }
        let mut done: std::collections::HashMap<ExprId, Reg> = Default::default();
        self.expr_reg(root, p, &mut uses, &mut done)
    }

    fn expr_reg(
        &mut self,
        e: ExprId,
        p: P,
        uses: &mut std::collections::HashMap<ExprId, u32>,
        done: &mut std::collections::HashMap<ExprId, Reg>,
    ) -> Result<Reg, TapeError> {
        let reg = match done.get(&e) {
            Some(&r) => r,
            None => {
                let out;
                if !self.uses_point[e.0 as usize] {
                    out = self.alloc();
                    self.push(Op::Const { c: self.v(e), out })?;
                } else {
                    match self.scene.exprs.get(e) {
                        Expr::Point(i) => {
                            out = self.alloc();
                            self.push(Op::Copy { a: p[i as usize], out })?;
                        }
                        Expr::Unary(op, a) => {
                            let ra = self.expr_reg(a, p, uses, done)?;
                            out = self.alloc();
                            self.push(Op::Unary { op, a: ra, out })?;
                            self.used(a, uses, done);
                        }
                        Expr::Binary(op, a, b) => {
                            let (ra, rb) = (self.expr_reg(a, p, uses, done)?, self.expr_reg(b, p, uses, done)?);
                            out = self.alloc();
                            self.push(Op::Binary { op, a: ra, b: rb, out })?;
                            self.used(a, uses, done);
                            self.used(b, uses, done);
                        }
                        Expr::Ternary(op, a, b, c) => {
                            let ra = self.expr_reg(a, p, uses, done)?;
                            let rb = self.expr_reg(b, p, uses, done)?;
                            let rc = self.expr_reg(c, p, uses, done)?;
                            out = self.alloc();
                            self.push(Op::Ternary { op, a: ra, b: rb, c: rc, out })?;
                            self.used(a, uses, done);
                            self.used(b, uses, done);
                            self.used(c, uses, done);
                        }
                        Expr::Const(_) | Expr::Time | Expr::Param(_) => unreachable!("these do not depend on the point"),
                    }
                }
                done.insert(e, out);
                out
            }
        };
        Ok(reg)
    }

    /// One use of subexpression `e` is over: its register is released after the last.
    fn used(&mut self, e: ExprId, uses: &mut std::collections::HashMap<ExprId, u32>, done: &mut std::collections::HashMap<ExprId, Reg>) {
        let n = uses.get_mut(&e).expect("every subexpression was counted");
        *n -= 1;
        if *n == 0
            && let Some(r) = done.remove(&e)
        {
            self.release(r);
        }
    }
}
