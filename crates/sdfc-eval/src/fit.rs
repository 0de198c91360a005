//! Fitting a scene's `param`s to points on a surface: the values that make the scene's distance
//! at the points smallest, by Levenberg–Marquardt over the distances and their partials in the
//! params ([`crate::gradient`]), with the params held inside their declared ranges and a robust
//! loss against outliers. What `sdfc fit --points` and `--mesh` solve.
//!
//! The residual of point `i` is the distance `dᵢ(θ)`; the loss is `mean ρ(dᵢ)`, `ρ` one of
//! [`Loss`]. A robust loss is minimised by iteratively reweighted least squares: in each round
//! the scale `s` is set from the residuals (1.4826 times their median absolute value, never
//! below [`MIN_SCALE`] of the points' spread), each point weighted by `ρ'(d)/d`, and the weighted
//! squares minimised by Levenberg–Marquardt; rounds repeat until a round leaves the params
//! where it found them (to [`ROUND_TOLERANCE`] of their ranges).
//!
//! Invariant: every value tried lies inside its param's range, and an accepted step never
//! raises the round's weighted loss.

use crate::gradient::GradientTape;
use sdfc_ir::Scene;
use sdfc_ir::as_expr::Unexpressible;

/// How residuals count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loss {
    /// `d²`: least squares, for clean points.
    Squared,
    /// `d²` within 1.345·s of the surface, linear beyond: noise and a few outliers.
    Huber,
    /// `s² ln(1 + d²/s²)`: many outliers (a redescending loss; start near the answer).
    Cauchy,
}

/// Where a fit stops and how it weighs points.
#[derive(Clone, Debug)]
pub struct FitOptions {
    pub loss: Loss,
    /// Levenberg–Marquardt iterations at most, over all rounds.
    pub max_iterations: usize,
    /// Stop when a step moves every param by less than this times its range.
    pub tolerance: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions { loss: Loss::Huber, max_iterations: 200, tolerance: 1e-10 }
    }
}

/// A param to fit: its index in the scene's params and its range.
#[derive(Clone, Debug, PartialEq)]
pub struct Free {
    pub index: u32,
    pub min: f64,
    pub max: f64,
}

/// One Levenberg–Marquardt iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct Iteration {
    /// The mean squared residual at the iteration's params: of points, their distance; of a
    /// silhouette, each pixel's soft mask less the target's.
    pub mean_squared: f64,
    /// The robust loss, `mean ρ(d)`, at the round's scale.
    pub loss: f64,
    /// The damping of the step.
    pub damping: f64,
}

/// What a fit found.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    /// Every param's value (those not fitted at their given values).
    pub params: Vec<f64>,
    pub iterations: Vec<Iteration>,
    /// Whether it stopped because the params stopped moving (not at the iteration limit).
    pub converged: bool,
}

/// Why a fit could not run.
#[derive(Clone, Debug, PartialEq)]
pub enum FitError {
    /// The scene has no expression to differentiate (an imported mesh).
    Unexpressible(Unexpressible),
    NoPoints,
    NoParams,
}

/// The floor of the robust scale, relative to the points' spread (the diagonal of their box):
/// points on the surface to rounding give residuals far below it.
pub const MIN_SCALE: f64 = 1e-9;

/// Fits the params `free` of `scene` at `time`, from `params` (every param's starting value),
/// to `points` on its surface.
pub fn fit_points(
    scene: &Scene,
    time: f64,
    params: &[f64],
    free: &[Free],
    points: &[[f64; 3]],
    options: &FitOptions,
) -> Result<FitReport, FitError> {
    if points.is_empty() {
        return Err(FitError::NoPoints);
    }
    let indices: Vec<u32> = free.iter().map(|f| f.index).collect();
    let spread = spread(points).max(1e-300);
    least_squares(free, params, options, MIN_SCALE * spread, 1, &mut |theta, _round| {
        let tape = GradientTape::new(scene, time, theta, &indices).map_err(FitError::Unexpressible)?;
        let g = tape.eval(points);
        Ok(Residuals { values: g.distance, partials: g.params })
    })
}

