//! How the renderers take a surface's normal, the same way on every backend: the exact
//! gradient of the scene's distance, from the scene as one expression of the point with `time`
//! and every param left as inputs (`as_expr::scene_expr_symbolic`) and its partials in the
//! point written by `derive`, so that one program serves every frame and every host; or, for a
//! scene that has no such expression or whose gradient is too big to be worth it, central
//! differences on a tetrahedron of four evaluations (`SDFC_NORMAL_STEP` apart).
//!
//! Invariant: a [`SceneGradient`]'s `distance` is the scene expression's (the tree evaluator's
//! distance with culled unions' grids off, the contract's value) and `gradient` its partials in
//! `x`, `y`, `z` by `derive`'s rules, with `noise` and `worley` differenced over
//! [`NORMAL_NOISE_STEP`]; [`Normals::of`] depends on the scene alone (and which of its nodes
//! the analysis found reachable).

use crate::as_expr::scene_expr_symbolic;
use crate::derive::gradient_with_noise_step;
use crate::expr::{ExprId, Exprs};
use crate::{NodeKind, Scene};

/// The most values (operations and leaves) of a scene's distance and gradient together for
/// which normals are analytic. The gradient is evaluated once per hit, where central
/// differences cost four distances; past this size the program is also slower to build and,
/// in WGSL, to compile, than the four evaluations are to run.
pub const GRADIENT_VALUES: usize = 16_384;

/// The step over which `noise` and `worley` are differenced in the renderers' gradients
/// (2⁻¹⁰). The WGSL program runs in f32, whose rounding of an argument near 100 is 8·10⁻⁶:
/// this step is far above it, and the error it leaves (of order step² times the third
/// derivative) is below what a normal shows.
pub const NORMAL_NOISE_STEP: f64 = 1.0 / 1024.0;

/// The scene's distance and its exact gradient in the point, as expressions of the point,
/// `time` and the params.
#[derive(Clone, Debug)]
pub struct SceneGradient {
    pub exprs: Exprs,
    pub distance: ExprId,
    /// ∂d/∂x, ∂d/∂y, ∂d/∂z.
    pub gradient: [ExprId; 3],
}

/// How a scene's normals are taken.
#[derive(Clone, Debug)]
pub enum Normals {
    /// From the exact gradient.
    Analytic(SceneGradient),
    /// By central differences on a tetrahedron, and why.
    Differences(String),
}

impl Normals {
    /// The normals of `scene`: analytic where the scene has an expression that takes run-time
    /// inputs and its gradient is at most [`GRADIENT_VALUES`] values. `reachable` is the
    /// analysis's, one flag per node.
    pub fn of(scene: &Scene, reachable: &[bool]) -> Normals {
        let reached = |f: &dyn Fn(&NodeKind) -> bool| scene.nodes.iter().zip(reachable).any(|(n, &r)| r && f(&n.kind));
        // A culled union is evaluated through its grid, a cost its expression (every child)
        // would not keep.
        if reached(&|k| matches!(k, NodeKind::Culled { .. })) {
            return Normals::Differences("the scene has a culled union, which is evaluated through its grid".into());
        }
        let mut e = match scene_expr_symbolic(scene, GRADIENT_VALUES) {
            Ok(e) => e,
            Err(u) => return Normals::Differences(format!("{} has no formula of the point and the inputs", u.what)),
        };
        let wrt = [0, 1, 2].map(|a| e.exprs.point(a));
        let partials = gradient_with_noise_step(&mut e.exprs, e.distance, &wrt, NORMAL_NOISE_STEP);
        let gradient = [partials[0], partials[1], partials[2]];
        let values = e.exprs.post_order(&[e.distance, gradient[0], gradient[1], gradient[2]], |_| true).len();
        if values > GRADIENT_VALUES {
            return Normals::Differences(format!(
                "its distance and gradient are {values} values, over the {GRADIENT_VALUES} of analytic normals"
            ));
        }
        Normals::Analytic(SceneGradient { exprs: e.exprs, distance: e.distance, gradient })
    }

    pub fn is_analytic(&self) -> bool {
        matches!(self, Normals::Analytic(_))
    }

    /// `"analytic"` or `"differences"`, as the manifest and `--stats` name the method.
    pub fn method(&self) -> &'static str {
        match self {
            Normals::Analytic(_) => "analytic",
            Normals::Differences(_) => "differences",
        }
    }
}
