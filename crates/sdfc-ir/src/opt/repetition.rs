//! Regular structure: a hard union whose children include copies of one shape translated over
//! a full regular grid (what `for` loops over `translate` produce) becomes limited repetition,
//! O(1) work per evaluation instead of O(n).
//!
//! Invariant: the distance is unchanged for exact shapes. Only the copy in the cell that holds
//! the point is evaluated, which is exact when the shape lies inside its cell and is mirror-
//! symmetric about the cell centre on every repeated axis (the copy nearest to any point is then
//! the one in its own cell).

use super::rewrite;
use crate::bounds::node_bounds;
use crate::lipschitz::node_exact;
use crate::scene::*;
use crate::warp::WarpKind;
use rustc_hash::{FxHashMap, FxHasher};
use std::collections::HashMap;
use std::hash::{Hash, Hasher};

/// Fewest copies worth turning into repetition.
pub const MIN_COPIES: usize = 8;

pub fn run(scene: Scene) -> Scene {
    let canon = canonical(&scene);
    // Per hard union (by node index), the classes of its copies that lie on a full grid.
    let plans: HashMap<usize, Vec<Plan>> = scene
        .nodes
        .iter()
        .enumerate()
        .filter_map(|(i, n)| match &n.kind {
            NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children } if children.len() >= MIN_COPIES => {
                Some((i, gridded_copies(&scene, &canon, children))).filter(|(_, p)| !p.is_empty())
            }
            _ => None,
        })
        .collect();
    if plans.is_empty() {
        return scene;
    }
    let bounds = node_bounds(&scene);
    let exact = node_exact(&scene);
    let sym = symmetric_axes(&scene);
    // (The walk also reads the old arena, so the new one starts as a copy.)
    let mut exprs = scene.exprs.clone();
    let rewritten = rewrite(&scene, |b, node, kind| {
        // (`b.map` holds the ids of the old nodes before this one.)
        let Some(plans) = plans.get(&b.map.len()) else { return b.push(kind, node.span) };
        let NodeKind::Combine { children, .. } = &kind else { unreachable!("plans are made for unions") };
        let mut taken = vec![false; children.len()];
        let mut extra = vec![];
        for &Plan { shape, ref members, spacing, count, centre } in plans {
            if !exact[shape.0 as usize] {
                continue;
            }
            let sb = bounds[shape.0 as usize];
            let fits = (0..3).all(|a| match spacing[a] {
                Some(s) => sb.is_finite() && sb.min[a] > -s / 2.0 && sb.max[a] < s / 2.0 && sym[shape.0 as usize][a],
                None => true,
            });
            if !fits {
                continue;
            }
            for &m in members {
                taken[m] = true;
            }
            let new_shape = b.map[shape.0 as usize];
            // An axis without a spacing is not repeated: spacing 0, one copy.
            let mut args: Vec<_> = spacing.iter().map(|s| exprs.constant(s.unwrap_or(0.0))).collect();
            args.extend((0..3).map(|a| exprs.constant(if spacing[a].is_some() { count[a] as f64 } else { 1.0 })));
            let rep = Transform::Warp(Warp { kind: WarpKind::of(&crate::warp::repeat::DEF), args });
            let r = b.push(NodeKind::Transform { transform: rep, child: new_shape }, node.span);
            let zero = exprs.constant(0.0);
            let one = exprs.constant(1.0);
            let rigid = Transform::Rigid {
                rotation: [one, zero, zero, zero, one, zero, zero, zero, one],
                translation: centre.map(|c| exprs.constant(c)),
            };
            extra.push(b.push(NodeKind::Transform { transform: rigid, child: r }, node.span));
        }
        if extra.is_empty() {
            return b.push(kind.clone(), node.span);
        }
        let mut kept: Vec<NodeId> = children.iter().enumerate().filter(|(i, _)| !taken[*i]).map(|(_, c)| *c).collect();
        kept.extend(extra);
        if kept.len() == 1 {
            return kept[0];
        }
        b.push(NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children: kept }, node.span)
    });
    let mut out = rewritten.into_scene(scene);
    out.exprs = exprs;
    out
}

/// Copies of one shape in a union that lie on a full regular grid.
struct Plan {
    /// The shape's class ([`canonical`]).
    shape: NodeId,
    /// The copies' indices among the union's children.
    members: Vec<usize>,
    spacing: [Option<f64>; 3],
    count: [usize; 3],
    centre: [f64; 3],
}

/// The children of a union that are constant translations of one shape, at least
/// [`MIN_COPIES`] of them on a full grid, by class in the order of the classes.
fn gridded_copies(scene: &Scene, canon: &[u32], children: &[NodeId]) -> Vec<Plan> {
    let mut classes: HashMap<u32, Vec<(usize, [f64; 3])>> = HashMap::new();
    for (i, &c) in children.iter().enumerate() {
        if let Some((shape, t)) = translated(scene, c) {
            classes.entry(canon[shape.0 as usize]).or_default().push((i, t));
        }
    }
    let mut plans: Vec<Plan> = classes
        .into_iter()
        .filter(|(_, m)| m.len() >= MIN_COPIES)
        .filter_map(|(key, m)| {
            let (spacing, count, centre) = grid(m.iter().map(|m| m.1).collect())?;
            Some(Plan { shape: NodeId(key), members: m.into_iter().map(|m| m.0).collect(), spacing, count, centre })
        })
        .collect();
    plans.sort_by_key(|p| p.shape);
    plans
}

