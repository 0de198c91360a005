//! Mesh checks: what "closed and manifold" means, as a function the tests, `--stats`, the
//! certificate ([`crate::certify`]) and the mesher's own debug builds all use.

use crate::Mesh;
use std::collections::HashMap;

/// What [`check`] found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    pub vertices: usize,
    pub triangles: usize,
    /// Undirected edges in one triangle only: the rims of holes.
    pub boundary_edges: usize,
    /// Undirected edges in three or more triangles.
    pub non_manifold_edges: usize,
    /// Vertices whose triangles are not one fan (two surfaces touching at a point).
    pub non_manifold_vertices: usize,
    /// Directed edges used twice (two triangles wound the same way across an edge).
    pub misoriented_edges: usize,
    /// Triangles with a repeated vertex or (nearly) no area.
    pub degenerate: usize,
    /// Triangles with the same three vertices as another.
    pub duplicates: usize,
    /// Vertices not used by any triangle.
    pub unused_vertices: usize,
    /// `V - E + F` over the used vertices.
    pub euler: i64,
    /// Pieces that share no vertex.
    pub components: usize,
    /// The enclosed volume (positive when triangles face outwards).
    pub volume: f64,
    pub area: f64,
}

impl Report {
    /// Closed, manifold, consistently oriented, with no degenerate or duplicate triangle.
    pub fn is_watertight_manifold(&self) -> bool {
        self.boundary_edges == 0
            && self.non_manifold_edges == 0
            && self.non_manifold_vertices == 0
            && self.misoriented_edges == 0
            && self.degenerate == 0
            && self.duplicates == 0
    }

    /// The number of handles, summed over the pieces (`(2·components − euler) / 2`), for a mesh
    /// that is closed and manifold; otherwise it is not defined.
    pub fn genus(&self) -> Option<i64> {
        let closed = self.boundary_edges == 0 && self.non_manifold_edges == 0 && self.non_manifold_vertices == 0;
        closed.then(|| (2 * self.components as i64 - self.euler) / 2)
    }
}

/// Checks a mesh; `min_area` is the area below which a triangle counts as degenerate.
pub fn check(mesh: &Mesh, min_area: f64) -> Report {
    let mut r = Report { vertices: mesh.positions.len(), triangles: mesh.triangles.len(), ..Report::default() };
    let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.triangles.len() * 3);
    let mut undirected: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.triangles.len() * 3 / 2);
    let mut faces: HashMap<[u32; 3], u32> = HashMap::with_capacity(mesh.triangles.len());
    let mut used = vec![false; mesh.positions.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        let area = 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        r.area += area;
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(area > min_area) {
            r.degenerate += 1;
        }
        r.volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0;
        let mut sorted = *t;
        sorted.sort();
        *faces.entry(sorted).or_insert(0) += 1;
        for k in 0..3 {
            let (x, y) = (t[k], t[(k + 1) % 3]);
            used[x as usize] = true;
            *directed.entry((x, y)).or_insert(0) += 1;
            *undirected.entry((x.min(y), x.max(y))).or_insert(0) += 1;
        }
    }
    r.boundary_edges = undirected.values().filter(|&&n| n == 1).count();
    r.non_manifold_edges = undirected.values().filter(|&&n| n > 2).count();
    r.non_manifold_vertices = non_manifold_vertices(mesh);
    r.components = components(mesh, &used);
    r.misoriented_edges = directed.values().filter(|&&n| n != 1).count();
    r.duplicates = faces.values().map(|&n| n as usize - 1).sum();
    r.unused_vertices = used.iter().filter(|u| !**u).count();
    let v = (mesh.positions.len() - r.unused_vertices) as i64;
    r.euler = v - undirected.len() as i64 + mesh.triangles.len() as i64;
    r
}

/// A vertex is manifold when its triangles form one fan: each reaches every other by crossing
/// edges at the vertex. Counted by joining, around each vertex, the triangles that share an edge.
fn non_manifold_vertices(mesh: &Mesh) -> usize {
    let mut around: Vec<Vec<u32>> = vec![vec![]; mesh.positions.len()];
    for (k, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            if around[v as usize].last() != Some(&(k as u32)) {
                around[v as usize].push(k as u32);
            }
        }
    }
    let mut bad = 0;
    for (v, tris) in around.iter().enumerate() {
        if tris.len() < 2 {
            continue;
        }
        // The other ends of the edges at `v`: triangles that share one are in one fan.
        let mut parent: Vec<usize> = (0..tris.len()).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        let mut by_end: HashMap<u32, usize> = HashMap::new();
        for (i, &t) in tris.iter().enumerate() {
            for &w in &mesh.triangles[t as usize] {
                if w as usize == v {
                    continue;
                }
                if let Some(&j) = by_end.get(&w) {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                    parent[a] = b;
                } else {
                    by_end.insert(w, i);
                }
            }
        }
        let fans = (0..tris.len()).filter(|&i| root(&mut parent, i) == i).count();
        if fans > 1 {
            bad += 1;
        }
    }
    bad
}

/// Pieces: the used vertices joined by the triangles' edges.
fn components(mesh: &Mesh, used: &[bool]) -> usize {
    let mut parent: Vec<u32> = (0..mesh.positions.len() as u32).collect();
    fn root(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    for t in &mesh.triangles {
        for k in 1..3 {
            let (a, b) = (root(&mut parent, t[0]), root(&mut parent, t[k]));
            parent[a as usize] = b;
        }
    }
    (0..mesh.positions.len() as u32).filter(|&i| used[i as usize] && root(&mut parent, i) == i).count()
}
