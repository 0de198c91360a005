//! Transforms printed as WGSL: the point the child is evaluated at, the factor its distance is
//! multiplied by, and the term added after (elongation), as `eval.rs` computes them.
//!
//! Invariant: each of the three is one WGSL expression of `p` and the scene's values, and adds
//! no statement to the body it is placed in. A transform that needs names of its own (twist,
//! bend, polar repetition, elongation) calls a helper function ([`WarpHelper`]) that declares
//! them in its own scope, so that any number of transforms can share one body (the members of
//! a block, a leaf inlined into its parent) without their names meeting.

use super::expr::{Body, Helper, Helpers};
use sdfc_ir::*;

/// `(point expression, distance factor, correction term)` of a transform, with `p` the input.
pub(crate) fn transform_code(t: &Transform, b: &mut Body, used: &mut Helpers) -> (String, String, String) {
    let one = "1.0".to_string();
    let none = String::new();
    let axes = ["x", "y", "z"];
    match t {
        Transform::Translate(v) => (format!("p - {}", b.v3(v, used)), one, none),
        Transform::Rotate(m) => {
            let c: Vec<String> = m.iter().map(|e| b.expr(*e, used)).collect();
            // WGSL matrices are column-major: this mat3x3 has the rows of R as columns, so it is
            // transpose(R), which is what the child is evaluated at.
            (format!("{} * p", mat3(&c)), one, none)
        }
        Transform::Scale(s) => {
            let s = b.expr(*s, used);
            (format!("p / {s}"), s, none)
        }
        Transform::ScaleVec(v) => {
            let s = b.v3(v, used);
            (format!("p / {s}"), format!("min({s}.x, min({s}.y, {s}.z))"), none)
        }
        Transform::Mirror(m) => {
            let c: Vec<String> = (0..3).map(|i| if m[i] { format!("abs(p.{})", axes[i]) } else { format!("p.{}", axes[i]) }).collect();
            (format!("vec3<f32>({}, {}, {})", c[0], c[1], c[2]), one, none)
        }
        // An axis whose spacing is ≤ 0 at run time is not repeated (contract §7): `select`.
        Transform::Repeat(spacing) => {
            let c: Vec<String> = (0..3)
                .map(|i| {
                    let a = axes[i];
                    match spacing[i] {
                        Some(s) => {
                            let s = b.expr(s, used);
                            if is_positive_literal(&s) {
                                format!("p.{a} - {s} * round(p.{a} / {s})")
                            } else {
                                format!("select(p.{a}, p.{a} - {s} * round(p.{a} / {s}), {s} > 0.0)")
                            }
                        }
                        None => format!("p.{a}"),
                    }
                })
                .collect();
            (format!("vec3<f32>({}, {}, {})", c[0], c[1], c[2]), one, none)
        }
        Transform::RepeatCount { spacing, count } => {
            let c: Vec<String> = (0..3)
                .map(|i| {
                    let a = axes[i];
                    match spacing[i] {
                        Some(s) => {
                            let s = b.expr(s, used);
                            let n = b.expr(count[i], used);
                            let q = format!(
                                "p.{a} - {s} * (clamp(round(p.{a} / {s} + ({n} - 1.0) * 0.5), 0.0, {n} - 1.0) - ({n} - 1.0) * 0.5)"
                            );
                            if is_positive_literal(&s) { q } else { format!("select(p.{a}, {q}, {s} > 0.0)") }
                        }
                        None => format!("p.{a}"),
                    }
                })
                .collect();
            (format!("vec3<f32>({}, {}, {})", c[0], c[1], c[2]), one, none)
        }
        Transform::RepeatPolar(n) => {
            let n = b.expr(*n, used);
            used.insert(Helper::Warp(WarpHelper::RepeatPolar));
            (format!("{}(p, {n})", WarpHelper::RepeatPolar.name()), one, none)
        }
        Transform::Twist(k) => {
            let k = b.expr(*k, used);
            used.insert(Helper::Warp(WarpHelper::Twist));
            (format!("{}(p, {k})", WarpHelper::Twist.name()), one, none)
        }
        Transform::Revolve(o) => {
            let o = b.expr(*o, used);
            (format!("vec3<f32>(length(p.xz) - {o}, p.y, 0.0)"), one, none)
        }
        Transform::Bend(k) => {
            let k = b.expr(*k, used);
            used.insert(Helper::Warp(WarpHelper::Bend));
            (format!("{}(p, {k})", WarpHelper::Bend.name()), one, none)
        }
        Transform::Rigid { rotation, translation } => {
            let c: Vec<String> = rotation.iter().map(|e| b.expr(*e, used)).collect();
            let t = b.v3(translation, used);
            let identity = (0..9).all(|i| c[i] == if i % 4 == 0 { "1.0" } else { "0.0" });
            let shifted = if t == "vec3<f32>(0.0)" { "p".to_string() } else { format!("(p - {t})") };
            if identity { (shifted, one, none) } else { (format!("{} * {shifted}", mat3(&c)), one, none) }
        }
        Transform::Elongate(v) => {
            let v = b.v3(v, used);
            used.insert(Helper::Warp(WarpHelper::ElongatePoint));
            used.insert(Helper::Warp(WarpHelper::ElongateRest));
            (format!("{}(p, {v})", WarpHelper::ElongatePoint.name()), one, format!(" + {}(p, {v})", WarpHelper::ElongateRest.name()))
        }
    }
}

