//! The tape: a scene specialised for one frame (its `time` and params known) and lowered to a
//! flat program over registers, in evaluation order, as fidget's VM does. Every
//! point-independent value is folded to a constant once per frame, every rotation is a matrix,
//! every child is in evaluation order; only the point's coordinates and what depends on them
//! are computed per point.
//!
//! A register holds one value for each of [`LANES`] points (structure of arrays), and every
//! instruction is a loop over the lanes, so the compiler vectorises the simple ones; a
//! primitive's formula is called through its registry's static dispatch
//! ([`sdfc_ir::prim::eval_lanes`]), inlined into its loop.
//!
//! Invariant: for every point, [`Tape::eval`] computes the same operations on the same values as
//! the tree evaluator ([`super::tree`]) in the same order, so the two agree to rounding (the
//! tests hold them within 1e-12): the warps, blends and primitives call the same functions (their registries' definitions).
//! Culled unions read their grids when the tape is built for tracing, as the tree evaluator does
//! with [`super::Evaluator::grids`].
//!
//! This file holds the instructions and their evaluation; `build` lowers a scene to them, and
//! `culled` holds a culled union's grid and records.

use super::tree::{extrude, rotate_transposed};
use culled::{Grid, culled_hit};
use sdfc_ir::analysis::SceneInfo;
use sdfc_ir::blend::BlendKind;
use sdfc_ir::blend::{combine, picks_child};
use sdfc_ir::expr::{Binary, Ternary, Unary};
use sdfc_ir::expr::{apply_binary, apply_ternary, apply_unary};
use sdfc_ir::prim::{self, MAX_SCALARS, PrimKind};
use sdfc_ir::scene::*;
use sdfc_ir::warp::{self, WarpKind};

mod build;
mod culled;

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
    Const {
        c: f64,
        out: Reg,
    },
    Copy {
        a: Reg,
        out: Reg,
    },
    Translate {
        p: P,
        v: [f64; 3],
        out: P,
    },
    /// `transpose(m) · (p - t)`, `m` row-major.
    Rigid {
        p: P,
        m: [f64; 9],
        t: [f64; 3],
        out: P,
    },
    /// `p / s` on each axis.
    Divide {
        p: P,
        s: [f64; 3],
        out: P,
    },
    /// A warp's map of `p` into `out` and, where it has one, its rest term into `rest`.
    Warp {
        kind: WarpKind,
        args: [f64; warp::MAX_SCALARS],
        n: u8,
        p: P,
        out: P,
        rest: Option<Reg>,
    },
    Prim {
        kind: PrimKind,
        args: [f64; MAX_SCALARS],
        n: u8,
        p: P,
        out: Reg,
    },
    Combine {
        op: CombineOp,
        blend: Option<(BlendKind, f64, f64)>,
        a: Reg,
        b: Reg,
        out: Reg,
    },
    /// `s · a`.
    Scale {
        a: Reg,
        s: f64,
        out: Reg,
    },
    Add {
        a: Reg,
        b: Reg,
        out: Reg,
    },
    /// `a - c`.
    SubConst {
        a: Reg,
        c: f64,
        out: Reg,
    },
    /// `|a| - t`.
    Onion {
        a: Reg,
        t: f64,
        out: Reg,
    },
    /// The profile's distance `a` cut to `|z| ≤ h / 2`.
    Extrude {
        a: Reg,
        z: Reg,
        h: f64,
        out: Reg,
    },
    Unary {
        op: Unary,
        a: Reg,
        out: Reg,
    },
    Binary {
        op: Binary,
        a: Reg,
        b: Reg,
        out: Reg,
    },
    Ternary {
        op: Ternary,
        a: Reg,
        b: Reg,
        c: Reg,
        out: Reg,
    },
    /// A big expression of the point (`crate::expr_tape`), run over the lanes by its own tape.
    Expr {
        tape: u32,
        p: P,
        out: Reg,
    },
    /// The distance to an imported mesh of [`Tape::meshes`], point by point.
    ImportedMesh {
        mesh: u32,
        p: P,
        out: Reg,
    },
    /// A culled union read through its grid.
    Culled {
        grid: u32,
        p: P,
        out: Reg,
    },
    /// A combination step that also keeps the material of the surface that wins.
    CombineHit {
        op: CombineOp,
        blend: Option<(BlendKind, f64, f64)>,
        a: Reg,
        ma: Reg,
        b: Reg,
        mb: Reg,
        out: Reg,
        mout: Reg,
    },
    /// A culled union through its grid, with the material of the nearest listed child.
    CulledHit {
        grid: u32,
        p: P,
        out: Reg,
        mout: Reg,
    },
    /// The box around the batch's points in `p` (its first `n` lanes), into box slot `slot`.
    PointsBox {
        p: P,
        slot: u32,
    },
    /// Jump to `to` when the box `lo..hi` is apart from the points' box in `slot` by at least
    /// the largest `acc`: the union child that follows (with a value box) cannot lower `acc`.
    SkipIfFar {
        slot: u32,
        lo: [f64; 3],
        hi: [f64; 3],
        acc: Reg,
        to: u32,
    },
    /// `acc = min(acc, b)`: a hard union's fold, in place, so that a skipped child leaves it.
    MinInto {
        acc: Reg,
        b: Reg,
    },
    /// The same with the material of the nearer surface.
    MinHitInto {
        acc: Reg,
        macc: Reg,
        b: Reg,
        mb: Reg,
    },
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
    meshes: Vec<std::sync::Arc<sdfc_ir::imported::ImportedMesh>>,
    /// The tapes of `Op::Expr`.
    exprs: Vec<crate::expr_tape::ExprTape>,
}

