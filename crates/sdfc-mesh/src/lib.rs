//! `sdfc-mesh`: a scene's surface as a triangle mesh that is closed (watertight) and manifold by
//! construction, with sharp edges and corners kept.
//!
//! The pipeline, one module each:
//! - [`octree`]: a sparse octree over the bounds finds the cells of the finest grid that can hold
//!   surface (a cell whose centre's distance exceeds its half-diagonal times the scene's
//!   Lipschitz bound cannot, and is pruned with everything below it), so work grows with the
//!   surface area, not the volume.
//! - [`extract`]: in each of those cells, the surface crosses the grid edges whose corners
//!   differ in sign; the crossings are joined into closed loops across the cell's faces (a face
//!   with four crossings is resolved by the sign at its centre, the same for both cells that share
//!   it), and each loop is a patch: a fan of triangles from one vertex placed by a quadratic error
//!   function on the crossings' planes ([`qef`]), clamped to the cell (sharp mode), or at the
//!   surface near the loop's centre (smooth mode). Neighbouring cells share crossings and agree on
//!   every face, so the patches close up into a manifold (Extended Marching Cubes, with
//!   face-consistent disambiguation).
//! - [`simplify`]: flat regions are not over-tessellated: vertices whose triangles all lie in one
//!   plane are removed when the hole they leave can be re-triangulated in that plane.
//! - [`decimate`]: adaptive output: edges collapsed in the order of their quadric error while
//!   the surface stays within the tolerance of the scene's distance, closed and manifold kept.
//!   Then the positions are rounded to f32, as the files store them, and triangles the rounding
//!   flattens are collapsed, so that the mesh checked is the mesh written.
//! - [`check`]: the mesh checks (every edge in exactly two triangles, consistent orientation, no
//!   degenerate or duplicate triangles, the Euler characteristic).
//! - [`certify`]: the certificate, every promise checked: the above, no self-intersections (a
//!   bounding-volume hierarchy and exact predicates), genus, area, volume, and the distance to
//!   the scene's surface bounded at samples on every triangle.
//! - [`read`]: STL, OBJ, PLY and GLB files in, so that another tool's mesh can be certified.
//! - [`sample`]: points drawn on a mesh's surface by area, with a seed (`sdfc fit --mesh`).
//! - [`write`](mod@write): binary STL, OBJ with its `.mtl`, binary PLY with normals and colours, and GLB
//!   (glTF 2.0, one primitive per material with PBR materials); bytes out, the caller writes them.
//!
//! The distance comes from the per-frame tape ([`sdfc_eval::Tape`]), exact (culled unions as the
//! unions they stand for), evaluated in batches on all cores.

pub mod certify;
pub mod check;
pub mod decimate;
pub mod extract;
pub mod octree;
pub mod qef;
pub mod read;
pub mod sample;
pub mod simplify;
pub mod write;

use sdfc_eval::FrameEvaluator;
use sdfc_ir::bounds::Aabb;
use sdfc_ir::{Grids, MaterialId, Prepared, Scene, SceneInfo};
use std::time::{Duration, Instant};

/// Cells along the longest side of the bounds by default.
pub const DEFAULT_RESOLUTION: u32 = 256;
/// The most cells along any side.
pub const MAX_RESOLUTION: u32 = 4096;
/// The default tolerance of [`decimate`], in cells of the finest grid.
pub const DEFAULT_TOLERANCE_CELLS: f64 = 0.1;
/// The most triangles a mesh may have.
pub const MAX_TRIANGLES: usize = 50_000_000;
/// The most cells of the finest grid that may hold surface (each costs its corners' distances
/// and its crossings in memory).
pub const MAX_ACTIVE_CELLS: usize = 40_000_000;

/// How vertices inside cells are placed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placement {
    /// On the planes of the crossings (a quadratic error function): edges and corners stay sharp.
    Sharp,
    /// On the surface near the centre of the crossings: rounded, for organic shapes.
    Smooth,
}

/// What to mesh and how finely.
#[derive(Clone, Debug)]
pub struct Options {
    /// The region meshed; the surface is closed at its faces where the shape reaches them.
    pub bounds: Aabb,
    /// Side of a cell of the finest grid.
    pub cell: f64,
    pub placement: Placement,
    /// Remove vertices inside flat regions.
    pub simplify: bool,
    /// Merge triangles while the surface stays within this distance of the scene's (scene
    /// units; [`decimate`]); `None` keeps the extraction's triangles.
    pub tolerance: Option<f64>,
    pub time: f64,
    pub params: Vec<f64>,
}

/// A triangle mesh with per-vertex normals and per-triangle materials. Triangles are wound
/// counter-clockwise seen from outside.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    pub normals: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub materials: Vec<MaterialId>,
}

