//! The tables of built-in names: shape methods, block shapes, functions, constants and settings
//! keys. Primitives have a file each in [`crate::prim`]; [`primitive`] looks them up.
//!
//! One table per kind, used by the elaborator to bind arguments, by diagnostics for "did you
//! mean", by the language server for hover and completion, and by tests that check the grammar
//! files list the same names.

use crate::prim::{self, PrimDef};

pub use crate::params::{ArgTy, Default, Domain, MIN_POSITIVE, ParamSpec};

const fn req(name: &'static str, ty: ArgTy) -> ParamSpec {
    ParamSpec { name, ty, default: Default::Required, domain: Domain::Any, constant: false }
}
const fn num(name: &'static str, v: f64) -> ParamSpec {
    ParamSpec { name, ty: ArgTy::Num, default: Default::Num(v), domain: Domain::Any, constant: false }
}
const fn opt(name: &'static str, ty: ArgTy) -> ParamSpec {
    ParamSpec { name, ty, default: Default::None, domain: Domain::Any, constant: false }
}

#[derive(Clone)]
pub struct Signature {
    pub name: &'static str,
    /// One sentence: what it does (hover text).
    pub summary: &'static str,
    pub params: &'static [ParamSpec],
}

use ArgTy::*;

/// The named arguments of a combination block: each blend of [`crate::blend`] and the blends'
/// second arguments, in the registry's order.
static BLEND_PARAMS: std::sync::LazyLock<Vec<ParamSpec>> = std::sync::LazyLock::new(|| {
    let blends = crate::blend::BLENDS.iter().map(|b| opt(b.name, Num));
    let seconds = crate::blend::BLENDS.iter().filter_map(|b| b.second).map(|(name, _)| opt(name, Num));
    blends.chain(seconds).collect()
});

/// Shapes written with a `{ … }` block: their named arguments.
pub static BLOCK_SHAPES: std::sync::LazyLock<Vec<Signature>> = std::sync::LazyLock::new(|| {
    vec![
        Signature { name: "union", summary: "The union of the shapes in the block (hard, or with one blend).", params: &BLEND_PARAMS },
        Signature {
            name: "intersection",
            summary: "The intersection of the shapes in the block (hard, or with one blend).",
            params: &BLEND_PARAMS,
        },
        Signature {
            name: "difference",
            summary: "The first shape of the block minus each of the others (hard, or with one blend).",
            params: &BLEND_PARAMS,
        },
        Signature {
            name: "field",
            summary: "A distance written as an expression of the point `p`; `lipschitz` bounds its gradient.",
            params: FIELD_PARAMS,
        },
        Signature {
            name: "value",
            summary: "The value of the expression at the end of the block, after the block's `let`s (each evaluated once): a function's body or a displacement with names of its own.",
            params: &[],
        },
        Signature {
            name: "profile",
            summary: "A 2D profile written as an expression of the point `p` (a vec2); `lipschitz` bounds its gradient.",
            params: FIELD_PARAMS,
        },
    ]
});

const FIELD_PARAMS: &[ParamSpec] = &[num("lipschitz", 1.0)];

/// The methods that are not warps and come before them in [`METHODS`]: the rigid motions and
/// scales.
const MOVES: &[Signature] = &[
    Signature { name: "translate", summary: "Moves the shape by `v`.", params: &[req("v", Vec3)] },
    Signature {
        name: "rotate",
        summary: "Rotates the shape: by `v.x` about X, then the fixed Y, then the fixed Z (degrees); or by an angle about `axis`.",
        params: &[req("v", NumOrVec3), opt("axis", Vec3)],
    },
    Signature { name: "scale", summary: "Scales the shape: exact for a number, a bound for a vector.", params: &[req("s", NumOrVec3)] },
];

/// The methods that change the distance or the material, after the warps in [`METHODS`].
const MODIFIERS: &[Signature] = &[
    Signature { name: "round", summary: "Rounds the shape by `r`: `d - r`.", params: &[req("r", Num)] },
    Signature { name: "onion", summary: "A shell of wall thickness `2t`: `abs(d) - t`.", params: &[req("t", Num)] },
    Signature {
        name: "displace",
        summary: "Adds `expr` (an expression of the local point `p`) to the distance; `lipschitz` bounds its gradient.",
        params: &[req("expr", Num), num("lipschitz", 1.0)],
    },
    Signature {
        name: "extrude",
        summary: "Lifts a profile into a solid: the profile in the XY plane swept along Z from `-height / 2` to `height / 2` (exact when the profile is).",
        params: &[req("height", Num)],
    },
    Signature { name: "material", summary: "Gives the shape a declared material.", params: &[req("name", Any)] },
    Signature { name: "color", summary: "Gives the shape an anonymous material of colour `c`.", params: &[req("c", Vec3)] },
];

