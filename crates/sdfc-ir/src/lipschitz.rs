//! Lipschitz bounds of node distances: how fast each distance can change per unit of space.
//!
//! An exact distance has bound 1. The tracer divides its step by the root's bound so that twist,
//! bend, displacement and `field(lipschitz: L)` never step through a surface; `eval` and the
//! emitted distance function stay unscaled (contract §7).
//!
//! Invariant: `|d(p) - d(q)| ≤ L · |p - q|` for the node's distance `d`, as far as the formulas
//! allow (repetition assumes the shape fits in its cell).

use crate::bounds::Aabb;
use crate::scene::*;

/// Per node, indexed by node id.
pub fn node_lipschitz(scene: &Scene, bounds: &[Aabb]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(scene.nodes.len());
    for node in &scene.nodes {
        let l = match &node.kind {
            NodeKind::Empty => 1.0,
            NodeKind::Prim(p) => p.def().lipschitz,
            // The exact distance (the CPU's) is 1-Lipschitz; the GPU's trilinear field of its
            // samples is at most √3 (`imported::grid`), and tracers on both step by the same.
            NodeKind::ImportedMesh(_) => 3f64.sqrt(),
            NodeKind::Combine { blend, children, .. } => {
                let m = children.iter().map(|c| out[c.0 as usize]).fold(1.0f64, f64::max);
                match blend {
                    Blend::Hard => m,
                    Blend::Soft { kind, .. } => m * kind.def().lipschitz,
                }
            }
            NodeKind::Culled { children, .. } => children.iter().map(|c| out[c.0 as usize]).fold(1.0f64, f64::max),
            NodeKind::Transform { transform, child } => {
                let c = out[child.0 as usize];
                match transform {
                    Transform::Warp(w) => c * (w.def().lipschitz)(&crate::bounds::warp_intervals(scene, w), &bounds[child.0 as usize]),
                    _ => c,
                }
            }
            NodeKind::Round { child, .. } | NodeKind::Onion { child, .. } | NodeKind::Material { child, .. } => out[child.0 as usize],
            // The profile's gradient lies in the XY plane and the cut's along Z: orthogonal, so
            // the combination's gradient is at most the larger of the two (the cut's is 1).
            NodeKind::Extrude { child, .. } => out[child.0 as usize].max(1.0),
            NodeKind::Displace { lipschitz, child, .. } => out[child.0 as usize] + lipschitz,
            NodeKind::Field { lipschitz, .. } => *lipschitz,
        };
        out.push(l);
    }
    out
}

/// Whether each node's distance is exact (a true Euclidean distance), per the contract's table.
pub fn node_exact(scene: &Scene) -> Vec<bool> {
    let mut out: Vec<bool> = Vec::with_capacity(scene.nodes.len());
    for node in &scene.nodes {
        let e = match &node.kind {
            NodeKind::Empty => true,
            NodeKind::Prim(p) => p.is_exact(),
            NodeKind::ImportedMesh(_) => true,
            NodeKind::Combine { children, .. } | NodeKind::Culled { children, .. } => children.iter().all(|c| out[c.0 as usize]),
            NodeKind::Transform { transform, child } => {
                out[child.0 as usize]
                    && match transform {
                        Transform::ScaleVec(_) => false,
                        Transform::Warp(w) => w.def().exact,
                        _ => true,
                    }
            }
            NodeKind::Round { child, .. }
            | NodeKind::Onion { child, .. }
            | NodeKind::Extrude { child, .. }
            | NodeKind::Material { child, .. } => out[child.0 as usize],
            NodeKind::Displace { .. } => false,
            NodeKind::Field { lipschitz, .. } => *lipschitz <= 1.0,
        };
        out.push(e);
    }
    out
}
