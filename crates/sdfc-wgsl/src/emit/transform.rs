//! Transforms printed as WGSL: the point the child is evaluated at, the factor its distance is
//! multiplied by, and the term added after (elongation), as `eval.rs` computes them.
//!
//! Invariant: each of the three is one WGSL expression of `p` and the scene's values, and adds
//! no statement to the body it is placed in. Every warp calls its registry's helper functions
//! (`sdfc_warp_<name>`, [`sdfc_ir::warp`]), which declare their names in their own scope, so
//! that any number of transforms can share one body (the members of a block, a leaf inlined
//! into its parent) without their names meeting.

use super::expr::{Body, Helper, Helpers};
use sdfc_ir::builtins::{ArgTy, ParamSpec};
use sdfc_ir::*;

/// `(point expression, distance factor, correction term)` of a transform, with `p` the input.
pub(crate) fn transform_code(t: &Transform, b: &mut Body, used: &mut Helpers) -> (String, String, String) {
    let one = "1.0".to_string();
    let none = String::new();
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
        Transform::Warp(w) => {
            let def = w.def();
            used.insert(Helper::Warp(w.kind));
            let args = scalar_args(def.params, &w.args, b, used);
            let rest = def.rest_helper().map_or(String::new(), |h| format!(" + {h}(p{args})"));
            (format!("{}(p{args})", def.helper()), one, rest)
        }
        Transform::Rigid { rotation, translation } => {
            let c: Vec<String> = rotation.iter().map(|e| b.expr(*e, used)).collect();
            let t = b.v3(translation, used);
            let identity = (0..9).all(|i| c[i] == if i % 4 == 0 { "1.0" } else { "0.0" });
            let shifted = if t == "vec3<f32>(0.0)" { "p".to_string() } else { format!("(p - {t})") };
            if identity { (shifted, one, none) } else { (format!("{} * {shifted}", mat3(&c)), one, none) }
        }
    }
}

/// `, a, b, …`: a built-in's scalars as its WGSL helper takes them after the point, grouped by
/// its parameters (numbers `f32`, vectors `vec3<f32>` or `vec2<f32>`).
pub(crate) fn scalar_args(params: &[ParamSpec], args: &[ExprId], b: &mut Body, used: &mut Helpers) -> String {
    let mut out = String::new();
    let mut at = 0;
    for p in params {
        let text = match p.ty {
            ArgTy::Vec3 => b.v3(&[args[at], args[at + 1], args[at + 2]], used),
            ArgTy::Vec2 => format!("vec2<f32>({}, {})", b.expr(args[at], used), b.expr(args[at + 1], used)),
            ArgTy::Int => format!("{}", b.scene.exprs.as_const(args[at]).unwrap_or(0.0) as i32),
            _ => b.expr(args[at], used),
        };
        at += sdfc_ir::prim::scalar_width(p.ty);
        out.push_str(", ");
        out.push_str(&text);
    }
    out
}

/// A `mat3x3<f32>` whose columns are the rows of a row-major `R` (so it is `transpose(R)`).
fn mat3(c: &[String]) -> String {
    format!(
        "mat3x3<f32>(vec3<f32>({}, {}, {}), vec3<f32>({}, {}, {}), vec3<f32>({}, {}, {}))",
        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8]
    )
}
