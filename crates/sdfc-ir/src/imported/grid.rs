//! The sampled field a GPU traces for an imported mesh: the exact signed distance sampled on a
//! grid of cells of side `h`, in bricks of [`BRICK`]³ cells, interpolated trilinearly.
//!
//! - A brick that may hold a point nearer the surface than the band is *fine*: its (B + 1)³
//!   corner samples are exact (B = [`BRICK`]), so there the field is within `(√3/2)·h` of the
//!   distance (a trilinear blend of a 1-Lipschitz function's samples is within half a cell
//!   diagonal of it) and its gradient is at most `√3` (each axis's slope is a blend of sample
//!   differences over one cell, each at most 1).
//! - Every other brick is *coarse*: it reads the grid of brick corners, whose samples are moved
//!   toward zero by [`SampledGrid::coarse_shrink`], the interpolation error over a brick plus a
//!   fine cell's, so that a coarse value never exceeds the distance to the sampled surface: a
//!   tracer stepping by it cannot pass through the surface.
//! - Outside the grid's box the value at the nearest point `c` of the box, `v`, and the distance
//!   `o` to it give `√(o² + v²)`: the closest point of the surface lies in the box, and a
//!   projection onto a convex set makes an obtuse angle, so the distance is at least that.
//!
//! [`SampledGrid::value`] computes in f64 what the WGSL computes in f32 from the same samples
//! (the GPU's `sdfc_mesh_grid`): the tests hold it to these claims.

use super::ImportedMesh;
use rayon::prelude::*;

/// Cells per brick side.
pub const BRICK: usize = 8;
/// Samples per fine brick: (B + 1)³.
pub const BRICK_SAMPLES: usize = (BRICK + 1) * (BRICK + 1) * (BRICK + 1);
/// Cells along the longest side of the grid unless a scene asks for others.
pub const DEFAULT_CELLS: u32 = 160;
/// A coarse brick's entry in [`SampledGrid::table`].
pub const COARSE: u32 = u32::MAX;

#[derive(Clone, Debug)]
pub struct SampledGrid {
    pub origin: [f64; 3],
    /// `h`, the side of a cell.
    pub cell: f64,
    /// Bricks along each axis.
    pub bricks: [u32; 3],
    /// The brick corners' samples, x fastest, shrunk by [`SampledGrid::coarse_shrink`].
    pub coarse: Vec<f32>,
    /// By brick (x fastest): [`COARSE`], or the first of its samples in `fine`.
    pub table: Vec<u32>,
    /// The fine bricks' samples, each brick's (B + 1)³ x fastest.
    pub fine: Vec<f32>,
}

impl SampledGrid {
    /// The grid of `mesh` with `cells` cells along the longest side of the box it covers: the
    /// mesh's box grown by the band and two cells. Bricks that may hold a point within `band`
    /// of the surface are fine.
    pub fn new(mesh: &ImportedMesh, cells: u32, band: f64) -> SampledGrid {
        let b = mesh.bounds;
        let ext = (0..3).map(|i| b.max[i] - b.min[i]).fold(0.0, f64::max).max(1e-9);
        // The band and two cells of room on each side, in a box whose longest side has
        // `cells` cells.
        let cells = cells.max(BRICK as u32);
        let h = (ext + 2.0 * band) / (cells as f64 - 4.0).max(1.0);
        let pad = band + 2.0 * h;
        let origin = b.min.map(|c| c - pad);
        let bricks: [u32; 3] = std::array::from_fn(|i| (((b.max[i] - b.min[i] + 2.0 * pad) / (h * BRICK as f64)).ceil() as u32).max(1));
        let [nx, ny, nz] = bricks.map(|n| n as usize);
        let brick = h * BRICK as f64;
        let corner =
            |i: usize, j: usize, k: usize| [origin[0] + i as f64 * brick, origin[1] + j as f64 * brick, origin[2] + k as f64 * brick];
        let shrink = Self::shrink_of(h);
        let coarse: Vec<f32> = signed_lattice(mesh, [nx + 1, ny + 1, nz + 1], brick, origin)
            .iter()
            .map(|&d| (d.signum() * (d.abs() - shrink).max(0.0)) as f32)
            .collect();
        // A brick is fine where its centre is nearer the surface than the band plus half its
        // diagonal: then some point of it may be within the band.
        let half_diagonal = 0.5 * brick * 3f64.sqrt();
        let fine_bricks: Vec<bool> = (0..nx * ny * nz)
            .into_par_iter()
            .map(|n| {
                let (i, j, k) = (n % nx, n / nx % ny, n / (nx * ny));
                let c = corner(i, j, k).map(|x| x + 0.5 * brick);
                mesh.unsigned_distance(c) <= band + half_diagonal
            })
            .collect();
        let mut table = vec![COARSE; nx * ny * nz];
        let mut order = vec![];
        for (n, &f) in fine_bricks.iter().enumerate() {
            if f {
                table[n] = (order.len() * BRICK_SAMPLES) as u32;
                order.push(n);
            }
        }
        let fine: Vec<f32> = order
            .par_iter()
            .flat_map_iter(|&n| {
                let (i, j, k) = (n % nx, n / nx % ny, n / (nx * ny));
                signed_lattice(mesh, [BRICK + 1; 3], h, corner(i, j, k)).into_iter().map(|d| d as f32)
            })
            .collect();
        SampledGrid { origin, cell: h, bricks, coarse, table, fine }
    }

