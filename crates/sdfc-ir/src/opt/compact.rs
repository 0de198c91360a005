//! Drops the nodes the root (and no volume's shape) does not reach and renumbers the rest.
//!
//! Invariant: the distance function is unchanged; children still come before parents and the
//! root is last.

use crate::scene::{NodeId, Scene};

pub fn run(mut scene: Scene) -> Scene {
    let mut reach = vec![false; scene.nodes.len()];
    reach[scene.root.0 as usize] = true;
    for v in &scene.volumes {
        if let Some(s) = v.shape {
            reach[s.0 as usize] = true;
        }
    }
    // Parents come after children, so one backward sweep marks everything reachable.
    for i in (0..scene.nodes.len()).rev() {
        if reach[i] {
            for c in scene.nodes[i].kind.children() {
                reach[c.0 as usize] = true;
            }
        }
    }
    let mut map = vec![NodeId(u32::MAX); scene.nodes.len()];
    let old = std::mem::take(&mut scene.nodes);
    let mut out = scene;
    for (i, node) in old.into_iter().enumerate() {
        if reach[i] {
            let kind = node.kind.map_children(|c| map[c.0 as usize]);
            map[i] = NodeId(out.nodes.len() as u32);
            out.nodes.push(crate::scene::Node { kind, span: node.span });
        }
    }
    out.root = map[out.root.0 as usize];
    for v in &mut out.volumes {
        v.shape = v.shape.map(|s| map[s.0 as usize]);
    }
    out
}
