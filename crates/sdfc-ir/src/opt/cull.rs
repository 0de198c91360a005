//! Culling (`-O2`): a hard union of many shapes with finite bounds becomes a [`NodeKind::Culled`]
//! union over a grid of cells, built here at compile time, so that a point evaluates only the
//! few children near it instead of all of them.
//!
//! Invariant: the culled distance is never larger than the union's, equals it wherever the
//! union's distance is below the grid's margin (so inside/outside, hits and normals are
//! unchanged), and is still a lower bound of the distance to the surface everywhere, so that
//! sphere tracing stays safe. This rests on every culled child's distance being at least the
//! distance to its bounding box: an unlisted child is then at least the cell's stand-in
//! distance away. Each cell holds two lists, one a prefix of the other ([`CullGrid`]): camera
//! rays read the short one, with a quarter-cell margin; every other ray reads the whole one,
//! whose margin is sized for soft shadows. The invariant holds for each with its own margin.
//!
//! The children culled are cullable primitives ([`crate::prim`]) with constant sizes under rigid
//! motions ([`prim_record`]), and groups of a few of those with constant arguments
//! ([`cull_record`]): blended unions, and intersections and differences, hard or blended (a box
//! with a hole). The GPU evaluates them from a table, with no per-child code,
//! because lavapipe runs a switch over thousands of child functions many times slower than the
//! plain union (the book's *Performance* chapter has the measurement). A blended union is
//! listed in the cells its members' bounds meet, each widened by the blend's widening (a blend
//! lowers a union by at most that much, [`crate::blend::BlendDef::widen`]), so a group whose
//! members lie far apart is still listed only near them; an intersection or a difference is
//! listed where its first member's bounds are. Other children (a floor plane, fractals, blends of
//! other shapes) stay in an ordinary union beside the culled one.

use super::rewrite;
use crate::bounds::{Aabb, node_bounds};
use crate::prim::MAX_RECORD_SCALARS;
use crate::records::{CullRecord, PrimRecord};
use crate::scene::*;
use std::collections::VecDeque;

/// Fewer children than this are evaluated faster without the grid (a group counts its
/// members: a union of 12 groups of four and 50 tori is culled).
pub const MIN_CHILDREN: usize = 64;
/// The grid has about this many cells per child, and at most `MAX_CELLS`.
const CELLS_PER_CHILD: f64 = 2.0;
const MAX_CELLS: f64 = 262_144.0;
/// Cells per axis, at most.
const MAX_DIM: u32 = 128;
/// The smallest margin: below it, distances are exact (the optimizer tests compare there).
const MIN_MARGIN: f64 = 0.01;
/// The camera rays' margin, in cells: a point farther than this from every listed child
/// steps at least this far, so a smaller margin lists fewer children but takes more steps.
const CAMERA_MARGIN: f64 = 0.25;
/// Past this many listed children per child on average, culling would not pay.
const MAX_LISTINGS_PER_CHILD: usize = 216;
/// A blended union of more primitives than this stays beside the grid: a listed group is
/// evaluated whole, and its members' boxes widen the lists of every cell near any of them.
pub const MAX_GROUP_MEMBERS: usize = 16;

/// Whether a node is a union this pass may cull: a hard union of enough children that, with
/// groups counting their members, they could reach [`MIN_CHILDREN`].
pub fn is_candidate(kind: &NodeKind) -> bool {
    matches!(kind, NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children } if children.len() >= MIN_CHILDREN / MAX_GROUP_MEMBERS)
}