/// The helper functions of the transforms that need names of their own: each takes the point
/// (and the transform's values) and returns the point the child is evaluated at (or, for
/// elongation's rest, the term added to the distance).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) enum WarpHelper {
    Twist,
    Bend,
    RepeatPolar,
    ElongatePoint,
    ElongateRest,
}

impl WarpHelper {
    pub(crate) const ALL: [WarpHelper; 5] =
        [WarpHelper::Twist, WarpHelper::Bend, WarpHelper::RepeatPolar, WarpHelper::ElongatePoint, WarpHelper::ElongateRest];

    pub(crate) fn name(self) -> &'static str {
        match self {
            WarpHelper::Twist => "sdfc_warp_twist",
            WarpHelper::Bend => "sdfc_warp_bend",
            WarpHelper::RepeatPolar => "sdfc_warp_repeat_polar",
            WarpHelper::ElongatePoint => "sdfc_warp_elongate",
            WarpHelper::ElongateRest => "sdfc_warp_elongate_rest",
        }
    }

    pub(crate) fn wgsl(self) -> &'static str {
        match self {
            WarpHelper::Twist => {
                "fn sdfc_warp_twist(p: vec3<f32>, k: f32) -> vec3<f32> {\n    let th = radians(k * p.y);\n    let c = cos(th);\n    let s = sin(th);\n    return vec3<f32>(c * p.x - s * p.z, p.y, s * p.x + c * p.z);\n}\n"
            }
            WarpHelper::Bend => {
                "fn sdfc_warp_bend(p: vec3<f32>, k: f32) -> vec3<f32> {\n    let th = radians(k * p.x);\n    let c = cos(th);\n    let s = sin(th);\n    return vec3<f32>(c * p.x - s * p.y, s * p.x + c * p.y, p.z);\n}\n"
            }
            WarpHelper::RepeatPolar => {
                "fn sdfc_warp_repeat_polar(p: vec3<f32>, n: f32) -> vec3<f32> {\n    let sector = 6.2831853 / n;\n    let a0 = atan2(p.z, p.x);\n    let a = a0 - sector * round(a0 / sector);\n    let r = length(p.xz);\n    return vec3<f32>(r * cos(a), p.y, r * sin(a));\n}\n"
            }
            WarpHelper::ElongatePoint => {
                "fn sdfc_warp_elongate(p: vec3<f32>, h: vec3<f32>) -> vec3<f32> {\n    return sign(p) * max(abs(p) - h * 0.5, vec3<f32>(0.0));\n}\n"
            }
            WarpHelper::ElongateRest => {
                "fn sdfc_warp_elongate_rest(p: vec3<f32>, h: vec3<f32>) -> f32 {\n    let w = abs(p) - h * 0.5;\n    return min(max(w.x, max(w.y, w.z)), 0.0);\n}\n"
            }
        }
    }
}

/// A `mat3x3<f32>` whose columns are the rows of a row-major `R` (so it is `transpose(R)`).
fn mat3(c: &[String]) -> String {
    format!(
        "mat3x3<f32>(vec3<f32>({}, {}, {}), vec3<f32>({}, {}, {}), vec3<f32>({}, {}, {}))",
        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8]
    )
}

/// A printed constant greater than zero (`lit` parenthesizes negative ones).
fn is_positive_literal(s: &str) -> bool {
    s.parse::<f32>().is_ok_and(|v| v > 0.0)
}
