//! The tables of built-in names: shape methods, block shapes, functions, constants and settings
//! keys. Primitives have a file each in [`crate::prim`]; [`primitive`] looks them up.
//!
//! One table per kind, used by the elaborator to bind arguments, by diagnostics for "did you
//! mean", by the language server for hover and completion, and by tests that check the grammar
//! files list the same names.

use crate::prim::{self, PrimDef};

/// The type an argument is converted to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArgTy {
    Num,
    /// A vec3; a number broadcasts.
    Vec3,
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
}

impl ParamSpec {
    pub const fn num(name: &'static str) -> ParamSpec {
        ParamSpec { name, ty: ArgTy::Num, default: Default::Required, domain: Domain::Any }
    }
    pub const fn vec3(name: &'static str) -> ParamSpec {
        ParamSpec { name, ty: ArgTy::Vec3, default: Default::Required, domain: Domain::Any }
    }
    pub const fn int(name: &'static str) -> ParamSpec {
        ParamSpec { name, ty: ArgTy::Int, default: Default::Required, domain: Domain::Any }
    }
    pub const fn default(self, v: f64) -> ParamSpec {
        ParamSpec { default: Default::Num(v), ..self }
    }
    pub const fn domain(self, domain: Domain) -> ParamSpec {
        ParamSpec { domain, ..self }
    }
}

const fn req(name: &'static str, ty: ArgTy) -> ParamSpec {
    ParamSpec { name, ty, default: Default::Required, domain: Domain::Any }
}
const fn num(name: &'static str, v: f64) -> ParamSpec {
    ParamSpec { name, ty: ArgTy::Num, default: Default::Num(v), domain: Domain::Any }
}
const fn opt(name: &'static str, ty: ArgTy) -> ParamSpec {
    ParamSpec { name, ty, default: Default::None, domain: Domain::Any }
}

pub struct Signature {
    pub name: &'static str,
    /// One sentence: what it does (hover text).
    pub summary: &'static str,
    pub params: &'static [ParamSpec],
}

use ArgTy::*;

const BLEND_PARAMS: &[ParamSpec] =
    &[opt("smooth", Num), opt("chamfer", Num), opt("round", Num), opt("stairs", Num), opt("steps", Num)];

/// Shapes written with a `{ … }` block: their named arguments.
pub const BLOCK_SHAPES: &[Signature] = &[
    Signature { name: "union", summary: "The union of the shapes in the block (hard, or with one blend).", params: BLEND_PARAMS },
    Signature {
        name: "intersection",
        summary: "The intersection of the shapes in the block (hard, or with one blend).",
        params: BLEND_PARAMS,
    },
    Signature {
        name: "difference",
        summary: "The first shape of the block minus each of the others (hard, or with one blend).",
        params: BLEND_PARAMS,
    },
    Signature {
        name: "field",
        summary: "A distance written as an expression of the point `p`; `lipschitz` bounds its gradient.",
        params: &[num("lipschitz", 1.0)],
    },
];