/// Postfix methods on shapes (contract §7): the moves, every warp of [`crate::warp`] in its
/// registry's order, and the modifiers.
pub static METHODS: std::sync::LazyLock<Vec<Signature>> = std::sync::LazyLock::new(|| {
    let warps = crate::warp::ALL.iter().map(|w| Signature { name: w.name, summary: w.summary, params: w.params });
    MOVES.iter().map(Signature::clone).chain(warps).chain(MODIFIERS.iter().map(Signature::clone)).collect()
});

/// The methods a profile takes (contract §5b); `extrude` and `revolve` make it a solid and are
/// not shape methods.
pub const PROFILE_METHODS: &[&str] = &["translate", "rotate", "scale", "mirror", "round", "onion", "extrude", "revolve"];

/// A built-in function on numbers and vectors: numbers broadcast and vectors go component-wise,
/// except where the summary says otherwise.
pub struct Function {
    pub name: &'static str,
    /// The parameters as the book and hover show them: `x, lo, hi`.
    pub params: &'static str,
    pub summary: &'static str,
}

impl Function {
    pub fn arity(&self) -> usize {
        self.params.split(", ").count()
    }
}

/// Every built-in function, in the order of the book's table.
pub const FUNCTIONS: &[Function] = &[
    Function { name: "abs", params: "x", summary: "The absolute value." },
    Function { name: "sign", params: "x", summary: "-1, 0 or 1, as `x` is negative, zero or positive." },
    Function { name: "floor", params: "x", summary: "The largest whole number not above `x`." },
    Function { name: "ceil", params: "x", summary: "The smallest whole number not below `x`." },
    Function { name: "fract", params: "x", summary: "`x - floor(x)`." },
    Function { name: "mod", params: "x, y", summary: "The floored remainder `x - y · floor(x / y)`, the same as `x % y`." },
    Function { name: "min", params: "a, b", summary: "The smaller of the two." },
    Function { name: "max", params: "a, b", summary: "The larger of the two." },
    Function { name: "clamp", params: "x, lo, hi", summary: "`min(max(x, lo), hi)`." },
    Function { name: "mix", params: "a, b, t", summary: "`a + (b - a) · t`." },
    Function { name: "step", params: "edge, x", summary: "0 where `x < edge`, else 1." },
    Function {
        name: "smoothstep",
        params: "lo, hi, x",
        summary: "The cubic Hermite step from 0 at `lo` to 1 at `hi`: `t · t · (3 - 2t)` with `t = clamp((x - lo) / (hi - lo), 0, 1)`.",
    },
    Function { name: "sqrt", params: "x", summary: "The square root." },
    Function { name: "pow", params: "x, y", summary: "`x` to the power `y`." },
    Function { name: "exp", params: "x", summary: "e to the power `x`." },
    Function { name: "log", params: "x", summary: "The natural logarithm." },
    Function { name: "sin", params: "x", summary: "The sine of `x` in radians." },
    Function { name: "cos", params: "x", summary: "The cosine of `x` in radians." },
    Function { name: "tan", params: "x", summary: "The tangent of `x` in radians." },
    Function { name: "asin", params: "x", summary: "The arcsine, in radians." },
    Function { name: "acos", params: "x", summary: "The arccosine, in radians." },
    Function { name: "atan", params: "x", summary: "The arctangent, in radians." },
    Function { name: "atan2", params: "y, x", summary: "The angle of the point `(x, y)` from the +x axis, in radians, from -π to π." },
    Function { name: "length", params: "v", summary: "The Euclidean length of a vector (of a number: its absolute value)." },
    Function { name: "distance", params: "a, b", summary: "`length(a - b)`." },
    Function { name: "dot", params: "a, b", summary: "The dot product." },
    Function { name: "cross", params: "a, b", summary: "The cross product of two vec3s." },
    Function { name: "normalize", params: "v", summary: "`v / length(v)`." },
    Function { name: "radians", params: "degrees", summary: "Degrees to radians." },
    Function {
        name: "noise",
        params: "p",
        summary: "Gradient noise of the vec3 `p`, from about -1 to 1, 0 at whole-number points (the formula is in the reference).",
    },
    Function {
        name: "fbm",
        params: "p, octaves, lacunarity = 2, gain = 0.5",
        summary: "Fractal noise: the sum over `k < octaves` (a whole number from 1 to 16) of `gain^k · noise(lacunarity^k · p)`.",
    },
    Function {
        name: "worley",
        params: "p",
        summary: "Cellular noise: the distance from the vec3 `p` to the nearest of one feature point per unit cell, from 0 to about 1.",
    },
    Function { name: "degrees", params: "radians", summary: "Radians to degrees." },
];

