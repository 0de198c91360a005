//! Fitting a scene's `param`s to a silhouette: a mask seen by the scene's camera, one value per
//! pixel (1 where the object covers the pixel's centre, 0 where it does not). What
//! `sdfc fit --mask` solves.
//!
//! Each pixel's ray (the pinhole, or orthographic, ray through its centre, as the renderer casts
//! it) is marched through the scene: sphere tracing to the surface, then inside it, keeping the
//! sample where the distance is smallest, which a golden-section search along the ray refines.
//! That value `m` is the ray's closest approach (negative where it passes through the object).
//! The pixel's soft coverage is `σ((ε − m) / τ)` (`σ` the logistic function, `ε` the scene's
//! hit `epsilon`, within which the renderer's mask counts a ray as a hit, `τ` a softness of some
//! pixels' footprint at that depth), and its residual the coverage less the target's. By the
//! envelope theorem the derivative of `m` in a param is the distance's partial at the closest
//! point, with the point held: `∂r/∂θ = −σ(1 − σ) / τ · ∂d/∂θ(p*)`.
//!
//! The softness falls from [`SOFTNESS_PIXELS`]' first value to its last over the rounds of the
//! fit, so that a start some pixels off still sees the edges, and the last rounds place them to
//! a fraction of a pixel.
//!
//! Invariant: the residuals are those of the rays of the camera at the start's params (a camera
//! that moves with the params is held where it starts).

use crate::expr_tape::{EXPR_LANES, ExprScratch, ExprTape};
use crate::fit::{FitError, FitOptions, FitReport, Free, Residuals, least_squares};
use crate::gradient::GradientTape;
use rayon::prelude::*;
use sdfc_ir::Scene;
use sdfc_ir::analysis::SceneInfo;
use sdfc_ir::as_expr::scene_expr;

/// A silhouette to fit to: the coverage of each pixel's centre, from 0 to 1, row-major from the
/// top-left, at the scene's image size.
#[derive(Clone, Debug, PartialEq)]
pub struct Mask {
    pub width: u32,
    pub height: u32,
    pub coverage: Vec<f64>,
}

/// The softness of the coverage in pixels, round by round.
pub const SOFTNESS_PIXELS: [f64; 6] = [16.0, 8.0, 4.0, 2.0, 1.0, 0.5];

/// The least step (relative to each param's range) that goes on: a silhouette places an edge to
/// a fraction of a pixel, so steps far below that only polish the soft coverage.
pub const SILHOUETTE_TOLERANCE: f64 = 1e-7;

/// Sphere-tracing steps per ray at most, and steps inside the object.
const MAX_STEPS: usize = 400;
const MAX_INSIDE_STEPS: usize = 48;
/// Golden-section steps of the closest approach along a ray: the bracket shrinks to 0.618¹⁶,
/// under a thousandth, and the distance's error, second order at the minimum, far more.
const REFINE_STEPS: usize = 16;
/// Rays whose smallest sample is farther than this many softnesses from the surface are not
/// refined.
const REFINED_SOFTNESSES: f64 = 6.0;

/// One pixel's ray: its origin, unit direction, the range of `t` inside the scene's bounds and
/// the pixel's footprint per unit of `t` (constant for an orthographic camera).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ray {
    pub(crate) origin: [f64; 3],
    pub(crate) dir: [f64; 3],
    pub(crate) near: f64,
    pub(crate) far: f64,
    /// The footprint at `t` is `footprint.0 + footprint.1 · t`.
    pub(crate) footprint: (f64, f64),
}

impl Ray {
    pub(crate) fn at(&self, t: f64) -> [f64; 3] {
        std::array::from_fn(|a| self.origin[a] + self.dir[a] * t)
    }
}

