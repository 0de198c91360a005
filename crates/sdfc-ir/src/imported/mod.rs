//! Meshes brought into a scene by `mesh(path)`: the triangles of a file as a shape whose
//! distance is the signed distance to them (the book's reference, *Meshes in*).
//!
//! The distance is exact: the distance to the closest point of any triangle, found through a
//! bounding-volume hierarchy ([`bvh`]). The sign is the generalized winding number's
//! ([`winding`]): a point is inside where the winding number exceeds one half, which is the
//! plain inside of a closed mesh and stays right for meshes with small holes. The evaluators
//! call [`ImportedMesh::distance`]; reading the file is the caller's (the command line's
//! loader), so this module stays pure: triangles in, distances out.

mod bvh;
pub mod field;
pub mod grid;
mod winding;

use crate::aabb::Aabb;
use bvh::Bvh;
use rustc_hash::FxHashMap;
use std::hash::Hasher;
use winding::WindingTree;

/// A triangle mesh made ready to measure distances to.
pub struct ImportedMesh {
    /// The path as the scene wrote it (the IR's text form, diagnostics).
    pub path: String,
    /// A hash of the vertices and triangles: meshes with equal contents are one shape.
    pub hash: u64,
    pub triangles: usize,
    /// Edges that only one triangle has: zero for a closed mesh.
    pub boundary_edges: usize,
    /// Triangles of zero area (or with a repeated corner) that were left out: they add no
    /// point that their neighbours do not already hold, and no winding.
    pub degenerate: usize,
    pub bounds: Aabb,
    bvh: Bvh,
    winding: WindingTree,
    /// Whether the winding number is an integer wherever it is defined (no boundary edges), so
    /// that an approximation within one half of it is enough for the sign.
    closed: bool,
    /// The sampled grids made for GPUs so far, by cells and band (f64 bits).
    grids: std::sync::Mutex<Vec<((u32, u64), std::sync::Arc<grid::SampledGrid>)>>,
}

impl std::fmt::Debug for ImportedMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "mesh({:?}, {} triangles, {:016x})", self.path, self.triangles, self.hash)
    }
}

impl PartialEq for ImportedMesh {
    fn eq(&self, o: &ImportedMesh) -> bool {
        self.hash == o.hash && self.triangles == o.triangles && self.path == o.path
    }
}

/// Why a mesh cannot be a shape.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshProblem(pub String);

impl ImportedMesh {
    /// The mesh of these vertices and triangles (indices into `vertices`). Refused: a mesh
    /// with no triangle of positive area, a coordinate that is not finite, an index past the
    /// vertices, more triangles than [`crate::limits::MAX_IMPORTED_TRIANGLES`].
    pub fn new(path: &str, vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<ImportedMesh, MeshProblem> {
        if triangles.len() > crate::limits::MAX_IMPORTED_TRIANGLES {
            return Err(MeshProblem(format!(
                "the mesh has {} triangles, more than the limit of {}",
                triangles.len(),
                crate::limits::MAX_IMPORTED_TRIANGLES
            )));
        }
        if let Some(i) = vertices.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
            return Err(MeshProblem(format!("vertex {i} has a coordinate that is not a finite number: {:?}", vertices[i])));
        }
        if let Some(t) = triangles.iter().find(|t| t.iter().any(|&i| i as usize >= vertices.len())) {
            return Err(MeshProblem(format!(
                "a triangle refers to vertex {}, past the {} vertices",
                t.iter().max().unwrap(),
                vertices.len()
            )));
        }
        let mut kept = Vec::with_capacity(triangles.len());
        let mut degenerate = 0;
        for t in triangles {
            let [a, b, c] = t.map(|i| glam::DVec3::from(vertices[i as usize]));
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || (b - a).cross(c - a).length_squared() == 0.0 {
                degenerate += 1;
            } else {
                kept.push(*t);
            }
        }
        if kept.is_empty() {
            return Err(MeshProblem(if triangles.is_empty() {
                "the mesh has no triangles".to_string()
            } else if triangles.len() == 1 {
                "the mesh's only triangle has zero area".to_string()
            } else {
                format!("all {} triangles of the mesh have zero area", triangles.len())
            }));
        }
        let mut hasher = rustc_hash::FxHasher::default();
        for t in &kept {
            for &i in t {
                for c in vertices[i as usize] {
                    hasher.write_u64(c.to_bits());
                }
            }
        }
        let mut edges: FxHashMap<(u32, u32), i64> = FxHashMap::default();
        for t in &kept {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                // An edge met once each way is shared; once in one direction alone is a border.
                *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let boundary_edges = edges.values().filter(|&&n| n % 2 == 1).count();
        let corners: Vec<[[f64; 3]; 3]> = kept.iter().map(|t| t.map(|i| vertices[i as usize])).collect();
        let bvh = Bvh::new(&corners);
        let winding = WindingTree::new(&bvh);
        let bounds = bvh.bounds();
        Ok(ImportedMesh {
            path: path.to_string(),
            hash: hasher.finish(),
            triangles: kept.len(),
            boundary_edges,
            degenerate,
            bounds,
            bvh,
            winding,
            closed: boundary_edges == 0,
            grids: std::sync::Mutex::new(vec![]),
        })
    }

    /// The signed distance at `p`: the distance to the closest point of any triangle, negative
    /// where the winding number exceeds one half.
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        let d = self.bvh.closest_distance_squared(p).sqrt();
        if self.inside(p) { -d } else { d }
    }

