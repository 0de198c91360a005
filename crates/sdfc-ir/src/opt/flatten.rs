//! Flattening and pruning: nested hard unions (and hard intersections) become one n-ary node,
//! empty shapes leave unions, one-child combinations become the child, identity transforms and
//! repeated `.material` wrappers disappear.
//!
//! Invariant: the distance and material at every point are unchanged (`min` and `max` are
//! associative and commutative, so only float rounding order could differ, and it does not:
//! they are exact).

use super::{Builder, rewrite};
use crate::expr::Exprs;
use crate::scene::*;

pub fn run(scene: &Scene) -> Scene {
    let exprs = scene.exprs.clone();
    rewrite(scene, |b, node, kind| match kind {
        NodeKind::Combine { op, blend: Blend::Hard, children } if op != CombineOp::Difference => {
            let mut flat = vec![];
            for c in children {
                match b.kind(c) {
                    NodeKind::Combine { op: o, blend: Blend::Hard, children: cc } if *o == op => flat.extend(cc.iter().copied()),
                    NodeKind::Empty if op == CombineOp::Union => {}
                    _ => flat.push(c),
                }
            }
            match flat.len() {
                0 => b.push(NodeKind::Empty, node.span),
                1 => flat[0],
                _ => b.push(NodeKind::Combine { op, blend: Blend::Hard, children: flat }, node.span),
            }
        }
        NodeKind::Transform { transform, child } if is_identity(&exprs, &transform) => {
            let _ = &transform;
            child
        }
        NodeKind::Material { material, child } => {
            // The outermost material wins, so an inner one is dead.
            let inner = match b.kind(child) {
                NodeKind::Material { child: c, .. } => *c,
                _ => child,
            };
            b.push(NodeKind::Material { material, child: inner }, node.span)
        }
        other => push(b, other, node),
    })
}

fn push(b: &mut Builder, kind: NodeKind, node: &Node) -> NodeId {
    b.push(kind, node.span)
}

fn is_identity(ex: &Exprs, t: &Transform) -> bool {
    let c = |e: crate::expr::ExprId, v: f64| ex.as_const(e) == Some(v);
    match t {
        Transform::Translate(v) => v.iter().all(|e| c(*e, 0.0)),
        Transform::Scale(s) => c(*s, 1.0),
        Transform::Rotate(m) | Transform::Rigid { rotation: m, .. } => {
            let rot = (0..9).all(|i| c(m[i], if i % 4 == 0 { 1.0 } else { 0.0 }));
            match t {
                Transform::Rigid { translation, .. } => rot && translation.iter().all(|e| c(*e, 0.0)),
                _ => rot,
            }
        }
        Transform::Mirror(axes) => !axes.iter().any(|a| *a),
        Transform::Repeat(s) => s.iter().all(Option::is_none),
        Transform::Elongate(v) => v.iter().all(|e| c(*e, 0.0)),
        Transform::Twist(k) | Transform::Bend(k) => c(*k, 0.0),
        _ => false,
    }
}
