//! Expressions printed as WGSL: constants as f32 literals, run-time subexpressions as `let`s shared
//! within one function, and the helper functions the printed code calls.

use super::Mode;
use sdfc_ir::blend::BlendKind;
use sdfc_ir::expr::{Binary, Expr, ExprId, Exprs, Ternary, Unary};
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
    /// The parts of a big expression ([`Parts`]).
    Parts(ExprId),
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
    /// The arena the expressions are in: the scene's, or one derived from it (its gradient).
    exprs: &'s Exprs,
    pub mode: &'s Mode,
    pub lets: String,
    cache: HashMap<ExprId, String>,
    point: String,
}

impl<'s> Body<'s> {
    pub fn new(scene: &'s Scene, mode: &'s Mode, point: &str) -> Self {
        Body::over(scene, &scene.exprs, mode, point)
    }

    /// A body of expressions of `exprs`, whose params are `scene`'s.
    pub fn over(scene: &'s Scene, exprs: &'s Exprs, mode: &'s Mode, point: &str) -> Self {
        Body { scene, exprs, mode, lets: String::new(), cache: HashMap::new(), point: point.to_string() }
    }

    /// `d`, counted as one primitive evaluation in the counting tracer.
    pub fn counted(&self, d: String) -> String {
        if self.mode.count { format!("sdfc_counted({d})") } else { d }
    }

    /// The text of `e` where it needs no `let`: a constant, an input, the point, or a
    /// subexpression this function already holds.
    fn leaf(&self, e: ExprId) -> Option<String> {
        leaf_text(self.scene, self.exprs, e, &self.point).or_else(|| self.cache.get(&e).cloned())
    }

    /// Whether `e` is a [`Self::leaf`], without printing it.
    fn is_leaf(&self, e: ExprId) -> bool {
        is_leaf(self.exprs, e) || self.cache.contains_key(&e)
    }

    /// Whether `e` needs no statement of its own: a constant, an input or the point.
    pub fn holds(&self, e: ExprId) -> bool {
        self.is_leaf(e)
    }

    pub fn expr(&mut self, e: ExprId, used: &mut Helpers) -> String {
        if let Some(t) = self.leaf(e) {
            return t;
        }
        // Iteratively, in the DAG's order: a chain of `let`s is as deep as it is long.
        let order = self.exprs.post_order(&[e], |x| !self.is_leaf(x));
        let statements: Vec<ExprId> = order.into_iter().filter(|&x| !self.is_leaf(x)).collect();
        let name = format!("e{}", e.0);
        if statements.len() > PART_STATEMENTS {
            let parts = Parts::of(self.scene, e, used);
            used.insert(Helper::Parts(e));
            for j in 0..parts.count {
                let _ = writeln!(self.lets, "    sdfc_part{}_{j}({}, inp);", e.0, self.point);
            }
            let _ = writeln!(self.lets, "    let {name} = sdfc_spill{}[{}];", e.0, parts.root_slots[0]);
        } else {
            for x in statements {
                let text = statement(self.exprs, x, &|o| self.leaf(o).expect("operands come first"), used);
                let n = format!("e{}", x.0);
                let _ = writeln!(self.lets, "    let {n} = {text};");
                self.cache.insert(x, n);
            }
        }
        self.cache.insert(e, name.clone());
        name
    }

    pub fn v3(&mut self, v: &[ExprId; 3], used: &mut Helpers) -> String {
        let c: Vec<String> = v.iter().map(|e| self.expr(*e, used)).collect();
        if c[0] == c[1] && c[1] == c[2] { format!("vec3<f32>({})", c[0]) } else { format!("vec3<f32>({}, {}, {})", c[0], c[1], c[2]) }
    }
}

/// The most statements of one expression a function holds; a bigger expression is printed as
/// parts, functions of this many statements each, because naga's parse and validation of a
/// function grow with the square of its statements.
pub const PART_STATEMENTS: usize = 256;

/// The text of a constant, an input or a component of the point named `point`.
fn leaf_text(scene: &Scene, exprs: &Exprs, e: ExprId, point: &str) -> Option<String> {
    Some(match exprs.get(e) {
        Expr::Const(c) => lit(c),
        Expr::Time => "inp.time".into(),
        Expr::Param(i) => format!("inp.{}", param_field(&scene.params[i as usize].name)),
        Expr::Point(i) => format!("{point}.{}", ["x", "y", "z"][i as usize]),
        _ => return None,
    })
}

/// Whether `e` is a constant, an input or a component of the point ([`leaf_text`]'s).
fn is_leaf(exprs: &Exprs, e: ExprId) -> bool {
    matches!(exprs.get(e), Expr::Const(_) | Expr::Time | Expr::Param(_) | Expr::Point(_))
}

