//! Distance fields brought into a scene by `levelset(path)`: a level set read from another
//! tool's file (a 3MF implicit function), as one expression of the point in an arena of its own,
//! with the bound on its gradient that sphere tracing divides by.
//!
//! A foreign function need not be a distance: its gradient bound is measured over its
//! evaluation box (central differences at a lattice of points, the largest found, with a
//! margin), and never taken below 1.

use crate::aabb::Aabb;
use crate::expr::{ExprId, Exprs};

/// Points per axis of the lattice the gradient is measured at.
const LATTICE: usize = 24;
/// The margin on the largest gradient measured: the lattice misses the steepest points.
const MARGIN: f64 = 1.25;

pub struct ImportedField {
    /// The path as the scene wrote it.
    pub path: String,
    pub exprs: Exprs,
    /// The distance at the point (`Expr::Point`), already clipped to `bounds`.
    pub distance: ExprId,
    /// Where the level set is defined: its value is above 0 outside.
    pub bounds: Aabb,
    /// `|f(p) - f(q)| ≤ lipschitz · |p - q|`, as measured.
    pub lipschitz: f64,
    /// The largest gradient measured, before the margin (for the warning that a field is not
    /// a distance).
    pub measured: f64,
}

impl ImportedField {
    pub fn new(path: &str, exprs: Exprs, distance: ExprId, bounds: Aabb) -> ImportedField {
        let measured = measure_gradient(&exprs, distance, &bounds);
        ImportedField { path: path.to_string(), exprs, distance, bounds, lipschitz: (measured * MARGIN).max(1.0), measured }
    }
}

/// The largest central-difference gradient of `e` at a lattice of points in `b`.
fn measure_gradient(exprs: &Exprs, e: ExprId, b: &Aabb) -> f64 {
    let size: Vec<f64> = (0..3).map(|i| b.max[i] - b.min[i]).collect();
    let h = size.iter().fold(f64::INFINITY, |m, &s| m.min(s)).max(1e-9) * 1e-4;
    let mut points = vec![];
    for i in 0..LATTICE {
        for j in 0..LATTICE {
            for k in 0..LATTICE {
                let t = [i, j, k].map(|n| (n as f64 + 0.5) / LATTICE as f64);
                let p: [f64; 3] = std::array::from_fn(|a| b.min[a] + t[a] * size[a]);
                for axis in 0..3 {
                    for s in [-1.0, 1.0] {
                        let mut q = p;
                        q[axis] += s * h;
                        points.push(q);
                    }
                }
            }
        }
    }
    let v = exprs.eval_at(e, 0.0, &[], &points);
    v.chunks(6)
        .map(|c| {
            let g: f64 = (0..3).map(|a| ((c[2 * a + 1] - c[2 * a]) / (2.0 * h)).powi(2)).sum();
            g.sqrt()
        })
        .filter(|g| g.is_finite())
        .fold(0.0, f64::max)
}