pub fn run(owned: Scene) -> Scene {
    let scene = &owned;
    if !scene.nodes.iter().any(|n| is_candidate(&n.kind)) {
        return owned;
    }
    let bounds = node_bounds(scene);
    let shadow_sharpness = scene.lights.iter().map(|l| l.shadow).fold(0.0, f64::max);
    // The records and boxes of the tabled children of the unions that may be culled; none for
    // the others.
    let mut tabled: Vec<Option<(CullRecord, Vec<Aabb>)>> = vec![None; scene.nodes.len()];
    for node in &scene.nodes {
        if let NodeKind::Combine { children, .. } = &node.kind
            && is_candidate(&node.kind)
        {
            for &c in children {
                let i = c.0 as usize;
                if tabled[i].is_none() {
                    tabled[i] = cull_record(scene, c).map(|r| {
                        let b = cull_boxes(&r, bounds[i]);
                        (r, b)
                    });
                }
            }
        }
    }
    // Decided on the old arena, applied on the new one (`rewrite` maps ids forward): `origin`
    // is the old node each new one stands for.
    let mut origin: Vec<usize> = Vec::with_capacity(scene.nodes.len());
    let rewritten = rewrite(scene, |b, node, kind| {
        let old = b.map.len();
        let id = match &kind {
            NodeKind::Combine { children, .. } if is_candidate(&kind) => {
                // By the boxes the grid lists it in, not its bounds: an intersection whose
                // members' boxes do not meet has none, and is still cheapest in the grid.
                let (cull, keep): (Vec<NodeId>, Vec<NodeId>) = children.iter().partition(|c| {
                    tabled[origin[c.0 as usize]].as_ref().is_some_and(|(_, boxes)| boxes.iter().all(|b| b.is_finite() && !b.is_empty()))
                });
                let table = |c: &NodeId| tabled[origin[c.0 as usize]].as_ref().expect("partitioned by having a record");
                let child_boxes: Vec<&[Aabb]> = cull.iter().map(|c| table(c).1.as_slice()).collect();
                let prims: usize = child_boxes.iter().map(|b| b.len()).sum();
                match (prims >= MIN_CHILDREN).then(|| build_grid(&child_boxes, shadow_sharpness)).flatten() {
                    Some(mut grid) => {
                        grid.records = cull.iter().map(|c| table(c).0.clone()).collect();
                        let culled = b.push(NodeKind::Culled { children: cull, grid: std::sync::Arc::new(grid) }, node.span);
                        if keep.is_empty() {
                            culled
                        } else {
                            let mut children = keep;
                            children.push(culled);
                            b.push(NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children }, node.span)
                        }
                    }
                    None => b.push(kind.clone(), node.span),
                }
            }
            _ => b.push(kind, node.span),
        };
        // The new nodes' facts are the old node's: same shape (a culled union is never a
        // child of another union here, since `flatten` ran before).
        origin.resize(b.nodes.len(), old);
        id
    });
    rewritten.into_scene(owned)
}

/// The record of node `id`, if the cull pass can table it: a primitive ([`prim_record`]), or
/// a group of 2 to [`MAX_GROUP_MEMBERS`] of them ([`is_group`]) with constant `k` (and second
/// argument), under the same constant rigid motions and materials a primitive may have (the
/// outermost material, as everywhere, gives every member's).
pub fn cull_record(scene: &Scene, id: NodeId) -> Option<CullRecord> {
    let placed = place(scene, id)?;
    match &scene.node(placed.node).kind {
        NodeKind::Prim(_) => placed_prim(scene, placed).map(CullRecord::Prim),
        kind @ NodeKind::Combine { op, blend, children } if is_group(kind) => {
            let (blend, k, second) = match blend {
                Blend::Hard => (None, 0.0, 0.0),
                Blend::Soft { kind, k, second } => (Some(*kind), scene.exprs.as_const(*k)?, scene.exprs.as_const(*second)?),
            };
            let (mm, tt) = (placed.m, placed.t);
            let members = children
                .iter()
                .map(|&c| {
                    let mut r = prim_record(scene, c)?;
                    // The member at m_i (M (p - T) - t_i) = (m_i M) (p - (T + Mᵀ t_i)).
                    let t: [f64; 3] = std::array::from_fn(|i| tt[i] + (0..3).map(|j| mm[3 * j + i] * r.t[j]).sum::<f64>());
                    let m: [f64; 9] = std::array::from_fn(|e| (0..3).map(|j| r.m[3 * (e / 3) + j] * mm[3 * j + e % 3]).sum());
                    (r.m, r.t) = (m, t);
                    if let Some(mat) = placed.material {
                        r.material = mat;
                    }
                    Some(r)
                })
                .collect::<Option<Vec<_>>>()?;
            Some(CullRecord::Group { op: *op, blend, k, second, members })
        }
        _ => None,
    }
}

/// Whether a combination may be a group, if its children are tabled primitives: a blended union
/// (a hard one is flattened into its parent), or any intersection or difference, of 2 to
/// [`MAX_GROUP_MEMBERS`] children.
pub fn is_group(kind: &NodeKind) -> bool {
    match kind {
        NodeKind::Combine { op, blend, children } => {
            (2..=MAX_GROUP_MEMBERS).contains(&children.len()) && (*op != CombineOp::Union || *blend != Blend::Hard)
        }
        _ => false,
    }
}

