//! Surface extraction in the cells the octree kept: crossings on grid edges, loops of crossings
//! across each cell's faces, and one fan of triangles per loop around a vertex inside the cell.
//!
//! Invariant (what makes the mesh closed and manifold): every crossing is shared by the four
//! cells around its grid edge, and every face's segments are decided by the face alone (its
//! corners' signs and, with four crossings, the sign at its centre), so the two cells sharing a
//! face use the same segments, oriented oppositely. Each cell's segments form disjoint loops,
//! each loop becomes a disk (a fan), and the disks meet exactly along the segments: each mesh
//! edge between a crossing and a cell's vertex belongs to two triangles of one fan; each edge
//! between two crossings (a segment) to one triangle of each of the two cells sharing the face.

use crate::octree::Grid;
use crate::qef;
use crate::{ClippedDistance, Mesh, MeshError, Placement};
use rayon::prelude::*;
use rustc_hash::FxHashMap as HashMap;

type V = [f64; 3];

/// The corners of a cell: corner `c` is at offset `(c & 1, (c >> 1) & 1, (c >> 2) & 1)`.
fn corner_offset(c: usize) -> [u32; 3] {
    [(c & 1) as u32, ((c >> 1) & 1) as u32, ((c >> 2) & 1) as u32]
}

/// The 12 edges of a cell as (corner, corner, axis), the first corner the lower one.
const EDGES: [(usize, usize, usize); 12] =
    [(0, 1, 0), (2, 3, 0), (4, 5, 0), (6, 7, 0), (0, 2, 1), (1, 3, 1), (4, 6, 1), (5, 7, 1), (0, 4, 2), (1, 5, 2), (2, 6, 2), (3, 7, 2)];

/// Whether two edges of a cell lie on one of its faces.
fn shares_face(a: usize, b: usize) -> bool {
    let (a0, a1, _) = EDGES[a];
    let (b0, b1, _) = EDGES[b];
    // A face is a set of four corners agreeing in one coordinate bit.
    (0..3).any(|bit| {
        let side = a0 >> bit & 1;
        [a0, a1, b0, b1].iter().all(|&c| c >> bit & 1 == side)
    })
}

fn edge_between(a: usize, b: usize) -> usize {
    EDGES.iter().position(|&(x, y, _)| (x, y) == (a.min(b), a.max(b))).expect("corners of an edge")
}

/// The 6 faces of a cell: the axis of the normal, the side (0 low, 1 high), and the 4 corners in
/// a cycle.
fn faces() -> [(usize, u32, [usize; 4]); 6] {
    let mut out = [(0, 0, [0; 4]); 6];
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in 0..2u32 {
            let at = |du: usize, dv: usize| (side as usize) << axis | du << u | dv << v;
            out[axis * 2 + side as usize] = (axis, side, [at(0, 0), at(1, 0), at(1, 1), at(0, 1)]);
        }
    }
    out
}

/// Packs grid coordinates (below 2²⁰ each) and a small tag into one key.
fn key(c: [u32; 3], tag: u64) -> u64 {
    (c[0] as u64) | (c[1] as u64) << 20 | (c[2] as u64) << 40 | tag << 60
}

/// A vertex of a triangle: a crossing (by its index) or a loop's vertex inside a cell (by its
/// index in that cell's list).
#[derive(Clone, Copy)]
enum Ref {
    Crossing(u32),
    Inner(u32),
}