/// The diagonal of the points' box: the size of a target, which scales what counts as near.
pub fn spread(points: &[[f64; 3]]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt()
}

/// Residuals at some params, and their partials in the free params (a column per param).
pub struct Residuals {
    pub values: Vec<f64>,
    pub partials: Vec<Vec<f64>>,
}

/// Levenberg–Marquardt over the residuals `eval` gives at params `theta` in round `round` (a
/// round may change the residuals: a robust loss's scale, a silhouette's softness), from
/// `params`, each of `free` inside its range. Rounds repeat until the params stop moving in
/// one, and at least `min_rounds` are run.
pub(crate) fn least_squares(
    free: &[Free],
    params: &[f64],
    options: &FitOptions,
    min_scale: f64,
    min_rounds: usize,
    eval: &mut dyn FnMut(&[f64], usize) -> Result<Residuals, FitError>,
) -> Result<FitReport, FitError> {
    if free.is_empty() {
        return Err(FitError::NoParams);
    }
    let mut theta = params.to_vec();
    for f in free {
        theta[f.index as usize] = theta[f.index as usize].clamp(f.min, f.max);
    }
    let n = free.len();
    let within = |a: &[f64], b: &[f64], tolerance: f64| {
        free.iter().all(|f| {
            let i = f.index as usize;
            (a[i] - b[i]).abs() <= tolerance * (f.max - f.min).max(f64::MIN_POSITIVE)
        })
    };
    let mut iterations = vec![];
    let mut converged = false;
    let mut g = eval(&theta, 0)?;
    'rounds: for round in 0..MAX_ROUNDS.max(min_rounds) {
        if round > 0 && round < min_rounds {
            g = eval(&theta, round)?;
        }
        let scale = match options.loss {
            Loss::Squared => f64::INFINITY,
            _ => robust_scale(&g.values).max(min_scale),
        };
        let start = theta.clone();
        let mut damping = 1e-3;
        loop {
            if iterations.len() >= options.max_iterations {
                break 'rounds;
            }
            iterations.push(Iteration { mean_squared: mean_squared(&g.values), loss: loss(options.loss, &g.values, scale), damping });
            // Each iteration weighs the residuals by their values now (iteratively reweighted
            // least squares) and takes a damped Gauss–Newton step of the weighted squares:
            // (JᵀWJ + λ diag(JᵀWJ)) δ = −JᵀW r.
            let w: Vec<f64> = g.values.iter().map(|&r| weight(options.loss, r, scale)).collect();
            let cost = weighted(&g.values, &w);
            if cost == 0.0 {
                break;
            }
            let (jtj, jtr) = normal_equations(&g, &w, n);
            let mut accepted = false;
            while damping < 1e16 {
                let mut m = jtj.clone();
                for a in 0..n {
                    m[a * n + a] += damping * jtj[a * n + a].max(1e-300);
                }
                let Some(step) = solve(&m, &jtr.iter().map(|v| -v).collect::<Vec<_>>(), n) else {
                    damping *= 10.0;
                    continue;
                };
                let mut trial = theta.clone();
                for (f, s) in free.iter().zip(&step) {
                    let i = f.index as usize;
                    trial[i] = (theta[i] + s).clamp(f.min, f.max);
                }
                if within(&trial, &theta, options.tolerance) {
                    break;
                }
                let gt = eval(&trial, round)?;
                let trial_cost = weighted(&gt.values, &w);
                if trial_cost <= cost {
                    (theta, g) = (trial, gt);
                    damping = (damping / 3.0).max(1e-12);
                    // A step that barely lowers the loss ends the round as well.
                    accepted = cost - trial_cost > RELATIVE_DECREASE * cost;
                    break;
                }
                damping *= 4.0;
            }
            // No step lowers the loss, or the params stopped moving: the round's minimum.
            if !accepted {
                break;
            }
        }
        if round + 1 >= min_rounds && (options.loss == Loss::Squared || within(&theta, &start, ROUND_TOLERANCE)) {
            converged = true;
            break;
        }
    }
    iterations.push(Iteration { mean_squared: mean_squared(&g.values), loss: f64::NAN, damping: f64::NAN });
    Ok(FitReport { params: theta, iterations, converged })
}

