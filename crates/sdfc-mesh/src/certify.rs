//! The mesh certificate: what `sdfc mesh --verify` and `sdfc verify` promise of a mesh, each
//! promise checked, none assumed — closed, manifold, consistently oriented and facing out, no
//! degenerate triangle, no two triangles that cross or touch where they share no edge, and, when
//! a scene is given, how far the mesh lies from the scene's surface.
//!
//! Self-intersections are found exactly: a bounding-volume hierarchy over the triangles' boxes
//! gives the pairs whose boxes meet, and each pair is decided with Shewchuk's exact orientation
//! predicates (`robust`), so touching triangles are found and neighbours are not reported. Two
//! triangles that share an edge intersect only if they fold onto each other (coplanar, on the
//! same side of the edge); two that share a vertex only if the edge opposite it in one meets the
//! other; two that share nothing if an edge of one meets the other.
//!
//! The distance is measured at sample points on every triangle (its corners, and a barycentric
//! grid whose spacing is at most the sample spacing asked for). At each, a point of the surface
//! is found: the scene's distance `d` at the sample, a step along the gradient to a point of the
//! other sign, and bisection of that segment until it is shorter than a millionth of the
//! spacing. The length from the sample to the far end of the bracket is then an upper bound of
//! its distance to the surface, whatever the scene (an exact distance or only a bound), and
//! `|d| / L` (L the scene's Lipschitz bound) a lower bound.

use crate::Mesh;
use crate::check::{Report, check};
use rayon::prelude::*;

/// What [`certify`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Certificate {
    pub report: Report,
    /// Pairs of triangles that cross or touch where they share no edge.
    pub self_intersections: usize,
    /// The first such pair (triangle indices) and the first one's centre, to look at.
    pub first_intersection: Option<(u32, u32, [f64; 3])>,
    pub deviation: Option<Deviation>,
}

/// How far the mesh lies from a surface, over the samples.
#[derive(Clone, Debug, PartialEq)]
pub struct Deviation {
    pub samples: usize,
    /// Upper bounds of the samples' distances to the surface: the largest, the 99th percentile
    /// and the mean.
    pub max: f64,
    /// The sample where `max` is.
    pub max_at: [f64; 3],
    pub p99: f64,
    pub mean: f64,
    /// The largest lower bound (`|d| / L`): the true largest distance lies between it and `max`.
    pub max_lower: f64,
    /// Samples where no point of the other sign was found within the search radius (or the
    /// distance was not a number); their distance is not bounded, and `max` does not count them.
    pub unbounded: usize,
}

/// One promise and whether the mesh keeps it.
#[derive(Clone, Debug, PartialEq)]
pub struct Promise {
    pub name: &'static str,
    pub kept: bool,
    /// What was found, in a few words.
    pub detail: String,
}

impl Promise {
    /// A promise that these counts of faults are all zero; the detail names those that are not
    /// (each with its singular and plural wording), or says `ok`.
    fn counted(name: &'static str, faults: &[(usize, &str, &str)], ok: &str) -> Promise {
        let found: Vec<String> = faults.iter().filter(|f| f.0 > 0).map(|&(n, one, many)| count(n, one, many)).collect();
        Promise { name, kept: found.is_empty(), detail: if found.is_empty() { ok.to_string() } else { found.join(", ") } }
    }
}

/// `n` things, in the singular or the plural.
fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

