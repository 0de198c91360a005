//! The tree evaluator: the scene's distance (and material) at a point, in f64, straight from the
//! IR. It is the slow, obvious reference: the contract's formulas (§5–§7) applied node by node,
//! unscaled by any Lipschitz factor. `sdfc eval` prints it, the conformance tests hold it to the
//! float64 reference, and the faster evaluators are tested against it.
//!
//! Culled unions are evaluated as the unions they stand for unless [`Evaluator::grids`] is set:
//! a grid's stand-in distance is a bound for tracing, not the contract's value.

use sdfc_ir::blend::{combine, picks_child};
use sdfc_ir::expr::{EvalEnv, ExprId};
use sdfc_ir::prim::MAX_SCALARS;
use sdfc_ir::scene::*;

pub type P3 = [f64; 3];

/// Evaluates one scene with fixed run-time inputs (`time`, params).
pub struct Evaluator<'s> {
    pub scene: &'s Scene,
    pub time: f64,
    pub params: Vec<f64>,
    /// Which lists of culled unions' grids to read, if any (for tracing; the value is then a
    /// lower bound away from surfaces, no longer the contract's distance).
    pub grids: Grids,
}

impl<'s> Evaluator<'s> {
    /// An evaluator at `time = 0` with every param at its default.
    pub fn new(scene: &'s Scene) -> Self {
        Evaluator { scene, time: 0.0, params: scene.default_params(), grids: Grids::Off }
    }

    /// An evaluator with the given run-time inputs.
    pub fn with_inputs(scene: &'s Scene, time: f64, params: Vec<f64>) -> Self {
        Evaluator { scene, time, params, grids: Grids::Off }
    }

    fn x(&self, e: ExprId, p: P3) -> f64 {
        self.scene.exprs.eval(e, &EvalEnv { point: p, time: self.time, params: &self.params })
    }

    fn v3(&self, v: &V3, p: P3) -> P3 {
        [self.x(v[0], p), self.x(v[1], p), self.x(v[2], p)]
    }

    /// The scene's distance at `p`.
    pub fn distance(&self, p: P3) -> f64 {
        self.node(self.scene.root, p)
    }

    /// The distance at `p` and the material of the surface nearest to it.
    pub fn hit(&self, p: P3) -> (f64, MaterialId) {
        let (d, m, _) = self.node_hit(self.scene.root, p);
        (d, m)
    }

    /// [`Self::hit`], and `p` in the coordinates of the shape the material was given to (where
    /// a textured material is evaluated).
    pub fn hit_at(&self, p: P3) -> (f64, MaterialId, P3) {
        self.node_hit(self.scene.root, p)
    }

    pub fn node(&self, id: NodeId, p: P3) -> f64 {
        match &self.scene.node(id).kind {
            NodeKind::Empty => f64::INFINITY,
            NodeKind::Prim(prim) => self.prim(prim, p),
            NodeKind::ImportedMesh(mesh) => mesh.distance(p),
            NodeKind::Combine { op, blend, children } => {
                let mut d = self.node(children[0], p);
                for &c in &children[1..] {
                    d = self.combine(*op, blend, d, self.node(c, p), p);
                }
                d
            }
            NodeKind::Culled { children, grid } if self.grids.on() => match grid.locate(p, self.grids) {
                Err(d) => d,
                Ok((cell, stand_in)) => {
                    grid.listed(cell, self.grids).iter().fold(stand_in, |d, &i| d.min(self.node(children[i as usize], p)))
                }
            },
            NodeKind::Culled { children, .. } => children.iter().fold(f64::INFINITY, |d, &c| d.min(self.node(c, p))),
            NodeKind::Transform { transform, child } => {
                let (q, scale) = self.transform_point(transform, p);
                scale * self.node(*child, q) + self.rest(transform, p)
            }
            NodeKind::Round { radius, child } => self.node(*child, p) - self.x(*radius, p),
            NodeKind::Onion { thickness, child } => self.node(*child, p).abs() - self.x(*thickness, p),
            NodeKind::Extrude { height, child } => extrude(self.node(*child, p), p[2], self.x(*height, p)),
            NodeKind::Displace { expr, child, .. } => self.node(*child, p) + self.x(*expr, p),
            NodeKind::Field { expr, .. } => self.x(*expr, p),
            NodeKind::Material { child, .. } => self.node(*child, p),
        }
    }

