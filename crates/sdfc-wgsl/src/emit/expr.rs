//! Expressions printed as WGSL: constants as f32 literals, run-time subexpressions as `let`s shared
//! within one function, and the helper functions the printed code calls.

use super::Mode;
use sdfc_ir::blend::BlendKind;
use sdfc_ir::expr::{Binary, Expr, ExprId, Ternary, Unary};
use sdfc_ir::prim::PrimKind;
use sdfc_ir::*;
use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;

/// A helper function that emitted code calls; each is written once, before the node functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Helper {
    /// Floored modulo (`%`).
    Mod,
    Prim(PrimKind),
    Blend(BlendKind),
    /// A warp's helper functions ([`sdfc_ir::warp::WarpDef::wgsl`]).
    Warp(sdfc_ir::warp::WarpKind),
    /// The record evaluator of culled unions; its cases are the kinds the scene's grids hold.
    CullPrim,
    /// The integer hash `sdfc_hash3` (`sdfc_ir::noise`).
    Hash,
    /// `sdfc_noise` and `sdfc_worley` (`sdfc_ir::noise`).
    Noise,
    /// `sdfc_mesh_grid`, an imported mesh's sampled field read from the buffer.
    MeshGrid,
}

pub(crate) type Helpers = BTreeSet<Helper>;

pub(crate) const MOD_WGSL: &str = "fn sdfc_mod(a: f32, b: f32) -> f32 {\n    return a - b * floor(a / b);\n}\n";

/// Formats an f64 as a WGSL f32 literal, parenthesized when negative (negative zero included,
/// so that `atan2(-0.0, x)` keeps its sign).
pub fn lit(x: f64) -> String {
    let f = x as f32;
    let f = if f.is_finite() { f } else { f32::MAX.copysign(f) };
    if f == 0.0 {
        return if f.is_sign_negative() { "(-0.0)".to_string() } else { "0.0".to_string() };
    }
    let s = format!("{f:?}");
    if f < 0.0 { format!("({s})") } else { s }
}

pub fn vec3_lit(v: [f64; 3]) -> String {
    format!("vec3<f32>({}, {}, {})", lit(v[0]), lit(v[1]), lit(v[2]))
}

/// WGSL field name of a param in `SdfcInputs`.
pub fn param_field(name: &str) -> String {
    format!("param_{name}")
}

/// Per-function state: `let` statements for run-time subexpressions, shared within the function.
pub(crate) struct Body<'s> {
    pub scene: &'s Scene,
    pub mode: &'s Mode,
    pub lets: String,
    cache: HashMap<ExprId, String>,
    point: String,
}

impl<'s> Body<'s> {
    pub fn new(scene: &'s Scene, mode: &'s Mode, point: &str) -> Self {
        Body { scene, mode, lets: String::new(), cache: HashMap::new(), point: point.to_string() }
    }

    /// `d`, counted as one primitive evaluation in the counting tracer.
    pub fn counted(&self, d: String) -> String {
        if self.mode.count { format!("sdfc_counted({d})") } else { d }
    }

    pub fn expr(&mut self, e: ExprId, used: &mut Helpers) -> String {
        let ex = &self.scene.exprs;
        let text = match ex.get(e) {
            Expr::Const(c) => return lit(c),
            Expr::Time => return "inp.time".into(),
            Expr::Param(i) => return format!("inp.{}", param_field(&self.scene.params[i as usize].name)),
            Expr::Point(i) => return format!("{}.{}", self.point, ["x", "y", "z"][i as usize]),
            _ if self.cache.contains_key(&e) => return self.cache[&e].clone(),
            Expr::Unary(op, a) => {
                let a = self.expr(a, used);
                match op {
                    Unary::Neg => format!("-({a})"),
                    _ => format!("{}({a})", unary_name(op)),
                }
            }
            Expr::Binary(op, a, b) => {
                let (a, b) = (self.expr(a, used), self.expr(b, used));
                match op {
                    Binary::Add => format!("{a} + {b}"),
                    Binary::Sub => format!("{a} - {b}"),
                    Binary::Mul => format!("{a} * {b}"),
                    Binary::Div => format!("{a} / {b}"),
                    Binary::Mod => {
                        used.insert(Helper::Mod);
                        format!("sdfc_mod({a}, {b})")
                    }
                    Binary::Min => format!("min({a}, {b})"),
                    Binary::Max => format!("max({a}, {b})"),
                    Binary::Pow => format!("pow({a}, {b})"),
                    Binary::Atan2 => format!("atan2({a}, {b})"),
                    Binary::Step => format!("step({a}, {b})"),
                }
            }
            Expr::Ternary(op, a, b, c) => {
                let (a, b, c) = (self.expr(a, used), self.expr(b, used), self.expr(c, used));
                let f = match op {
                    Ternary::Clamp => "clamp",
                    Ternary::Mix => "mix",
                    Ternary::Smoothstep => "smoothstep",
                    Ternary::Noise | Ternary::Worley => {
                        used.insert(Helper::Noise);
                        used.insert(Helper::Hash);
                        if op == Ternary::Noise { "sdfc_noise" } else { "sdfc_worley" }
                    }
                };
                if matches!(op, Ternary::Noise | Ternary::Worley) {
                    format!("{f}(vec3<f32>({a}, {b}, {c}))")
                } else {
                    format!("{f}({a}, {b}, {c})")
                }
            }
        };
        let name = format!("e{}", e.0);
        let _ = writeln!(self.lets, "    let {name} = {text};");
        self.cache.insert(e, name.clone());
        name
    }

    pub fn v3(&mut self, v: &[ExprId; 3], used: &mut Helpers) -> String {
        let c: Vec<String> = v.iter().map(|e| self.expr(*e, used)).collect();
        if c[0] == c[1] && c[1] == c[2] { format!("vec3<f32>({})", c[0]) } else { format!("vec3<f32>({}, {}, {})", c[0], c[1], c[2]) }
    }
}

fn unary_name(op: Unary) -> &'static str {
    match op {
        Unary::Neg => "-",
        Unary::Abs => "abs",
        Unary::Sign => "sign",
        Unary::Floor => "floor",
        Unary::Ceil => "ceil",
        Unary::Fract => "fract",
        Unary::Sqrt => "sqrt",
        Unary::Exp => "exp",
        Unary::Log => "log",
        Unary::Sin => "sin",
        Unary::Cos => "cos",
        Unary::Tan => "tan",
        Unary::Asin => "asin",
        Unary::Acos => "acos",
        Unary::Atan => "atan",
        Unary::Radians => "radians",
        Unary::Degrees => "degrees",
        Unary::Round => "round",
    }
}

/// The type the hit functions return: `SdfcHit` (distance and material), or in a scene with
/// textured materials `SdfcHitAt`, which also carries the point in the coordinates of the shape
/// the material was given to.
pub(crate) fn hit_type(scene: &Scene) -> &'static str {
    if scene.has_textures() { "SdfcHitAt" } else { "SdfcHit" }
}

/// A hit value of [`hit_type`] from its distance, material and point.
pub(crate) fn hit_value(scene: &Scene, d: &str, m: &str, point: &str) -> String {
    if scene.has_textures() { format!("SdfcHitAt({d}, {m}, {point})") } else { format!("SdfcHit({d}, {m})") }
}