    /// The sampled field a GPU traces ([`grid`]): `cells` cells along the longest side, exact
    /// samples where a point may be within `band` of the surface. Made once per mesh and
    /// setting.
    pub fn sampled(&self, cells: u32, band: f64) -> std::sync::Arc<grid::SampledGrid> {
        let key = (cells, band.to_bits());
        let mut grids = self.grids.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, g)) = grids.iter().find(|(k, _)| *k == key) {
            return g.clone();
        }
        let g = std::sync::Arc::new(grid::SampledGrid::new(self, cells, band));
        grids.push((key, g.clone()));
        g
    }

    /// The distance at `p` without its sign.
    pub fn unsigned_distance(&self, p: [f64; 3]) -> f64 {
        self.bvh.closest_distance_squared(p).sqrt()
    }

    /// The distance at `p` without its sign, given that it is at most `bound`.
    pub fn unsigned_distance_below(&self, p: [f64; 3], bound: f64) -> f64 {
        self.bvh.closest_distance_squared_below(p, bound * bound).sqrt()
    }

    /// Whether the generalized winding number at `p` exceeds one half.
    pub fn inside(&self, p: [f64; 3]) -> bool {
        // Outside the box every triangle lies in a half-space away from `p`, which they cover
        // less than once: the winding number is below one half.
        if self.bounds.distance_squared(p) > 0.0 {
            return false;
        }
        self.winding_number_within(p, if self.closed { 0.25 } else { 0.01 }) > 0.5
    }

    /// The generalized winding number at `p`, computed with far clusters approximated.
    pub fn winding_number(&self, p: [f64; 3]) -> f64 {
        self.winding_number_within(p, 0.01)
    }

    fn winding_number_within(&self, p: [f64; 3], accuracy: f64) -> f64 {
        self.winding.at(&self.bvh, p, accuracy)
    }

    /// The winding number summed over every triangle exactly (tests compare the tree with it).
    pub fn winding_number_exact(&self, p: [f64; 3]) -> f64 {
        self.bvh.triangles().iter().map(|t| winding::solid_angle(t, p)).sum::<f64>() / (4.0 * std::f64::consts::PI)
    }

    /// The distance to the closest triangle by visiting every one (tests compare the tree
    /// with it).
    pub fn distance_brute_force(&self, p: [f64; 3]) -> f64 {
        self.bvh.triangles().iter().map(|t| bvh::closest_distance_squared(t, p)).fold(f64::INFINITY, f64::min).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An octahedron of radius 1 (closed), and the same without one face (a hole).
    fn octahedron(open: bool) -> ImportedMesh {
        let v = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
        let mut t = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        if open {
            t.pop();
        }
        ImportedMesh::new("octahedron", &v, &t).unwrap()
    }

    fn points(n: usize) -> impl Iterator<Item = [f64; 3]> {
        (0..n).map(|i| {
            let f = i as f64;
            [(f * 0.77).sin() * 1.6, (f * 1.31).cos() * 1.4, (f * 0.413).sin() * 1.5]
        })
    }

    #[test]
    fn the_closed_octahedron_is_its_exact_distance() {
        let m = octahedron(false);
        assert_eq!((m.boundary_edges, m.degenerate, m.triangles), (0, 0, 8));
        for p in points(2000) {
            // The octahedron |x| + |y| + |z| = 1: inside, the distance is to the nearest face plane.
            let s = p.iter().map(|c| c.abs()).sum::<f64>();
            let d = m.distance(p);
            assert_eq!(d < 0.0, s < 1.0, "{p:?}");
            if s < 1.0 {
                assert!((d + (1.0 - s) / 3f64.sqrt()).abs() < 1e-12, "{p:?}: {d}");
            }
            assert!((d.abs() - m.distance_brute_force(p)).abs() < 1e-15);
        }
    }

    #[test]
    fn the_winding_number_tree_agrees_with_the_exact_sum() {
        for open in [false, true] {
            let m = octahedron(open);
            assert_eq!(m.boundary_edges, if open { 3 } else { 0 });
            for p in points(2000) {
                let (fast, exact) = (m.winding_number(p), m.winding_number_exact(p));
                assert!((fast - exact).abs() < 0.01, "{p:?}: {fast} against {exact}");
                if (exact - 0.5).abs() > 0.02 && m.bounds.distance_squared(p) == 0.0 {
                    assert_eq!(m.inside(p), exact > 0.5, "{p:?}");
                }
            }
        }
    }

    /// The sampled grid keeps its claims: within half a cell's diagonal of the distance in
    /// fine bricks, never above the distance (nor of another sign) elsewhere, a lower bound
    /// outside its box, and nowhere steeper than √3.
    #[test]
    fn the_sampled_grid_keeps_its_bounds() {
        let m = octahedron(false);
        for (cells, band) in [(24, 0.05), (40, 0.2)] {
            let g = m.sampled(cells, band);
            assert!(g.table.iter().any(|&e| e == grid::COARSE) && g.table.iter().any(|&e| e != grid::COARSE), "both kinds of brick");
            let mut prev: Option<([f64; 3], f64)> = None;
            for i in 0..20_000 {
                let f = i as f64;
                let p = [(f * 0.377).sin() * 2.5, (f * 0.131).cos() * 2.5, (f * 0.0713).sin() * 2.5];
                let (v, d) = (g.value(p), m.distance(p));
                if d.abs() <= band {
                    assert!((v - d).abs() <= g.fine_error() + 1e-6, "{p:?}: grid {v}, distance {d}");
                }
                assert!(
                    v.abs() <= d.abs() + g.fine_error() + 1e-6 && (v * d >= 0.0 || d.abs() <= g.fine_error()),
                    "{p:?}: grid {v}, distance {d}"
                );
                // A tracer's step from here, v / √3, does not reach the surface.
                if let Some((q, w)) = prev {
                    let dist = (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt();
                    let same_fine = d.abs() <= band && m.distance(q).abs() <= band;
                    if same_fine && dist < g.cell {
                        assert!((v - w).abs() <= 3f64.sqrt() * dist + 1e-6, "steeper than √3 between {q:?} and {p:?}");
                    }
                }
                prev = Some((p, v));
            }
            // Along a line through fine bricks, neighbouring points: the slope bound.
            for i in 0..2000 {
                let t = i as f64 / 2000.0;
                let (p, q) = ([0.3 + 0.4 * t, 0.2, 0.45 - 0.3 * t], [0.3 + 0.4 * t + 1e-3, 0.2 + 5e-4, 0.45 - 0.3 * t]);
                let dist = (1e-6f64 + 0.25e-6).sqrt();
                assert!((g.value(p) - g.value(q)).abs() <= 3f64.sqrt() * dist + 1e-6, "{p:?}");
            }
        }
    }

    #[test]
    fn bad_meshes_are_refused_with_a_reason() {
        let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(ImportedMesh::new("x", &v, &[]).unwrap_err().0.contains("no triangles"));
        assert!(ImportedMesh::new("x", &v, &[[0, 1, 1]]).unwrap_err().0.contains("zero area"));
        assert!(ImportedMesh::new("x", &v, &[[0, 1, 3]]).unwrap_err().0.contains("past the 3 vertices"));
        let nan = [[0.0, 0.0, 0.0], [1.0, f64::NAN, 0.0], [0.0, 1.0, 0.0]];
        assert!(ImportedMesh::new("x", &nan, &[[0, 1, 2]]).unwrap_err().0.contains("not a finite number"));
        let many = vec![[0, 1, 2]; crate::limits::MAX_IMPORTED_TRIANGLES + 1];
        assert!(ImportedMesh::new("x", &v, &many).unwrap_err().0.contains("more than the limit of 20000000"));
        let one = ImportedMesh::new("x", &v, &[[0, 1, 2], [0, 0, 1]]).unwrap();
        assert_eq!((one.degenerate, one.boundary_edges), (1, 3));
    }
}