pub fn extract(field: &ClippedDistance, grid: &Grid, active: &[[u32; 3]], placement: Placement) -> Result<Mesh, MeshError> {
    let cell = grid.cell;
    // Corner values, once per grid point.
    let mut corner_index: HashMap<u64, usize> = HashMap::default();
    let mut corner_points = vec![];
    for c in active {
        for k in 0..8 {
            let o = corner_offset(k);
            let g = [c[0] + o[0], c[1] + o[1], c[2] + o[2]];
            corner_index.entry(key(g, 0)).or_insert_with(|| {
                corner_points.push(grid.point(g));
                corner_points.len() - 1
            });
        }
    }
    let corner_values = field.eval(&corner_points);
    // A value of exactly 0 counts as outside, so that every crossing lies strictly inside its edge.
    let inside_at = |g: [u32; 3]| corner_values[corner_index[&key(g, 0)]] < 0.0;
    let value_at = |g: [u32; 3]| corner_values[corner_index[&key(g, 0)]];

    // The cells with a sign change, their corner signs, and their crossing edges.
    let mixed: Vec<([u32; 3], u8)> = active
        .iter()
        .filter_map(|c| {
            let mut signs = 0u8;
            for k in 0..8 {
                let o = corner_offset(k);
                if inside_at([c[0] + o[0], c[1] + o[1], c[2] + o[2]]) {
                    signs |= 1 << k;
                }
            }
            (signs != 0 && signs != 0xff).then_some((*c, signs))
        })
        .collect();
    let faces = faces();

    // Crossings, once per grid edge; face centres where a face has four crossings.
    let mut crossing_index: HashMap<u64, u32> = HashMap::default();
    let mut crossing_edges: Vec<([u32; 3], usize)> = vec![];
    let mut centre_index: HashMap<u64, usize> = HashMap::default();
    let mut centre_points = vec![];
    for (c, signs) in &mixed {
        let inside = |k: usize| signs >> k & 1 == 1;
        for &(a, b, axis) in &EDGES {
            if inside(a) != inside(b) {
                let o = corner_offset(a);
                let g = [c[0] + o[0], c[1] + o[1], c[2] + o[2]];
                crossing_index.entry(key(g, axis as u64 + 1)).or_insert_with(|| {
                    crossing_edges.push((g, axis));
                    crossing_edges.len() as u32 - 1
                });
            }
        }
        for &(axis, side, q) in &faces {
            let changes = (0..4).filter(|&i| inside(q[i]) != inside(q[(i + 1) % 4])).count();
            if changes == 4 {
                let mut f = *c;
                f[axis] += side;
                centre_index.entry(key(f, axis as u64 + 4)).or_insert_with(|| {
                    let mut p = grid.point(f);
                    p[(axis + 1) % 3] += 0.5 * cell;
                    p[(axis + 2) % 3] += 0.5 * cell;
                    centre_points.push(p);
                    centre_points.len() - 1
                });
            }
        }
    }
    let centre_inside: Vec<bool> = field.eval(&centre_points).iter().map(|d| *d < 0.0).collect();
    let positions = crossings(field, grid, &crossing_edges, &value_at);
    let normals = field.normals(&positions, cell * 1e-3);

    // Each cell's loops, fans and inner vertices, in parallel.
    let per_cell: Vec<(Vec<V>, Vec<[Ref; 3]>)> = mixed
        .par_iter()
        .map(|&(c, signs)| {
            let inside = |k: usize| signs >> k & 1 == 1;
            // successor[e] = the crossing edge after e along its loop.
            let mut successor = [usize::MAX; 12];
            for &(axis, side, q) in &faces {
                let crossed: Vec<usize> = (0..4).filter(|&i| inside(q[i]) != inside(q[(i + 1) % 4])).collect();
                let edge = |i: usize| edge_between(q[i], q[(i + 1) % 4]);
                // Segments as pairs of face-edge positions (edge i joins corners i and i + 1),
                // each with the corner it cuts off.
                let segments: Vec<(usize, usize, usize)> = match crossed.len() {
                    0 => vec![],
                    2 => {
                        let (i, j) = (crossed[0], crossed[1]);
                        // Any inside corner lies on the inside of the one segment.
                        let reference = (0..4).find(|&k| inside(q[k])).expect("a face with crossings has an inside corner");
                        vec![(i, j, reference)]
                    }
                    _ => {
                        let mut f = c;
                        f[axis] += side;
                        let centre_in = centre_inside[centre_index[&key(f, axis as u64 + 4)]];
                        // The corners on the centre's side are joined through it; the other two
                        // are cut off, each by the segment between its two edges.
                        let cut: Vec<usize> = (0..4).filter(|&k| inside(q[k]) != centre_in).collect();
                        cut.iter().map(|&k| ((k + 3) % 4, k, k)).collect()
                    }
                };
                for (i, j, reference) in segments {
                    let (ei, ej) = (edge(i), edge(j));
                    // Orient the segment with the inside on its left seen from outside the cell.
                    let mid = |e: usize| {
                        let (a, b, _) = EDGES[e];
                        let (oa, ob) = (corner_offset(a), corner_offset(b));
                        [0, 1, 2].map(|k| (oa[k] + ob[k]) as f64 / 2.0)
                    };
                    let (pa, pb) = (mid(ei), mid(ej));
                    let q0 = corner_offset(q[reference]).map(|x| x as f64);
                    let ab = [pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]];
                    let aq = [q0[0] - pa[0], q0[1] - pa[1], q0[2] - pa[2]];
                    let cross = [ab[1] * aq[2] - ab[2] * aq[1], ab[2] * aq[0] - ab[0] * aq[2], ab[0] * aq[1] - ab[1] * aq[0]];
                    let normal = if side == 1 { 1.0 } else { -1.0 };
                    let left = cross[axis] * normal > 0.0;
                    let reference_inside = inside(q[reference]);
                    let (from, to) = if left == reference_inside { (ei, ej) } else { (ej, ei) };
                    successor[from] = to;
                }
            }
            let global = |e: usize| {
                let (a, _, axis) = EDGES[e];
                let o = corner_offset(a);
                crossing_index[&key([c[0] + o[0], c[1] + o[1], c[2] + o[2]], axis as u64 + 1)]
            };
            let lo = grid.point(c);
            let mut inner = vec![];
            let mut triangles = vec![];
            let mut seen = [false; 12];
            for start in 0..12 {
                if successor[start] == usize::MAX || seen[start] {
                    continue;
                }
                let mut ring = vec![];
                let mut ring_edges = vec![];
                let mut e = start;
                // Every crossing edge has one successor (its two faces orient it oppositely).
                while e != usize::MAX && !seen[e] {
                    seen[e] = true;
                    ring.push(global(e));
                    ring_edges.push(e);
                    e = successor[e];
                }
                debug_assert_eq!(e, start, "a loop of crossings closes");
                let nrm: Vec<V> = ring.iter().map(|&i| normals[i as usize]).collect();
                // A flat loop of three or four crossings needs no vertex inside: its polygon is
                // the surface. A quad is cut along a diagonal whose edges share no face of the
                // cell, which no other cell can hold, so the diagonal is no other triangle's.
                let flat = placement == Placement::Sharp && nrm.iter().all(|n| (0..3).map(|i| n[i] * nrm[0][i]).sum::<f64>() > 1.0 - 1e-9);
                if flat && ring.len() == 3 {
                    triangles.push([Ref::Crossing(ring[2]), Ref::Crossing(ring[1]), Ref::Crossing(ring[0])]);
                    continue;
                }
                if flat && ring.len() == 4 {
                    let apart = |a: usize, b: usize| !shares_face(ring_edges[a], ring_edges[b]);
                    let cut = if apart(0, 2) {
                        Some(0)
                    } else if apart(1, 3) {
                        Some(1)
                    } else {
                        None
                    };
                    if let Some(k) = cut {
                        let r = |i: usize| Ref::Crossing(ring[(k + i) % 4]);
                        triangles.push([r(2), r(1), r(0)]);
                        triangles.push([r(0), r(3), r(2)]);
                        continue;
                    }
                }
                let pts: Vec<V> = ring.iter().map(|&i| positions[i as usize]).collect();
                let v = inner_vertex(&pts, &nrm, placement, lo, cell);
                let id = inner.len() as u32;
                inner.push(v);
                for k in 0..ring.len() {
                    let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
                    triangles.push([Ref::Inner(id), Ref::Crossing(b), Ref::Crossing(a)]);
                }
            }
            (inner, triangles)
        })
        .collect();

    let mut mesh = Mesh { positions, ..Mesh::default() };
    let total: usize = per_cell.iter().map(|(_, t)| t.len()).sum();
    if total > crate::MAX_TRIANGLES {
        return Err(MeshError::Limit(format!("the mesh would have {total} triangles, over the limit of {}", crate::MAX_TRIANGLES)));
    }
    mesh.triangles.reserve(total);
    for (inner, triangles) in per_cell {
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(inner);
        for t in triangles {
            mesh.triangles.push(t.map(|r| match r {
                Ref::Crossing(i) => i,
                Ref::Inner(i) => base + i,
            }));
        }
    }
    Ok(mesh)
}

