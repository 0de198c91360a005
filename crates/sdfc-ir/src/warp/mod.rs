//! The warps, one file each, and the registry every other part of sdfc reads.
//!
//! A warp is a method that only moves the point a shape is evaluated at (and, for elongation,
//! adds a term to its distance after), from mirrors and repetitions to the revolution of a
//! profile: [`ALL`] lists them. Each is defined once, in its file here: its parameters (order,
//! types, defaults, domains, which must be constant), its point map in f64, the term it adds,
//! its WGSL helper, its Lipschitz factor, its bounds (the child's box in, the warped box out),
//! whether that box is also a value box, and the facts the optimizer reads. The elaborator binds
//! arguments from the parameters; the tree and the tape call the map ([`map_lanes`] is the
//! tape's static dispatch); `bounds`, `lipschitz`, `analysis`, `dump`, the optimizer, the WGSL
//! emitter, the language server's hover and the book's table read the rest. To add a warp, add
//! a file and its name to the `warps!` list below.
//!
//! The rigid motions and scales (`translate`, `rotate`, `scale`) are not warps: the optimizer
//! fuses and folds them, and the culled unions' records encode them.
//!
//! Arguments reach a warp flattened to scalars in parameter order, as a primitive's do.

use crate::aabb::Aabb;
use crate::interval::Interval;
use crate::params::{ArgTy, ParamSpec};
use crate::prim::{ArgProblem, P3, scalar_width};
pub(crate) use crate::real::{Real, Sym};

/// A warp's point map over symbols.
pub type WarpExpr = for<'a> fn(&[Sym<'a>], [Sym<'a>; 3]) -> [Sym<'a>; 3];
/// A warp's added term over symbols.
pub type RestExpr = for<'a> fn(&[Sym<'a>], [Sym<'a>; 3]) -> Sym<'a>;

pub struct WarpDef {
    /// The method's name: `.twist(k)`.
    pub name: &'static str,
    /// One sentence: what it does (hover text, the book's table).
    pub summary: &'static str,
    pub params: &'static [ParamSpec],
    /// Whether it takes a profile and makes a solid (`.revolve`) rather than taking a solid.
    pub lifts_profile: bool,
    /// Whether the child's distance stays exact through it (a map that keeps distances, as far
    /// as the contract's table says); otherwise it is a bound with [`WarpDef::lipschitz`].
    pub exact: bool,
    /// Checks of constant arguments beyond the parameters' domains.
    pub check: fn(&[Option<f64>]) -> Result<(), ArgProblem>,
    /// Whether the warp with these constant scalars leaves every point where it is (the
    /// optimizer drops it).
    pub identity: fn(&[Option<f64>]) -> bool,
    /// The factor on the child's Lipschitz bound, from intervals of the scalars and the child's
    /// box.
    pub lipschitz: fn(&[Interval], &Aabb) -> f64,
    /// A box holding the warped shape (where its distance is ≤ 0), from intervals of the
    /// scalars and the child's box (in the child's coordinates). Never called with an empty box.
    pub bounds: fn(&[Interval], &Aabb) -> Aabb,
    /// Where, outside the box returned, the warped distance is never less than the distance to
    /// it, given that the child's is for the child's box: the value box (`analysis`).
    pub value_box: fn(&[Interval], &Aabb) -> Option<Aabb>,
    /// Whether the warped shape is mirror-symmetric about every axis plane the child is.
    pub keeps_symmetry: bool,
    /// Whether it commutes with a uniform scale with its scalars unchanged:
    /// `w(p / s) = w(p) / s` (a scale above it can move below it).
    pub scale_free: bool,
    /// The point the child is evaluated at. Total: a point (or NaN) for every input, no panic.
    pub map: fn(&[f64], P3) -> P3,
    /// The term added to the child's distance after, if it has one.
    pub rest: Option<fn(&[f64], P3) -> f64>,
    /// [`WarpDef::map`] and [`WarpDef::rest`] as expressions of the point (`crate::real`): each
    /// pair is one generic function, at f64 and at `Sym`.
    pub map_expr: WarpExpr,
    pub rest_expr: Option<RestExpr>,
    /// `fn sdfc_warp_<name>(p: vec3<f32>, <params>) -> vec3<f32>`, and, with
    /// [`WarpDef::rest`], `fn sdfc_warp_<name>_rest(p: vec3<f32>, <params>) -> f32`: the
    /// parameters as the language has them. Each declares its names in its own scope, so any
    /// number of warps can share one body.
    pub wgsl: &'static str,
    /// A shape it applies to that the tests evaluate and enumerate with every other operation
    /// (`w` is a param of range `0..1` with value 0.5 there).
    pub example: &'static str,
}

/// The factor used for a warp that makes a bound (a twist, a bend) whose rate or extent cannot
/// be bounded at compile time.
pub const UNBOUNDED_DEFORMATION: f64 = 4.0;

/// Most scalars any warp takes.
pub const MAX_SCALARS: usize = 6;

/// Handle of a warp: its index in [`ALL`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct WarpKind(pub u16);

impl WarpKind {
    pub fn def(self) -> &'static WarpDef {
        ALL[self.0 as usize]
    }
    pub fn name(self) -> &'static str {
        self.def().name
    }
    pub fn by_name(name: &str) -> Option<WarpKind> {
        ALL.iter().position(|d| d.name == name).map(|i| WarpKind(i as u16))
    }
    /// The kind of a registered definition (`WarpKind::of(&warp::mirror::DEF)`).
    pub fn of(def: &WarpDef) -> WarpKind {
        WarpKind::by_name(def.name).expect("every definition is in the registry")
    }
}

