//! The sparse octree: which cells of the finest grid can hold surface.
//!
//! Invariant: every cell of the grid whose corners differ in sign is returned. A cell (at any
//! level) is pruned only where `|d(centre)| > L · r`, `r` its half-diagonal and `L` the
//! distance's Lipschitz bound: every point of it then has the sign of its centre, so none of its
//! cells has a sign change. Declared bounds (`field`, `.displace`) are part of `L`, so thin parts
//! are not lost to a wrong skip.

use crate::{ClippedDistance, Stats};

/// The finest grid: `dims` cells of side `cell` from `origin`.
#[derive(Clone, Debug)]
pub struct Grid {
    pub origin: [f64; 3],
    pub cell: f64,
    pub dims: [u32; 3],
}

impl Grid {
    /// The position of grid point `(x, y, z)` (a cell corner).
    pub fn point(&self, c: [u32; 3]) -> [f64; 3] {
        std::array::from_fn(|i| self.origin[i] + c[i] as f64 * self.cell)
    }
}

/// The cells of the finest grid that may hold surface, level by level from one root cube.
pub fn active_cells(field: &ClippedDistance, grid: &Grid, stats: &mut Stats) -> Vec<[u32; 3]> {
    let longest = grid.dims.iter().copied().max().unwrap_or(1);
    let mut size = longest.next_power_of_two();
    let mut level: Vec<[u32; 3]> = vec![[0, 0, 0]];
    loop {
        let centres: Vec<[f64; 3]> =
            level.iter().map(|c| std::array::from_fn(|i| grid.origin[i] + (c[i] as f64 + size as f64 / 2.0) * grid.cell)).collect();
        let d = field.eval(&centres);
        stats.cells_visited += level.len();
        let radius = size as f64 * grid.cell * 3f64.sqrt() / 2.0;
        // A little slack for rounding in the distance and in the centre's position.
        let keep = radius * field.lipschitz * (1.0 + 1e-9) + 1e-12 * grid.cell;
        let mut next = Vec::with_capacity(level.len() * 4);
        for (c, d) in level.iter().zip(&d) {
            if !(d.abs() <= keep) && !d.is_nan() {
                stats.cells_pruned += 1;
                continue;
            }
            if size == 1 {
                next.push(*c);
                continue;
            }
            let half = size / 2;
            for k in 0..8u32 {
                let child = [c[0] + (k & 1) * half, c[1] + ((k >> 1) & 1) * half, c[2] + ((k >> 2) & 1) * half];
                if (0..3).all(|i| child[i] < grid.dims[i]) {
                    next.push(child);
                }
            }
        }
        if size == 1 {
            return next;
        }
        level = next;
        size /= 2;
    }
}
