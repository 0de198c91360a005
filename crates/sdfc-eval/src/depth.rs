//! Fitting a scene's `param`s to a depth image seen by its camera: each pixel's distance along
//! its ray to the surface, or none where the ray misses. What `sdfc fit --depth` solves.
//!
//! Each pixel's ray (the one `silhouette` casts) is sphere-traced to the surface and the hit
//! refined by Newton's method on the distance along the ray to `d = ε / 2`, `ε` the scene's
//! hit `epsilon` (the renderer's march stops somewhere between `d = ε` and `d = 0`). The residual of a pixel
//! where both the scene and the target hit is the difference of the two distances, `t − t̂`; by
//! the implicit function theorem at the hit point `p`, `∂t/∂θ = −(∂d/∂θ) / (∇d · dir)`. Pixels
//! where either misses count 0: a depth image fits the surface it sees, and a silhouette
//! (`--mask`) the outline.
//!
//! Invariant: every residual is of a pixel whose ray hits in the target and at the params.

use crate::expr_tape::ExprTape;
use crate::fit::{FitError, FitOptions, FitReport, Free, Residuals, least_squares};
use crate::gradient::GradientTape;
use crate::silhouette::{distances, rays};
use sdfc_ir::Scene;
use sdfc_ir::analysis::SceneInfo;
use sdfc_ir::as_expr::scene_expr;

/// A depth image to fit to: each pixel's distance along its ray to the surface, `None` where
/// it sees nothing; row-major from the top-left, at the scene's image size.
#[derive(Clone, Debug, PartialEq)]
pub struct Depth {
    pub width: u32,
    pub height: u32,
    pub distance: Vec<Option<f64>>,
}

/// Where a ray's march is: on its way at `t`, on the surface at `t`, or past the scene.
enum March {
    Going(f64),
    Hit(f64),
    Missed,
}

/// Sphere-tracing steps per ray at most, and the Newton steps of a hit.
const MAX_STEPS: usize = 512;
const NEWTON_STEPS: usize = 3;

/// Fits the params `free` of `scene` at `time`, from `params`, to the depth image `depth`.
pub fn fit_depth(
    scene: &Scene,
    time: f64,
    params: &[f64],
    free: &[Free],
    depth: &Depth,
    options: &FitOptions,
) -> Result<FitReport, FitError> {
    if !depth.distance.iter().any(Option::is_some) {
        return Err(FitError::NoPoints);
    }
    let rays = rays(scene, time, params, depth.width, depth.height);
    let indices: Vec<u32> = free.iter().map(|f| f.index).collect();
    let divisor = SceneInfo::of(scene).step_divisor(scene);
    let min_scale = 1e-9 * scene.render.max_distance;
    // The renderer's depth is where its march stops, at a distance between 0 and `epsilon`
    // from the surface: the model's hit is where the distance is half of it.
    let stop = 0.5 * scene.render.epsilon;
    least_squares(free, params, options, min_scale, 1, &mut |theta, _round| {
        let distance = scene_expr(scene, time, theta).map_err(FitError::Unexpressible)?;
        let tape = ExprTape::new(&distance.exprs, distance.distance, time, theta);
        let gradient = GradientTape::new(scene, time, theta, &indices).map_err(FitError::Unexpressible)?;
        // The rays the target sees, traced to the scene's surface.
        let seen: Vec<usize> = (0..rays.len()).filter(|&k| depth.distance[k].is_some()).collect();
        let mut march: Vec<March> =
            seen.iter().map(|&k| if rays[k].near <= rays[k].far { March::Going(rays[k].near) } else { March::Missed }).collect();
        for _ in 0..MAX_STEPS {
            let active: Vec<(usize, f64)> =
                march.iter().enumerate().filter_map(|(j, m)| if let March::Going(t) = m { Some((j, *t)) } else { None }).collect();
            if active.is_empty() {
                break;
            }
            let points: Vec<[f64; 3]> = active.iter().map(|&(j, t)| rays[seen[j]].at(t)).collect();
            let d = distances(&tape, &points);
            for (&(j, t), &d) in active.iter().zip(&d) {
                let ray = &rays[seen[j]];
                march[j] = if !d.is_finite() || t > ray.far {
                    March::Missed
                } else if d > 1e-3 * (ray.footprint.0 + ray.footprint.1 * t) {
                    March::Going(t + d / divisor)
                } else {
                    March::Hit(t)
                };
            }
        }
        let mut hits: Vec<(usize, f64)> =
            march.iter().enumerate().filter_map(|(j, m)| if let March::Hit(t) = m { Some((seen[j], *t)) } else { None }).collect();
        for _ in 0..NEWTON_STEPS {
            let points: Vec<[f64; 3]> = hits.iter().map(|&(k, t)| rays[k].at(t)).collect();
            let gk = gradient.eval(&points);
            for (j, (k, t)) in hits.iter_mut().enumerate() {
                let slope: f64 = (0..3).map(|a| gk.point[a][j] * rays[*k].dir[a]).sum();
                if slope < -1e-9 {
                    *t -= (gk.distance[j] - stop) / slope;
                }
            }
        }
        // The partials at the refined hits.
        let points: Vec<[f64; 3]> = hits.iter().map(|&(k, t)| rays[k].at(t)).collect();
        let g = gradient.eval(&points);
        let mut values = vec![0.0; rays.len()];
        let mut partials = vec![vec![0.0; rays.len()]; free.len()];
        for (j, &(k, t)) in hits.iter().enumerate() {
            let slope: f64 = (0..3).map(|a| g.point[a][j] * rays[k].dir[a]).sum();
            if !(slope < -1e-9) {
                continue;
            }
            values[k] = t - depth.distance[k].unwrap_or(t);
            for (column, dd) in partials.iter_mut().zip(&g.params) {
                column[k] = -dd[j] / slope;
            }
        }
        Ok(Residuals { values, partials })
    })
}