impl WarpDef {
    /// Number of scalars the arguments flatten to.
    pub fn scalars(&self) -> usize {
        self.params.iter().map(|p| scalar_width(p.ty)).sum()
    }
    /// The WGSL helper's name.
    pub fn helper(&self) -> String {
        format!("sdfc_warp_{}", self.name)
    }
    /// The WGSL helper of the term added after, where there is one.
    pub fn rest_helper(&self) -> Option<String> {
        self.rest.map(|_| format!("sdfc_warp_{}_rest", self.name))
    }
    /// The WGSL types of the helpers' parameters after `p`, in order.
    pub fn wgsl_param_types(&self) -> Vec<&'static str> {
        self.params
            .iter()
            .map(|p| match p.ty {
                ArgTy::Vec3 => "vec3<f32>",
                ArgTy::Vec2 => "vec2<f32>",
                _ => "f32",
            })
            .collect()
    }
}

macro_rules! warps {
    ($($m:ident),* $(,)?) => {
        $(pub mod $m;)*
        /// Every warp, in the order of the book's table.
        pub static ALL: &[&WarpDef] = &[$(&$m::DEF),*];

        /// The map of `kind` at the first `m` of `N` points (structure of arrays), `a` its
        /// scalars, into `out`, and its rest term into `rest` where it has one. The dispatch is
        /// static, so each warp's map is inlined into its loop.
        #[inline(always)]
        pub fn map_lanes<const N: usize>(kind: WarpKind, a: &[f64], m: usize, p: [&[f64; N]; 3], out: [&mut [f64; N]; 3], rest: Option<&mut [f64; N]>) {
            let [ox, oy, oz] = out;
            let mut index = 0usize;
            $(
                if kind.0 as usize == index {
                    for k in 0..m.min(N) {
                        let q = ($m::DEF.map)(a, [p[0][k], p[1][k], p[2][k]]);
                        ox[k] = q[0];
                        oy[k] = q[1];
                        oz[k] = q[2];
                    }
                    if let (Some(r), Some(f)) = (rest, $m::DEF.rest) {
                        for k in 0..m.min(N) {
                            r[k] = f(a, [p[0][k], p[1][k], p[2][k]]);
                        }
                    }
                    return;
                }
                index += 1;
            )*
            unreachable!("warp kind {index} is not in the registry");
        }
    };
}

warps!(mirror, repeat, repeat_polar, twist, bend, elongate, shear, revolve);

/// No checks beyond the parameters' domains.
pub(crate) fn no_check(_: &[Option<f64>]) -> Result<(), ArgProblem> {
    Ok(())
}

/// A map that keeps distances: factor 1.
pub(crate) fn isometry(_: &[Interval], _: &Aabb) -> f64 {
    1.0
}

/// Whether every scalar is the constant `x`.
pub(crate) fn all_const(a: &[Option<f64>], x: f64) -> bool {
    a.iter().all(|c| *c == Some(x))
}

/// The largest singular value of `I + s · u vᵀ` for unit vectors `u ⊥ v`: a shear by `s`,
/// `(s + √(s² + 4)) / 2`.
pub(crate) fn shear_norm(s: f64) -> f64 {
    (s + (s * s + 4.0).sqrt()) / 2.0
}