/// Work done, for `--stats`.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Octree cells whose centre was evaluated.
    pub cells_visited: usize,
    /// Octree cells found empty of surface (each with all its descendants).
    pub cells_pruned: usize,
    /// Cells of the finest grid that may hold surface.
    pub cells_active: usize,
    pub grid: [u32; 3],
    pub vertices_before_simplify: usize,
    pub triangles_before_simplify: usize,
    pub triangles_before_decimate: usize,
    pub collapses: usize,
    /// Triangles that rounding to f32 left without area (their collapse was refused).
    pub degenerate_after_rounding: usize,
    pub octree: Duration,
    pub extract: Duration,
    pub simplify: Duration,
    pub decimate: Duration,
    pub attributes: Duration,
}

#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// A limit would be passed: what, and the limit's value.
    Limit(String),
}

impl std::fmt::Display for MeshError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshError::Limit(m) => f.write_str(m),
        }
    }
}

/// The grid of cells over `bounds` with cells of side `cell`: how many along each axis.
pub fn grid_dims(bounds: &Aabb, cell: f64) -> [u64; 3] {
    std::array::from_fn(|i| (((bounds.max[i] - bounds.min[i]) / cell).ceil() as u64).max(1))
}

/// The distance the mesher meshes: the scene's, intersected with the bounds' box so that a
/// shape reaching the bounds is closed there.
pub struct ClippedDistance<'s> {
    pub points: FrameEvaluator<'s>,
    pub bounds: Aabb,
    /// The Lipschitz bound of the clipped distance.
    pub lipschitz: f64,
}