/// Rounds of reweighting at most.
const MAX_ROUNDS: usize = 20;
/// Rounds end when a round moves every param by less than this times its range: the scale
/// of a robust loss settles slowly, and what it still moves is far below what the points tell.
const ROUND_TOLERANCE: f64 = 1e-6;
/// A round ends at a step that lowers its loss by less than this part of it.
const RELATIVE_DECREASE: f64 = 1e-6;

/// `JᵀWJ` (row-major, `n × n`) and `JᵀW r` of the residuals' partials `J`.
fn normal_equations(g: &Residuals, w: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut jtj = vec![0.0; n * n];
    let mut jtr = vec![0.0; n];
    for (i, (&wi, &di)) in w.iter().zip(&g.values).enumerate() {
        if wi == 0.0 || !di.is_finite() {
            continue;
        }
        for a in 0..n {
            let ja = g.partials[a][i];
            if !ja.is_finite() {
                continue;
            }
            jtr[a] += wi * ja * di;
            for b in 0..=a {
                let jb = g.partials[b][i];
                if jb.is_finite() {
                    jtj[a * n + b] += wi * ja * jb;
                }
            }
        }
    }
    for a in 0..n {
        for b in 0..a {
            jtj[b * n + a] = jtj[a * n + b];
        }
    }
    (jtj, jtr)
}

/// 1.4826 times the median absolute residual: the standard deviation of normal noise.
fn robust_scale(d: &[f64]) -> f64 {
    let mut a: Vec<f64> = d.iter().filter(|v| v.is_finite()).map(|v| v.abs()).collect();
    if a.is_empty() {
        return 0.0;
    }
    let mid = a.len() / 2;
    let (_, m, _) = a.select_nth_unstable_by(mid, f64::total_cmp);
    1.4826 * *m
}

/// The weight `ρ'(d) / d` of a residual at scale `s` (1 for least squares).
fn weight(loss: Loss, d: f64, s: f64) -> f64 {
    match loss {
        Loss::Squared => 1.0,
        Loss::Huber => {
            let k = 1.345 * s;
            if d.abs() <= k { 1.0 } else { k / d.abs() }
        }
        Loss::Cauchy => 1.0 / (1.0 + (d / s) * (d / s)),
    }
}

/// `mean ρ(d)` at scale `s`.
fn loss(loss: Loss, d: &[f64], s: f64) -> f64 {
    let rho = |r: f64| match loss {
        Loss::Squared => r * r,
        Loss::Huber => {
            let k = 1.345 * s;
            if r.abs() <= k { r * r } else { 2.0 * k * r.abs() - k * k }
        }
        Loss::Cauchy => s * s * (r * r / (s * s)).ln_1p(),
    };
    d.iter().map(|&r| rho(r)).sum::<f64>() / d.len() as f64
}

fn mean_squared(d: &[f64]) -> f64 {
    d.iter().map(|r| r * r).sum::<f64>() / d.len() as f64
}

fn weighted(d: &[f64], w: &[f64]) -> f64 {
    d.iter().zip(w).map(|(r, w)| if r.is_finite() { w * r * r } else { f64::INFINITY }).sum()
}

/// The solution of the symmetric positive definite `m · x = b` (`n × n`, row-major) by
/// Cholesky factorisation, or `None` where `m` is not positive definite.
fn solve(m: &[f64], b: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = m[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if !(s > 0.0) {
                    return None;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    let mut y = vec![0.0; n];
    for i in 0..n {
        let s: f64 = (0..i).map(|k| l[i * n + k] * y[k]).sum();
        y[i] = (b[i] - s) / l[i * n + i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| l[k * n + i] * x[k]).sum();
        x[i] = (y[i] - s) / l[i * n + i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}
