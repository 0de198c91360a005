//! The primitives, one file each, and the registry that every other part of sdfc reads.
//!
//! A primitive is defined once, in its file here: its parameters (order, types, defaults and
//! domains), whether its distance is exact, its Lipschitz bound, its mirror symmetries, its
//! bounding box, its f64 formula, its WGSL helper and whether a culled union may hold it in its
//! record table. The elaborator binds arguments from the parameters, the evaluator and the tape
//! call the formula, `bounds`, `lipschitz`, `dump`, the optimizer's passes and the WGSL emitter read
//! the rest; the TextMate grammar and the book's summary table are generated from [`ALL`] and
//! checked by tests (`tests/sourcegen.rs`). To add a primitive, add a file and its name to the
//! `primitives!` list below.
//!
//! Arguments reach a primitive flattened to scalars in parameter order: a number or whole number
//! is one scalar, a vec3 three.

use crate::aabb::Aabb;
use crate::interval::Interval;
use crate::params::{ArgTy, ParamSpec};
pub(crate) use crate::real::{Real, Sym};

pub type P3 = [f64; 3];

/// A primitive's formula over symbols: its expression at a point, from its scalars'.
pub type PrimExpr = for<'a> fn(&[Sym<'a>], [Sym<'a>; 3]) -> Sym<'a>;

/// Whether the formula gives the true Euclidean distance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exactness {
    Exact,
    /// Exact outside the shape; inside it never overestimates the depth.
    ExactOutside,
    /// Never overestimates the distance (divided by the Lipschitz bound).
    Bound,
}

impl Exactness {
    pub fn text(self) -> &'static str {
        match self {
            Exactness::Exact => "exact",
            Exactness::ExactOutside => "exact outside",
            Exactness::Bound => "a bound",
        }
    }
}

/// A constant argument outside what the formula accepts: the parameter and the message.
pub struct ArgProblem {
    pub param: usize,
    pub message: String,
}

pub struct PrimDef {
    pub name: &'static str,
    /// One sentence: what the shape is (hover text, the book's table).
    pub summary: &'static str,
    pub params: &'static [ParamSpec],
    pub exactness: Exactness,
    /// `|d(p) - d(q)| ≤ lipschitz · |p - q|` for the formula.
    pub lipschitz: f64,
    /// Axes about whose plane through the origin the shape is mirror-symmetric.
    pub symmetric: [bool; 3],
    /// A box holding every point where the distance is ≤ 0, given intervals of the scalars.
    pub bounds: fn(&[Interval]) -> Aabb,
    /// The contract's formula in f64, at `p`, with the scalars in parameter order. Total: it
    /// returns a number (or ±∞) for every input, never panics.
    pub eval: fn(&[f64], P3) -> f64,
    /// The same formula as an expression of the point (`crate::real`): both are one generic
    /// function, at f64 and at `Sym`. `None` where the formula cannot be one (an escape loop).
    pub expr: Option<PrimExpr>,
    /// Checks of constant arguments beyond the parameters' domains.
    pub check: fn(&[Option<f64>]) -> Result<(), ArgProblem>,
    /// `fn sdfc_<name>(p: vec3<f32>, <params>) -> f32`, the parameters as the language has them
    /// (numbers `f32`, vectors `vec3<f32>`, whole numbers `i32`).
    pub wgsl: &'static str,
    /// Whether a culled union may list it in its record table: exact, with at most
    /// [`MAX_RECORD_SCALARS`] constant scalars.
    pub cullable: bool,
    /// Whether every scalar is a length and the formula scales with them:
    /// `s · d(p / s, a) = d(p, s · a)` for `s > 0`, so that a uniform `.scale(s)` folds into the
    /// arguments (`opt/scale.rs`) and a scaled primitive can still be culled.
    pub homogeneous: bool,
    /// Whether, outside its bounding box, the formula is never less than the distance to the box
    /// (true of every exact formula; a bound may have it too). Evaluators skip such a child of a
    /// union where the box is farther than the union's value so far.
    pub above_box_distance: bool,
    /// The radius of a ball about the origin that holds the surface, from the scalars, where it
    /// is tighter than the ball through the corners of [`PrimDef::bounds`] (the screen lists
    /// test it against rays).
    pub bounding_radius: Option<fn(&[f64]) -> f64>,
    /// Whether the shape is a half-space: its scalars are the plane's normal (not necessarily
    /// of length 1) and offset, `dot(p, n) / |n| - offset`, so that a tracer can meet it exactly
    /// instead of marching to it (`analysis::PlaneSplit`).
    pub half_space: bool,
    /// A profile (contract §5b): a 2D distance of `p.xy`, the same at every `z`, that only
    /// combines with profiles and becomes a solid by `.extrude` or `.revolve`.
    pub profile: bool,
}

