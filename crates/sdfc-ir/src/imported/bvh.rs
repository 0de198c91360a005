//! The bounding-volume hierarchy of an imported mesh: boxes over triangles, split at the
//! median of the longest axis, and the closest-point query that visits the nearer child first
//! and skips every box farther than the closest triangle so far. Distances are f64 and exact
//! to rounding: the query prunes only boxes that cannot hold a closer point.

use crate::aabb::Aabb;
use glam::DVec3;

pub(super) type Triangle = [[f64; 3]; 3];

/// Triangles per leaf.
const LEAF: usize = 4;

#[derive(Clone, Copy)]
pub(super) struct Node {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    /// A leaf's first triangle, or an inner node's second child (its first is the next node).
    pub index: u32,
    /// A leaf's triangle count; 0 for an inner node.
    pub count: u32,
}

pub(super) struct Bvh {
    /// Depth first: an inner node's first child follows it.
    pub nodes: Vec<Node>,
    /// The triangles in leaf order.
    triangles: Vec<Triangle>,
}

fn box_of(ts: &[Triangle]) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for t in ts {
        for v in t {
            for i in 0..3 {
                lo[i] = lo[i].min(v[i]);
                hi[i] = hi[i].max(v[i]);
            }
        }
    }
    (lo, hi)
}

fn centroid(t: &Triangle, axis: usize) -> f64 {
    t[0][axis] + t[1][axis] + t[2][axis]
}

impl Bvh {
    pub fn new(triangles: &[Triangle]) -> Bvh {
        let mut tris = triangles.to_vec();
        let mut nodes = Vec::with_capacity(2 * tris.len() / LEAF + 1);
        // (start, end, the node's slot) in depth-first order: a node's first child is built
        // right after it, its second after the first's whole subtree.
        let mut stack = vec![(0usize, tris.len(), None::<usize>)];
        while let Some((start, end, parent)) = stack.pop() {
            let at = nodes.len();
            if let Some(p) = parent {
                let p: &mut Node = &mut nodes[p];
                p.index = at as u32;
            }
            let (lo, hi) = box_of(&tris[start..end]);
            if end - start <= LEAF {
                nodes.push(Node { lo, hi, index: start as u32, count: (end - start) as u32 });
                continue;
            }
            let ext: [f64; 3] = std::array::from_fn(|i| hi[i] - lo[i]);
            let axis = (0..3).max_by(|&a, &b| ext[a].total_cmp(&ext[b])).unwrap();
            let mid = (start + end) / 2;
            tris[start..end].select_nth_unstable_by(mid - start, |a, b| centroid(a, axis).total_cmp(&centroid(b, axis)));
            nodes.push(Node { lo, hi, index: 0, count: 0 });
            // The second child's slot is filled when it is built; the first is the next node.
            stack.push((mid, end, Some(at)));
            stack.push((start, mid, None));
        }
        Bvh { nodes, triangles: tris }
    }

    pub fn bounds(&self) -> Aabb {
        Aabb { min: self.nodes[0].lo, max: self.nodes[0].hi }
    }

    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }

    pub fn leaf(&self, n: &Node) -> &[Triangle] {
        &self.triangles[n.index as usize..(n.index + n.count) as usize]
    }

    /// The squared distance from `p` to the closest point of any triangle.
    pub fn closest_distance_squared(&self, p: [f64; 3]) -> f64 {
        self.closest_distance_squared_below(p, f64::INFINITY)
    }

    /// [`Bvh::closest_distance_squared`], given a squared distance `bound` that some triangle
    /// is known to be within (a neighbour's distance plus the way to it): boxes farther than
    /// it are never opened.
    pub fn closest_distance_squared_below(&self, p: [f64; 3], bound: f64) -> f64 {
        // Widened by a little, so that rounding in the bound never hides the closest triangle.
        let mut best = bound * (1.0 + 1e-9) + 1e-300;
        // Nodes to visit and their boxes' distances: a median split keeps the depth below 32
        // for any mesh under the limit, and each level leaves at most one node behind.
        let mut stack: [(u32, f64); 64] = [(0, 0.0); 64];
        let mut top = 1;
        stack[0] = (0, box_distance_squared(&self.nodes[0], p));
        while top > 0 {
            top -= 1;
            let (i, near) = stack[top];
            if near >= best {
                continue;
            }
            let n = &self.nodes[i as usize];
            if n.count > 0 {
                for t in self.leaf(n) {
                    best = best.min(closest_distance_squared(t, p));
                }
                continue;
            }
            let (a, b) = (i + 1, n.index);
            let (da, db) = (box_distance_squared(&self.nodes[a as usize], p), box_distance_squared(&self.nodes[b as usize], p));
            // The nearer child is pushed last, so it is visited first.
            let (first, second) = if da <= db { ((a, da), (b, db)) } else { ((b, db), (a, da)) };
            if second.1 < best {
                stack[top] = second;
                top += 1;
            }
            if first.1 < best {
                stack[top] = first;
                top += 1;
            }
        }
        best
    }
}

pub(super) fn box_distance_squared(n: &Node, p: [f64; 3]) -> f64 {
    let mut s = 0.0;
    for i in 0..3 {
        let g = (n.lo[i] - p[i]).max(p[i] - n.hi[i]).max(0.0);
        s += g * g;
    }
    s
}

/// The squared distance from `p` to the triangle (Ericson, *Real-Time Collision Detection*
/// 5.1.5: the Voronoi regions of the corners, the edges and the face).
#[inline(always)]
pub(super) fn closest_distance_squared(t: &Triangle, p: [f64; 3]) -> f64 {
    let sub = |u: [f64; 3], v: [f64; 3]| [u[0] - v[0], u[1] - v[1], u[2] - v[2]];
    let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let [a, b, c] = *t;
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return dot(ap, ap);
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return dot(bp, bp);
    }
    let at = |o: [f64; 3], e: [f64; 3], t: f64| {
        let q = sub(p, [o[0] + t * e[0], o[1] + t * e[1], o[2] + t * e[2]]);
        dot(q, q)
    };
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return at(a, ab, d1 / (d1 - d3));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return dot(cp, cp);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return at(a, ac, d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return at(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    let q = sub(ap, [ab[0] * v + ac[0] * w, ab[1] * v + ac[1] * w, ab[2] * v + ac[2] * w]);
    let d = dot(q, q);
    if d.is_finite() {
        d
    } else {
        // A sliver whose area rounds to nothing: the closest point is on an edge.
        let [a, b, c] = t.map(DVec3::from);
        [(a, b), (b, c), (c, a)].iter().map(|&(u, v)| segment_distance_squared(u, v, DVec3::from(p))).fold(f64::INFINITY, f64::min)
    }
}

fn segment_distance_squared(a: DVec3, b: DVec3, p: DVec3) -> f64 {
    let ab = b - a;
    let l = ab.length_squared();
    let t = if l > 0.0 { ((p - a).dot(ab) / l).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + t * ab)).length_squared()
}