/// `Rigid(I, t)` around a shape, with a constant `t`; any other node is itself at `t = 0` (a
/// copy translated by zero lost its transform in `flatten`).
fn translated(scene: &Scene, id: NodeId) -> Option<(NodeId, [f64; 3])> {
    let NodeKind::Transform { transform: Transform::Rigid { rotation, translation }, child } = &scene.node(id).kind else {
        return Some((id, [0.0; 3]));
    };
    let ex = &scene.exprs;
    for (i, r) in rotation.iter().enumerate() {
        if ex.as_const(*r)? != if i % 4 == 0 { 1.0 } else { 0.0 } {
            return None;
        }
    }
    Some((*child, [ex.as_const(translation[0])?, ex.as_const(translation[1])?, ex.as_const(translation[2])?]))
}

/// The spacing (None: a single layer), count and centre of a full regular grid of points.
fn grid(points: Vec<[f64; 3]>) -> Option<([Option<f64>; 3], [usize; 3], [f64; 3])> {
    let mut spacing = [None; 3];
    let mut count = [1usize; 3];
    let mut centre = [0.0; 3];
    let mut axes: Vec<Vec<f64>> = vec![];
    for a in 0..3 {
        let mut v: Vec<f64> = points.iter().map(|p| p[a]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|x, y| (*x - *y).abs() <= 1e-9 * (1.0 + y.abs()));
        centre[a] = (v[0] + v[v.len() - 1]) / 2.0;
        if v.len() > 1 {
            let s = (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64;
            if s <= 0.0 || v.windows(2).any(|w| ((w[1] - w[0]) - s).abs() > 1e-6 * s) {
                return None;
            }
            spacing[a] = Some(s);
            count[a] = v.len();
        }
        axes.push(v);
    }
    if count[0] * count[1] * count[2] != points.len() {
        return None;
    }
    // Every grid point present exactly once.
    let mut seen = std::collections::HashSet::new();
    for p in &points {
        let idx: Vec<i64> = (0..3)
            .map(|a| match spacing[a] {
                Some(s) => ((p[a] - axes[a][0]) / s).round() as i64,
                None => 0,
            })
            .collect();
        if !seen.insert(idx) {
            return None;
        }
    }
    Some((spacing, count, centre))
}

/// Structural equality classes: `canon[i]` is the first node structurally equal to node `i`.
pub fn canonical(scene: &Scene) -> Vec<u32> {
    let mut canon = Vec::with_capacity(scene.nodes.len());
    // By a hash of the kind with its children replaced by their classes; equal hashes are
    // compared in full.
    let mut seen: FxHashMap<u64, Vec<(NodeKind, u32)>> = FxHashMap::default();
    for (i, node) in scene.nodes.iter().enumerate() {
        let k = node.kind.map_children(|c| NodeId(canon[c.0 as usize]));
        let same = seen.entry(shape_hash(&k)).or_default();
        let id = match same.iter().find(|(kind, _)| *kind == k) {
            Some(&(_, id)) => id,
            None => {
                same.push((k, i as u32));
                i as u32
            }
        };
        canon.push(id);
    }
    canon
}

/// A hash of a node's kind, equal for equal kinds.
fn shape_hash(kind: &NodeKind) -> u64 {
    let mut h = FxHasher::default();
    std::mem::discriminant(kind).hash(&mut h);
    match kind {
        NodeKind::Empty => {}
        NodeKind::Prim(p) => p.hash(&mut h),
        NodeKind::ImportedMesh(m) => m.hash.hash(&mut h),
        NodeKind::Combine { op, blend, children } => (op, blend, children).hash(&mut h),
        NodeKind::Transform { transform, child } => (transform, child).hash(&mut h),
        NodeKind::Round { radius: e, child } | NodeKind::Onion { thickness: e, child } | NodeKind::Extrude { height: e, child } => {
            (e, child).hash(&mut h)
        }
        NodeKind::Displace { expr, lipschitz, child } => (expr, lipschitz.to_bits(), child).hash(&mut h),
        NodeKind::Field { expr, lipschitz } => (expr, lipschitz.to_bits()).hash(&mut h),
        NodeKind::Material { material, child } => (material, child).hash(&mut h),
        // The grid follows from the children.
        NodeKind::Culled { children, .. } => children.hash(&mut h),
    }
    h.finish()
}

/// The axes along which each node's shape is mirror-symmetric about the origin.
fn symmetric_axes(scene: &Scene) -> Vec<[bool; 3]> {
    let mut out: Vec<[bool; 3]> = Vec::with_capacity(scene.nodes.len());
    for node in &scene.nodes {
        let s = match &node.kind {
            NodeKind::Prim(p) => p.def().symmetric,
            NodeKind::Material { child, .. } | NodeKind::Round { child, .. } | NodeKind::Onion { child, .. } => out[child.0 as usize],
            NodeKind::Transform { transform: Transform::Warp(w), child } if w.def().keeps_symmetry => out[child.0 as usize],
            NodeKind::Combine { children, .. } => children.iter().fold([true; 3], |a, c| [0, 1, 2].map(|i| a[i] && out[c.0 as usize][i])),
            _ => [false; 3],
        };
        out.push(s);
    }
    out
}
