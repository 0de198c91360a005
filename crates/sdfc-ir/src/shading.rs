//! Lights and materials (contract §8, and the book's reference for what varies). Their fields are
//! expressions: constants fold at compile time; a light may read `time` and params, a material
//! also the point `p` (in the coordinates of the shape it was given to), so that a floor can be
//! a checkerboard without geometry. The elaborator takes run-time values into their domains
//! (`max(x, 0)`, `clamp(x, 0, 1)`) inside the expressions, so every back end computes the same
//! defined value; [`Light::at`] and [`Material::at`] evaluate them in f64.

use crate::expr::V3;
use crate::expr::{EvalEnv, ExprId, Exprs};

#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// Pointing from the surface towards the light (not normalized).
    Directional(V3),
    Point(V3),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Linear RGB, at least 0.
    pub color: V3,
    /// At least 0.
    pub intensity: ExprId,
    /// Soft-shadow sharpness k; 0 turns shadows off. Compile-time: it decides the shader's code.
    pub shadow: f64,
}

/// A light at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightAt {
    pub directional: bool,
    /// The unit direction towards a directional light, or a point light's position.
    pub vector: [f64; 3],
    /// Colour times intensity; zero for a directional light whose direction is zero.
    pub radiance: [f64; 3],
    pub shadow: f64,
}

/// Default light (contract §8): a white directional light from `[-0.5, 1, 0.3]`.
pub const DEFAULT_LIGHT_DIRECTION: [f64; 3] = [-0.5, 1.0, 0.3];
pub const DEFAULT_SHADOW: f64 = 16.0;

impl Light {
    pub fn default_light(ex: &mut Exprs) -> Light {
        Light {
            kind: LightKind::Directional(DEFAULT_LIGHT_DIRECTION.map(|x| ex.constant(x))),
            color: [ex.constant(1.0); 3],
            intensity: ex.constant(1.0),
            shadow: DEFAULT_SHADOW,
        }
    }

    pub fn at(&self, ex: &Exprs, time: f64, params: &[f64]) -> LightAt {
        let env = EvalEnv { point: [0.0; 3], time, params };
        let v3 = |a: &V3| a.map(|e| ex.eval(e, &env));
        let intensity = ex.eval(self.intensity, &env);
        let mut radiance = v3(&self.color).map(|c| c * intensity);
        let (directional, vector) = match &self.kind {
            LightKind::Directional(d) => {
                let d = v3(d);
                let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                if !(l > DIRECTION_MIN) {
                    radiance = [0.0; 3];
                }
                (true, d.map(|x| x / l.max(DIRECTION_MIN)))
            }
            LightKind::Point(p) => (false, v3(p)),
        };
        LightAt { directional, vector, radiance, shadow: self.shadow }
    }

    /// Whether the light depends on `time` or a param.
    pub fn moves(&self, ex: &Exprs) -> bool {
        let v = match &self.kind {
            LightKind::Directional(v) | LightKind::Point(v) => v,
        };
        v.iter().chain(&self.color).chain(std::iter::once(&self.intensity)).any(|e| ex.as_const(*e).is_none())
    }
}

/// A run-time direction shorter than this turns its light off (a constant one is an error).
pub const DIRECTION_MIN: f64 = 1e-12;

#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// `None` for anonymous materials made by `.color(c)` and for the default.
    pub name: Option<String>,
    /// Linear RGB, at least 0.
    pub color: V3,
    /// In [0, 1].
    pub roughness: ExprId,
    /// In [0, 1].
    pub metallic: ExprId,
    /// Linear RGB, at least 0.
    pub emission: V3,
}

/// A material at one point and instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialAt {
    /// Linear RGB.
    pub color: [f64; 3],
    pub roughness: f64,
    pub metallic: f64,
    pub emission: [f64; 3],
}

impl Default for MaterialAt {
    /// The contract's default material: `#cccccc`, roughness 0.5, not metallic, no emission.
    fn default() -> Self {
        let c = srgb_to_linear(0xcc as f64 / 255.0);
        MaterialAt { color: [c, c, c], roughness: 0.5, metallic: 0.0, emission: [0.0; 3] }
    }
}

impl Material {
    pub fn constant(ex: &mut Exprs, name: Option<String>, m: &MaterialAt) -> Material {
        let mut v3 = |a: [f64; 3]| a.map(|x| ex.constant(x));
        let (color, emission) = (v3(m.color), v3(m.emission));
        Material { name, color, roughness: ex.constant(m.roughness), metallic: ex.constant(m.metallic), emission }
    }

    /// The material at `point` (in the coordinates of the shape it was given to).
    pub fn at(&self, ex: &Exprs, env: &EvalEnv<'_>) -> MaterialAt {
        let v3 = |a: &V3| a.map(|e| ex.eval(e, env));
        MaterialAt {
            color: v3(&self.color),
            roughness: ex.eval(self.roughness, env),
            metallic: ex.eval(self.metallic, env),
            emission: v3(&self.emission),
        }
    }

    fn exprs(&self) -> impl Iterator<Item = ExprId> + '_ {
        self.color.iter().chain(&self.emission).copied().chain([self.roughness, self.metallic])
    }

    /// The material's values when it varies with nothing.
    pub fn as_constant(&self, ex: &Exprs) -> Option<MaterialAt> {
        if self.exprs().all(|e| ex.as_const(e).is_some()) {
            Some(self.at(ex, &EvalEnv { point: [0.0; 3], time: 0.0, params: &[] }))
        } else {
            None
        }
    }

    /// Whether the material depends on the point `p` (a texture).
    pub fn uses_point(&self, ex: &Exprs) -> bool {
        self.exprs().any(|e| ex.uses_point(e))
    }
}

pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}