/// Postfix methods on shapes, contract §7.
pub const METHODS: &[Signature] = &[
    Signature { name: "translate", summary: "Moves the shape by `v`.", params: &[req("v", Vec3)] },
    Signature {
        name: "rotate",
        summary: "Rotates the shape: by `v.x` about X, then the fixed Y, then the fixed Z (degrees); or by an angle about `axis`.",
        params: &[req("v", NumOrVec3), opt("axis", Vec3)],
    },
    Signature { name: "scale", summary: "Scales the shape: exact for a number, a bound for a vector.", params: &[req("s", NumOrVec3)] },
    Signature { name: "mirror", summary: "Reflects the positive half onto the negative half on each axis whose component is not 0.", params: &[req("v", Vec3)] },
    Signature {
        name: "repeat",
        summary: "Copies on each axis whose spacing is positive: infinitely, or `count` copies centred on the origin.",
        params: &[req("spacing", Vec3), opt("count", Vec3)],
    },
    Signature { name: "repeat_polar", summary: "`n` copies around the Y axis.", params: &[req("n", Num)] },
    Signature { name: "twist", summary: "Turns the cross-section at height y by `k · y` degrees about +Y (a bound).", params: &[req("k", Num)] },
    Signature { name: "bend", summary: "Bends the shape in the XY plane by `k · x` degrees about +Z (a bound).", params: &[req("k", Num)] },
    Signature { name: "elongate", summary: "Stretches the shape by `v` (full extra length per axis), splitting it at the origin.", params: &[req("v", Vec3)] },
    Signature { name: "round", summary: "Rounds the shape by `r`: `d - r`.", params: &[req("r", Num)] },
    Signature { name: "onion", summary: "A shell of wall thickness `2t`: `abs(d) - t`.", params: &[req("t", Num)] },
    Signature {
        name: "displace",
        summary: "Adds `expr` (an expression of the local point `p`) to the distance; `lipschitz` bounds its gradient.",
        params: &[req("expr", Num), num("lipschitz", 1.0)],
    },
    Signature { name: "material", summary: "Gives the shape a declared material.", params: &[req("name", Any)] },
    Signature { name: "color", summary: "Gives the shape an anonymous material of colour `c`.", params: &[req("c", Vec3)] },
];

/// Built-in functions on numbers and vectors, with their arity.
pub const FUNCTIONS: &[(&str, usize)] = &[
    ("abs", 1),
    ("sign", 1),
    ("floor", 1),
    ("ceil", 1),
    ("fract", 1),
    ("min", 2),
    ("max", 2),
    ("clamp", 3),
    ("mix", 3),
    ("step", 2),
    ("smoothstep", 3),
    ("sqrt", 1),
    ("pow", 2),
    ("exp", 1),
    ("log", 1),
    ("sin", 1),
    ("cos", 1),
    ("tan", 1),
    ("asin", 1),
    ("acos", 1),
    ("atan", 1),
    ("atan2", 2),
    ("length", 1),
    ("distance", 2),
    ("dot", 2),
    ("cross", 2),
    ("normalize", 1),
    ("radians", 1),
    ("degrees", 1),
];

/// Built-in constants and run-time values.
pub const CONSTANTS: &[&str] = &["pi", "tau", "time"];

/// Keys of the settings blocks.
pub const CAMERA_KEYS: &[&str] = &["position", "target", "up", "fov"];
pub const LIGHT_KEYS: &[&str] = &["direction", "position", "color", "intensity", "shadow"];
pub const MATERIAL_KEYS: &[&str] = &["color", "roughness", "metallic", "emission"];
pub const RENDER_KEYS: &[&str] =
    &["width", "height", "samples", "max_steps", "max_distance", "epsilon", "background", "ao", "fog"];

pub fn primitive(name: &str) -> Option<&'static PrimDef> {
    prim::ALL.iter().copied().find(|d| d.name == name)
}
/// The names of every primitive.
pub fn primitive_names() -> impl Iterator<Item = &'static str> {
    prim::ALL.iter().map(|d| d.name)
}
pub fn block_shape(name: &str) -> Option<&'static Signature> {
    BLOCK_SHAPES.iter().find(|s| s.name == name)
}
pub fn method(name: &str) -> Option<&'static Signature> {
    METHODS.iter().find(|s| s.name == name)
}
pub fn function(name: &str) -> Option<usize> {
    FUNCTIONS.iter().find(|(n, _)| *n == name).map(|(_, a)| *a)
}

/// Parameters as a signature shows them: `size, radius = 0`.
pub fn signature_text(params: &[ParamSpec]) -> String {
    params
        .iter()
        .map(|p| match p.default {
            Default::Required => p.name.to_string(),
            Default::Num(v) => format!("{} = {v}", p.name),
            Default::Vec3(v) => format!("{} = [{}, {}, {}]", p.name, v[0], v[1], v[2]),
            Default::None => format!("{}: …", p.name),
        })
        .collect::<Vec<_>>()
        .join(", ")
}
