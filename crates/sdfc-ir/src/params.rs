//! Parameters: a scene's `param`s (name, default, range) and the parameter specifications of the
//! built-ins (types, defaults, domains, whether they must be constant) that primitives and warps
//! declare and the elaborator binds. A leaf.

use sdfc_syntax::Span;

/// A `param` of the scene: a run-time input with a default and a range.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: String,
    pub default: f64,
    pub min: f64,
    pub max: f64,
    pub span: Span,
}

/// The type an argument is converted to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArgTy {
    Num,
    /// A vec3; a number broadcasts.
    Vec3,
    /// A vec2 (profiles, contract §5b); a number broadcasts.
    Vec2,
    /// A compile-time whole number.
    Int,
    /// A number or a vec3, kept as given.
    NumOrVec3,
    /// Anything; checked by the caller.
    Any,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Default {
    Required,
    Num(f64),
    Vec3([f64; 3]),
    /// Optional with no value.
    None,
}

/// The values a numeric argument may take. A constant outside is an error; a run-time value is
/// taken to the nearest allowed one (`max(x, 0)`, or `max(x, MIN_POSITIVE)`), the same on every
/// backend, so every formula is total.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Domain {
    Any,
    NonNegative,
    /// The formula divides by it.
    Positive,
}

/// What a run-time argument of a [`Domain::Positive`] parameter is raised to when it is smaller.
pub const MIN_POSITIVE: f64 = 1e-6;

#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    pub name: &'static str,
    pub ty: ArgTy,
    pub default: Default,
    pub domain: Domain,
    /// Whether the value must be known when the scene is compiled (not depend on `time`, a
    /// `param` or `p`).
    pub constant: bool,
}

impl ParamSpec {
    pub const fn num(name: &'static str) -> ParamSpec {
        ParamSpec { name, ty: ArgTy::Num, default: Default::Required, domain: Domain::Any, constant: false }
    }
    pub const fn vec3(name: &'static str) -> ParamSpec {
        ParamSpec { name, ty: ArgTy::Vec3, default: Default::Required, domain: Domain::Any, constant: false }
    }
    pub const fn vec2(name: &'static str) -> ParamSpec {
        ParamSpec { name, ty: ArgTy::Vec2, default: Default::Required, domain: Domain::Any, constant: false }
    }
    pub const fn int(name: &'static str) -> ParamSpec {
        ParamSpec { name, ty: ArgTy::Int, default: Default::Required, domain: Domain::Any, constant: false }
    }
    pub const fn default(self, v: f64) -> ParamSpec {
        ParamSpec { default: Default::Num(v), ..self }
    }
    pub const fn domain(self, domain: Domain) -> ParamSpec {
        ParamSpec { domain, ..self }
    }
    pub const fn constant(self) -> ParamSpec {
        ParamSpec { constant: true, ..self }
    }
}
