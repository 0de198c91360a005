//! Mesh checks: what "closed and manifold" means, as a function the tests, `--stats` and the
//! mesher's own debug builds all use.

use crate::Mesh;
use std::collections::HashMap;

/// What [`check`] found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    pub vertices: usize,
    pub triangles: usize,
    /// Undirected edges not in exactly two triangles.
    pub non_manifold_edges: usize,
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
    /// The enclosed volume (positive when triangles face outwards).
    pub volume: f64,
}

impl Report {
    /// Closed, manifold, consistently oriented, with no degenerate or duplicate triangle.
    pub fn is_watertight_manifold(&self) -> bool {
        self.non_manifold_edges == 0 && self.misoriented_edges == 0 && self.degenerate == 0 && self.duplicates == 0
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
    r.non_manifold_edges = undirected.values().filter(|&&n| n != 2).count();
    r.misoriented_edges = directed.values().filter(|&&n| n != 1).count();
    r.duplicates = faces.values().map(|&n| n as usize - 1).sum();
    r.unused_vertices = used.iter().filter(|u| !**u).count();
    let v = (mesh.positions.len() - r.unused_vertices) as i64;
    r.euler = v - undirected.len() as i64 + mesh.triangles.len() as i64;
    r
}
