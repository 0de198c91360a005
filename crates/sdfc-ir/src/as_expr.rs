//! The scene as one expression of the point: its distance (and its surface colour) written out
//! in a fresh [`Exprs`] arena at one instant and one set of param values, from the same
//! definitions the evaluators run (each primitive's, warp's and blend's formula over
//! [`crate::real::Sym`]). Exports that carry formulas rather than samples (3MF's implicit
//! functions) read it.
//!
//! Invariant: at every point, the expression's value is the tree evaluator's distance with the
//! culled unions' grids off (the contract's value), up to the order of IEEE operations that
//! both share; a node that has no formula (an imported mesh) is refused with its id, never
//! approximated.

use crate::blend::combine_by;
use crate::expr::{Expr, ExprId, Exprs};
use crate::real::{Real, Sym, SymArena, math};
use crate::{Blend, CombineOp, NodeId, NodeKind, Scene, Transform};
use rustc_hash::FxHashMap as HashMap;

/// Why a scene has no expression: the node and what it is.
#[derive(Clone, Debug, PartialEq)]
pub struct Unexpressible {
    pub node: NodeId,
    pub what: String,
}

/// A scene's distance as an expression whose run-time inputs are the point's coordinates (and
/// the free params of [`scene_expr_of`]).
pub struct SceneExpr {
    pub exprs: Exprs,
    pub distance: ExprId,
    /// The linear RGB colour of the material of the nearest surface at the point (as the tree
    /// evaluator's `hit_at` picks it), where the scene gives any shape a material.
    pub color: Option<[ExprId; 3]>,
}

/// The distance of `scene` at `time` with these params, as one expression of the point.
pub fn scene_expr(scene: &Scene, time: f64, params: &[f64]) -> Result<SceneExpr, Unexpressible> {
    scene_expr_of(scene, time, params, &[])
}

/// [`scene_expr`] with the params listed in `free` kept as `Expr::Param` leaves, the run-time
/// inputs of the expression beside the point (what derivatives with respect to them read); a
/// free param that sets a loop's count makes the scene unexpressible.
pub fn scene_expr_of(scene: &Scene, time: f64, params: &[f64], free: &[u32]) -> Result<SceneExpr, Unexpressible> {
    lower_scene(scene, Some(time), params, free, usize::MAX)
}

/// The scene's distance with `time` and every param left as run-time inputs (`Expr::Time`,
/// `Expr::Param` leaves): one expression for every frame, which a shader reads its inputs into.
/// A param or `time` that sets a loop's count makes the scene unexpressible, and so does an
/// expression that grows past `limit` values (a shape evaluated at many points, each level of
/// a fractal's folds at several, grows as their product), which stops the lowering there.
pub fn scene_expr_symbolic(scene: &Scene, limit: usize) -> Result<SceneExpr, Unexpressible> {
    let free: Vec<u32> = (0..scene.params.len() as u32).collect();
    lower_scene(scene, None, &[], &free, limit)
}

/// The scene's expression at `time` (kept free where it is `None`), the params not in `free`
/// put in from `params`.
fn lower_scene(scene: &Scene, time: Option<f64>, params: &[f64], free: &[u32], limit: usize) -> Result<SceneExpr, Unexpressible> {
    let arena = SymArena::default();
    let mut lower = Lower { scene, time, params, free, limit, arena: &arena, copies: HashMap::default(), nodes: HashMap::default() };
    let p = [0, 1, 2].map(|i| {
        let id = arena.exprs.borrow_mut().point(i);
        arena.sym(id)
    });
    let d = lower.node(scene.root, p)?;
    if let Some(what) = arena.unexpressible.borrow().clone() {
        return Err(Unexpressible { node: scene.root, what });
    }
    let distance = d.id;
    let color = match scene.materials.len() > 1 {
        true => Some(lower.hit(scene.root, p)?.1.map(|c| c.id)),
        false => None,
    };
    drop(lower);
    Ok(SceneExpr { exprs: arena.exprs.into_inner(), distance, color })
}

struct Lower<'s, 'a> {
    scene: &'s Scene,
    /// The instant, or `None` for `time` kept as an input.
    time: Option<f64>,
    params: &'s [f64],
    free: &'s [u32],
    /// The most values the expression may grow to.
    limit: usize,
    arena: &'a SymArena,
    /// A scene expression copied at a point, by the point's ids.
    copies: HashMap<(ExprId, [ExprId; 3]), ExprId>,
    /// A node's distance at a point: a node shared by several parents at the same point is
    /// written once.
    nodes: HashMap<(NodeId, [ExprId; 3]), ExprId>,
}

