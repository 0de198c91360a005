//! Transforms printed as WGSL: the point the child is evaluated at, the factor its distance is
//! multiplied by, and the term added after (elongation), as `eval.rs` computes them.

use super::expr::{Body, Helpers};
use sdfc_ir::*;
use std::fmt::Write as _;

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
            let _ = writeln!(b.lets, "    let s = {s};");
            ("p / s".into(), "min(s.x, min(s.y, s.z))".into(), none)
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
                            let q = format!("p.{a} - {s} * (clamp(round(p.{a} / {s} + ({n} - 1.0) * 0.5), 0.0, {n} - 1.0) - ({n} - 1.0) * 0.5)");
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
            let _ = writeln!(b.lets, "    let sector = 6.2831853 / {n};");
            let _ = writeln!(b.lets, "    let a0 = atan2(p.z, p.x);");
            let _ = writeln!(b.lets, "    let a = a0 - sector * round(a0 / sector);");
            let _ = writeln!(b.lets, "    let r = length(p.xz);");
            ("vec3<f32>(r * cos(a), p.y, r * sin(a))".into(), one, none)
        }
        Transform::Twist(k) => {
            let k = b.expr(*k, used);
            let _ = writeln!(b.lets, "    let th = radians({k} * p.y);");
            let _ = writeln!(b.lets, "    let c = cos(th);\n    let s = sin(th);");
            ("vec3<f32>(c * p.x - s * p.z, p.y, s * p.x + c * p.z)".into(), one, none)
        }
        Transform::Revolve(o) => {
            let o = b.expr(*o, used);
            (format!("vec3<f32>(length(p.xz) - {o}, p.y, 0.0)"), one, none)
        }
        Transform::Bend(k) => {
            let k = b.expr(*k, used);
            let _ = writeln!(b.lets, "    let th = radians({k} * p.x);");
            let _ = writeln!(b.lets, "    let c = cos(th);\n    let s = sin(th);");
            ("vec3<f32>(c * p.x - s * p.y, s * p.x + c * p.y, p.z)".into(), one, none)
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
            let _ = writeln!(b.lets, "    let w = abs(p) - {v} * 0.5;");
            ("sign(p) * max(w, vec3<f32>(0.0))".into(), one, " + min(max(w.x, max(w.y, w.z)), 0.0)".into())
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
