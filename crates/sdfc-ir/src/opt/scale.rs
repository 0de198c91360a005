//! Uniform scales folded into what they scale: `.scale(s)` of a primitive whose scalars are all
//! lengths becomes the primitive with its arguments times `s`, and a scale above translations,
//! rotations, materials, mirrors, combinations, `.round` and `.onion` moves below them, so that a
//! scaled primitive, group or part is placed by rigid motions alone and can be culled.
//!
//! For a constant `s > 0`, with `d` the child's distance:
//! - a [`crate::prim::PrimDef::homogeneous`] primitive: `s · d(p / s, a) = d(p, s · a)`;
//! - `s · d(p / s - v) = s · d((p - s v) / s)`: a translation by `v` becomes one by `s v`
//!   above the scale (the pass runs before [`super::rigid`] joins motions); a rotation, a
//!   mirror and a material (one that does not read the point) commute with it;
//! - `s · min(a, b) = min(s a, s b)`, the same for `max` and negation, and every blend is
//!   homogeneous in its operands and `k` (its second argument, the stairs' count, is not a
//!   length): `s · blend(a, b, k) = blend(s a, s b, s k)`;
//! - `s · (d - r) = s d - s r` and `s · (|d| - t) = |s d| - s t`;
//! - two scales make one, `s t`.
//!
//! Invariant: the distance and material at every point are unchanged up to float rounding.
//! Where anything below cannot take the scale (another primitive, a twist, a textured
//! material), the scale stays where it was.

use super::{Builder, rewrite};
use crate::expr::{ExprId, Exprs};
use crate::scene::*;

/// The most nodes one scale may copy, so that a shape shared many times below it (a DAG that
/// unfolds exponentially) keeps its scale instead.
const MAX_COPIED: usize = 256;

pub fn run(mut scene: Scene) -> Scene {
    let point_materials: Vec<bool> = scene.materials.iter().map(|m| m.uses_point(&scene.exprs)).collect();
    let mut exprs = std::mem::take(&mut scene.exprs);
    let rewritten = rewrite(&scene, |b, node, kind| {
        if let NodeKind::Transform { transform: Transform::Scale(s), child } = &kind
            && exprs.as_const(*s).is_some_and(|s| s > 0.0 && s.is_finite())
        {
            let mut fold = Fold { b, exprs: &mut exprs, point_materials: &point_materials, s: *s, copied: 0 };
            if let Some(id) = fold.scaled(*child) {
                return id;
            }
        }
        b.push(kind, node.span)
    });
    let mut out = rewritten.into_scene(scene);
    out.exprs = exprs;
    out
}

struct Fold<'a> {
    b: &'a mut Builder,
    exprs: &'a mut Exprs,
    point_materials: &'a [bool],
    /// The scale, a positive constant.
    s: ExprId,
    copied: usize,
}

impl Fold<'_> {
    /// `s · d(p / s)` of new node `id` without a scale node, if everything below takes it.
    fn scaled(&mut self, id: NodeId) -> Option<NodeId> {
        self.copied += 1;
        if self.copied > MAX_COPIED {
            return None;
        }
        let s = self.s;
        // Each copy keeps the span of what it copies, for the diagnostics and the editor.
        let span = self.b.nodes[id.0 as usize].span;
        let kind = match self.b.kind(id).clone() {
            NodeKind::Empty => NodeKind::Empty,
            NodeKind::Prim(p) => {
                if !p.def().homogeneous || p.args.iter().any(|&a| self.exprs.uses_point(a)) {
                    return None;
                }
                let args = p.args.iter().map(|&a| self.exprs.mul(s, a)).collect();
                NodeKind::Prim(Prim { kind: p.kind, args })
            }
            NodeKind::Transform { transform, child } => {
                let transform = match transform {
                    Transform::Translate(v) => Transform::Translate(v.map(|c| self.exprs.mul(s, c))),
                    t @ Transform::Rotate(_) => t,
                    Transform::Warp(w) if w.def().scale_free && !w.args.iter().any(|&a| self.exprs.uses_point(a)) => Transform::Warp(w),
                    // Two scales make one, above whatever the inner one could not pass.
                    Transform::Scale(t) => {
                        let st = self.exprs.mul(s, t);
                        return Some(self.b.push(NodeKind::Transform { transform: Transform::Scale(st), child }, span));
                    }
                    _ => return None,
                };
                NodeKind::Transform { transform, child: self.scaled(child)? }
            }
            NodeKind::Material { material, child } => {
                if self.point_materials[material.0 as usize] {
                    return None;
                }
                NodeKind::Material { material, child: self.scaled(child)? }
            }
            NodeKind::Combine { op, blend, children } => {
                let blend = match blend {
                    Blend::Hard => Blend::Hard,
                    Blend::Soft { kind, k, second } => {
                        let second = if kind.def().second.is_some() { second } else { self.exprs.mul(s, second) };
                        Blend::Soft { kind, k: self.exprs.mul(s, k), second }
                    }
                };
                let children = children.iter().map(|&c| self.scaled(c)).collect::<Option<Vec<_>>>()?;
                NodeKind::Combine { op, blend, children }
            }
            NodeKind::Round { radius, child } => NodeKind::Round { radius: self.exprs.mul(s, radius), child: self.scaled(child)? },
            NodeKind::Onion { thickness, child } => NodeKind::Onion { thickness: self.exprs.mul(s, thickness), child: self.scaled(child)? },
            _ => return None,
        };
        Some(self.b.push(kind, span))
    }
}