/// Registers for evaluating one tape on one thread.
pub struct Scratch {
    regs: Vec<Lane>,
    /// The registers of the tapes of `Op::Expr`, one at a time.
    expr: crate::expr_tape::ExprScratch,
    boxes: Vec<([f64; 3], [f64; 3])>,
    /// The children of the camera rays' culled union that the points' tile of pixels can meet
    /// ([`sdfc_ir::screen`]), in a camera tape.
    listed: Option<sdfc_ir::screen::TileList>,
}

impl Scratch {
    /// From now on, the culled union camera rays march evaluates only these children (the
    /// list of the tile of pixels whose rays the points are on), or its grid with `None`.
    pub fn set_listed(&mut self, list: Option<sdfc_ir::screen::TileList>) {
        self.listed = list;
    }
}

impl Tape {
    /// The tape of `scene` at `time` with `params`. With `grids` on, culled unions read those
    /// lists of their grids (for tracing: the value is then a lower bound away from surfaces);
    /// with [`Grids::Off`], they are the unions they stand for, and the tape computes the
    /// contract's distance.
    pub fn new(scene: &Scene, info: &SceneInfo, time: f64, params: &[f64], grids: Grids) -> Result<Tape, TapeError> {
        build::lower(scene, info, time, params, grids, false, None)
    }

    /// The hard union of some nodes only (the tracer's rest, [`sdfc_ir::analysis::PlaneSplit`]);
    /// `+∞` for none.
    pub fn new_union(
        scene: &Scene,
        info: &SceneInfo,
        time: f64,
        params: &[f64],
        grids: Grids,
        children: &[NodeId],
    ) -> Result<Tape, TapeError> {
        build::lower(scene, info, time, params, grids, false, Some(children))
    }

    /// A tape that also computes the material of the nearest surface, as the tree evaluator's
    /// [`super::Evaluator::hit`] does: for shading, once per pixel.
    pub fn new_hit(scene: &Scene, info: &SceneInfo, time: f64, params: &[f64], grids: Grids) -> Result<Tape, TapeError> {
        build::lower(scene, info, time, params, grids, true, None)
    }

    /// Instructions in the tape.
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    pub fn scratch(&self) -> Scratch {
        Scratch {
            regs: vec![[0.0; LANES]; self.registers],
            expr: Default::default(),
            boxes: vec![([0.0; 3], [0.0; 3]); self.boxes],
            listed: None,
        }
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
        let expr_scratch = &mut scratch.expr;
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
                Op::Warp { kind, args, n: count, p, out, rest } => warp::map_lanes(
                    *kind,
                    &args[..*count as usize],
                    m,
                    [r(p[0]), r(p[1]), r(p[2])],
                    [w(out[0]), w(out[1]), w(out[2])],
                    rest.map(|c| w(c)),
                ),
                Op::Prim { kind, args, n: count, p, out } => {
                    prim::eval_lanes(*kind, &args[..*count as usize], m, r(p[0]), r(p[1]), r(p[2]), w(*out))
                }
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
                            sdfc_ir::blend::union_lanes(*kind, signs, *kk, *second, m, a, b, o);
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
                Op::Expr { tape, p, out } => {
                    let (x, y, z) = (&r(p[0])[..m], &r(p[1])[..m], &r(p[2])[..m]);
                    self.exprs[*tape as usize].eval(expr_scratch, x, y, z, &mut w(*out)[..m]);
                }
                Op::ImportedMesh { mesh, p, out } => {
                    let mesh = &self.meshes[*mesh as usize];
                    let (x, y, z, o) = (r(p[0]), r(p[1]), r(p[2]), w(*out));
                    // Only the lanes that matter: a query costs far more than the vector's rest.
                    for k in 0..n {
                        o[k] = mesh.distance([x[k], y[k], z[k]]);
                    }
                    o[n..m].fill(f64::INFINITY);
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
