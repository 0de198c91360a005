//! Adaptive output: edges are collapsed where the surface stays within the tolerance, so that
//! curved parts get as few triangles as their curvature needs and flat ones almost none.
//!
//! Garland and Heckbert's quadric error metric orders the collapses (each vertex carries the sum
//! of its triangles' planes, weighted by area, so a vertex on a sharp edge or corner stays on it:
//! the planes of both sides pin it), and the scene's distance decides them: a collapse is made
//! only if the new vertex and a grid of points a cell apart on every triangle it changes lie
//! within the tolerance of the surface (`|d| / min(|∇d|, 1) ≤ tolerance`, the gradient taken at
//! the vertices around the collapse: where the distance is only a bound, `|d|` alone would
//! understate it).
//!
//! Invariant: the mesh stays closed, manifold and consistently oriented. A collapse of edge `uv`
//! is refused unless the neighbours that `u` and `v` share are exactly the two corners opposite
//! the edge (the link condition, which keeps every edge in two triangles), those two corners
//! keep three neighbours or more, no triangle around it turns by more than 60° or loses its area (no
//! fold-over), and the merged vertex has at most 16 neighbours.
//!
//! This is edge-collapse decimation of the dense, closed mesh rather than adaptive dual
//! contouring's octree merging: the extraction's manifold guarantee is kept as it is proved,
//! each collapse is checked against the scene's own distance, and the error bound is the user's
//! tolerance in scene units, not a QEF residual.

use crate::{ClippedDistance, Mesh};
use glam::{DMat3, DVec3};

/// The largest turn of a triangle's normal a collapse may cause (cos 60°).
const MIN_NORMAL_COS: f64 = 0.5;
/// A triangle whose doubled area is below this share of its longest side squared is a sliver
/// that rounding to f32 has flattened.
const SLIVER: f64 = 1e-12;
/// The most neighbours a vertex may have after a collapse.
const MAX_VALENCE: usize = 16;

/// A symmetric 4×4 quadric, `[a11 a12 a13 a22 a23 a33 b1 b2 b3 c]`: the error of point `p` is
/// `pᵀAp + 2b·p + c`.
#[derive(Clone, Copy, Default)]
struct Quadric([f64; 10]);

impl Quadric {
    fn plane(n: DVec3, d: f64, w: f64) -> Quadric {
        Quadric([
            w * n.x * n.x,
            w * n.x * n.y,
            w * n.x * n.z,
            w * n.y * n.y,
            w * n.y * n.z,
            w * n.z * n.z,
            w * n.x * d,
            w * n.y * d,
            w * n.z * d,
            w * d * d,
        ])
    }

    fn add(&self, o: &Quadric) -> Quadric {
        Quadric(std::array::from_fn(|i| self.0[i] + o.0[i]))
    }

    fn error(&self, p: DVec3) -> f64 {
        let q = &self.0;
        let ap =
            DVec3::new(q[0] * p.x + q[1] * p.y + q[2] * p.z, q[1] * p.x + q[3] * p.y + q[4] * p.z, q[2] * p.x + q[4] * p.y + q[5] * p.z);
        (p.dot(ap) + 2.0 * DVec3::new(q[6], q[7], q[8]).dot(p) + q[9]).max(0.0)
    }

    /// The point of least error, if the quadric pins one down.
    fn minimum(&self) -> Option<DVec3> {
        let q = &self.0;
        let a = DMat3::from_cols(DVec3::new(q[0], q[1], q[2]), DVec3::new(q[1], q[3], q[4]), DVec3::new(q[2], q[4], q[5]));
        let det = a.determinant();
        let scale = (q[0] + q[3] + q[5]).powi(3);
        if !(det.abs() > 1e-9 * scale) {
            return None;
        }
        Some(a.inverse() * -DVec3::new(q[6], q[7], q[8]))
    }
}

