//! The tables of built-in names: primitives, shape methods, block shapes, functions, constants.
//!
//! One table per kind, used by the elaborator to bind arguments, by diagnostics for "did you
//! mean", and by tests that check the grammar files list the same names.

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

#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    pub name: &'static str,
    pub ty: ArgTy,
    pub default: Default,
}

const fn req(name: &'static str, ty: ArgTy) -> ParamSpec {
    ParamSpec { name, ty, default: Default::Required }
}
const fn num(name: &'static str, v: f64) -> ParamSpec {
    ParamSpec { name, ty: ArgTy::Num, default: Default::Num(v) }
}
const fn int(name: &'static str, v: f64) -> ParamSpec {
    ParamSpec { name, ty: ArgTy::Int, default: Default::Num(v) }
}
const fn opt(name: &'static str, ty: ArgTy) -> ParamSpec {
    ParamSpec { name, ty, default: Default::None }
}

pub struct Signature {
    pub name: &'static str,
    pub params: &'static [ParamSpec],
}

use ArgTy::*;

/// Primitives of contract §5, with their positional order and defaults.
pub const PRIMITIVES: &[Signature] = &[
    Signature { name: "sphere", params: &[req("radius", Num)] },
    Signature { name: "box", params: &[req("size", Vec3), num("radius", 0.0)] },
    Signature { name: "box_frame", params: &[req("size", Vec3), req("thickness", Num)] },
    Signature { name: "torus", params: &[req("major", Num), req("minor", Num)] },
    Signature { name: "link", params: &[req("length", Num), req("major", Num), req("minor", Num)] },
    Signature { name: "cylinder", params: &[req("radius", Num), req("height", Num)] },
    Signature { name: "cone", params: &[req("radius", Num), req("height", Num), num("top", 0.0)] },
    Signature { name: "capsule", params: &[req("radius", Num), req("height", Num)] },
    Signature {
        name: "plane",
        params: &[ParamSpec { name: "normal", ty: Vec3, default: Default::Vec3([0.0, 1.0, 0.0]) }, num("offset", 0.0)],
    },
    Signature { name: "ellipsoid", params: &[req("radii", Vec3)] },
    Signature { name: "octahedron", params: &[req("radius", Num)] },
    Signature { name: "hex_prism", params: &[req("radius", Num), req("height", Num)] },
    Signature { name: "tri_prism", params: &[req("radius", Num), req("height", Num)] },
    Signature { name: "pyramid", params: &[req("base", Num), req("height", Num)] },
    Signature { name: "gyroid", params: &[num("scale", 1.0), num("thickness", 0.1)] },
    Signature { name: "mandelbulb", params: &[num("power", 8.0), int("iterations", 8.0)] },
    Signature { name: "menger", params: &[num("size", 2.0), int("iterations", 4.0)] },
    Signature { name: "sierpinski", params: &[num("size", 1.0), int("iterations", 8.0)] },
];

/// Shapes written with a `{ … }` block: their named arguments.
pub const BLOCK_SHAPES: &[Signature] = &[
    Signature {
        name: "union",
        params: &[opt("smooth", Num), opt("chamfer", Num), opt("round", Num), opt("stairs", Num), opt("steps", Num)],
    },
    Signature {
        name: "intersection",
        params: &[opt("smooth", Num), opt("chamfer", Num), opt("round", Num), opt("stairs", Num), opt("steps", Num)],
    },
    Signature {
        name: "difference",
        params: &[opt("smooth", Num), opt("chamfer", Num), opt("round", Num), opt("stairs", Num), opt("steps", Num)],
    },
    Signature { name: "field", params: &[num("lipschitz", 1.0)] },
];

/// Postfix methods on shapes, contract §7.
pub const METHODS: &[Signature] = &[
    Signature { name: "translate", params: &[req("v", Vec3)] },
    Signature { name: "rotate", params: &[req("v", NumOrVec3), opt("axis", Vec3)] },
    Signature { name: "scale", params: &[req("s", NumOrVec3)] },
    Signature { name: "mirror", params: &[req("v", Vec3)] },
    Signature { name: "repeat", params: &[req("spacing", Vec3), opt("count", Vec3)] },
    Signature { name: "repeat_polar", params: &[req("n", Num)] },
    Signature { name: "twist", params: &[req("k", Num)] },
    Signature { name: "bend", params: &[req("k", Num)] },
    Signature { name: "elongate", params: &[req("v", Vec3)] },
    Signature { name: "round", params: &[req("r", Num)] },
    Signature { name: "onion", params: &[req("t", Num)] },
    Signature { name: "displace", params: &[req("expr", Num), num("lipschitz", 1.0)] },
    Signature { name: "material", params: &[req("name", Any)] },
    Signature { name: "color", params: &[req("c", Vec3)] },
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

pub fn primitive(name: &str) -> Option<&'static Signature> {
    PRIMITIVES.iter().find(|s| s.name == name)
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
