//! The optimizer: scene IR to scene IR, one pass per file.
//!
//! | level | passes |
//! |---|---|
//! | `-O0` | none: the straight lowering of the program |
//! | `-O1` | [`scale`], [`flatten`], [`rigid`], then [`compact`] |
//! | `-O2` (default) | `-O1`, then [`repetition`], [`distribute`] and [`cull`] |
//!
//! Constant folding itself happens as expressions are built ([`crate::expr`]), because loop
//! bounds must be known while unrolling; the passes here work on shapes.
//!
//! Every pass keeps the scene invariants (children before parents, root last) by building a new
//! node arena in one forward walk; [`compact`] then drops what the root no longer reaches.

pub mod compact;
pub mod cull;
pub mod distribute;
pub mod flatten;
pub mod repetition;
pub mod rigid;
pub mod scale;

use crate::scene::{Node, NodeId, NodeKind, Scene};

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum OptLevel {
    O0,
    O1,
    O2,
}

pub fn optimize(scene: &Scene, level: OptLevel) -> Scene {
    optimize_owned(scene.clone(), level)
}

/// [`optimize`] for a caller that has no more use for the unoptimized scene: no copy of it.
pub fn optimize_owned(scene: Scene, level: OptLevel) -> Scene {
    // Each pass takes the scene and gives it back rebuilt, so the expression arena (with its
    // table of shared expressions) and the settings are moved along, not copied per pass.
    let mut s = scene;
    if level >= OptLevel::O1 {
        s = scale::run(s);
        s = flatten::run(s);
        s = rigid::run(s);
        s = compact::run(s);
    }
    if level >= OptLevel::O2 {
        s = repetition::run(s);
        s = distribute::run(s);
        s = compact::run(s);
        s = cull::run(s);
    }
    s
}

/// Rebuilds the node arena in one forward walk: `f` gets each old node with its children already
/// mapped to new ids, and pushes whatever replaces it through the builder, returning the new id.
/// [`Rewritten::into_scene`] then puts the new arena into the scene.
pub(crate) fn rewrite(scene: &Scene, mut f: impl FnMut(&mut Builder, &Node, NodeKind) -> NodeId) -> Rewritten {
    let mut b = Builder { nodes: Vec::with_capacity(scene.nodes.len()), map: Vec::with_capacity(scene.nodes.len()) };
    for node in &scene.nodes {
        let kind = node.kind.map_children(|c| b.map[c.0 as usize]);
        let id = f(&mut b, node, kind);
        b.map.push(id);
    }
    Rewritten(b)
}

/// A rebuilt node arena, with the map from the old ids.
pub(crate) struct Rewritten(Builder);

impl Rewritten {
    /// `scene` (the one rewritten) with the new arena.
    pub fn into_scene(self, mut out: Scene) -> Scene {
        let b = self.0;
        out.root = b.map[out.root.0 as usize];
        out.nodes = b.nodes;
        // Volumes' shapes live outside the root's DAG and move with it.
        for v in &mut out.volumes {
            v.shape = v.shape.map(|s| b.map[s.0 as usize]);
        }
        // Keep the root last.
        if out.root.0 as usize != out.nodes.len() - 1 {
            let r = out.nodes[out.root.0 as usize].clone();
            out.nodes.push(r);
            out.root = NodeId(out.nodes.len() as u32 - 1);
        }
        out
    }
}

pub(crate) struct Builder {
    pub nodes: Vec<Node>,
    /// Old id to new id, for the nodes walked so far.
    pub map: Vec<NodeId>,
}

impl Builder {
    pub fn push(&mut self, kind: NodeKind, span: sdfc_syntax::Span) -> NodeId {
        self.nodes.push(Node { kind, span });
        NodeId(self.nodes.len() as u32 - 1)
    }

    pub fn kind(&self, id: NodeId) -> &NodeKind {
        &self.nodes[id.0 as usize].kind
    }
}