/// The right-hand side of the `let` of the operation `e`, its operands named by `name`.
fn statement(exprs: &Exprs, e: ExprId, name: &dyn Fn(ExprId) -> String, used: &mut Helpers) -> String {
    match exprs.get(e) {
        Expr::Unary(op, a) => {
            let a = name(a);
            match op {
                Unary::Neg => format!("-({a})"),
                _ => format!("{}({a})", unary_name(op)),
            }
        }
        Expr::Binary(op, a, b) => {
            let (a, b) = (name(a), name(b));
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
        Expr::Ternary(Ternary::Select, a, b, c) => format!("select({}, {}, {} < 0.0)", name(c), name(b), name(a)),
        Expr::Ternary(op, a, b, c) => {
            let (a, b, c) = (name(a), name(b), name(c));
            let f = match op {
                Ternary::Clamp => "clamp",
                Ternary::Mix => "mix",
                Ternary::Smoothstep => "smoothstep",
                Ternary::Select => unreachable!("printed above"),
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
        Expr::Const(_) | Expr::Time | Expr::Param(_) | Expr::Point(_) => unreachable!("leaves have no statement"),
    }
}

/// A big expression printed as parts: functions `sdfc_part{name}_{j}(p, inp)` of at most
/// [`PART_STATEMENTS`] statements each, called in order, which hand the values a later part (or
/// the caller: the roots') reads over in the private array `sdfc_spill{name}`. A slot is reused
/// once the value in it has been read for the last time. The text depends on the expressions
/// alone, so every function that evaluates them calls the same parts, printed once.
pub(crate) struct Parts {
    pub count: usize,
    /// Where each root's value is left, in the order of the roots.
    pub root_slots: Vec<usize>,
    pub text: String,
}

impl Parts {
    /// The parts of the scene's expression `root`, named by its id.
    pub fn of(scene: &Scene, root: ExprId, used: &mut Helpers) -> Parts {
        Parts::of_many(scene, &scene.exprs, &root.0.to_string(), &[root], used)
    }

    /// The parts of `roots` of `exprs` together (the values they share computed once), named
    /// `name`, which must be unique in the module.
    pub fn of_many(scene: &Scene, exprs: &Exprs, name: &str, roots: &[ExprId], used: &mut Helpers) -> Parts {
        let order = exprs.post_order(roots, |x| !is_leaf(exprs, x));
        let statements: Vec<ExprId> = order.into_iter().filter(|&x| !is_leaf(exprs, x)).collect();
        let part: HashMap<ExprId, usize> = statements.iter().enumerate().map(|(i, &x)| (x, i / PART_STATEMENTS)).collect();
        let count = statements.len().div_ceil(PART_STATEMENTS);
        // The last part that reads each value; the roots' reader is the caller, after them all.
        let mut last_read: HashMap<ExprId, usize> = HashMap::new();
        for &x in &statements {
            for o in exprs.operands(x) {
                if part.contains_key(&o) {
                    let r = last_read.entry(o).or_insert(0);
                    *r = (*r).max(part[&x]);
                }
            }
        }
        for &root in roots {
            last_read.insert(root, count);
        }
        // The values whose last read is in each part.
        let mut expiring: Vec<Vec<ExprId>> = vec![vec![]; count + 1];
        for (&x, &r) in &last_read {
            expiring[r].push(x);
        }
        let mut slot: HashMap<ExprId, usize> = HashMap::new();
        let (mut free, mut slots) = (Vec::<usize>::new(), 0usize);
        let mut text = String::new();
        let mut functions = String::new();
        for (j, chunk) in statements.chunks(PART_STATEMENTS).enumerate() {
            let mut body = String::new();
            for &x in chunk {
                let operand = |o: ExprId| match leaf_text(scene, exprs, o, "p") {
                    Some(t) => t,
                    None if part[&o] == j => format!("e{}", o.0),
                    None => format!("sdfc_spill{name}[{}]", slot[&o]),
                };
                let rhs = statement(exprs, x, &operand, used);
                let _ = writeln!(body, "    let e{} = {rhs};", x.0);
            }
            // The slots whose values were read for the last time in this part are free for the
            // values it hands on, which are written after every read of it.
            for x in &expiring[j] {
                if let Some(s) = slot.remove(x) {
                    free.push(s);
                }
            }
            free.sort_unstable_by(|a, b| b.cmp(a));
            for &x in chunk {
                if last_read.get(&x).is_some_and(|&r| r > j) {
                    let s = free.pop().unwrap_or_else(|| {
                        slots += 1;
                        slots - 1
                    });
                    slot.insert(x, s);
                    let _ = writeln!(body, "    sdfc_spill{name}[{s}] = e{};", x.0);
                }
            }
            let _ = write!(functions, "fn sdfc_part{name}_{j}(p: vec3<f32>, inp: SdfcInputs) {{\n{body}}}\n\n");
        }
        let _ = write!(text, "var<private> sdfc_spill{name}: array<f32, {}>;\n\n{functions}", slots.max(1));
        Parts { count, root_slots: roots.iter().map(|r| slot[r]).collect(), text }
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