/// Fits the params `free` of `scene` at `time`, from `params`, to the silhouette `mask`.
pub fn fit_silhouette(
    scene: &Scene,
    time: f64,
    params: &[f64],
    free: &[Free],
    mask: &Mask,
    options: &FitOptions,
) -> Result<FitReport, FitError> {
    if !mask.coverage.iter().any(|&c| c > 0.0) {
        return Err(FitError::NoPoints);
    }
    let rays = rays(scene, time, params, mask.width, mask.height);
    let indices: Vec<u32> = free.iter().map(|f| f.index).collect();
    let divisor = SceneInfo::of(scene).step_divisor(scene);
    let options = FitOptions { tolerance: options.tolerance.max(SILHOUETTE_TOLERANCE), ..options.clone() };
    let epsilon = scene.render.epsilon;
    least_squares(free, params, &options, 1e-6, SOFTNESS_PIXELS.len(), &mut |theta, round| {
        let softness = SOFTNESS_PIXELS[round.min(SOFTNESS_PIXELS.len() - 1)];
        let distance = scene_expr(scene, time, theta).map_err(FitError::Unexpressible)?;
        let tape = ExprTape::new(&distance.exprs, distance.distance, time, theta);
        let closest = closest_approaches(&tape, &rays, divisor, softness);
        // The partials at the closest points of the rays that pass through the scene's bounds;
        // the others see nothing (coverage 0, no partials).
        let through: Vec<usize> = (0..rays.len()).filter(|&k| closest[k].is_some()).collect();
        let points: Vec<[f64; 3]> = through.iter().map(|&k| rays[k].at(closest[k].unwrap_or(0.0))).collect();
        let g = GradientTape::new(scene, time, theta, &indices).map_err(FitError::Unexpressible)?.eval(&points);
        let mut values: Vec<f64> = mask.coverage.iter().map(|c| -c).collect();
        let mut partials = vec![vec![0.0; rays.len()]; free.len()];
        for (j, &k) in through.iter().enumerate() {
            let ray = &rays[k];
            let tau = softness * (ray.footprint.0 + ray.footprint.1 * closest[k].unwrap_or(0.0));
            let s = logistic((epsilon - g.distance[j]) / tau);
            values[k] = s - mask.coverage[k];
            let slope = -s * (1.0 - s) / tau;
            for (column, dm) in partials.iter_mut().zip(&g.params) {
                column[k] = slope * dm[j];
            }
        }
        Ok(Residuals { values, partials })
    })
}

/// The soft coverage `σ((ε − m) / τ)` of each pixel of `mask`'s size for `scene` at `params`, with
/// the last round's softness: what the fit compares with the target (for pictures and tests).
pub fn coverage(scene: &Scene, time: f64, params: &[f64], width: u32, height: u32) -> Result<Vec<f64>, FitError> {
    let rays = rays(scene, time, params, width, height);
    let distance = scene_expr(scene, time, params).map_err(FitError::Unexpressible)?;
    let tape = ExprTape::new(&distance.exprs, distance.distance, time, params);
    let softness = SOFTNESS_PIXELS[SOFTNESS_PIXELS.len() - 1];
    let closest = closest_approaches(&tape, &rays, SceneInfo::of(scene).step_divisor(scene), softness);
    let points: Vec<[f64; 3]> = rays.iter().zip(&closest).map(|(r, t)| r.at(t.unwrap_or(0.0))).collect();
    let m = distances(&tape, &points);
    Ok(rays
        .iter()
        .zip(&closest)
        .zip(&m)
        .map(|((r, t), &m)| match t {
            Some(t) => logistic((scene.render.epsilon - m) / (softness * (r.footprint.0 + r.footprint.1 * t))),
            None => 0.0,
        })
        .collect())
}

fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// The rays through the pixels' centres of a `width × height` image under the scene's camera
/// at `time` and `params`, clipped to the scene's bounds (or its `max_distance`).
pub(crate) fn rays(scene: &Scene, time: f64, params: &[f64], width: u32, height: u32) -> Vec<Ray> {
    let view = scene.view_at(time, params);
    let (fwd, right, up) = view.basis();
    let tan_half = view.tan_half_fov();
    let (w, h) = (width as f64, height as f64);
    let aspect = w / h;
    let bounds = SceneInfo::of(scene).root_bounds(scene);
    let max_distance = scene.render.max_distance;
    let norm = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c / l)
    };
    let mut rays = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let (nx, ny) = (2.0 * (x as f64 + 0.5) / w - 1.0, 1.0 - 2.0 * (y as f64 + 0.5) / h);
            let combine = |a: f64, b: f64, c: f64| -> [f64; 3] { std::array::from_fn(|k| right[k] * a + up[k] * b + fwd[k] * c) };
            let (origin, dir, footprint) = if view.lens.ortho > 0.0 {
                let (ox, oy) = (nx * aspect * 0.5 * view.lens.ortho, ny * 0.5 * view.lens.ortho);
                let o = combine(ox, oy, 0.0);
                (std::array::from_fn(|k| view.position[k] + o[k]), fwd, (view.lens.ortho / h, 0.0))
            } else {
                (view.position, norm(combine(nx * aspect * tan_half, ny * tan_half, 1.0)), (0.0, 2.0 * tan_half / h))
            };
            let (mut near, mut far) = (0.0, max_distance);
            if let Some(b) = bounds {
                for a in 0..3 {
                    let inv = 1.0 / dir[a];
                    let (t0, t1) = ((b.min[a] - origin[a]) * inv, (b.max[a] - origin[a]) * inv);
                    let (t0, t1) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
                    if !t0.is_nan() {
                        near = f64::max(near, t0);
                    }
                    if !t1.is_nan() {
                        far = f64::min(far, t1);
                    }
                }
            }
            rays.push(Ray { origin, dir, near, far, footprint });
        }
    }
    rays
}

