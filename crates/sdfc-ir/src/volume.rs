//! Volumes (book: Volumes): participating media, defined once. The medium at a point, the
//! Henyey–Greenstein phase, the sample positions along a ray and the constants of the march are
//! here in f64 (the CPU backend calls these) and in WGSL ([`MARCH_WGSL`], for every tracer and
//! the library), so that both back ends march the same samples with the same weights.
//!
//! The march (per camera ray, through the union of the volumes' boxes, clipped to the first
//! surface): samples at the midpoints of segments of length `step` that start at
//! `t0 + (j - 1) · step` for the pixel's jitter `j ∈ [0, 1)` (so the first segment is `j · step`
//! long and the lengths add up to `t1 - t0` exactly), Beer–Lambert transmittance
//! `T ← T · exp(-σt · dt)` and the energy-conserving in-scattering `L ← L + T · S · (1 - e^(-σt dt)) / σt`
//! of the source `S = σs · albedo · (Σ lights + ambient) + emission`, stopping once `T < 10⁻³`.
//! Each light is taken with its soft shadow from surfaces and its transmittance `T` through the
//! volumes ([`LIGHT_STEPS`] samples), weighted by [`scatter_weight`] (single scattering plus two
//! octaves of multiple scattering, which keep thick clouds from going black inside); the ambient
//! is the sky's light from straight up, [`AMBIENT`] of it, weighted by [`ambient_weight`] of its
//! transmittance and under the surfaces' shadow.

use crate::expr::V3;
use crate::expr::{EvalEnv, ExprId, Exprs};
use sdfc_syntax::Span;

/// At most this many samples per camera ray: a longer path takes longer steps.
pub const MAX_STEPS: u32 = 256;
/// Samples of the transmittance towards a light.
pub const LIGHT_STEPS: u32 = 6;
/// The march stops when the transmittance falls below this.
pub const MIN_TRANSMITTANCE: f64 = 1e-3;
/// The anisotropy is taken into `[-G_LIMIT, G_LIMIT]` (the phase function's peak stays finite).
pub const G_LIMIT: f64 = 0.95;
/// The sky's light reaches a sample unless a surface above it, up to this far over the
/// volumes' box, shadows it (softly, with this `k` of the soft shadow).
pub const SKY_MARGIN: f64 = 0.5;
pub const SKY_SOFTNESS: f64 = 4.0;
/// Volumes per scene.
pub const MAX_VOLUMES: usize = 8;
/// The share of the sky's ambient light a medium scatters (as surfaces take 0.35 of it), times
/// the transmittance straight up and the soft shadow of the surfaces above.
pub const AMBIENT: f64 = 0.35;

/// One `volume { … }`: fields are expressions of the point `p` (the scene's coordinates),
/// `time` and params, already taken into their domains.
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    /// The density, `max(expr, 0)`.
    pub density: ExprId,
    /// σa and σs per unit density, per unit length.
    pub absorption: ExprId,
    pub scattering: ExprId,
    /// The scattering colour, linear.
    pub albedo: V3,
    /// Emitted radiance per unit density and length (the colour times `emission_strength`).
    pub emission: V3,
    /// The Henyey–Greenstein asymmetry `g`.
    pub anisotropy: ExprId,
    /// A shape whose inside the medium fills (its `shape:`), a node outside the scene's root
    /// DAG that the optimizer keeps and renumbers with the rest.
    pub shape: Option<crate::ids::NodeId>,
    /// The box the medium fills: centre and half size.
    pub center: [f64; 3],
    pub half: [f64; 3],
    /// The width over which the density fades to 0 at the box's faces.
    pub falloff: f64,
    /// The distance between samples along a ray.
    pub step: f64,
    pub span: Span,
}

/// The medium at one point: the volumes' coefficients added, colours weighted by scattering.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MediumAt {
    pub sigma_a: f64,
    pub sigma_s: f64,
    pub albedo: [f64; 3],
    pub emission: [f64; 3],
    pub g: f64,
}

impl MediumAt {
    pub fn extinction(&self) -> f64 {
        self.sigma_a + self.sigma_s
    }
}

