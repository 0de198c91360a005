//! The camera (contract §8). Its fields are expressions: constants fold at compile time, and a
//! camera that reads `time` or a `param` moves without recompiling, since every tracer takes the
//! camera of the instant it draws ([`View`]) from a uniform, computed here in f64.

use crate::expr::V3;
use crate::expr::{EvalEnv, ExprId, Exprs};
use glam::DVec3;

/// The scene's camera, as written: position, target and up may depend on `time` and params.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub position: V3,
    pub target: V3,
    pub up: V3,
    /// Vertical field of view, degrees.
    pub fov: ExprId,
    /// Depth of field and projection: constants.
    pub lens: Lens,
}

/// A camera's lens (compile-time constants): depth of field from a thin lens, and the choice of
/// an orthographic projection.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lens {
    /// The lens's radius in scene units; 0 is a pinhole (everything sharp).
    pub aperture: f64,
    /// Distance along the view direction to the plane in focus; `None`: the target's.
    pub focus: Option<f64>,
    /// The height of the view in scene units for an orthographic camera; 0 is a perspective one.
    pub ortho: f64,
}

/// The narrowest and widest field of view; a run-time fov is clamped into them, a constant one
/// outside them is an error.
pub const FOV_MIN: f64 = 0.01;
pub const FOV_MAX: f64 = 179.0;

impl Camera {
    /// A camera that does not move.
    pub fn constant(ex: &mut Exprs, v: &View) -> Camera {
        let mut v3 = |a: [f64; 3]| a.map(|x| ex.constant(x));
        let (position, target, up) = (v3(v.position), v3(v.target), v3(v.up));
        Camera { position, target, up, fov: ex.constant(v.fov), lens: v.lens }
    }

    /// Whether the camera depends on `time` or a param.
    pub fn moves(&self, ex: &Exprs) -> bool {
        self.exprs().any(|e| ex.as_const(e).is_none())
    }

    fn exprs(&self) -> impl Iterator<Item = ExprId> + '_ {
        self.position.iter().chain(&self.target).chain(&self.up).copied().chain(std::iter::once(self.fov))
    }

    /// The camera at `time` with these param values.
    pub fn at(&self, ex: &Exprs, time: f64, params: &[f64]) -> View {
        let env = EvalEnv { point: [0.0; 3], time, params };
        let v3 = |a: &V3| a.map(|e| ex.eval(e, &env));
        View {
            position: v3(&self.position),
            target: v3(&self.target),
            up: v3(&self.up),
            fov: ex.eval(self.fov, &env).clamp(FOV_MIN, FOV_MAX),
            lens: self.lens,
        }
    }
}

/// The camera at one instant, in f64.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    pub position: [f64; 3],
    pub target: [f64; 3],
    pub up: [f64; 3],
    /// Vertical field of view, degrees.
    pub fov: f64,
    pub lens: Lens,
}

impl Default for View {
    /// The contract's default camera.
    fn default() -> Self {
        View { position: [0.0, 2.0, 6.0], target: [0.0; 3], up: [0.0, 1.0, 0.0], fov: 45.0, lens: Lens::default() }
    }
}

impl View {
    /// Whether position, target and up fail to define a view (target at the position, or up
    /// along the view direction).
    pub fn is_degenerate(&self) -> bool {
        let f = DVec3::from(self.target) - DVec3::from(self.position);
        let u = DVec3::from(self.up);
        let c = f.cross(u);
        !(f.length() >= 1e-9 && c.length() >= 1e-9 * f.length() * u.length().max(1e-300))
    }

    /// `forward`, `right` and `up'` of contract §8.
    pub fn basis(&self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let forward = normalize(DVec3::from(self.target) - DVec3::from(self.position));
        let right = normalize(forward.cross(DVec3::from(self.up)));
        (forward.to_array(), right.to_array(), right.cross(forward).to_array())
    }

    /// The distance to the plane in focus: the lens's, or the target's.
    pub fn focus_distance(&self) -> f64 {
        self.lens.focus.unwrap_or_else(|| (DVec3::from(self.target) - DVec3::from(self.position)).length())
    }

    pub fn tan_half_fov(&self) -> f64 {
        (self.fov.to_radians() / 2.0).tan()
    }
}

/// `a / |a|`, dividing each component as the WGSL's `normalize` is specified (glam's multiplies
/// by the reciprocal, which rounds differently).
fn normalize(a: DVec3) -> DVec3 {
    a / a.length()
}