/// A candidate collapse. Kept small (the queue holds several per edge, the stale ones among
/// them): the point it moves to is computed again when it is taken.
#[derive(Clone, Copy)]
struct Candidate {
    u: u32,
    v: u32,
    /// The vertices' versions when it was computed (wrapping): a later change makes it stale.
    stamps: (u16, u16),
}

/// The candidates by cost, cheapest first, in buckets of costs within 4% of each other: the
/// bucket is the cost's f32 exponent and top four mantissa bits (monotonic in the cost), so
/// taking and adding are constant time and stay in cache, where a binary heap of millions of
/// mostly stale entries misses the cache at every level.
struct Queue {
    buckets: Vec<Vec<Candidate>>,
    lowest: usize,
}

impl Queue {
    const BUCKETS: usize = (0x7F80_0000u32 >> 19) as usize + 1;

    fn new() -> Queue {
        Queue { buckets: vec![vec![]; Queue::BUCKETS], lowest: Queue::BUCKETS }
    }

    fn push(&mut self, cost: f64, c: Candidate) {
        let b = ((cost.max(0.0) as f32).min(f32::MAX).to_bits() >> 19) as usize;
        self.buckets[b].push(c);
        self.lowest = self.lowest.min(b);
    }

    fn pop(&mut self) -> Option<Candidate> {
        while self.lowest < Queue::BUCKETS {
            if let Some(c) = self.buckets[self.lowest].pop() {
                return Some(c);
            }
            self.lowest += 1;
        }
        None
    }
}

struct Decimator {
    pos: Vec<DVec3>,
    tris: Vec<[u32; 3]>,
    alive: Vec<bool>,
    /// Live triangles around each vertex.
    around: Vec<Vec<u32>>,
    quadric: Vec<Quadric>,
    stamp: Vec<u16>,
    queue: Queue,
}

/// Collapses edges of `mesh` while the surface stays within `tolerance` of `field`'s, probed at
/// points about `spacing` apart (the cell); returns the number of collapses.
pub fn decimate(mesh: &mut Mesh, field: &ClippedDistance, tolerance: f64, spacing: f64) -> usize {
    // Where the scene's distance is only a bound, its gradient is shorter than 1 and `|d|`
    // understates the distance; `|d| / |∇d|` is its first-order estimate. Each vertex keeps the
    // largest `1 / |∇d|` (at least 1) of the vertices merged into it.
    let gradients = field.gradients(&mesh.positions, spacing * 1e-3);
    let mut stretch: Vec<f64> = gradients.iter().map(|g| 1.0 / g.clamp(0.1, 1.0)).collect();
    let mut d = Decimator::new(mesh);
    for t in 0..d.tris.len() {
        let tri = d.tris[t];
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            // Each edge of a closed, oriented mesh is crossed once each way: pushed once.
            if a < b {
                d.push(a, b);
            }
        }
    }
    let mut registers = field.points.registers();
    let mut probes: Vec<[f64; 3]> = vec![];
    let mut distances: Vec<f64> = vec![];
    let mut collapses = 0;
    while let Some(c) = d.queue.pop() {
        if d.stamp[c.u as usize] != c.stamps.0 || d.stamp[c.v as usize] != c.stamps.1 {
            continue;
        }
        let (to, _) = d.target(c.u, c.v);
        let Some(changed) = d.check(c.u, c.v, to, MAX_VALENCE) else { continue };
        // Within the tolerance: the new vertex, and a barycentric grid on each triangle it
        // changes, a cell apart at the most (up to twelve steps along an edge).
        probes.clear();
        probes.push(to.to_array());
        for tri in &changed {
            crate::certify::inner_grid(tri, spacing, 12, &mut probes);
        }
        distances.resize(probes.len(), 0.0);
        field.eval_on(&mut registers, &probes, &mut distances);
        let s = d.ring_max(c.u, c.v, &stretch);
        if distances.iter().any(|x| !(x.abs() * s <= tolerance)) {
            continue;
        }
        stretch[c.u as usize] = stretch[c.u as usize].max(stretch[c.v as usize]);
        d.collapse(c.u, c.v, to);
        collapses += 1;
    }
    d.finish(mesh);
    collapses
}