/// The fade at the box's faces: `s · s · (3 - 2s)` of `s = clamp(m / falloff, 0, 1)`, `m` the
/// distance from `p` to the nearest face inside the box (1 inside without falloff, 0 outside).
pub fn box_fade(p: [f64; 3], center: [f64; 3], half: [f64; 3], falloff: f64) -> f64 {
    let m = (0..3).map(|i| half[i] - (p[i] - center[i]).abs()).fold(f64::INFINITY, f64::min);
    if m < 0.0 {
        return 0.0;
    }
    if falloff <= 0.0 {
        return 1.0;
    }
    let s = (m / falloff).clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// The fade at a shape's boundary, from its distance `d`: `s² (3 − 2s)` of
/// `s = clamp(−d / falloff, 0, 1)`, or 1 inside and 0 outside without a falloff.
pub fn shape_fade(d: f64, falloff: f64) -> f64 {
    if falloff <= 0.0 {
        return if d <= 0.0 { 1.0 } else { 0.0 };
    }
    let s = (-d / falloff).clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// The medium of `volumes` at `p`; `shape` gives the distance of a volume's shape node.
pub fn medium_at(
    volumes: &[Volume],
    exprs: &Exprs,
    p: [f64; 3],
    time: f64,
    params: &[f64],
    shape: &dyn Fn(crate::ids::NodeId, [f64; 3]) -> f64,
) -> MediumAt {
    let env = EvalEnv { point: p, time, params };
    let mut m = MediumAt::default();
    let mut weighted = [0.0; 3];
    let mut g = 0.0;
    for v in volumes {
        // With a shape, the falloff is at the shape's boundary and the box cuts hard.
        let mut fade = box_fade(p, v.center, v.half, if v.shape.is_some() { 0.0 } else { v.falloff });
        if fade <= 0.0 {
            continue;
        }
        if let Some(s) = v.shape {
            fade *= shape_fade(shape(s, p), v.falloff);
            if fade <= 0.0 {
                continue;
            }
        }
        let rho = exprs.eval(v.density, &env).max(0.0) * fade;
        if rho <= 0.0 {
            continue;
        }
        let s = rho * exprs.eval(v.scattering, &env);
        m.sigma_a += rho * exprs.eval(v.absorption, &env);
        m.sigma_s += s;
        for c in 0..3 {
            weighted[c] += s * exprs.eval(v.albedo[c], &env);
            m.emission[c] += rho * exprs.eval(v.emission[c], &env);
        }
        g += s * exprs.eval(v.anisotropy, &env);
    }
    if m.sigma_s > 0.0 {
        m.albedo = weighted.map(|w| w / m.sigma_s);
        m.g = g / m.sigma_s;
    }
    m
}

/// The Henyey–Greenstein phase function: `(1 - g²) / (4π (1 + g² - 2g·c)^1.5)`, `c` the cosine
/// between the light's direction (towards the light) and the ray's (away from the eye).
pub fn phase(g: f64, c: f64) -> f64 {
    let d = 1.0 + g * g - 2.0 * g * c;
    (1.0 - g * g) / (4.0 * std::f64::consts::PI * d.max(1e-6).powf(1.5))
}

/// The weight of a light seen through transmittance `tr` at phase cosine `c`: single scattering
/// `4π · T · phase(g, c)` and two octaves of multiple scattering (Wrenninge's approximation:
/// each octave half as strong, seeing the medium half as thick, half as anisotropic), normalised
/// so that a thin isotropic medium takes what a white surface facing the light does:
/// `4π (T p(g) + ½ T^½ p(g/2) + ¼ T^¼ p(g/4)) / 1.75`.
pub fn scatter_weight(tr: f64, g: f64, c: f64) -> f64 {
    let (t2, t4) = (tr.sqrt(), tr.sqrt().sqrt());
    4.0 * std::f64::consts::PI * (tr * phase(g, c) + 0.5 * t2 * phase(0.5 * g, c) + 0.25 * t4 * phase(0.25 * g, c)) / 1.75
}

/// The same octaves for the isotropic sky light: `(T + ½ T^½ + ¼ T^¼) / 1.75`.
pub fn ambient_weight(tr: f64) -> f64 {
    (tr + 0.5 * tr.sqrt() + 0.25 * tr.sqrt().sqrt()) / 1.75
}

/// Where a ray is inside the box `min..max`: `t0..t1` with `t0 ≥ 0`, or `None`.
pub fn ray_box(ro: [f64; 3], rd: [f64; 3], min: [f64; 3], max: [f64; 3]) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for i in 0..3 {
        let inv = 1.0 / rd[i];
        let (a, b) = ((min[i] - ro[i]) * inv, (max[i] - ro[i]) * inv);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 <= t1).then_some((t0, t1))
}

/// The box holding every volume, and the smallest step.
pub fn union_box(volumes: &[Volume]) -> Option<([f64; 3], [f64; 3], f64)> {
    let first = volumes.first()?;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut step = first.step;
    for v in volumes {
        for i in 0..3 {
            lo[i] = lo[i].min(v.center[i] - v.half[i]);
            hi[i] = hi[i].max(v.center[i] + v.half[i]);
        }
        step = step.min(v.step);
    }
    Some((lo, hi, step))
}

/// The pixel's jitter of the first sample, in `[0, 1)`: the integer hash of `(x, y, sample)`.
pub fn jitter(x: u32, y: u32, sample: u32) -> f64 {
    (crate::noise::hash3(x as i32, y as i32, sample as i32 ^ 0x5bd1) >> 8) as f64 / 16_777_216.0
}

/// The step along `t0..t1`: `step`, or longer when [`MAX_STEPS`] samples would not reach `t1`.
pub fn ray_step(t0: f64, t1: f64, step: f64) -> f64 {
    step.max((t1 - t0) / MAX_STEPS as f64)
}

/// Sample `k` (from 0 to [`MAX_STEPS`]) of the segments: its midpoint and length (0 for the
/// first when the jitter is 0), or `None` past `t1`.
pub fn segment(t0: f64, t1: f64, dt: f64, jitter: f64, k: u32) -> Option<(f64, f64)> {
    let a = if k == 0 { t0 } else { t0 + (jitter + (k - 1) as f64) * dt };
    let b = (t0 + (jitter + k as f64) * dt).min(t1);
    (a < t1).then(|| (0.5 * (a + b), (b - a).max(0.0)))
}

/// The march in WGSL (`sdfc_volume_march`, `sdfc_volume_transmittance`, `sdfc_phase`), over the
/// emitted `sdfc_medium` and `sdfc_volume_lights`, the same steps as the f64 functions above.
pub const MARCH_WGSL: &str = include_str!("volume.wgsl");
