//! The scene's distance with its partial derivatives, with respect to the point and to chosen
//! `param`s, at many points: the scene as one expression (`sdfc_ir::as_expr`) with those params
//! left free, its partials written by `sdfc_ir::derive`, and all of them lowered to one tape
//! with several results ([`ExprTape::new_many`]) for one frame's inputs, so that the values
//! they share are computed once. What `sdfc eval --gradient` prints and `sdfc fit` solves with.
//!
//! Invariant: the distance is the tree evaluator's (the scene expression's invariant), and
//! each partial is the derivative of that distance where it is differentiable (one-sided where
//! it is not, by `sdfc_ir::derive`'s rules).

use crate::expr_tape::{EXPR_LANES, ExprScratch, ExprTape};
use rayon::prelude::*;
use sdfc_ir::Scene;
use sdfc_ir::as_expr::{Unexpressible, scene_expr_of};
use sdfc_ir::derive::gradient;

/// One frame's distance and partials, ready to evaluate.
pub struct GradientTape {
    tape: ExprTape,
    params: usize,
}

/// The distance and its partials at a list of points, each a column of one value per point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Gradients {
    pub distance: Vec<f64>,
    /// ∂d/∂x, ∂d/∂y, ∂d/∂z.
    pub point: [Vec<f64>; 3],
    /// ∂d/∂ each free param, in the order they were given.
    pub params: Vec<Vec<f64>>,
}

impl GradientTape {
    /// The tape of `scene`'s distance at `time` with `params`, and of its partials in the
    /// point's coordinates and in the params whose indices are `free`.
    pub fn new(scene: &Scene, time: f64, params: &[f64], free: &[u32]) -> Result<GradientTape, Unexpressible> {
        let mut e = scene_expr_of(scene, time, params, free)?;
        let mut wrt: Vec<_> = (0..3).map(|a| e.exprs.point(a)).collect();
        wrt.extend(free.iter().map(|&i| e.exprs.param(i)));
        let partials = gradient(&mut e.exprs, e.distance, &wrt);
        let mut roots = vec![e.distance];
        roots.extend(partials);
        Ok(GradientTape { tape: ExprTape::new_many(&e.exprs, &roots, time, params), params: free.len() })
    }

    /// The number of values of the program.
    pub fn len(&self) -> usize {
        self.tape.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tape.is_empty()
    }

    /// The distance and partials at `points`, over the cores.
    pub fn eval(&self, points: &[[f64; 3]]) -> Gradients {
        let outputs = self.tape.outputs();
        let chunk = (EXPR_LANES * 16).max(points.len().div_ceil(rayon::current_num_threads() * 4).next_multiple_of(EXPR_LANES));
        let parts: Vec<Vec<Vec<f64>>> = points
            .par_chunks(chunk)
            .map_init(ExprScratch::default, |scratch, pts| {
                let mut out = vec![Vec::new(); outputs];
                self.tape.eval_many(scratch, pts, &mut out);
                out
            })
            .collect();
        let mut columns: Vec<Vec<f64>> = (0..outputs).map(|_| Vec::with_capacity(points.len())).collect();
        for part in parts {
            for (c, p) in columns.iter_mut().zip(part) {
                c.extend(p);
            }
        }
        let mut columns = columns.into_iter();
        let distance = columns.next().unwrap_or_default();
        let point = [(); 3].map(|()| columns.next().unwrap_or_default());
        let params: Vec<Vec<f64>> = columns.collect();
        debug_assert_eq!(params.len(), self.params);
        Gradients { distance, point, params }
    }
}