impl Certificate {
    /// The promises, in the order they are reported; "within tolerance" only when a tolerance
    /// and a deviation are both given.
    pub fn promises(&self, tolerance: Option<f64>) -> Vec<Promise> {
        let r = &self.report;
        let mut v = vec![
            Promise::counted("closed", &[(r.boundary_edges, "edge on the rim of a hole", "edges on the rims of holes")], "no hole"),
            Promise::counted(
                "manifold",
                &[
                    (r.non_manifold_edges, "edge in three or more triangles", "edges in three or more triangles"),
                    (r.non_manifold_vertices, "vertex where surfaces touch", "vertices where surfaces touch"),
                ],
                "every edge in two triangles, every vertex in one fan",
            ),
            Promise {
                name: "consistently oriented",
                kept: r.misoriented_edges == 0 && r.volume > 0.0,
                detail: if r.misoriented_edges > 0 {
                    count(
                        r.misoriented_edges,
                        "edge crossed by two triangles wound the same way",
                        "edges crossed by two triangles wound the same way",
                    )
                } else if r.volume > 0.0 {
                    "every triangle faces out".into()
                } else if r.volume < 0.0 {
                    format!("the enclosed volume is {} (the triangles face in)", r.volume)
                } else {
                    "the triangles enclose no volume".into()
                },
            },
            Promise {
                name: "no self-intersections",
                kept: self.self_intersections == 0,
                detail: match self.first_intersection {
                    Some((a, b, p)) => format!(
                        "{}, the first triangles {} and {} (in file order), near [{:.6}, {:.6}, {:.6}]",
                        count(self.self_intersections, "pair of triangles crosses or touches", "pairs of triangles cross or touch"),
                        a + 1,
                        b + 1,
                        p[0],
                        p[1],
                        p[2]
                    ),
                    None => "no two triangles cross or touch".into(),
                },
            },
            Promise::counted(
                "no degenerate triangles",
                &[
                    (r.degenerate, "triangle without area", "triangles without area"),
                    (r.duplicates, "duplicate triangle", "duplicate triangles"),
                ],
                "every triangle has area, none repeated",
            ),
        ];
        if let (Some(t), Some(d)) = (tolerance, &self.deviation) {
            v.push(Promise {
                name: "within tolerance",
                kept: d.max <= t && d.unbounded == 0,
                detail: if d.unbounded > 0 {
                    format!("{} of {} samples found no surface near them", d.unbounded, d.samples)
                } else {
                    format!("at most {:.3e} from the surface, tolerance {t:.3e}", d.max)
                },
            });
        }
        v
    }

    /// Whether every promise is kept.
    pub fn holds(&self, tolerance: Option<f64>) -> bool {
        self.promises(tolerance).iter().all(|p| p.kept)
    }
}

/// Checks `mesh`; with `surface`, also measures its distance to that surface (see
/// [`measure`]).
pub fn certify(mesh: &Mesh, surface: Option<(&Surface, f64)>) -> Certificate {
    let report = check(mesh, 0.0);
    let pairs = self_intersections(mesh);
    let first_intersection = pairs.first().map(|&(a, b)| {
        let t = mesh.triangles[a as usize].map(|i| mesh.positions[i as usize]);
        (a, b, std::array::from_fn(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0))
    });
    let deviation = surface.map(|(s, spacing)| measure(mesh, s, spacing));
    Certificate { report, self_intersections: pairs.len(), first_intersection, deviation }
}

/// A distance field to measure against: distances at points (called with batches, from several
/// threads) and its Lipschitz bound.
pub struct Surface<'f> {
    pub distances: &'f (dyn Fn(&[[f64; 3]]) -> Vec<f64> + Sync),
    pub lipschitz: f64,
}

type P = [f64; 3];

fn coord(p: P) -> robust::Coord3D<f64> {
    robust::Coord3D { x: p[0], y: p[1], z: p[2] }
}