/// The boxes a culled child with this record and `bounds` is at least the distance to the
/// nearest of: its bounds, a blended union's members' boxes grown by the blend's widening, or
/// the first member's box for an intersection or difference, which is never below its first
/// member ([`CullRecord::widening`]). (Not the intersection's bounds: `max(a, b)` can be less
/// than the distance to the intersection of the members' boxes.)
pub fn cull_boxes(record: &CullRecord, bounds: Aabb) -> Vec<Aabb> {
    match record {
        CullRecord::Prim(_) => vec![bounds],
        CullRecord::Group { op: CombineOp::Union, members, .. } => members.iter().map(|r| record_box(r).grow(record.widening())).collect(),
        CullRecord::Group { members, .. } => vec![record_box(&members[0])],
    }
}

/// Whether a group's members, with these boxes ([`record_box`]) and blend argument `k`, lie
/// apart: the union of their boxes is wider (across its diagonal) than `n|k|`. Only then can a
/// point be far enough from some member for the fold to leave it out (`sdfc_eval::tape`'s
/// `fold_near`): every member is otherwise within `n|k|` of the nearest box, which is at most
/// its value away.
pub fn members_apart(k: f64, boxes: &[Aabb]) -> bool {
    let all = boxes.iter().fold(Aabb::EMPTY, |a, b| a.union(b));
    let diagonal = (0..3).map(|i| (all.max[i] - all.min[i]).powi(2)).sum::<f64>().sqrt();
    diagonal > boxes.len() as f64 * k.abs()
}

/// A sphere around a record's primitive where it is placed, where its surface lies: a sphere's
/// own, or the sphere through its own box's corners, moved by `mᵀ q + t` (a rotation keeps the
/// radius, so it is tighter than the sphere around [`record_box`] for a turned shape).
pub fn record_sphere(r: &PrimRecord) -> ([f64; 3], f64) {
    if let Some(radius) = r.kind.def().bounding_radius {
        return (r.t, radius(&r.args));
    }
    let (centre, h) = placed_local_box(r);
    (centre, h.iter().map(|x| x * x).sum::<f64>().sqrt())
}

/// The box of a record's primitive where it is placed, where its surface lies: its own box,
/// moved by `mᵀ q + t`.
pub fn record_box(r: &PrimRecord) -> Aabb {
    let (centre, h) = placed_local_box(r);
    let half: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| r.m[3 * j + i].abs() * h[j]).sum::<f64>());
    Aabb { min: std::array::from_fn(|i| centre[i] - half[i]), max: std::array::from_fn(|i| centre[i] + half[i]) }
}

/// The centre of a record's primitive's own box where it is placed (`mᵀ c + t`), and the box's
/// half extents along the primitive's own axes.
fn placed_local_box(r: &PrimRecord) -> ([f64; 3], [f64; 3]) {
    let args: Vec<crate::interval::Interval> =
        r.args[..r.kind.def().scalars()].iter().map(|&a| crate::interval::Interval::point(a)).collect();
    let local = (r.kind.def().bounds)(&args);
    let c: [f64; 3] = std::array::from_fn(|i| 0.5 * (local.min[i] + local.max[i]));
    let h: [f64; 3] = std::array::from_fn(|i| 0.5 * (local.max[i] - local.min[i]));
    (std::array::from_fn(|i| r.t[i] + (0..3).map(|j| r.m[3 * j + i] * c[j]).sum::<f64>()), h)
}

/// Node `id` with its constant rigid motions and materials peeled off: the node below them,
/// evaluated at `m · (p - t)`, and the outermost material.
struct Placed {
    node: NodeId,
    m: [f64; 9],
    t: [f64; 3],
    material: Option<MaterialId>,
}

fn place(scene: &Scene, mut id: NodeId) -> Option<Placed> {
    let c = |e: crate::ExprId| scene.exprs.as_const(e);
    let consts9 = |r: &[crate::ExprId; 9]| -> Option<[f64; 9]> {
        let mut out = [0.0; 9];
        for (o, &e) in out.iter_mut().zip(r) {
            *o = c(e)?;
        }
        Some(out)
    };
    let mut m = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let mut t = [0.0; 3];
    let mut material = None;
    // p ↦ m (p - t) so far; a child evaluated at x - v, or at transpose(R) x, composes onto it.
    let translate = |m: &[f64; 9], t: &mut [f64; 3], v: [f64; 3]| {
        for i in 0..3 {
            t[i] += m[i] * v[0] + m[3 + i] * v[1] + m[6 + i] * v[2];
        }
    };
    let rotate = |m: &mut [f64; 9], r: [f64; 9]| {
        let old = *m;
        for i in 0..3 {
            for j in 0..3 {
                m[3 * i + j] = (0..3).map(|k| r[3 * k + i] * old[3 * k + j]).sum();
            }
        }
    };
    for _ in 0..64 {
        match &scene.node(id).kind {
            // A textured material needs its point in its own coordinates, which a record's hit
            // does not report: such children stay in the plain union.
            NodeKind::Material { material: mat, .. } if scene.materials[mat.0 as usize].uses_point(&scene.exprs) => return None,
            NodeKind::Material { material: mat, child } => {
                material.get_or_insert(*mat);
                id = *child;
            }
            NodeKind::Transform { transform, child } => {
                match transform {
                    Transform::Translate(v) => translate(&m, &mut t, [c(v[0])?, c(v[1])?, c(v[2])?]),
                    Transform::Rotate(r) => rotate(&mut m, consts9(r)?),
                    Transform::Rigid { rotation, translation } => {
                        translate(&m, &mut t, [c(translation[0])?, c(translation[1])?, c(translation[2])?]);
                        rotate(&mut m, consts9(rotation)?);
                    }
                    _ => return None,
                }
                id = *child;
            }
            _ => return Some(Placed { node: id, m, t, material }),
        }
    }
    None
}