    /// How far coarse samples are moved toward zero: the trilinear error over a brick,
    /// `(√3/2)·B·h`, plus a fine cell's, `(√3/2)·h`.
    pub fn coarse_shrink(&self) -> f64 {
        Self::shrink_of(self.cell)
    }

    fn shrink_of(h: f64) -> f64 {
        0.5 * 3f64.sqrt() * h * (BRICK as f64 + 1.0)
    }

    /// The most the field differs from the distance in a fine brick: half a cell's diagonal.
    pub fn fine_error(&self) -> f64 {
        0.5 * 3f64.sqrt() * self.cell
    }

    /// The field at `p`, as the WGSL computes it.
    pub fn value(&self, p: [f64; 3]) -> f64 {
        let n = self.bricks.map(|b| b as usize);
        let q: [f64; 3] = std::array::from_fn(|i| (p[i] - self.origin[i]) / self.cell);
        let c: [f64; 3] = std::array::from_fn(|i| q[i].clamp(0.0, (n[i] * BRICK) as f64));
        let o = (0..3).map(|i| (q[i] - c[i]).powi(2)).sum::<f64>().sqrt() * self.cell;
        let b: [usize; 3] = std::array::from_fn(|i| ((c[i] / BRICK as f64) as usize).min(n[i] - 1));
        let entry = self.table[(b[2] * n[1] + b[1]) * n[0] + b[0]];
        let v = if entry == COARSE {
            let f: [f64; 3] = std::array::from_fn(|i| c[i] / BRICK as f64 - b[i] as f64);
            trilinear(f, |dx, dy, dz| self.coarse[((b[2] + dz) * (n[1] + 1) + b[1] + dy) * (n[0] + 1) + b[0] + dx] as f64)
        } else {
            let f: [f64; 3] = std::array::from_fn(|i| c[i] - (b[i] * BRICK) as f64);
            let i: [usize; 3] = f.map(|x| (x as usize).min(BRICK - 1));
            let t: [f64; 3] = std::array::from_fn(|k| f[k] - i[k] as f64);
            let s = BRICK + 1;
            trilinear(t, |dx, dy, dz| self.fine[entry as usize + ((i[2] + dz) * s + i[1] + dy) * s + i[0] + dx] as f64)
        };
        if o > 0.0 { (o * o + v.max(0.0) * v.max(0.0)).sqrt() } else { v }
    }
}

/// The signed distances at the points `origin + spacing · (a, b, c)` of a lattice of `n`
/// points along each axis, x fastest. A point's sign is its neighbour's (before it along x, else
/// y, else z) where that neighbour is farther than `spacing` from the surface, which then
/// cannot lie between them (the distance is 1-Lipschitz); only the others ask the winding
/// number.
fn signed_lattice(mesh: &ImportedMesh, n: [usize; 3], spacing: f64, origin: [f64; 3]) -> Vec<f64> {
    let count = n[0] * n[1] * n[2];
    let point = |s: usize| {
        let (a, b, c) = (s % n[0], s / n[0] % n[1], s / (n[0] * n[1]));
        [origin[0] + a as f64 * spacing, origin[1] + b as f64 * spacing, origin[2] + c as f64 * spacing]
    };
    // Row by row, each point's search bounded by the one before it plus the spacing.
    let unsigned: Vec<f64> = (0..n[1] * n[2])
        .into_par_iter()
        .flat_map_iter(|row| {
            let mut last = f64::INFINITY;
            (0..n[0]).map(move |a| {
                let s = row * n[0] + a;
                last = if last.is_finite() {
                    mesh.unsigned_distance_below(point(s), last + spacing)
                } else {
                    mesh.unsigned_distance(point(s))
                };
                last
            })
        })
        .collect();
    let mut out = vec![0.0; count];
    // The margin keeps rounding in the distances from deciding a sign.
    let clear = spacing * (1.0 + 1e-9) + 1e-12;
    for s in 0..count {
        let (a, b, c) = (s % n[0], s / n[0] % n[1], s / (n[0] * n[1]));
        let before = if a > 0 {
            Some(s - 1)
        } else if b > 0 {
            Some(s - n[0])
        } else if c > 0 {
            Some(s - n[0] * n[1])
        } else {
            None
        };
        let inside = match before {
            Some(t) if unsigned[t] > clear => out[t] < 0.0,
            _ => mesh.inside(point(s)),
        };
        out[s] = if inside { -unsigned[s] } else { unsigned[s] };
    }
    out
}

/// The trilinear blend at `t` ∈ [0, 1]³ of the corners `at(dx, dy, dz)`.
fn trilinear(t: [f64; 3], at: impl Fn(usize, usize, usize) -> f64) -> f64 {
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let x00 = lerp(at(0, 0, 0), at(1, 0, 0), t[0]);
    let x10 = lerp(at(0, 1, 0), at(1, 1, 0), t[0]);
    let x01 = lerp(at(0, 0, 1), at(1, 0, 1), t[0]);
    let x11 = lerp(at(0, 1, 1), at(1, 1, 1), t[0]);
    lerp(lerp(x00, x10, t[1]), lerp(x01, x11, t[1]), t[2])
}
