//! Lowering a scene to a tape: each node becomes instructions over registers, with every
//! point-independent value folded to a constant for the frame, registers reused as soon as
//! their value is dead, union children behind their value boxes' skips, and culled unions as
//! one instruction each over their records ([`super::culled`]).

use super::culled::{Grid, Tabled};
use super::{MAX_OPS, Op, P, Reg, Tape, TapeError, UNION_GROUP};
use sdfc_ir::analysis::SceneInfo;
use sdfc_ir::blend::BlendKind;
use sdfc_ir::bounds::Aabb;
use sdfc_ir::expr::{Expr, ExprId, apply_binary, apply_ternary, apply_unary};
use sdfc_ir::imported::ImportedMesh;
use sdfc_ir::prim::MAX_SCALARS;
use sdfc_ir::scene::*;

/// The tape of `scene` (its distance, its hit with `hit`, or with `union` the hard union of those
/// children), lowered for one frame.
pub(super) fn lower(
    scene: &Scene,
    info: &SceneInfo,
    time: f64,
    params: &[f64],
    grids: Grids,
    hit: bool,
    union: Option<&[NodeId]>,
) -> Result<Tape, TapeError> {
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
    let mut b = Builder {
        scene,
        info,
        values,
        uses_point,
        grids_on: grids,
        ops: vec![],
        free: vec![],
        registers: 3,
        boxes: 0,
        grids: vec![],
        meshes: vec![],
        exprs: vec![],
    };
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
    Ok(Tape { ops: b.ops, registers: b.registers, boxes: b.boxes, result, material, grids: b.grids, meshes: b.meshes, exprs: b.exprs })
}

pub(super) struct Builder<'s> {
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
    meshes: Vec<std::sync::Arc<ImportedMesh>>,
    exprs: Vec<crate::expr_tape::ExprTape>,
}

/// Operations of the point above which an expression is one `Op::Expr` of its own compact tape
/// rather than an instruction each: the scene tape's instructions are larger, and each costs
/// a dispatch per batch.
const BIG_EXPRESSION: usize = 64;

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
            NodeKind::ImportedMesh(mesh) => {
                let index = match self.meshes.iter().position(|m| std::sync::Arc::ptr_eq(m, mesh)) {
                    Some(i) => i,
                    None => {
                        self.meshes.push(mesh.clone());
                        self.meshes.len() - 1
                    }
                };
                let out = self.alloc();
                self.push(Op::ImportedMesh { mesh: index as u32, p, out })?;
                out
            }
            NodeKind::Combine { op, blend, children } => {
                let blend = match blend {
                    Blend::Hard => None,
                    Blend::Soft { kind, k, second } => Some((*kind, self.v(*k), self.v(*second))),
                };
                self.fold(*op, blend, children, p)?
            }
            NodeKind::Culled { grid, .. } if self.grids_on.on() => {
                let grid = self.grid(id, p, grid);
                let out = self.alloc();
                self.push(Op::Culled { grid, p, out })?;
                out
            }
            NodeKind::Culled { children, .. } => self.fold(CombineOp::Union, None, children, p)?,
            NodeKind::Transform { transform, child } => self.transform(transform, *child, p, false)?.0,
            kind @ (NodeKind::Round { child, .. }
            | NodeKind::Onion { child, .. }
            | NodeKind::Extrude { child, .. }
            | NodeKind::Displace { child, .. }) => {
                let d = self.node(*child, p)?;
                self.modify(kind, d, p)?
            }
            NodeKind::Field { expr, .. } => self.expr(*expr, p)?,
            NodeKind::Material { child, .. } => self.node(*child, p)?,
        })
    }

    /// A culled union's grid and records, for its instruction.
    fn grid(&mut self, node: NodeId, p: P, grid: &std::sync::Arc<CullGrid>) -> u32 {
        let records = grid.records.iter().map(Tabled::new).collect();
        self.grids.push(Grid {
            grid: grid.clone(),
            lists: self.grids_on,
            screen: self.info.march_culled == Some(node) && p == [0, 1, 2],
            records,
        });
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
            NodeKind::Culled { grid, .. } if self.grids_on.on() => {
                let grid = self.grid(id, p, grid);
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
            kind @ (NodeKind::Round { child, .. }
            | NodeKind::Onion { child, .. }
            | NodeKind::Extrude { child, .. }
            | NodeKind::Displace { child, .. }) => {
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
            Transform::Warp(w) => {
                let mut args = [0.0; sdfc_ir::warp::MAX_SCALARS];
                for (slot, e) in args.iter_mut().zip(&w.args) {
                    *slot = self.v(*e);
                }
                let rest = w.def().rest.map(|_| self.alloc());
                corr = rest;
                self.push(Op::Warp { kind: w.kind, args, n: w.args.len() as u8, p, out: q, rest })?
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
        // The DAG in evaluation order (iteratively: a chain of `let`s is as deep as it is long),
        // with the uses of each subexpression, so that its register is released after its last.
        let exprs = &self.scene.exprs;
        let uses_point = &self.uses_point;
        let order = exprs.post_order(&[root], |e| uses_point[e.0 as usize]);
        if order.iter().filter(|e| uses_point[e.0 as usize]).count() > BIG_EXPRESSION {
            let values = &self.values;
            let tape = crate::expr_tape::ExprTape::lower(exprs, &order, &|e| uses_point[e.0 as usize], &|e| values[e.0 as usize]);
            self.exprs.push(tape);
            let out = self.alloc();
            self.push(Op::Expr { tape: (self.exprs.len() - 1) as u32, p, out })?;
            return Ok(out);
        }
        let mut uses: rustc_hash::FxHashMap<ExprId, u32> = Default::default();
        for &e in &order {
            if uses_point[e.0 as usize] {
                for o in exprs.operands(e) {
                    *uses.entry(o).or_insert(0) += 1;
                }
            }
        }
        let mut reg: rustc_hash::FxHashMap<ExprId, Reg> = Default::default();
        for e in order {
            let out = self.alloc();
            if !self.uses_point[e.0 as usize] {
                self.push(Op::Const { c: self.v(e), out })?;
            } else {
                let r = |x: ExprId| reg[&x];
                let op = match self.scene.exprs.get(e) {
                    Expr::Point(i) => Op::Copy { a: p[i as usize], out },
                    Expr::Unary(op, a) => Op::Unary { op, a: r(a), out },
                    Expr::Binary(op, a, b) => Op::Binary { op, a: r(a), b: r(b), out },
                    Expr::Ternary(op, a, b, c) => Op::Ternary { op, a: r(a), b: r(b), c: r(c), out },
                    Expr::Const(_) | Expr::Time | Expr::Param(_) => unreachable!("these do not depend on the point"),
                };
                self.push(op)?;
                for o in self.scene.exprs.operands(e) {
                    let n = uses.get_mut(&o).expect("every operand was counted");
                    *n -= 1;
                    if *n == 0
                        && let Some(x) = reg.remove(&o)
                    {
                        self.release(x);
                    }
                }
            }
            reg.insert(e, out);
        }
        Ok(reg[&root])
    }
}