/// Built-in constants and run-time values.
pub const CONSTANTS: &[&str] = &["pi", "tau", "time"];

/// Every built-in name that is not a call, with what it is (hover text): the constants, and the
/// point and direction that fields, materials and skies are written in.
pub const NAMES: &[(&str, &str)] = &[
    ("pi", "π, 3.14159…"),
    ("tau", "τ = 2π, 6.28318…"),
    ("time", "The time of the frame in seconds (a run-time value: `sdfc render --time`, the preview's scrubber)."),
    (
        "p",
        "The point, inside `field { … }`, `.displace(…)`, `.color(…)` and `material` blocks (in the local coordinates of the shape), and `volume` blocks (in the scene's).",
    ),
    ("d", "The unit view direction, inside `sky { color: … }`."),
];

/// What each settings block is, for the keys' hover and completion.
pub const SETTINGS_BLOCKS: &[(&str, &[&str])] = &[
    ("camera", CAMERA_KEYS),
    ("light", LIGHT_KEYS),
    ("material", MATERIAL_KEYS),
    ("sky", SKY_KEYS),
    ("volume", VOLUME_KEYS),
    ("render", RENDER_KEYS),
];

/// Keys of the settings blocks.
pub const CAMERA_KEYS: &[&str] = &["position", "target", "up", "fov", "aperture", "focus", "orthographic"];
pub const LIGHT_KEYS: &[&str] = &["direction", "position", "color", "intensity", "shadow"];
pub const MATERIAL_KEYS: &[&str] = &["color", "roughness", "metallic", "emission"];
pub const SKY_KEYS: &[&str] = &["zenith", "horizon", "ground", "color"];
pub const VOLUME_KEYS: &[&str] = &[
    "density",
    "shape",
    "absorption",
    "scattering",
    "color",
    "emission",
    "emission_strength",
    "anisotropy",
    "center",
    "size",
    "falloff",
    "step",
];
pub const RENDER_KEYS: &[&str] =
    &["width", "height", "samples", "max_steps", "max_distance", "epsilon", "background", "ao", "fog", "shutter", "mesh_cells"];

pub fn primitive(name: &str) -> Option<&'static PrimDef> {
    prim::ALL.iter().copied().find(|d| d.name == name)
}
/// The names of every primitive.
pub fn primitive_names() -> impl Iterator<Item = &'static str> {
    prim::ALL.iter().map(|d| d.name).chain(SHAPES_NOT_IN_THE_REGISTRY.iter().map(|&(name, _)| name))
}

/// Shapes called like primitives that the elaborator lowers itself: `polygon` takes any number
/// of vertices (`sdfc-elaborate`, `polygon.rs`), `mesh` a file's path (`meshes.rs`, and
/// [`crate::imported`]).
/// Each with its parameters as a signature shows them.
pub const SHAPES_NOT_IN_THE_REGISTRY: &[(&str, &str)] = &[("polygon", "v0, v1, v2, …"), ("mesh", "path"), ("levelset", "path")];
pub fn block_shape(name: &str) -> Option<&'static Signature> {
    BLOCK_SHAPES.iter().find(|s| s.name == name)
}
pub fn method(name: &str) -> Option<&'static Signature> {
    METHODS.iter().find(|s| s.name == name)
}
pub fn function(name: &str) -> Option<usize> {
    FUNCTIONS.iter().find(|f| f.name == name).map(Function::arity)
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
