//! Parts opened up for culling (`-O2`): in a big hard union, a child that is a hard union moved
//! by rigid motions and materials (a `let` part placed many times, a block translated as a
//! whole) gives its members to the union, each under the part's motions and materials, so that
//! the cull pass ([`super::cull`]) lists every member where it lies instead of keeping the part
//! beside the grid.
//!
//! `min` is associative and commutes with evaluating at a moved point, and the outermost
//! material still wins for every member: `T(min(a, b)) = min(T a, T b)` for a translation,
//! rotation or rigid motion `T`, and `material(m, min(a, b))` hits `m` where either does.
//!
//! Invariant: the distance and material at every point are unchanged up to float rounding.
//! Only unions that the cull pass may take and that would have at least
//! [`super::cull::MIN_CHILDREN`] tabled shapes after opening are opened, since elsewhere a motion
//! evaluated once per part is cheaper than once per member.

use super::Builder;
use super::cull::{MIN_CHILDREN, is_candidate, is_group};
use super::rewrite;
use crate::scene::*;

/// The most members one union may take from its parts, so that a part shared many times
/// within parts (a DAG that unfolds exponentially) stays whole.
const MAX_OPENED: usize = 1 << 18;

pub fn run(owned: Scene) -> Scene {
    let scene = &owned;
    let leaves = leaf_counts(scene);
    let opens = |kind: &NodeKind| match kind {
        NodeKind::Combine { children, .. } if is_candidate(kind) => {
            let (tabled, all) = children.iter().fold((0usize, 0usize), |(t, a), c| {
                (t.saturating_add(leaves[c.0 as usize].tabled), a.saturating_add(leaves[c.0 as usize].all))
            });
            children.iter().any(|c| is_part(|id| &scene.node(id).kind, *c)) && tabled >= MIN_CHILDREN && all <= MAX_OPENED
        }
        _ => false,
    };
    if !scene.nodes.iter().any(|n| opens(&n.kind)) {
        return owned;
    }
    let rewritten = rewrite(scene, |b, node, kind| {
        if !opens(&node.kind) {
            return b.push(kind, node.span);
        }
        let NodeKind::Combine { children, .. } = kind else { unreachable!("opens only hard unions") };
        let mut members = Vec::with_capacity(children.len());
        let mut wrappers = vec![];
        for c in children {
            open(b, c, &mut wrappers, &mut members);
        }
        b.push(NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children: members }, node.span)
    });
    rewritten.into_scene(owned)
}

/// How many shapes a node stands for once its parts are opened: all of them, and those the
/// cull pass may table (a primitive, or a group of a few, counting its members).
#[derive(Clone, Copy, Default)]
struct Leaves {
    all: usize,
    tabled: usize,
}

fn leaf_counts(scene: &Scene) -> Vec<Leaves> {
    let mut counts: Vec<Leaves> = Vec::with_capacity(scene.nodes.len());
    for node in &scene.nodes {
        let c = match &node.kind {
            NodeKind::Transform { transform: Transform::Translate(_) | Transform::Rotate(_) | Transform::Rigid { .. }, child }
            | NodeKind::Material { child, .. } => counts[child.0 as usize],
            NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children } => children.iter().fold(Leaves::default(), |a, c| {
                let c = counts[c.0 as usize];
                Leaves { all: a.all.saturating_add(c.all), tabled: a.tabled.saturating_add(c.tabled) }
            }),
            NodeKind::Prim(p) if p.def().cullable => Leaves { all: 1, tabled: 1 },
            kind @ NodeKind::Combine { children, .. } if is_group(kind) => Leaves { all: 1, tabled: children.len() },
            _ => Leaves { all: 1, tabled: 0 },
        };
        counts.push(c);
    }
    counts
}

/// Whether node `id` is a hard union below rigid motions and materials only, with `kind` the
/// arena's (old or new) kinds.
fn is_part<'a>(kind: impl Fn(NodeId) -> &'a NodeKind, mut id: NodeId) -> bool {
    loop {
        match kind(id) {
            NodeKind::Transform { transform: Transform::Translate(_) | Transform::Rotate(_) | Transform::Rigid { .. }, child }
            | NodeKind::Material { child, .. } => id = *child,
            NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, .. } => return true,
            _ => return false,
        }
    }
}

/// Pushes onto `members` new node `id`'s members under `wrappers` (outermost first, each a
/// motion or material whose child is to be replaced): the node itself, if it is not a part.
fn open(b: &mut Builder, id: NodeId, wrappers: &mut Vec<(NodeKind, sdfc_syntax::Span)>, members: &mut Vec<NodeId>) {
    if !is_part(|n| b.kind(n), id) {
        let mut at = id;
        for (kind, span) in wrappers.iter().rev() {
            let kind = match kind.clone() {
                NodeKind::Transform { transform, .. } => NodeKind::Transform { transform, child: at },
                NodeKind::Material { material, .. } => NodeKind::Material { material, child: at },
                _ => unreachable!("only motions and materials are pushed"),
            };
            at = b.push(kind, *span);
        }
        members.push(at);
        return;
    }
    let span = b.nodes[id.0 as usize].span;
    match b.kind(id).clone() {
        NodeKind::Combine { children, .. } => {
            for c in children {
                open(b, c, wrappers, members);
            }
        }
        kind @ (NodeKind::Transform { child, .. } | NodeKind::Material { child, .. }) => {
            wrappers.push((kind, span));
            open(b, child, wrappers, members);
            wrappers.pop();
        }
        _ => unreachable!("a part is a hard union below motions and materials"),
    }
}