/// The distance of `tape` at `points`, over the cores.
pub(crate) fn distances(tape: &ExprTape, points: &[[f64; 3]]) -> Vec<f64> {
    let chunk = (EXPR_LANES * 16).max(points.len().div_ceil(rayon::current_num_threads() * 4).next_multiple_of(EXPR_LANES));
    points
        .par_chunks(chunk)
        .map_init(ExprScratch::default, |scratch, pts| {
            let mut out = vec![0.0; pts.len()];
            tape.eval_points(scratch, pts, &mut out);
            out
        })
        .flatten_iter()
        .collect()
}

/// Where along each ray the distance is smallest: the smallest sample of a march (sphere
/// tracing to the surface by `d / divisor`, then on inside the object by `|d|`, at least half
/// a pixel's footprint), refined by golden-section search between the samples beside it where
/// it is within [`REFINED_SOFTNESSES`] softnesses (`softness` pixels' footprints) of the
/// surface, on either side; `None` for a ray that misses the bounds.
fn closest_approaches(tape: &ExprTape, rays: &[Ray], divisor: f64, softness: f64) -> Vec<Option<f64>> {
    #[derive(Clone, Copy)]
    struct March {
        t: f64,
        last: f64,
        best: (f64, f64),
        around: (f64, f64),
        inside: usize,
        done: bool,
    }
    let mut state: Vec<March> = rays
        .iter()
        .map(|r| March {
            t: r.near,
            last: r.near,
            best: (f64::INFINITY, r.near),
            around: (r.near, r.far),
            inside: 0,
            done: !(r.near <= r.far),
        })
        .collect();
    for _ in 0..MAX_STEPS {
        let active: Vec<usize> = (0..rays.len()).filter(|&i| !state[i].done).collect();
        if active.is_empty() {
            break;
        }
        let points: Vec<[f64; 3]> = active.iter().map(|&i| rays[i].at(state[i].t)).collect();
        let d = distances(tape, &points);
        for (&i, &d) in active.iter().zip(&d) {
            let (r, s) = (&rays[i], &mut state[i]);
            let pixel = r.footprint.0 + r.footprint.1 * s.t;
            if d < s.best.0 {
                s.best = (d, s.t);
                s.around = (s.last, r.far);
            } else if s.around.1 == r.far && s.best.1 < s.t {
                s.around.1 = s.t;
            }
            s.last = s.t;
            if !d.is_finite() {
                s.done = true;
                continue;
            }
            let step = if s.inside > 0 || d < 0.5 * pixel {
                // On the surface or inside: on through the object, until it is left.
                if s.inside > 0 && d > 0.0 {
                    s.done = true;
                }
                s.inside += 1;
                (d.abs() / divisor).max(0.5 * pixel)
            } else {
                d / divisor
            };
            s.t += step;
            if s.t > r.far || s.inside > MAX_INSIDE_STEPS {
                s.done = true;
            }
        }
    }
    // Golden-section search of the smallest distance within the bracket of each ray near the
    // surface: farther, outside or inside, the coverage is 0 or 1 at this softness to σ(−6),
    // and its partials are nearly 0.
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let near: Vec<usize> = (0..rays.len())
        .filter(|&k| {
            let (r, s) = (&rays[k], &state[k]);
            r.near <= r.far && s.best.0.abs() < REFINED_SOFTNESSES * softness * (r.footprint.0 + r.footprint.1 * s.best.1)
        })
        .collect();
    let mut brackets: Vec<(f64, f64)> = near.iter().map(|&k| (state[k].around.0, state[k].around.1.max(state[k].around.0))).collect();
    for _ in 0..REFINE_STEPS {
        let probes: Vec<[f64; 3]> = brackets
            .iter()
            .zip(&near)
            .flat_map(|(&(a, b), &k)| {
                let c = b - (b - a) * INV_PHI;
                let e = a + (b - a) * INV_PHI;
                [rays[k].at(c), rays[k].at(e)]
            })
            .collect();
        let d = distances(tape, &probes);
        for (j, ((a, b), &k)) in brackets.iter_mut().zip(&near).enumerate() {
            let (c, e) = (*b - (*b - *a) * INV_PHI, *a + (*b - *a) * INV_PHI);
            let (dc, de) = (d[2 * j], d[2 * j + 1]);
            if dc.min(de) < state[k].best.0 {
                state[k].best = if dc <= de { (dc, c) } else { (de, e) };
            }
            if dc <= de {
                *b = e;
            } else {
                *a = c;
            }
        }
    }
    rays.iter().zip(&state).map(|(r, s)| (r.near <= r.far).then_some(s.best.1)).collect()
}
