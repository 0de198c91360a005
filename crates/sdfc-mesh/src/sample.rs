//! Points drawn on a mesh's surface at random, by area: each triangle chosen with probability
//! proportional to its area, a point uniform in it. The seed fixes the draw, so a fit to a mesh
//! (`sdfc fit --mesh`) is repeatable.

use crate::Mesh;

/// `n` points on `mesh`'s surface (none if no triangle has an area), the same for the same seed.
pub fn surface_points(mesh: &Mesh, n: usize, seed: u64) -> Vec<[f64; 3]> {
    let corner = |t: &[u32; 3], k: usize| glam::DVec3::from(mesh.positions[t[k] as usize]);
    // Cumulative areas, for choosing a triangle by area.
    let mut cumulative = Vec::with_capacity(mesh.triangles.len());
    let mut total = 0.0;
    for t in &mesh.triangles {
        let area = 0.5 * (corner(t, 1) - corner(t, 0)).cross(corner(t, 2) - corner(t, 0)).length();
        if area.is_finite() {
            total += area;
        }
        cumulative.push(total);
    }
    if !(total > 0.0) {
        return vec![];
    }
    let mut state = seed | 1;
    let mut next = move || {
        // xorshift64*: uniform in [0, 1).
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let r = next() * total;
            let i = cumulative.partition_point(|&c| c <= r).min(mesh.triangles.len() - 1);
            let t = &mesh.triangles[i];
            // A uniform point of the triangle: the unit square's folded over its diagonal.
            let (mut u, mut v) = (next(), next());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            (corner(t, 0) + (corner(t, 1) - corner(t, 0)) * u + (corner(t, 2) - corner(t, 0)) * v).to_array()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points fall on the triangles, in proportion to their areas.
    #[test]
    fn points_are_on_the_surface_by_area() {
        // Two triangles in z = 0 and z = 1, the second of three times the area.
        let mesh = Mesh {
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [3.0, 0.0, 1.0], [0.0, 1.0, 1.0]],
            normals: vec![],
            triangles: vec![[0, 1, 2], [3, 4, 5]],
            materials: vec![],
        };
        let pts = surface_points(&mesh, 40_000, 7);
        assert_eq!(pts, surface_points(&mesh, 40_000, 7), "the same seed draws the same points");
        let upper = pts.iter().filter(|p| p[2] == 1.0).count();
        for p in &pts {
            let s = if p[2] == 1.0 { p[0] / 3.0 + p[1] } else { p[0] + p[1] };
            assert!(p[0] >= 0.0 && p[1] >= 0.0 && s <= 1.0 + 1e-12 && (p[2] == 0.0 || p[2] == 1.0), "{p:?}");
        }
        assert!((upper as f64 / 40_000.0 - 0.75).abs() < 0.01, "{upper} of 40 000 on the larger triangle");
    }
}
