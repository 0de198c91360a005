//! The quadratic error function of dual contouring: the point nearest, in the least-squares
//! sense, to the planes of a patch's crossings (each a point and the surface's normal there).
//! Where the planes meet in a corner, it is the corner; along an edge, the point of the edge
//! nearest the crossings' mass point; on a flat patch, the mass point projected on the plane.

type V = [f64; 3];

/// Eigenvalues below this share of the largest are dropped (the planes are nearly parallel
/// along their eigenvector, which the mass point then decides).
const TRUNCATE: f64 = 0.05;

/// The minimiser of `Σ (nᵢ · (x - pᵢ))²` nearest the mass point of the `pᵢ`.
pub fn solve(points: &[V], normals: &[V]) -> V {
    let n = points.len() as f64;
    let mass: V = std::array::from_fn(|i| points.iter().map(|p| p[i]).sum::<f64>() / n);
    // AᵀA and Aᵀ(b - A m), with rows nᵢ and bᵢ = nᵢ · pᵢ, about the mass point m.
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for (p, nrm) in points.iter().zip(normals) {
        let r = (0..3).map(|i| nrm[i] * (p[i] - mass[i])).sum::<f64>();
        for i in 0..3 {
            atb[i] += nrm[i] * r;
            for j in 0..3 {
                ata[i][j] += nrm[i] * nrm[j];
            }
        }
    }
    let (values, vectors) = eigen_symmetric(ata);
    let largest = values.iter().copied().fold(0.0, f64::max);
    let mut x = mass;
    for k in 0..3 {
        if values[k] > TRUNCATE * largest && values[k] > 0.0 {
            let v = [vectors[0][k], vectors[1][k], vectors[2][k]];
            let c = (0..3).map(|i| v[i] * atb[i]).sum::<f64>() / values[k];
            for i in 0..3 {
                x[i] += c * v[i];
            }
        }
    }
    x
}

/// Eigenvalues and eigenvectors (the columns) of a symmetric 3×3 matrix, by Jacobi rotations.
fn eigen_symmetric(mut a: [[f64; 3]; 3]) -> (V, [[f64; 3]; 3]) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..32 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off < 1e-30 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A' = Jᵀ A J for the rotation J in the (p, q) plane.
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    ([a[0][0], a[1][1], a[2][2]], v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_planes_meet_in_their_corner() {
        let pts = [[0.3, 1.0, 0.2], [1.0, 0.7, 0.1], [0.2, 0.4, 1.0], [0.9, 1.0, 0.6]];
        let ns = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]];
        let x = solve(&pts, &ns);
        for (a, b) in x.iter().zip([1.0, 1.0, 1.0]) {
            assert!((a - b).abs() < 1e-12, "{x:?}");
        }
    }

    #[test]
    fn two_planes_give_the_edge_point_nearest_the_mass_point() {
        let pts = [[0.3, 1.0, 0.2], [1.0, 0.7, 0.6], [0.5, 1.0, 0.8]];
        let ns = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let x = solve(&pts, &ns);
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12 && (x[2] - (0.2 + 0.6 + 0.8) / 3.0).abs() < 1e-12, "{x:?}");
    }
}
