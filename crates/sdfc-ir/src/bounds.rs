//! Conservative axis-aligned bounding boxes of shape nodes.
//!
//! Invariant: every point where a node's distance is ≤ 0 lies inside its box. Boxes may be
//! infinite on any axis (planes, fields, infinite repetition, run-time sizes we cannot bound).

use crate::expr::{ExprId, Exprs};
use crate::interval::{self, Interval};
use crate::scene::*;

pub use crate::aabb::Aabb;

/// An upper bound of `|e|` over all run-time inputs, if one is known: constants, params (by their
/// range), and the operations that keep such bounds.
pub fn abs_bound(exprs: &Exprs, params: &[Param], e: ExprId) -> Option<f64> {
    let m = interval::of(exprs, params, e).magnitude();
    m.is_finite().then_some(m)
}

/// Bounds of every node, indexed by node id (children come first, so one forward pass).
pub fn node_bounds(scene: &Scene) -> Vec<Aabb> {
    let mut out: Vec<Aabb> = Vec::with_capacity(scene.nodes.len());
    let b = |e: ExprId| abs_bound(&scene.exprs, &scene.params, e).unwrap_or(f64::INFINITY);
    let b3 = |v: &V3| v.map(|e| abs_bound(&scene.exprs, &scene.params, e).unwrap_or(f64::INFINITY));
    for node in &scene.nodes {
        let bb = match &node.kind {
            NodeKind::Empty => Aabb::EMPTY,
            NodeKind::Prim(p) => {
                let args: Vec<Interval> = p.args.iter().map(|&e| interval::of(&scene.exprs, &scene.params, e)).collect();
                (p.def().bounds)(&args)
            }
            NodeKind::Combine { op, blend, children } => {
                let cb = children.iter().map(|c| out[c.0 as usize]);
                let widen = match blend {
                    Blend::Hard => 0.0,
                    Blend::Soft { kind, k, .. } => (kind.def().widen)(interval::of(&scene.exprs, &scene.params, *k)),
                };
                match op {
                    CombineOp::Union => cb.fold(Aabb::EMPTY, |a, c| a.union(&c)).grow(widen),
                    CombineOp::Intersection => cb.fold(Aabb::INFINITE, |a, c| a.intersect(&c)).grow(widen),
                    CombineOp::Difference => out[children[0].0 as usize].grow(widen),
                }
            }
            NodeKind::ImportedMesh(m) => m.bounds,
            NodeKind::Culled { children, .. } => children.iter().fold(Aabb::EMPTY, |a, c| a.union(&out[c.0 as usize])),
            NodeKind::Transform { transform, child } => transform_bounds(scene, transform, &out[child.0 as usize], &b, &b3),
            NodeKind::Round { radius, child } => out[child.0 as usize].grow(b(*radius)),
            NodeKind::Onion { thickness, child } => out[child.0 as usize].grow(b(*thickness)),
            NodeKind::Extrude { height, child } => extrude_bounds(&out[child.0 as usize], b(*height)),
            NodeKind::Displace { .. } | NodeKind::Field { .. } => Aabb::INFINITE,
            NodeKind::Material { child, .. } => out[child.0 as usize],
        };
        out.push(bb);
    }
    out
}

/// The box of a profile of box `c` extruded to height `h` (at most): its XY, `|z| ≤ h / 2`.
pub(crate) fn extrude_bounds(c: &Aabb, h: f64) -> Aabb {
    if c.is_empty() {
        return *c;
    }
    Aabb { min: [c.min[0], c.min[1], -h / 2.0], max: [c.max[0], c.max[1], h / 2.0] }
}

pub(crate) fn transform_bounds(scene: &Scene, t: &Transform, c: &Aabb, b: &dyn Fn(ExprId) -> f64, b3: &dyn Fn(&V3) -> [f64; 3]) -> Aabb {
    if c.is_empty() {
        return *c;
    }
    let consts = |v: &V3| -> Option<[f64; 3]> {
        let mut o = [0.0; 3];
        for i in 0..3 {
            o[i] = scene.exprs.as_const(v[i])?;
        }
        Some(o)
    };
    match t {
        Transform::Translate(v) => match consts(v) {
            Some(v) => Aabb { min: std::array::from_fn(|i| c.min[i] + v[i]), max: std::array::from_fn(|i| c.max[i] + v[i]) },
            None => Aabb::INFINITE,
        },
        Transform::Rigid { rotation, translation } => {
            let rotated = transform_bounds(scene, &Transform::Rotate(*rotation), c, b, b3);
            transform_bounds(scene, &Transform::Translate(*translation), &rotated, b, b3)
        }
        Transform::Rotate(m) => {
            let mut mm = [0.0; 9];
            for i in 0..9 {
                match scene.exprs.as_const(m[i]) {
                    Some(x) => mm[i] = x,
                    None => return Aabb::symmetric([c.radius(); 3]),
                }
            }
            // A profile (every z) turned in its plane keeps a box in the plane.
            let about_z = mm[2] == 0.0 && mm[5] == 0.0 && mm[6] == 0.0 && mm[7] == 0.0 && mm[8] == 1.0;
            if about_z && (0..2).all(|i| c.min[i].is_finite() && c.max[i].is_finite()) && !c.min[2].is_finite() {
                let flat = Aabb { min: [c.min[0], c.min[1], 0.0], max: [c.max[0], c.max[1], 0.0] };
                let turned = transform_bounds(scene, t, &flat, b, b3);
                return Aabb { min: [turned.min[0], turned.min[1], c.min[2]], max: [turned.max[0], turned.max[1], c.max[2]] };
            }
            if !c.is_finite() {
                return Aabb::INFINITE;
            }
            // The child at transpose(R) p: the shape is turned by R.
            let mut out = Aabb::EMPTY;
            for k in 0..8 {
                let q = [
                    if k & 1 == 0 { c.min[0] } else { c.max[0] },
                    if k & 2 == 0 { c.min[1] } else { c.max[1] },
                    if k & 4 == 0 { c.min[2] } else { c.max[2] },
                ];
                let r: [f64; 3] = std::array::from_fn(|i| mm[i * 3] * q[0] + mm[i * 3 + 1] * q[1] + mm[i * 3 + 2] * q[2]);
                out = out.union(&Aabb { min: r, max: r });
            }
            out
        }
        Transform::Scale(s) => match scene.exprs.as_const(*s) {
            Some(s) => Aabb { min: c.min.map(|x| x * s), max: c.max.map(|x| x * s) },
            None => Aabb::INFINITE,
        },
        Transform::ScaleVec(v) => match consts(v) {
            Some(s) => Aabb { min: std::array::from_fn(|i| c.min[i] * s[i]), max: std::array::from_fn(|i| c.max[i] * s[i]) },
            None => Aabb::INFINITE,
        },
        Transform::Warp(w) => (w.def().bounds)(&warp_intervals(scene, w), c),
    }
}

/// The intervals of a warp's scalars over every run-time input.
pub(crate) fn warp_intervals(scene: &Scene, w: &Warp) -> Vec<Interval> {
    w.args.iter().map(|&e| interval::of(&scene.exprs, &scene.params, e)).collect()
}