/// Rounds the positions to f32, as STL, PLY and GLB store them, and removes what the rounding
/// makes degenerate: a triangle whose corners fall on one point or nearly one line has its shortest
/// edge collapsed onto one of its ends, under the same checks as [`decimate`]'s (closed,
/// manifold, no fold-over), or else a corner moved by a few f32 steps. Returns the number of triangles still degenerate (none, unless a
/// collapse was refused).
pub fn round_to_f32(mesh: &mut Mesh) -> usize {
    for p in mesh.positions.iter_mut() {
        *p = p.map(|c| c as f32 as f64);
    }
    let mut d = Decimator::new(mesh);
    let flat = |d: &Decimator, t: usize| flat_tri(d.tris[t].map(|i| d.pos[i as usize]));
    let mut left = 0;
    for _ in 0..8 {
        let bad: Vec<usize> = (0..d.tris.len()).filter(|&t| d.alive[t] && flat(&d, t)).collect();
        left = 0;
        let mut fixed = 0;
        for t in bad {
            if !d.alive[t] || !flat(&d, t) {
                continue;
            }
            let tri = d.tris[t];
            let mut edges: Vec<(u32, u32)> = (0..3).map(|k| (tri[k], tri[(k + 1) % 3])).collect();
            edges.sort_by(|x, y| {
                let l = |e: &(u32, u32)| (d.pos[e.0 as usize] - d.pos[e.1 as usize]).length();
                l(x).total_cmp(&l(y))
            });
            let done = edges.iter().any(|&(u, v)| {
                [(u, v), (v, u)].into_iter().any(|(keep, gone)| {
                    let to = d.pos[keep as usize];
                    // Any valence: a flattened triangle is worse than a crowded vertex. Taken if
                    // fewer triangles around are flat after than before (the two on the edge go).
                    let before = d.around[keep as usize].iter().chain(&d.around[gone as usize]).filter(|&&t| flat(&d, t as usize)).count();
                    if d.check(keep, gone, to, usize::MAX).is_some_and(|changed| changed.iter().filter(|n| flat_tri(**n)).count() < before)
                    {
                        d.collapse(keep, gone, to);
                        true
                    } else {
                        false
                    }
                })
            });
            if done || d.nudge(t) {
                fixed += 1;
            } else {
                left += 1;
            }
        }
        if fixed == 0 {
            break;
        }
    }
    d.finish(mesh);
    left
}

impl Decimator {
    /// Where no collapse may remove flat triangle `t`, a corner is moved by a few f32 steps
    /// along an axis (a millionth of its coordinates at the most), if that leaves no triangle
    /// around it flat and turns none by more than a right angle.
    fn nudge(&mut self, t: usize) -> bool {
        for corner in self.tris[t] {
            let p = self.pos[corner as usize];
            for steps in [1.0, 2.0, 4.0, 8.0, 16.0] {
                for axis in 0..3 {
                    for sign in [1.0, -1.0] {
                        let mut q = p;
                        let ulp = (p[axis].abs() as f32).max(f32::MIN_POSITIVE);
                        q[axis] = (p[axis] as f32 + sign as f32 * steps as f32 * (ulp * f32::EPSILON)) as f64;
                        let ok = self.around[corner as usize].iter().all(|&t| {
                            let tri = self.tris[t as usize];
                            let old = tri.map(|i| self.pos[i as usize]);
                            let new = tri.map(|i| if i == corner { q } else { self.pos[i as usize] });
                            let (n_old, n_new) = ((old[1] - old[0]).cross(old[2] - old[0]), (new[1] - new[0]).cross(new[2] - new[0]));
                            !flat_tri(new) && (flat_tri(old) || n_old.dot(n_new) > 0.0)
                        });
                        if ok {
                            self.pos[corner as usize] = q;
                            return true;
                        }
                    }
                }
            }
        }
        false
    }