    fn node_hit(&self, id: NodeId, p: P3) -> (f64, MaterialId, P3) {
        match &self.scene.node(id).kind {
            NodeKind::Material { material, child } => (self.node(*child, p), *material, p),
            NodeKind::Combine { op, blend, children } => {
                let (mut d, mut m, mut at) = self.node_hit(children[0], p);
                for &c in &children[1..] {
                    let (dc, mc, atc) = self.node_hit(c, p);
                    if picks_child(*op, d, dc) {
                        m = mc;
                        at = atc;
                    }
                    d = self.combine(*op, blend, d, dc, p);
                }
                (d, m, at)
            }
            // The nearest listed child closer than the stand-in gives the material (as on the
            // GPU); with none, the point is far from every surface and any material will do.
            NodeKind::Culled { children, grid } if self.grids.on() => match grid.locate(p, self.grids) {
                Err(d) => (d, MaterialId(0), p),
                Ok((cell, stand_in)) => grid.listed(cell, self.grids).iter().fold((stand_in, MaterialId(0), p), |best, &i| {
                    let h = self.node_hit(children[i as usize], p);
                    if h.0 < best.0 { h } else { best }
                }),
            },
            NodeKind::Culled { children, .. } => children.iter().fold((f64::INFINITY, MaterialId(0), p), |best, &c| {
                let h = self.node_hit(c, p);
                if h.0 < best.0 { h } else { best }
            }),
            NodeKind::Transform { transform, child } => {
                let (q, scale) = self.transform_point(transform, p);
                let (d, m, at) = self.node_hit(*child, q);
                (scale * d + self.rest(transform, p), m, at)
            }
            NodeKind::Round { child, .. }
            | NodeKind::Onion { child, .. }
            | NodeKind::Extrude { child, .. }
            | NodeKind::Displace { child, .. } => {
                let (_, m, at) = self.node_hit(*child, p);
                (self.node(id, p), m, at)
            }
            _ => (self.node(id, p), MaterialId(0), p),
        }
    }

    fn combine(&self, op: CombineOp, blend: &Blend, a: f64, b: f64, p: P3) -> f64 {
        match blend {
            Blend::Hard => combine(op, None, a, b),
            Blend::Soft { kind, k, second } => combine(op, Some((*kind, self.x(*k, p), self.x(*second, p))), a, b),
        }
    }

    /// The point the child is evaluated at, and the factor its distance is multiplied by.
    pub fn transform_point(&self, t: &Transform, p: P3) -> (P3, f64) {
        match t {
            Transform::Translate(v) => {
                let v = self.v3(v, p);
                ([p[0] - v[0], p[1] - v[1], p[2] - v[2]], 1.0)
            }
            Transform::Rotate(m) => {
                let m: [f64; 9] = std::array::from_fn(|i| self.x(m[i], p));
                (rotate_transposed(&m, p), 1.0)
            }
            Transform::Scale(s) => {
                let s = self.x(*s, p);
                (p.map(|c| c / s), s)
            }
            Transform::ScaleVec(v) => {
                let s = self.v3(v, p);
                ([p[0] / s[0], p[1] / s[1], p[2] / s[2]], s[0].min(s[1]).min(s[2]))
            }
            Transform::Warp(w) => {
                let a = self.warp_args(w, p);
                ((w.def().map)(&a[..w.args.len()], p), 1.0)
            }
            Transform::Rigid { rotation, translation } => {
                let t = self.v3(translation, p);
                let m: [f64; 9] = std::array::from_fn(|i| self.x(rotation[i], p));
                (rotate_transposed(&m, [p[0] - t[0], p[1] - t[1], p[2] - t[2]]), 1.0)
            }
        }
    }

    /// The term a warp adds after evaluating its child (elongation's), or 0.
    pub fn rest(&self, t: &Transform, p: P3) -> f64 {
        match t {
            Transform::Warp(w) => match w.def().rest {
                Some(rest) => rest(&self.warp_args(w, p)[..w.args.len()], p),
                None => 0.0,
            },
            _ => 0.0,
        }
    }

    fn warp_args(&self, w: &Warp, p: P3) -> [f64; sdfc_ir::warp::MAX_SCALARS] {
        let mut a = [0.0; sdfc_ir::warp::MAX_SCALARS];
        for (slot, e) in a.iter_mut().zip(&w.args) {
            *slot = self.x(*e, p);
        }
        a
    }

    fn prim(&self, prim: &Prim, p: P3) -> f64 {
        let mut a = [0.0; MAX_SCALARS];
        for (slot, e) in a.iter_mut().zip(&prim.args) {
            *slot = self.x(*e, p);
        }
        (prim.def().eval)(&a[..prim.args.len()], p)
    }
}

/// `transpose(R) · p` for a row-major `R`.
#[inline]
pub fn rotate_transposed(m: &[f64; 9], p: P3) -> P3 {
    sdfc_ir::real::math::rotate_transposed(m, p)
}

/// `.extrude(h)` (contract §5b): the profile's distance `d` at `p.xy`, cut to `|z| ≤ h / 2`.
#[inline]
pub fn extrude(d: f64, z: f64, h: f64) -> f64 {
    sdfc_ir::real::math::extrude(d, z, h)
}