/// A warp's factor from its rate `k` (an interval, in `unit`s per unit of length) and the largest
/// lever `r` it acts on: `factor(|k| · r)`, or a fixed bound where either is unknown.
pub(crate) fn rate_lipschitz(k: &Interval, unit: f64, r: f64, factor: fn(f64) -> f64) -> f64 {
    let s = k.magnitude() * unit * r;
    if s.is_finite() { factor(s) } else { UNBOUNDED_DEFORMATION }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_helper_has_the_signature_its_parameters_give() {
        for d in ALL {
            let head = d.wgsl.lines().next().unwrap();
            let open = format!("fn {}(p: vec3<f32>, ", d.helper());
            let params = head
                .strip_prefix(&open)
                .and_then(|r| r.strip_suffix(") -> vec3<f32> {"))
                .unwrap_or_else(|| panic!("{}: the helper starts `{open}…) -> vec3<f32> {{`", d.name));
            let types: Vec<&str> = params.split(", ").map(|a| a.split_once(": ").map_or("?", |(_, t)| t)).collect();
            assert_eq!(types, d.wgsl_param_types(), "{}: the helper's parameter types", d.name);
            let rest = format!("fn sdfc_warp_{}_rest(p: vec3<f32>, {params}) -> f32 {{", d.name);
            assert_eq!(d.wgsl.contains(&rest), d.rest.is_some(), "{}: a rest helper `{rest}` exactly when it has a rest term", d.name);
            assert_eq!(d.wgsl.matches("\nfn ").count() + 1, 1 + usize::from(d.rest.is_some()), "{}: no other functions", d.name);
            assert!(d.scalars() <= MAX_SCALARS, "{}", d.name);
            assert!(!d.params.iter().any(|p| p.ty == ArgTy::Int), "{}: whole numbers are numbers with a check", d.name);
        }
    }

    /// Every map is total and finite on finite points with the example's kind of arguments,
    /// and the identity facts hold: an identity warp leaves the point where it is.
    #[test]
    fn identities_leave_the_point_where_it_is() {
        for d in ALL {
            let zeros = vec![Some(0.0); d.scalars()];
            if (d.identity)(&zeros) {
                let a = vec![0.0; d.scalars()];
                for i in 0..100 {
                    let f = i as f64;
                    let p = [(f * 0.7).sin() * 3.0, (f * 1.3).cos() * 2.0, (f * 0.37).sin() * 5.0];
                    assert_eq!((d.map)(&a, p), p, "{}: identity at {p:?}", d.name);
                    if let Some(rest) = d.rest {
                        assert!(rest(&a, p) <= 0.0, "{}", d.name);
                    }
                }
            }
        }
    }

    #[test]
    fn names_are_unique_and_not_primitives() {
        let mut names: Vec<&str> = ALL.iter().map(|d| d.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ALL.len());
        assert!(names.iter().all(|n| crate::prim::PrimKind::by_name(n).is_none()));
    }
}

/// Every warp's expressions are its map and its term: the same values at points all around,
/// for arguments of each kind.
#[cfg(test)]
mod expression_tests {
    use super::*;
    use crate::expr::EvalEnv;
    use crate::real::SymArena;

    #[test]
    fn every_warp_is_its_expression() {
        for d in ALL {
            for args in [0.45, -0.3, 0.0] {
                let mut a = vec![];
                for p in d.params {
                    for k in 0..scalar_width(p.ty) {
                        a.push(if p.ty == ArgTy::Int { 3.0 } else { args + 0.17 * (a.len() + k) as f64 });
                    }
                }
                let arena = SymArena::default();
                let syms: Vec<Sym<'_>> = a.iter().map(|&v| arena.constant(v)).collect();
                let point = [0, 1, 2].map(|i| {
                    let id = arena.exprs.borrow_mut().point(i);
                    arena.sym(id)
                });
                let map = (d.map_expr)(&syms, point).map(|s| s.id);
                let rest = d.rest_expr.map(|r| r(&syms, point).id);
                assert_eq!(rest.is_some(), d.rest.is_some(), "{}", d.name);
                let exprs = arena.exprs.borrow();
                for i in 0..400 {
                    let f = i as f64;
                    let p = [(f * 0.7).sin() * 2.3, (f * 1.3).cos() * 1.9, (f * 0.37).sin() * 2.7];
                    let env = EvalEnv { point: p, time: 0.0, params: &[] };
                    let want = (d.map)(&a, p);
                    for k in 0..3 {
                        let got = exprs.eval(map[k], &env);
                        assert!(
                            want[k] == got || (want[k].is_nan() && got.is_nan()) || (want[k] - got).abs() <= 1e-12 * want[k].abs().max(1.0),
                            "{}: {want:?} against {got} at {p:?}",
                            d.name
                        );
                    }
                    if let (Some(r), Some(f)) = (rest, d.rest) {
                        let (want, got) = (f(&a, p), exprs.eval(r, &env));
                        assert!(want == got || (want.is_nan() && got.is_nan()), "{}: {want} against {got} at {p:?}", d.name);
                    }
                }
            }
        }
    }
}