impl<'s> ClippedDistance<'s> {
    /// The prepared scene's distance (with materials) clipped to `opts.bounds`.
    pub fn of(prepared: &'s Prepared, opts: &Options) -> ClippedDistance<'s> {
        let (scene, info) = (prepared.scene(), prepared.info());
        let points = FrameEvaluator::new(scene, info, opts.time, &opts.params, Grids::Off, true);
        ClippedDistance::new(points, scene, info, opts)
    }

    /// `points` (made with hits) clipped to `opts.bounds`.
    pub fn new(points: FrameEvaluator<'s>, scene: &Scene, info: &SceneInfo, opts: &Options) -> ClippedDistance<'s> {
        ClippedDistance { points, bounds: opts.bounds, lipschitz: info.lipschitz[scene.root.0 as usize].max(1.0) }
    }

    /// Distances at `pts`, in parallel.
    pub fn eval(&self, pts: &[[f64; 3]]) -> Vec<f64> {
        use rayon::prelude::*;
        let mut out = vec![0.0; pts.len()];
        out.par_chunks_mut(1024).zip(pts.par_chunks(1024)).for_each_init(
            || self.points.registers(),
            |r, (o, p)| {
                self.points.distances(r, p, o);
                for (d, q) in o.iter_mut().zip(p) {
                    *d = d.max(box_distance(&self.bounds, *q));
                }
            },
        );
        out
    }

    /// Distances at `pts` on this thread, with its own registers (small batches, many times).
    pub fn eval_on(&self, registers: &mut sdfc_eval::FrameRegisters, pts: &[[f64; 3]], out: &mut [f64]) {
        self.points.distances(registers, pts, out);
        for (d, q) in out.iter_mut().zip(pts) {
            *d = d.max(box_distance(&self.bounds, *q));
        }
    }

    /// The material of the nearest surface at each point.
    pub fn materials(&self, pts: &[[f64; 3]]) -> Vec<MaterialId> {
        use rayon::prelude::*;
        let mut out = vec![(0.0, MaterialId(0)); pts.len()];
        out.par_chunks_mut(1024).zip(pts.par_chunks(1024)).for_each_init(|| self.points.registers(), |r, (o, p)| self.points.hits(r, p, o));
        out.into_iter().map(|(_, m)| m).collect()
    }

    /// The length of the gradient at `pts` (central differences of step `h`).
    pub fn gradients(&self, pts: &[[f64; 3]], h: f64) -> Vec<f64> {
        let d = self.eval(&axis_probes(pts, h));
        d.chunks(6).map(|d| ((d[0] - d[1]).powi(2) + (d[2] - d[3]).powi(2) + (d[4] - d[5]).powi(2)).sqrt() / (2.0 * h)).collect()
    }

    /// Unit gradients at `pts` (central differences of step `h`).
    pub fn normals(&self, pts: &[[f64; 3]], h: f64) -> Vec<[f64; 3]> {
        let d = self.eval(&axis_probes(pts, h));
        d.chunks(6)
            .map(|d| {
                let g = [d[0] - d[1], d[2] - d[3], d[4] - d[5]];
                let l = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
                if l > 0.0 { g.map(|c| c / l) } else { [0.0, 1.0, 0.0] }
            })
            .collect()
    }
}

/// The six points `p ± h` along each axis, for each of `pts`: central differences.
pub(crate) fn axis_probes(pts: &[[f64; 3]], h: f64) -> Vec<[f64; 3]> {
    let mut probes = Vec::with_capacity(pts.len() * 6);
    for p in pts {
        for axis in 0..3 {
            for s in [h, -h] {
                let mut q = *p;
                q[axis] += s;
                probes.push(q);
            }
        }
    }
    probes
}

/// Signed distance to a box: negative inside.
fn box_distance(b: &Aabb, p: [f64; 3]) -> f64 {
    let q: [f64; 3] = std::array::from_fn(|i| (b.min[i] - p[i]).max(p[i] - b.max[i]));
    let outside = q.iter().map(|c| c.max(0.0).powi(2)).sum::<f64>().sqrt();
    outside + q[0].max(q[1]).max(q[2]).min(0.0)
}

/// Meshes the prepared scene (its root's distance) inside `opts.bounds`. The progress callback gets the
/// name of each stage as it starts.
pub fn mesh(prepared: &Prepared, opts: &Options, progress: &mut dyn FnMut(&str)) -> Result<(Mesh, Stats), MeshError> {
    mesh_distance(&ClippedDistance::of(prepared, opts), opts, progress)
}

/// Meshes `field` inside `opts.bounds` ([`mesh`] with the evaluator chosen by the caller).
pub fn mesh_distance(field: &ClippedDistance, opts: &Options, progress: &mut dyn FnMut(&str)) -> Result<(Mesh, Stats), MeshError> {
    // The grid is shifted by a small odd fraction of a cell (and grown to cover the bounds), so
    // that faces at round coordinates, or at the bounds the compiler derived from the shape, do
    // not lie on grid planes: a surface through grid points would have its crossings pushed to
    // the ends of edges, and its sharp features blurred.
    let shift = [0.0123, 0.0231, 0.0312].map(|f| f * opts.cell);
    let origin: [f64; 3] = std::array::from_fn(|i| opts.bounds.min[i] - shift[i]);
    let covered = Aabb { min: origin, max: std::array::from_fn(|i| opts.bounds.max[i]) };
    let dims = grid_dims(&covered, opts.cell);
    let longest = dims.iter().copied().max().unwrap_or(1);
    if longest > MAX_RESOLUTION as u64 {
        return Err(MeshError::Limit(format!("{longest} cells along a side is over the limit of {MAX_RESOLUTION}")));
    }
    let mut stats = Stats { grid: dims.map(|d| d as u32), ..Stats::default() };
    progress("octree");
    let t = Instant::now();
    let grid = octree::Grid { origin, cell: opts.cell, dims: dims.map(|d| d as u32) };
    let active = octree::active_cells(field, &grid, &mut stats);
    stats.cells_active = active.len();
    stats.octree = t.elapsed();
    if active.len() > MAX_ACTIVE_CELLS {
        return Err(MeshError::Limit(format!(
            "{} cells hold surface, over the limit of {MAX_ACTIVE_CELLS}; use a coarser --resolution",
            active.len()
        )));
    }
    progress("extract");
    let t = Instant::now();
    let mut mesh = extract::extract(field, &grid, &active, opts.placement)?;
    stats.extract = t.elapsed();
    stats.vertices_before_simplify = mesh.positions.len();
    stats.triangles_before_simplify = mesh.triangles.len();
    if opts.simplify {
        progress("simplify");
        let t = Instant::now();
        simplify::flat_regions(&mut mesh, opts.cell);
        stats.simplify = t.elapsed();
    }
    stats.triangles_before_decimate = mesh.triangles.len();
    if let Some(tolerance) = opts.tolerance {
        progress("decimate");
        let t = Instant::now();
        stats.collapses = decimate::decimate(&mut mesh, field, tolerance, opts.cell);
        stats.decimate = t.elapsed();
    }
    // The files store f32: the mesh is rounded here, so that what is checked is what is written.
    stats.degenerate_after_rounding = decimate::round_to_f32(&mut mesh);
    progress("attributes");
    let t = Instant::now();
    mesh.normals = field.normals(&mesh.positions, opts.cell * 1e-3);
    let centroids: Vec<[f64; 3]> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            std::array::from_fn(|k| (a[k] + b[k] + c[k]) / 3.0)
        })
        .collect();
    mesh.materials = field.materials(&centroids);
    stats.attributes = t.elapsed();
    Ok((mesh, stats))
}