impl PrimDef {
    /// [`PrimDef::above_box_distance`], or exact (outside).
    pub fn value_above_box(&self) -> bool {
        self.above_box_distance || self.exactness != Exactness::Bound
    }
}

/// Scalars a cull record has room for.
pub const MAX_RECORD_SCALARS: usize = 4;
/// Most scalars any primitive takes.
pub const MAX_SCALARS: usize = 6;

/// Handle of a primitive: its index in [`ALL`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PrimKind(pub u16);

impl PrimKind {
    pub fn def(self) -> &'static PrimDef {
        ALL[self.0 as usize]
    }
    pub fn name(self) -> &'static str {
        self.def().name
    }
    pub fn by_name(name: &str) -> Option<PrimKind> {
        ALL.iter().position(|d| d.name == name).map(|i| PrimKind(i as u16))
    }

    /// The kind of a registered definition (`PrimKind::of(&prim::rectangle::DEF)`): a
    /// reference the compiler checks, where a name would be a string. (Definitions are
    /// constants, so they are told apart by their own names, not by address.)
    pub fn of(def: &PrimDef) -> PrimKind {
        let i = ALL.iter().position(|d| d.name == def.name).expect("every definition is in the registry");
        PrimKind(i as u16)
    }
}

impl PrimDef {
    /// Number of scalars the arguments flatten to.
    pub fn scalars(&self) -> usize {
        self.params.iter().map(|p| scalar_width(p.ty)).sum()
    }

    /// The WGSL helper's name.
    pub fn helper(&self) -> String {
        format!("sdfc_{}", self.name)
    }

    /// The WGSL types of the helper's parameters after `p`, in order.
    pub fn wgsl_param_types(&self) -> Vec<&'static str> {
        self.params
            .iter()
            .map(|p| match p.ty {
                ArgTy::Vec3 => "vec3<f32>",
                ArgTy::Vec2 => "vec2<f32>",
                ArgTy::Int => "i32",
                _ => "f32",
            })
            .collect()
    }
}

/// Scalars one parameter of this type takes.
pub fn scalar_width(ty: ArgTy) -> usize {
    match ty {
        ArgTy::Vec3 => 3,
        ArgTy::Vec2 => 2,
        _ => 1,
    }
}

macro_rules! primitives {
    ($($m:ident),* $(,)?) => {
        $(pub mod $m;)*
        /// Every primitive, in the order of the book's table.
        pub static ALL: &[&PrimDef] = &[$(&$m::DEF),*];

        /// The formula of `kind` at the first `m` of `N` points (structure of arrays), `a` its
        /// scalars. The dispatch is static, so each primitive's formula is inlined into its loop
        /// (the batched evaluators spend most of their time here); it is inlined into its callers
        /// so that it is compiled with their target features (wider vectors).
        #[inline(always)]
        pub fn eval_lanes<const N: usize>(kind: PrimKind, a: &[f64], m: usize, x: &[f64; N], y: &[f64; N], z: &[f64; N], out: &mut [f64; N]) {
            let mut index = 0usize;
            $(
                if kind.0 as usize == index {
                    for k in 0..m.min(N) {
                        out[k] = ($m::DEF.eval)(a, [x[k], y[k], z[k]]);
                    }
                    return;
                }
                index += 1;
            )*
            unreachable!("primitive kind {index} is not in the registry");
        }
    };
}

primitives!(
    sphere, r#box, box_frame, torus, link, cylinder, cone, capsule, round_cone, plane, ellipsoid, octahedron, hex_prism, tri_prism,
    pyramid, gyroid, mandelbulb, menger, sierpinski, circle, rectangle, segment,
);

/// No checks beyond the parameters' domains.
pub(crate) fn no_check(_: &[Option<f64>]) -> Result<(), ArgProblem> {
    Ok(())
}

/// Helpers of the formulas. `clamp` is WGSL's (`min(max(x, lo), hi)`), total where Rust's
/// `f64::clamp` panics on `lo > hi`, so the CPU and the GPU agree on every input.
pub(crate) mod math {
    use crate::real::Real;
    pub use crate::real::math::{len, len2, sd_box};

    pub fn clamp<R: Real>(x: R, lo: R, hi: R) -> R {
        x.clamp(lo, hi)
    }
    pub fn sign<R: Real>(x: R) -> R {
        x.sign()
    }
    /// `p` as a vec3 from scalars `a[i..i + 3]`.
    pub fn v3<R: Real>(a: &[R], i: usize) -> [R; 3] {
        [a[i], a[i + 1], a[i + 2]]
    }
}