/// Steps of the crossing search. Near a shape's edges the distance along a grid edge has kinks,
/// and the search is then linear until it brackets one smooth piece; this many reach the
/// crossing to about 1e-6 of a cell (what sharp corners need) in the worst cases the tests have.
const CROSSING_STEPS: usize = 12;

/// Where the surface crosses each edge: regula falsi (Illinois) from the corner values, all
/// edges at once, kept strictly inside the edge.
fn crossings(field: &ClippedDistance, grid: &Grid, edges: &[([u32; 3], usize)], value_at: &dyn Fn([u32; 3]) -> f64) -> Vec<V> {
    let ends: Vec<(V, V, f64, f64)> = edges
        .iter()
        .map(|&(g, axis)| {
            let mut h = g;
            h[axis] += 1;
            (grid.point(g), grid.point(h), value_at(g), value_at(h))
        })
        .collect();
    // The bracket [lo, hi] in the edge's parameter, with the values at its ends.
    let mut state: Vec<(f64, f64, f64, f64)> = ends.iter().map(|&(_, _, da, db)| (0.0, 1.0, da, db)).collect();
    let at = |(a, b, _, _): &(V, V, f64, f64), t: f64| -> V { std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t) };
    // The secant through the bracket's ends: inside it, since the values there differ in sign.
    let guess = |&(lo, hi, dlo, dhi): &(f64, f64, f64, f64)| {
        let t = if dhi != dlo { lo + (hi - lo) * dlo / (dlo - dhi) } else { (lo + hi) / 2.0 };
        t.clamp(lo, hi)
    };
    for _ in 0..CROSSING_STEPS {
        let ts: Vec<f64> = state.iter().map(guess).collect();
        let pts: Vec<V> = ends.iter().zip(&ts).map(|(e, &t)| at(e, t)).collect();
        let ds = field.eval(&pts);
        for ((s, &t), &d) in state.iter_mut().zip(&ts).zip(&ds) {
            // Keep the sign change inside the bracket; halve the stale end's value (Illinois).
            if (d < 0.0) == (s.2 < 0.0) {
                *s = (t, s.1, d, s.3 * 0.5);
            } else {
                *s = (s.0, t, s.2 * 0.5, d);
            }
        }
    }
    let margin = 1e-4;
    ends.iter().zip(&state).map(|(e, s)| at(e, guess(s).clamp(margin, 1.0 - margin))).collect()
}