impl<'s, 'a> Lower<'s, 'a> {
    fn sym(&self, id: ExprId) -> Sym<'a> {
        self.arena.sym(id)
    }

    /// The scene's expression `e` with the point `p`, `time` and the params put in.
    fn x(&mut self, e: ExprId, p: [Sym<'a>; 3]) -> Sym<'a> {
        let at = p.map(|s| s.id);
        if let Some(&id) = self.copies.get(&(e, at)) {
            return self.sym(id);
        }
        let src = &self.scene.exprs;
        let order = src.post_order(&[e], |o| !self.copies.contains_key(&(o, at)));
        let mut out = self.arena.exprs.borrow_mut();
        for o in order {
            if self.copies.contains_key(&(o, at)) {
                continue;
            }
            let get = |id: ExprId| self.copies[&(id, at)];
            let id = match src.get(o) {
                Expr::Const(v) => out.constant(v),
                Expr::Time => match self.time {
                    Some(t) => out.constant(t),
                    None => out.time(),
                },
                Expr::Param(i) if self.free.contains(&i) => out.param(i),
                Expr::Param(i) => out.constant(self.params.get(i as usize).copied().unwrap_or(f64::NAN)),
                Expr::Point(i) => at[i as usize],
                Expr::Unary(op, a) => {
                    let a = get(a);
                    out.unary(op, a)
                }
                Expr::Binary(op, a, b) => {
                    let (a, b) = (get(a), get(b));
                    out.binary(op, a, b)
                }
                Expr::Ternary(op, a, b, c) => {
                    let (a, b, c) = (get(a), get(b), get(c));
                    out.ternary(op, a, b, c)
                }
            };
            self.copies.insert((o, at), id);
        }
        drop(out);
        self.sym(self.copies[&(e, at)])
    }

    fn xs(&mut self, es: &[ExprId], p: [Sym<'a>; 3]) -> Vec<Sym<'a>> {
        es.iter().map(|&e| self.x(e, p)).collect()
    }

    fn node(&mut self, id: NodeId, p: [Sym<'a>; 3]) -> Result<Sym<'a>, Unexpressible> {
        let key = (id, p.map(|s| s.id));
        if let Some(&d) = self.nodes.get(&key) {
            return Ok(self.sym(d));
        }
        if self.arena.exprs.borrow().len() > self.limit {
            return Err(Unexpressible { node: id, what: format!("an expression over {} values", self.limit) });
        }
        let inf = || self.arena.constant(f64::INFINITY);
        let d = match &self.scene.node(id).kind {
            NodeKind::Empty => inf(),
            NodeKind::Prim(prim) => {
                let a = self.xs(&prim.args, p);
                let Some(formula) = prim.def().expr else {
                    return Err(Unexpressible { node: id, what: format!("`{}`", prim.name()) });
                };
                formula(&a, p)
            }
            NodeKind::ImportedMesh(_) => return Err(Unexpressible { node: id, what: "an imported mesh (`mesh(path)`)".into() }),
            NodeKind::Combine { op, blend, children } => {
                let mut d = self.node(children[0], p)?;
                for &c in &children[1..] {
                    let b = self.node(c, p)?;
                    d = match blend {
                        Blend::Hard => combine_by(*op, d, b, |a, b| a.min(b)),
                        Blend::Soft { kind, k, second } => {
                            let (k, n) = (self.x(*k, p), self.x(*second, p));
                            combine_by(*op, d, b, |a, b| (kind.def().union_expr)(a, b, k, n))
                        }
                    };
                }
                d
            }
            NodeKind::Culled { children, .. } => {
                let mut d = inf();
                for &c in children {
                    d = d.min(self.node(c, p)?);
                }
                d
            }
            NodeKind::Transform { transform, child } => {
                let (q, scale) = self.transform_point(transform, p);
                let d = self.node(*child, q)?;
                let d = match scale {
                    Some(s) => s * d,
                    None => d,
                };
                match transform {
                    Transform::Warp(w) => match w.def().rest_expr {
                        Some(rest) => {
                            let a = self.xs(&w.args, p);
                            d + rest(&a, p)
                        }
                        None => d,
                    },
                    _ => d,
                }
            }
            NodeKind::Round { radius, child } => self.node(*child, p)? - self.x(*radius, p),
            NodeKind::Onion { thickness, child } => self.node(*child, p)?.abs() - self.x(*thickness, p),
            NodeKind::Extrude { height, child } => {
                let d = self.node(*child, p)?;
                math::extrude(d, p[2], self.x(*height, p))
            }
            NodeKind::Displace { expr, child, .. } => self.node(*child, p)? + self.x(*expr, p),
            NodeKind::Field { expr, .. } => self.x(*expr, p),
            NodeKind::Material { child, .. } => self.node(*child, p)?,
        };
        self.nodes.insert(key, d.id);
        Ok(d)
    }

    /// The distance and the colour of the material of the nearest surface, as the tree
    /// evaluator's `node_hit` picks it: the nearer child of a union, the farther of an
    /// intersection, the first of a difference; the material's colour at the point where it
    /// was given.
    fn hit(&mut self, id: NodeId, p: [Sym<'a>; 3]) -> Result<(Sym<'a>, [Sym<'a>; 3]), Unexpressible> {
        let color_of = |l: &mut Self, m: crate::MaterialId, p: [Sym<'a>; 3]| {
            let c = l.scene.materials[m.0 as usize].color;
            [0, 1, 2].map(|i| l.x(c[i], p))
        };
        Ok(match &self.scene.node(id).kind {
            NodeKind::Material { material, child } => (self.node(*child, p)?, color_of(self, *material, p)),
            NodeKind::Combine { op, blend, children } => {
                let (mut d, mut c) = self.hit(children[0], p)?;
                for &child in &children[1..] {
                    let (dc, cc) = self.hit(child, p)?;
                    c = match op {
                        CombineOp::Union => dc.if_lt_all(d, || cc, || c),
                        CombineOp::Intersection => d.if_lt_all(dc, || cc, || c),
                        CombineOp::Difference => c,
                    };
                    d = match blend {
                        Blend::Hard => combine_by(*op, d, dc, |a, b| a.min(b)),
                        Blend::Soft { kind, k, second } => {
                            let (k, n) = (self.x(*k, p), self.x(*second, p));
                            combine_by(*op, d, dc, |a, b| (kind.def().union_expr)(a, b, k, n))
                        }
                    };
                }
                (d, c)
            }
            NodeKind::Culled { children, .. } => {
                let mut best = (self.arena.constant(f64::INFINITY), color_of(self, crate::MaterialId(0), p));
                for &child in children {
                    let (dc, cc) = self.hit(child, p)?;
                    best = (best.0.min(dc), dc.if_lt_all(best.0, || cc, || best.1));
                }
                best
            }
            NodeKind::Transform { child, .. } => {
                let d = self.node(id, p)?;
                let NodeKind::Transform { transform, .. } = &self.scene.node(id).kind else { unreachable!() };
                let (q, _) = self.transform_point(transform, p);
                (d, self.hit(*child, q)?.1)
            }
            NodeKind::Round { child, .. }
            | NodeKind::Onion { child, .. }
            | NodeKind::Extrude { child, .. }
            | NodeKind::Displace { child, .. } => {
                let c = self.hit(*child, p)?.1;
                (self.node(id, p)?, c)
            }
            _ => (self.node(id, p)?, color_of(self, crate::MaterialId(0), p)),
        })
    }

    /// The point the child is evaluated at, and the factor on its distance (none for 1), as the
    /// tree evaluator's `transform_point` computes them.
    fn transform_point(&mut self, t: &Transform, p: [Sym<'a>; 3]) -> ([Sym<'a>; 3], Option<Sym<'a>>) {
        match t {
            Transform::Translate(v) => {
                let v = self.xs(v, p);
                ([p[0] - v[0], p[1] - v[1], p[2] - v[2]], None)
            }
            Transform::Rotate(m) => {
                let m: Vec<Sym<'a>> = self.xs(m, p);
                (math::rotate_transposed(&m, p), None)
            }
            Transform::Scale(s) => {
                let s = self.x(*s, p);
                (p.map(|c| c / s), Some(s))
            }
            Transform::ScaleVec(v) => {
                let s = self.xs(v, p);
                ([p[0] / s[0], p[1] / s[1], p[2] / s[2]], Some(s[0].min(s[1]).min(s[2])))
            }
            Transform::Warp(w) => {
                let a = self.xs(&w.args, p);
                ((w.def().map_expr)(&a, p), None)
            }
            Transform::Rigid { rotation, translation } => {
                let t = self.xs(translation, p);
                let m: Vec<Sym<'a>> = self.xs(rotation, p);
                (math::rotate_transposed(&m, [p[0] - t[0], p[1] - t[1], p[2] - t[2]]), None)
            }
        }
    }
}