/// Bounds helpers: the largest magnitude of a scalar (∞ when unknown).
pub(crate) fn mag(i: &Interval) -> f64 {
    i.magnitude()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_helper_has_the_signature_its_parameters_give() {
        for d in ALL {
            // `fn sdfc_<name>(p: vec3<f32>, a: T, …) -> f32 {`, the types those of the parameters
            // (the names may differ: a WGSL parameter must not shadow a built-in it calls).
            let head = d.wgsl.lines().next().unwrap();
            let open = format!("fn sdfc_{}(p: vec3<f32>, ", d.name);
            let params = head
                .strip_prefix(&open)
                .and_then(|r| r.strip_suffix(") -> f32 {"))
                .unwrap_or_else(|| panic!("{}: the helper starts `{open}…) -> f32 {{`", d.name));
            let types: Vec<&str> = params.split(", ").map(|a| a.split_once(": ").map_or("?", |(_, t)| t)).collect();
            assert_eq!(types, d.wgsl_param_types(), "{}: the helper's parameter types", d.name);
            assert!(d.scalars() <= MAX_SCALARS, "{}", d.name);
            if d.cullable {
                assert!(d.scalars() <= MAX_RECORD_SCALARS && d.exactness != Exactness::Bound, "{} cannot be culled", d.name);
                assert!(!d.params.iter().any(|p| p.ty == ArgTy::Int), "{}", d.name);
            }
        }
    }

    /// The primitives marked `homogeneous` scale with their arguments, at points inside, near
    /// and outside them, for a shrinking and a growing scale.
    #[test]
    fn homogeneous_primitives_scale_with_their_arguments() {
        for d in ALL.iter().filter(|d| d.homogeneous) {
            assert!(!d.params.iter().any(|p| p.ty == ArgTy::Int), "{}: a whole number is not a length", d.name);
            let a: Vec<f64> = (0..d.scalars()).map(|i| 0.3 + 0.17 * i as f64).collect();
            for s in [0.37, 2.9] {
                let sa: Vec<f64> = a.iter().map(|v| s * v).collect();
                for i in 0..200 {
                    let f = i as f64;
                    let p = [(f * 0.7).sin() * 1.3, (f * 1.3).cos() * 0.9, (f * 0.37).sin() * 1.7].map(|c| c * s);
                    let (scaled, folded) = (s * (d.eval)(&a, p.map(|c| c / s)), (d.eval)(&sa, p));
                    assert!(
                        (scaled - folded).abs() <= 1e-9 * scaled.abs().max(1.0),
                        "{}: {scaled} against {folded} at {p:?}, scale {s}",
                        d.name
                    );
                }
            }
        }
    }

    #[test]
    fn names_are_unique() {
        let mut names: Vec<&str> = ALL.iter().map(|d| d.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ALL.len());
    }
}

/// Every primitive's expression is its formula: the same value at points inside, near and
/// outside it, for arguments of each kind (whole numbers a small count).
#[cfg(test)]
mod expression_tests {
    use super::*;
    use crate::expr::EvalEnv;
    use crate::real::SymArena;

    #[test]
    fn every_primitive_is_its_expression() {
        for d in ALL {
            let Some(expr) = d.expr else { panic!("{} has no expression", d.name) };
            let mut a = vec![];
            for p in d.params {
                for k in 0..scalar_width(p.ty) {
                    a.push(if p.ty == ArgTy::Int { 3.0 } else { 0.45 + 0.17 * (a.len() + k) as f64 });
                }
            }
            let arena = SymArena::default();
            let args: Vec<Sym<'_>> = a.iter().map(|&v| arena.constant(v)).collect();
            let point = [0, 1, 2].map(|i| {
                let id = arena.exprs.borrow_mut().point(i);
                arena.sym(id)
            });
            let e = expr(&args, point).id;
            assert!(arena.unexpressible.borrow().is_none(), "{}", d.name);
            let exprs = arena.exprs.borrow();
            for i in 0..400 {
                let f = i as f64;
                let p = [(f * 0.7).sin() * 1.3, (f * 1.3).cos() * 0.9, (f * 0.37).sin() * 1.7];
                let (want, got) = ((d.eval)(&a, p), exprs.eval(e, &EvalEnv { point: p, time: 0.0, params: &[] }));
                assert!(want == got || (want - got).abs() <= 1e-12 * want.abs().max(1.0), "{}: {want} against {got} at {p:?}", d.name);
            }
        }
    }
}