/// The sign of the volume of tetrahedron `abcd`, exactly.
fn orient(a: P, b: P, c: P, d: P) -> i8 {
    let v = robust::orient3d(coord(a), coord(b), coord(c), coord(d));
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

fn orient2(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> i8 {
    let v = robust::orient2d(robust::Coord { x: a[0], y: a[1] }, robust::Coord { x: b[0], y: b[1] }, robust::Coord { x: c[0], y: c[1] });
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// The two coordinates that keep a triangle of normal `n` non-degenerate (dropping the largest).
fn plane_axes(n: P) -> (usize, usize) {
    let a = n.map(f64::abs);
    if a[0] >= a[1] && a[0] >= a[2] {
        (1, 2)
    } else if a[1] >= a[2] {
        (0, 2)
    } else {
        (0, 1)
    }
}

fn normal(t: [P; 3]) -> P {
    let u: P = std::array::from_fn(|i| t[1][i] - t[0][i]);
    let v: P = std::array::from_fn(|i| t[2][i] - t[0][i]);
    [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
}

/// Whether closed segments `pq` and `rs` of the plane meet.
fn segments_meet(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> bool {
    let (o1, o2, o3, o4) = (orient2(p, q, r), orient2(p, q, s), orient2(r, s, p), orient2(r, s, q));
    if o1 * o2 < 0 && o3 * o4 < 0 {
        return true;
    }
    let on = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        orient2(a, b, c) == 0 && c[0] >= a[0].min(b[0]) && c[0] <= a[0].max(b[0]) && c[1] >= a[1].min(b[1]) && c[1] <= a[1].max(b[1])
    };
    on(p, q, r) || on(p, q, s) || on(r, s, p) || on(r, s, q)
}

/// Whether point `p` lies in the closed triangle `t` of the plane.
fn in_triangle2(p: [f64; 2], t: [[f64; 2]; 3]) -> bool {
    let o = [orient2(t[0], t[1], p), orient2(t[1], t[2], p), orient2(t[2], t[0], p)];
    !(o.contains(&1) && o.contains(&-1))
}

/// Whether the closed segment `pq` meets the closed, non-degenerate triangle `t`.
fn segment_meets_triangle(p: P, q: P, t: [P; 3]) -> bool {
    let (op, oq) = (orient(t[0], t[1], t[2], p), orient(t[0], t[1], t[2], q));
    if op * oq > 0 {
        return false;
    }
    if op == 0 && oq == 0 {
        let (i, j) = plane_axes(normal(t));
        let f = |x: P| [x[i], x[j]];
        let t2 = t.map(f);
        let (p2, q2) = (f(p), f(q));
        return in_triangle2(p2, t2) || in_triangle2(q2, t2) || (0..3).any(|k| segments_meet(p2, q2, t2[k], t2[(k + 1) % 3]));
    }
    // The segment meets the plane at one point: inside the triangle when the line pq passes
    // each edge on the same side.
    let o = [orient(p, q, t[0], t[1]), orient(p, q, t[1], t[2]), orient(p, q, t[2], t[0])];
    !(o.contains(&1) && o.contains(&-1))
}

/// Whether triangles `a` and `b` (vertex ids `ia`, `ib`) meet other than along what they share.
fn triangles_meet(a: [P; 3], ia: [u32; 3], b: [P; 3], ib: [u32; 3]) -> bool {
    let shared: Vec<(usize, usize)> = (0..3).flat_map(|i| (0..3).filter(move |&j| ia[i] == ib[j]).map(move |j| (i, j))).collect();
    match shared.len() {
        0 => (0..3).any(|k| segment_meets_triangle(a[k], a[(k + 1) % 3], b) || segment_meets_triangle(b[k], b[(k + 1) % 3], a)),
        1 => {
            let (i, j) = shared[0];
            segment_meets_triangle(a[(i + 1) % 3], a[(i + 2) % 3], b) || segment_meets_triangle(b[(j + 1) % 3], b[(j + 2) % 3], a)
        }
        2 => {
            // Folded onto each other: coplanar, with the far corners on the same side of the edge.
            let (e0, e1) = (a[shared[0].0], a[shared[1].0]);
            let fa = a[3 - shared[0].0 - shared[1].0];
            let fb = b[3 - shared[0].1 - shared[1].1];
            if orient(e0, e1, fa, fb) != 0 {
                return false;
            }
            let (i, j) = plane_axes(normal(a));
            let f = |x: P| [x[i], x[j]];
            orient2(f(e0), f(e1), f(fa)) == orient2(f(e0), f(e1), f(fb))
        }
        _ => false,
    }
}

/// A node of the hierarchy: its box, and its two children or, at a leaf, its triangles (a
/// range of `order`).
struct Node {
    min: P,
    max: P,
    children: Option<(u32, u32)>,
    start: u32,
    count: u32,
}

/// The pairs of triangles (`a < b`) that meet other than along what they share.
pub fn self_intersections(mesh: &Mesh) -> Vec<(u32, u32)> {
    let tris: Vec<[P; 3]> = mesh.triangles.iter().map(|t| t.map(|i| mesh.positions[i as usize])).collect();
    let degenerate: Vec<bool> = tris.iter().map(|t| normal(*t).iter().all(|c| *c == 0.0)).collect();
    let boxes: Vec<(P, P)> = tris
        .iter()
        .map(|t| {
            let min = std::array::from_fn(|i| t[0][i].min(t[1][i]).min(t[2][i]));
            let max = std::array::from_fn(|i| t[0][i].max(t[1][i]).max(t[2][i]));
            (min, max)
        })
        .collect();
    let mut order: Vec<u32> = (0..tris.len() as u32).collect();
    let mut nodes = vec![];
    build(&boxes, &mut order, 0, tris.len(), &mut nodes);
    let overlap = |a: &(P, P), min: &P, max: &P| (0..3).all(|i| a.0[i] <= max[i] && min[i] <= a.1[i]);
    let mut pairs: Vec<(u32, u32)> = (0..tris.len() as u32)
        .into_par_iter()
        .filter(|&t| !degenerate[t as usize])
        .flat_map_iter(|t| {
            let mut found = vec![];
            let mut stack = vec![0u32];
            let bt = &boxes[t as usize];
            while let Some(n) = stack.pop() {
                let node = &nodes[n as usize];
                if !overlap(bt, &node.min, &node.max) {
                    continue;
                }
                if let Some((l, r)) = node.children {
                    stack.extend([l, r]);
                    continue;
                }
                for &u in &order[node.start as usize..(node.start + node.count) as usize] {
                    if u <= t || degenerate[u as usize] || !overlap(bt, &boxes[u as usize].0, &boxes[u as usize].1) {
                        continue;
                    }
                    let (ia, ib) = (mesh.triangles[t as usize], mesh.triangles[u as usize]);
                    if triangles_meet(tris[t as usize], ia, tris[u as usize], ib) {
                        found.push((t, u));
                    }
                }
            }
            found
        })
        .collect();
    pairs.sort_unstable();
    pairs
}

fn build(boxes: &[(P, P)], order: &mut [u32], start: usize, end: usize, nodes: &mut Vec<Node>) -> u32 {
    let mut min = [f64::INFINITY; 3];
    let mut max = [f64::NEG_INFINITY; 3];
    for &t in &order[start..end] {
        for i in 0..3 {
            min[i] = min[i].min(boxes[t as usize].0[i]);
            max[i] = max[i].max(boxes[t as usize].1[i]);
        }
    }
    let id = nodes.len() as u32;
    nodes.push(Node { min, max, children: None, start: start as u32, count: (end - start) as u32 });
    if end - start > 4 {
        let axis = (0..3).max_by(|&a, &b| (max[a] - min[a]).total_cmp(&(max[b] - min[b]))).unwrap_or(0);
        let centre = |t: u32| boxes[t as usize].0[axis] + boxes[t as usize].1[axis];
        let mid = (start + end) / 2;
        order[start..end].select_nth_unstable_by(mid - start, |&a, &b| centre(a).total_cmp(&centre(b)));
        let l = build(boxes, order, start, mid, nodes);
        let r = build(boxes, order, mid, end, nodes);
        nodes[id as usize].children = Some((l, r));
    }
    id
}

/// Sample points on every triangle: its corners and a barycentric grid of spacing at most
/// `spacing`, sixteen steps along an edge at the most.
pub fn samples(mesh: &Mesh, spacing: f64) -> Vec<P> {
    let mut out = mesh.positions.clone();
    for t in &mesh.triangles {
        let tri = t.map(|i| glam::DVec3::from(mesh.positions[i as usize]));
        inner_grid(&tri, spacing, 16, &mut out);
    }
    out
}

/// The points of a barycentric grid on `tri` at most `step` apart, `max_steps` along an edge at
/// the most, without the corners (the mesh's vertices, which the callers have); the centre when
/// one step spans the triangle.
pub(crate) fn inner_grid(tri: &[glam::DVec3; 3], step: f64, max_steps: usize, out: &mut Vec<P>) {
    let [a, b, c] = *tri;
    let longest = (b - a).length().max((c - b).length()).max((a - c).length());
    let n = ((longest / step).ceil() as usize).clamp(1, max_steps);
    if n == 1 {
        out.push(((a + b + c) / 3.0).to_array());
        return;
    }
    for i in 0..=n {
        for j in 0..=n - i {
            let k = n - i - j;
            if i == n || j == n || k == n {
                continue;
            }
            let (u, v, w) = (i as f64 / n as f64, j as f64 / n as f64, k as f64 / n as f64);
            out.push((a * u + b * v + c * w).to_array());
        }
    }
}

/// The distance from `mesh` to `surface` at [`samples`] of spacing `spacing`, bounded from above
/// by a bracketed point of the surface and from below by `|d| / L`.
pub fn measure(mesh: &Mesh, surface: &Surface, spacing: f64) -> Deviation {
    let pts = samples(mesh, spacing);
    let l = surface.lipschitz.max(1.0);
    let d = (surface.distances)(&pts);
    let h = spacing * 1e-3;
    // Gradient directions by central differences.
    let g = (surface.distances)(&crate::axis_probes(&pts, h));
    let dirs: Vec<P> = g
        .chunks(6)
        .map(|g| {
            let v = [g[0] - g[1], g[2] - g[3], g[4] - g[5]];
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if n > 0.0 { v.map(|c| c / n) } else { [0.0; 3] }
        })
        .collect();
    // Each sample steps against the gradient (towards the surface) by growing multiples of
    // |d| / L until the sign changes; rounds batch every sample still looking.
    let mut upper = vec![f64::NAN; pts.len()];
    let mut far: Vec<P> = vec![[0.0; 3]; pts.len()];
    let mut looking: Vec<usize> = vec![];
    for i in 0..pts.len() {
        if d[i] == 0.0 {
            upper[i] = 0.0;
        } else if d[i].is_finite() {
            looking.push(i);
        }
    }
    let step = |i: usize, t: f64| -> P {
        let s = d[i].signum();
        std::array::from_fn(|q| pts[i][q] - s * t * dirs[i][q])
    };
    let reach = |i: usize| (d[i].abs() / l).max(spacing * 1e-3);
    for factor in [1.0, 1.5, 2.5, 4.0, 8.0, 16.0] {
        if looking.is_empty() {
            break;
        }
        let qs: Vec<P> = looking.iter().map(|&i| step(i, factor * reach(i) + spacing * 1e-6)).collect();
        let dq = (surface.distances)(&qs);
        let (mut still, mut found) = (vec![], vec![]);
        for (k, &i) in looking.iter().enumerate() {
            if dq[k] == 0.0 || (dq[k].is_finite() && dq[k].signum() != d[i].signum()) {
                far[i] = qs[k];
                found.push(i);
            } else {
                still.push(i);
            }
        }
        bisect(&pts, &d, &mut far, &found, surface, spacing);
        for i in found {
            upper[i] = dist(pts[i], far[i]);
        }
        looking = still;
    }
    let unbounded = upper.iter().filter(|u| u.is_nan()).count();
    let max_at = (0..pts.len()).filter(|&i| !upper[i].is_nan()).max_by(|&a, &b| upper[a].total_cmp(&upper[b])).map_or([0.0; 3], |i| pts[i]);
    let mut bounded: Vec<f64> = upper.iter().copied().filter(|u| !u.is_nan()).collect();
    bounded.sort_by(f64::total_cmp);
    let max = bounded.last().copied().unwrap_or(0.0);
    let p99 = bounded.get(((bounded.len() as f64 * 0.99) as usize).min(bounded.len().saturating_sub(1))).copied().unwrap_or(0.0);
    let mean = if bounded.is_empty() { 0.0 } else { bounded.iter().sum::<f64>() / bounded.len() as f64 };
    let max_lower = d.iter().filter(|x| x.is_finite()).map(|x| x.abs() / l).fold(0.0, f64::max);
    Deviation { samples: pts.len(), max, max_at, p99, mean, max_lower, unbounded }
}

fn dist(a: P, b: P) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Shrinks each bracket `[pts[i], far[i]]` (the ends of opposite signs) towards the sample until
/// it is shorter than a millionth of `spacing`, keeping `far[i]` on the other side.
fn bisect(pts: &[P], d: &[f64], far: &mut [P], which: &[usize], surface: &Surface, spacing: f64) {
    let mut near: Vec<P> = which.iter().map(|&i| pts[i]).collect();
    for _ in 0..60 {
        let open: Vec<usize> = (0..which.len()).filter(|&k| dist(near[k], far[which[k]]) > spacing * 1e-6).collect();
        if open.is_empty() {
            break;
        }
        let mids: Vec<P> = open.iter().map(|&k| std::array::from_fn(|q| 0.5 * (near[k][q] + far[which[k]][q]))).collect();
        let dm = (surface.distances)(&mids);
        for (m, &k) in open.iter().enumerate() {
            let i = which[k];
            if !dm[m].is_finite() || (dm[m] != 0.0 && dm[m].signum() == d[i].signum()) {
                near[k] = mids[m];
            } else {
                far[i] = mids[m];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(a: [P; 3], ia: [u32; 3], b: [P; 3], ib: [u32; 3]) -> bool {
        let one = triangles_meet(a, ia, b, ib);
        assert_eq!(one, triangles_meet(b, ib, a, ia), "the test is symmetric");
        one
    }

    #[test]
    fn exact_triangle_pairs() {
        let base = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let ids = [0, 1, 2];
        // A corner resting on the face, sharing no vertex: they touch.
        assert!(check(base, ids, [[0.25, 0.25, 0.0], [0.25, 0.25, 1.0], [0.5, 0.0, 1.0]], [3, 4, 5]));
        // The same a hair above: apart.
        assert!(!check(base, ids, [[0.25, 0.25, 1e-300], [0.25, 0.25, 1.0], [0.5, 0.0, 1.0]], [3, 4, 5]));
        // Piercing through the middle.
        assert!(check(base, ids, [[0.2, 0.2, -1.0], [0.2, 0.2, 1.0], [0.3, 0.1, 1.0]], [3, 4, 5]));
        // Neighbours across an edge, bent: only the edge in common.
        assert!(!check(base, ids, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.5, 0.5, 1.0]], [1, 2, 3]));
        // Neighbours across an edge, flat and on opposite sides: only the edge.
        assert!(!check(base, ids, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]], [1, 2, 3]));
        // Folded onto each other: they overlap.
        assert!(check(base, ids, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.1, 0.1, 0.0]], [1, 2, 3]));
        // Sharing a corner, fanned apart: only the corner.
        assert!(!check(base, ids, [[0.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.5]], [0, 3, 4]));
        // Sharing a corner, one passing through the other.
        assert!(check(base, ids, [[0.0, 0.0, 0.0], [0.5, 0.4, -1.0], [0.4, 0.5, 1.0]], [0, 3, 4]));
        // Coplanar, apart, and overlapping.
        assert!(!check(base, ids, [[2.0, 0.0, 0.0], [3.0, 0.0, 0.0], [2.0, 1.0, 0.0]], [3, 4, 5]));
        assert!(check(base, ids, [[0.1, 0.1, 0.0], [0.2, 0.1, 0.0], [0.1, 0.2, 0.0]], [3, 4, 5]));
    }
}
