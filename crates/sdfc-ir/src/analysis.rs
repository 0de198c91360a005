//! The facts about a scene that its back ends need, computed once, in one pass per fact over
//! the node arena, into a side table indexed by node id, as naga's validator hands `ModuleInfo`
//! to its back ends. The WGSL emitter, the CPU renderer, the tape and the mesher read it; none
//! recomputes a fact.
//!
//! Invariant: a `SceneInfo` describes exactly the scene it was computed from; any rewrite of the
//! scene (an optimizer pass, a per-frame specialisation) needs a new one.

use crate::bounds::{Aabb, node_bounds};
use crate::lipschitz::{node_exact, node_lipschitz};
use crate::scene::*;

#[derive(Clone, Debug)]
pub struct SceneInfo {
    /// A box around every point where the node's distance is ≤ 0 (`bounds.rs`).
    pub bounds: Vec<Aabb>,
    /// Bound on the gradient of the node's distance (`lipschitz.rs`).
    pub lipschitz: Vec<f64>,
    /// Whether the node's distance is exact (`lipschitz.rs`).
    pub exact: Vec<bool>,
    /// Whether the root reaches the node.
    pub reachable: Vec<bool>,
    /// Whether the root reaches the node without passing through a culled union: the nodes the
    /// tracer evaluates as code when grids are read from their buffer.
    pub reachable_past_grids: Vec<bool>,
    /// The one material of the node's whole subtree, if it has only one.
    pub uniform_material: Vec<Option<MaterialId>>,
    /// Whether the root's Lipschitz bound rests on one the user declared (`field`, `.displace`).
    pub declares_lipschitz: bool,
}

impl SceneInfo {
    pub fn of(scene: &Scene) -> SceneInfo {
        let bounds = node_bounds(scene);
        let lipschitz = node_lipschitz(scene, &bounds);
        let exact = node_exact(scene);
        let reachable = reach(scene, false);
        let reachable_past_grids = reach(scene, true);
        let uniform_material = uniform_materials(scene);
        let declares_lipschitz = scene
            .nodes
            .iter()
            .zip(&reachable)
            .any(|(n, &r)| r && matches!(n.kind, NodeKind::Field { .. } | NodeKind::Displace { .. }));
        SceneInfo { bounds, lipschitz, exact, reachable, reachable_past_grids, uniform_material, declares_lipschitz }
    }

    /// The root's bounds, where they are finite and not empty: what the tracer clips rays to.
    pub fn root_bounds(&self, scene: &Scene) -> Option<Aabb> {
        let b = self.bounds[scene.root.0 as usize];
        (b.is_finite() && !b.is_empty()).then_some(b)
    }

    /// What the tracer divides its steps by: the root's Lipschitz bound, at least 1.
    pub fn step_divisor(&self, scene: &Scene) -> f64 {
        self.lipschitz[scene.root.0 as usize].max(1.0)
    }

    /// Whether the tracer refines near misses: where asked (`RenderSettings::refine`) and where
    /// the scene's Lipschitz bound rests on one the user declared. The compiler's own bounds are
    /// safe, and folding operations (repetition) are traced as the contract's reference tracer
    /// traces them.
    pub fn refines_near_misses(&self, scene: &Scene) -> bool {
        scene.render.refine && self.declares_lipschitz
    }
}

fn reach(scene: &Scene, stop_at_grids: bool) -> Vec<bool> {
    let mut seen = vec![false; scene.nodes.len()];
    seen[scene.root.0 as usize] = true;
    // Parents come after children, so one backward sweep marks everything reachable.
    for i in (0..scene.nodes.len()).rev() {
        if seen[i] && !(stop_at_grids && matches!(scene.nodes[i].kind, NodeKind::Culled { .. })) {
            for c in scene.nodes[i].kind.children() {
                seen[c.0 as usize] = true;
            }
        }
    }
    seen
}

fn uniform_materials(scene: &Scene) -> Vec<Option<MaterialId>> {
    let mut out: Vec<Option<MaterialId>> = Vec::with_capacity(scene.nodes.len());
    for node in &scene.nodes {
        let m = match &node.kind {
            NodeKind::Material { material, .. } => Some(*material),
            NodeKind::Combine { op: CombineOp::Difference, children, .. } => out[children[0].0 as usize],
            NodeKind::Combine { children, .. } | NodeKind::Culled { children, .. } => {
                let first = out[children[0].0 as usize];
                if children.iter().all(|c| out[c.0 as usize] == first) { first } else { None }
            }
            NodeKind::Transform { child, .. } | NodeKind::Round { child, .. } | NodeKind::Onion { child, .. } | NodeKind::Displace { child, .. } => {
                out[child.0 as usize]
            }
            NodeKind::Empty | NodeKind::Prim(_) | NodeKind::Field { .. } => Some(MaterialId(0)),
        };
        out.push(m);
    }
    out
}