/// The table record of node `id`, if it is a cullable primitive ([`crate::prim::PrimDef`]) with
/// constant arguments, under constant translations and rotations (and at most one `.material`,
/// not a textured one).
pub fn prim_record(scene: &Scene, id: NodeId) -> Option<PrimRecord> {
    placed_prim(scene, place(scene, id)?)
}

/// The record of the primitive below `placed`'s motions and materials, if it is tabled.
fn placed_prim(scene: &Scene, placed: Placed) -> Option<PrimRecord> {
    let Placed { node, m, t, material } = placed;
    let NodeKind::Prim(p) = &scene.node(node).kind else { return None };
    if !p.def().cullable {
        return None;
    }
    let mut args = [0.0; MAX_RECORD_SCALARS];
    for (a, &e) in args.iter_mut().zip(&p.args) {
        *a = scene.exprs.as_const(e)?;
    }
    Some(PrimRecord { kind: p.kind, args, m, t, material: material.unwrap_or(MaterialId(0)) })
}

/// The grid over children with these (finite) boxes ([`cull_boxes`]: each child's distance is
/// at least the distance to the nearest of its boxes), or `None` where it would not pay; its
/// `records` are left for the caller to fill.
/// `shadow_sharpness` is the largest soft-shadow k of the scene's lights: a soft shadow darkens
/// by `k · d / t` where a shadow ray passes at distance `d` after travelling `t`, so distances up
/// to about `t / k` must be exact for penumbrae to come out as without culling; the margin is
/// sized for shadow rays as long as half the grid's diagonal, up to one cell. Camera rays need
/// exact distances only near the surface they stop at: their lists, the first part of each
/// cell's list, use the smaller `CAMERA_MARGIN` (a quarter cell), which lists about half as
/// many children per cell.
pub fn build_grid(child_boxes: &[&[Aabb]], shadow_sharpness: f64) -> Option<CullGrid> {
    // Cells and listings scale with the boxes (a group has one per member).
    let n = child_boxes.iter().map(|b| b.len()).sum::<usize>();
    let all = child_boxes.iter().copied().flatten().fold(Aabb::EMPTY, |a, c| a.union(c));
    let extent: [f64; 3] = std::array::from_fn(|i| all.max[i] - all.min[i]);
    let cells = (n as f64 * CELLS_PER_CHILD).min(MAX_CELLS);
    // A first side from the volume; flat scenes get one cell across their thin axis.
    let volume: f64 = extent.iter().map(|e| e.max(1e-9)).product();
    let mut side = (volume / cells).cbrt();
    let thin = extent.iter().filter(|&&e| e < side).count();
    if thin > 0 && thin < 3 {
        let area: f64 = extent.iter().filter(|&&e| e >= side).product();
        side = (area / cells).powf(1.0 / (3 - thin) as f64);
    }
    let diagonal = extent.iter().map(|e| e * e).sum::<f64>().sqrt();
    let penumbra = if shadow_sharpness > 0.0 { 0.5 * diagonal / shadow_sharpness } else { 0.0 };
    // At most one cell: past that, dense sets list too many children per cell to pay.
    let margin = (CAMERA_MARGIN * side).max(penumbra.min(side)).max(MIN_MARGIN);
    let lo: [f64; 3] = std::array::from_fn(|i| all.min[i] - margin);
    let full: [f64; 3] = std::array::from_fn(|i| extent[i] + 2.0 * margin);
    let dims: [u32; 3] = std::array::from_fn(|i| ((full[i] / side).ceil() as u32).clamp(1, MAX_DIM));
    let cell: [f64; 3] = std::array::from_fn(|i| full[i] / dims[i] as f64);
    let count = dims.iter().map(|&d| d as usize).product::<usize>();
    let index = |c: [u32; 3]| (c[0] + dims[0] * (c[1] + dims[1] * c[2])) as usize;
    let range = |b: &Aabb, grow: f64| -> ([u32; 3], [u32; 3]) {
        let f = |x: f64, i: usize| (((x - lo[i]) / cell[i]).floor().max(0.0) as u32).min(dims[i] - 1);
        (std::array::from_fn(|i| f(b.min[i] - grow, i)), std::array::from_fn(|i| f(b.max[i] + grow, i)))
    };
    // Listings: each child in every cell its widened bounds meet, first in the cells its
    // bounds widened by the camera rays' margin meet.
    let camera_margin = (CAMERA_MARGIN * side).max(MIN_MARGIN).min(margin);
    // Each listing as (2 × cell, + 1 past the camera rays' part; child), sorted into place below.
    let mut listings: Vec<(u32, u32)> = vec![];
    let mut listed = 0usize;
    let mut occupied = vec![false; count];
    // A child's cells, and whether it is within the camera margin of each (over its boxes).
    let mut child_cells: Vec<(usize, bool)> = vec![];
    for (k, boxes) in child_boxes.iter().enumerate() {
        child_cells.clear();
        for b in boxes.iter() {
            let (a, z) = range(b, margin);
            let (camera_lo, camera_hi) = range(b, camera_margin);
            for cz in a[2]..=z[2] {
                let camera_z = (camera_lo[2]..=camera_hi[2]).contains(&cz);
                for cy in a[1]..=z[1] {
                    let camera_zy = camera_z && (camera_lo[1]..=camera_hi[1]).contains(&cy);
                    let row = index([0, cy, cz]);
                    child_cells
                        .extend((a[0]..=z[0]).map(|cx| (row + cx as usize, camera_zy && (camera_lo[0]..=camera_hi[0]).contains(&cx))));
                }
            }
            let (a, z) = range(b, 0.0);
            for cz in a[2]..=z[2] {
                for cy in a[1]..=z[1] {
                    for cx in a[0]..=z[0] {
                        occupied[index([cx, cy, cz])] = true;
                    }
                }
            }
        }
        if boxes.len() > 1 {
            // Camera first, so that a cell's first entry says whether any box is near.
            child_cells.sort_unstable_by_key(|&(c, camera)| (c, !camera));
            child_cells.dedup_by_key(|&mut (c, _)| c);
        }
        listings.extend(child_cells.iter().map(|&(c, camera)| ((2 * c + usize::from(!camera)) as u32, k as u32)));
        listed += child_cells.len();
        if listed > MAX_LISTINGS_PER_CHILD * n {
            return None;
        }
    }
    // Far: k layers of cells (Chebyshev) from the nearest occupied cell put every child's
    // bounds at least (k - 1) cells away.
    let mut layers = vec![u32::MAX; count];
    let mut queue = VecDeque::new();
    for (i, &o) in occupied.iter().enumerate() {
        if o {
            layers[i] = 0;
            queue.push_back(i);
        }
    }
    while let Some(i) = queue.pop_front() {
        let c = [i as u32 % dims[0], (i as u32 / dims[0]) % dims[1], i as u32 / (dims[0] * dims[1])];
        for dz in -1i64..=1 {
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let q = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                    if (0..3).any(|a| q[a] < 0 || q[a] >= dims[a] as i64) {
                        continue;
                    }
                    let j = index([q[0] as u32, q[1] as u32, q[2] as u32]);
                    if layers[j] == u32::MAX {
                        layers[j] = layers[i] + 1;
                        queue.push_back(j);
                    }
                }
            }
        }
    }
    let step = cell.iter().cloned().fold(f64::INFINITY, f64::min);
    let far = layers.iter().map(|&k| k.saturating_sub(1) as f64 * step).collect();
    // A counting sort by cell, camera rays' part first, children in order within each part.
    let mut at = vec![0u32; 2 * count + 1];
    for &(key, _) in &listings {
        at[key as usize + 1] += 1;
    }
    for i in 1..at.len() {
        at[i] += at[i - 1];
    }
    let starts: Vec<u32> = (0..=count).map(|c| at[2 * c]).collect();
    let camera_ends: Vec<u32> = (0..count).map(|c| at[2 * c + 1]).collect();
    let mut items = vec![0u32; listings.len()];
    for &(key, k) in &listings {
        items[at[key as usize] as usize] = k;
        at[key as usize] += 1;
    }
    Some(CullGrid { lo, cell, dims, margin, camera_margin, starts, camera_ends, items, far, records: vec![] })
}
