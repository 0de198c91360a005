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

pub fn run(scene: Scene) -> Scene {
    let exprs = &scene.exprs;
    let merged = merged_into_parent(&scene);
    let rewritten = rewrite(&scene, |b, node, kind| match kind {
        NodeKind::Combine { op, blend: Blend::Hard, children } if op != CombineOp::Difference => {
            let me = b.map.len();
            if merged[me] {
                // Its parent takes its children; this copy becomes unreachable.
                return b.push(NodeKind::Combine { op, blend: Blend::Hard, children }, node.span);
            }
            // Collect the leaves through every merged descendant, left to right, in one walk, so a
            // chain `a | b | c | …` costs O(n) and not O(n²).
            let NodeKind::Combine { children: old, .. } = &node.kind else { unreachable!() };
            let mut flat = vec![];
            let mut stack: Vec<NodeId> = old.iter().rev().copied().collect();
            while let Some(c) = stack.pop() {
                if merged[c.0 as usize] {
                    let NodeKind::Combine { children: cc, .. } = &scene.node(c).kind else { unreachable!() };
                    stack.extend(cc.iter().rev());
                    continue;
                }
                let n = b.map[c.0 as usize];
                if op == CombineOp::Union && matches!(b.kind(n), NodeKind::Empty) {
                    continue;
                }
                flat.push(n);
            }
            match flat.len() {
                0 => b.push(NodeKind::Empty, node.span),
                1 => flat[0],
                _ => b.push(NodeKind::Combine { op, blend: Blend::Hard, children: flat }, node.span),
            }
        }
        NodeKind::Transform { transform, child } if is_identity(exprs, &transform) => child,
        NodeKind::Material { material, child } => {
            // The outermost material wins, so an inner one is dead.
            let inner = match b.kind(child) {
                NodeKind::Material { child: c, .. } => *c,
                _ => child,
            };
            b.push(NodeKind::Material { material, child: inner }, node.span)
        }
        other => push(b, other, node),
    });
    rewritten.into_scene(scene)
}

/// Hard unions (intersections) used once, by a hard union (intersection): their parent merges
/// their children into its own.
fn merged_into_parent(scene: &Scene) -> Vec<bool> {
    let mut uses = vec![0u32; scene.nodes.len()];
    let mut parent_op: Vec<Option<CombineOp>> = vec![None; scene.nodes.len()];
    for node in &scene.nodes {
        let op = match &node.kind {
            NodeKind::Combine { op, blend: Blend::Hard, .. } if *op != CombineOp::Difference => Some(*op),
            _ => None,
        };
        for c in node.kind.children() {
            uses[c.0 as usize] += 1;
            parent_op[c.0 as usize] = op;
        }
    }
    scene
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| match &n.kind {
            NodeKind::Combine { op, blend: Blend::Hard, .. } => uses[i] == 1 && parent_op[i] == Some(*op) && i != scene.root.0 as usize,
            _ => false,
        })
        .collect()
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
        Transform::Warp(w) => (w.def().identity)(&w.args.iter().map(|&e| ex.as_const(e)).collect::<Vec<_>>()),
        Transform::ScaleVec(_) => false,
    }
}