    fn new(mesh: &mut Mesh) -> Decimator {
        let n = mesh.positions.len();
        let pos: Vec<DVec3> = mesh.positions.iter().map(|p| DVec3::from(*p)).collect();
        let mut around: Vec<Vec<u32>> = vec![vec![]; n];
        let mut quadric = vec![Quadric::default(); n];
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let [a, b, c] = tri.map(|i| pos[i as usize]);
            let cross = (b - a).cross(c - a);
            let len = cross.length();
            if len > 0.0 {
                let nrm = cross / len;
                let q = Quadric::plane(nrm, -nrm.dot(a), 0.5 * len);
                for &i in tri {
                    quadric[i as usize] = quadric[i as usize].add(&q);
                }
            }
            for &i in tri {
                around[i as usize].push(t as u32);
            }
        }
        let alive = vec![true; mesh.triangles.len()];
        let tris = std::mem::take(&mut mesh.triangles);
        Decimator { pos, tris, alive, around, quadric, stamp: vec![0; n], queue: Queue::new() }
    }

    /// Writes the live triangles and their vertices back.
    fn finish(self, mesh: &mut Mesh) {
        mesh.triangles = self.tris.iter().zip(&self.alive).filter(|(_, a)| **a).map(|(t, _)| *t).collect();
        mesh.positions = self.pos.iter().map(|p| p.to_array()).collect();
        compact(mesh);
    }

    /// The largest of `values` over `u`, `v` and their neighbours.
    fn ring_max(&self, u: u32, v: u32, values: &[f64]) -> f64 {
        let mut m = values[u as usize].max(values[v as usize]);
        for &t in self.around[u as usize].iter().chain(&self.around[v as usize]) {
            for &w in &self.tris[t as usize] {
                m = m.max(values[w as usize]);
            }
        }
        m
    }

    fn neighbours(&self, v: u32) -> Vec<u32> {
        let mut out: Vec<u32> = vec![];
        for &t in &self.around[v as usize] {
            for &w in &self.tris[t as usize] {
                if w != v && !out.contains(&w) {
                    out.push(w);
                }
            }
        }
        out
    }

    /// Queues the collapse of edge `ab`.
    fn push(&mut self, a: u32, b: u32) {
        let (_, cost) = self.target(a, b);
        self.queue.push(cost, Candidate { u: a, v: b, stamps: (self.stamp[a as usize], self.stamp[b as usize]) });
    }

    /// The point edge `ab` collapses to, and its quadric error.
    fn target(&self, a: u32, b: u32) -> (DVec3, f64) {
        let q = self.quadric[a as usize].add(&self.quadric[b as usize]);
        let (pa, pb) = (self.pos[a as usize], self.pos[b as usize]);
        let mid = (pa + pb) * 0.5;
        // The quadric's minimum where it is near the edge; else the best of the ends and middle.
        let best = q.minimum().filter(|p| (*p - mid).length() <= (pb - pa).length());
        let to = best.unwrap_or_else(|| [pa, pb, mid].into_iter().min_by(|x, y| q.error(*x).total_cmp(&q.error(*y))).unwrap_or(mid));
        (to, q.error(to))
    }

    /// The triangles that the collapse of `uv` to `to` would change, with their new corners, if
    /// it keeps the mesh closed, manifold and unfolded and the merged vertex has at most
    /// `max_valence` neighbours.
    fn check(&self, u: u32, v: u32, to: DVec3, max_valence: usize) -> Option<Vec<[DVec3; 3]>> {
        let shared: Vec<u32> = self.around[u as usize].iter().copied().filter(|t| self.tris[*t as usize].contains(&v)).collect();
        if shared.len() != 2 {
            return None;
        }
        let opposite: Vec<u32> =
            shared.iter().map(|&t| self.tris[t as usize].into_iter().find(|&w| w != u && w != v).unwrap_or(u)).collect();
        let (nu, nv) = (self.neighbours(u), self.neighbours(v));
        let common: Vec<u32> = nu.iter().copied().filter(|w| nv.contains(w)).collect();
        if common.len() != 2 || !opposite.iter().all(|o| common.contains(o)) {
            return None;
        }
        // The merged vertex's neighbours: at least three, and not so many that its fan turns
        // into a star of slivers (the collapses of a flat region would otherwise all gather
        // on one vertex).
        let valence = nu.len() + nv.len() - 4;
        if opposite.iter().any(|&o| self.neighbours(o).len() <= 3) || !(3..=max_valence).contains(&valence) {
            return None;
        }
        let mut changed = vec![];
        for &t in self.around[u as usize].iter().chain(&self.around[v as usize]) {
            if shared.contains(&t) {
                continue;
            }
            let tri = self.tris[t as usize];
            let old = tri.map(|i| self.pos[i as usize]);
            let new = tri.map(|i| if i == u || i == v { to } else { self.pos[i as usize] });
            let n_old = (old[1] - old[0]).cross(old[2] - old[0]);
            let n_new = (new[1] - new[0]).cross(new[2] - new[0]);
            let (lo, ln) = (n_old.length(), n_new.length());
            // A triangle already flat (rounding's) has no normal to keep; it may only improve.
            let was_flat = !(lo > SLIVER * longest_squared(old));
            if !was_flat && (!(ln > 1e-12 * lo) || n_old.dot(n_new) < MIN_NORMAL_COS * lo * ln) {
                return None;
            }
            changed.push(new);
        }
        Some(changed)
    }

    /// Merges `v` into `u` at `to`.
    fn collapse(&mut self, u: u32, v: u32, to: DVec3) {
        let v_tris = std::mem::take(&mut self.around[v as usize]);
        for t in v_tris {
            let tri = &mut self.tris[t as usize];
            if tri.contains(&u) {
                // One of the two triangles on the edge: gone from its other corners too.
                self.alive[t as usize] = false;
                let tri = *tri;
                for w in tri {
                    self.around[w as usize].retain(|&x| x != t);
                }
            } else {
                for w in tri.iter_mut() {
                    if *w == v {
                        *w = u;
                    }
                }
                self.around[u as usize].push(t);
            }
        }
        self.pos[u as usize] = to;
        self.quadric[u as usize] = self.quadric[u as usize].add(&self.quadric[v as usize]);
        self.stamp[u as usize] = self.stamp[u as usize].wrapping_add(1);
        self.stamp[v as usize] = self.stamp[v as usize].wrapping_add(1);
        for w in self.neighbours(u) {
            self.push(u, w);
        }
    }
}

/// The longest side of `t`, squared.
fn longest_squared([a, b, c]: [DVec3; 3]) -> f64 {
    (b - a).length_squared().max((c - b).length_squared()).max((a - c).length_squared())
}

/// Flat: no area, or a sliver whose height is a vanishing share of its longest side.
fn flat_tri(t: [DVec3; 3]) -> bool {
    !((t[1] - t[0]).cross(t[2] - t[0]).length() > SLIVER * longest_squared(t))
}

/// Drops the vertices no triangle uses, renumbering the rest in order.
fn compact(mesh: &mut Mesh) {
    let mut new_id = vec![u32::MAX; mesh.positions.len()];
    let mut positions = vec![];
    for t in mesh.triangles.iter_mut() {
        for i in t.iter_mut() {
            if new_id[*i as usize] == u32::MAX {
                new_id[*i as usize] = positions.len() as u32;
                positions.push(mesh.positions[*i as usize]);
            }
            *i = new_id[*i as usize];
        }
    }
    mesh.positions = positions;
}