/// The vertex of a loop: on the crossings' planes (sharp) or on the surface near their centre
/// (smooth), inside the cell, and never on a crossing (no degenerate triangle).
fn inner_vertex(points: &[V], normals: &[V], placement: Placement, lo: V, cell: f64) -> V {
    let n = points.len() as f64;
    let mass: V = std::array::from_fn(|i| points.iter().map(|p| p[i]).sum::<f64>() / n);
    let mut v = match placement {
        Placement::Sharp => qef::solve(points, normals),
        // The mass point moved onto the mean plane of the crossings: the surface near it.
        Placement::Smooth => {
            let mut nm = [0.0; 3];
            for nr in normals {
                for i in 0..3 {
                    nm[i] += nr[i];
                }
            }
            let l = (nm[0] * nm[0] + nm[1] * nm[1] + nm[2] * nm[2]).sqrt();
            if l > 1e-12 {
                let nm = nm.map(|c| c / l);
                let off = points.iter().zip(normals).map(|(p, _)| (0..3).map(|i| nm[i] * (p[i] - mass[i])).sum::<f64>()).sum::<f64>() / n;
                std::array::from_fn(|i| mass[i] + nm[i] * off)
            } else {
                mass
            }
        }
    };
    // Clamped to the cell (shrunk a little, so that the vertex is strictly inside).
    let inset = 1e-6 * cell;
    for i in 0..3 {
        v[i] = v[i].clamp(lo[i] + inset, lo[i] + cell - inset);
    }
    if points.iter().any(|p| (0..3).map(|i| (p[i] - v[i]).powi(2)).sum::<f64>() < (1e-6 * cell).powi(2)) {
        v = mass.map(|c| c + 1e-5 * cell);
    }
    v
}
