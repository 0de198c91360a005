//! Random programs, grammar-aware: [`shape`] gives mostly valid shapes (every primitive kind the
//! generator knows, transforms, blends, loops, run-time `time` and a param `w`), [`program`]
//! wraps one in a scene and sometimes breaks it. Shared by `crates/sdfc-wgsl/tests/generated.rs`
//! (robustness) and `tests/it/differential.rs` (the evaluators against each other).

#![allow(dead_code)]

use proptest::prelude::*;

pub fn atom() -> impl Strategy<Value = String> {
    prop_oneof![
        (-3.0f64..3.0).prop_map(|v| format!("{v:.2}")),
        Just("0".to_string()),
        Just("1e30".to_string()),
        Just("[1, 2, 3]".to_string()),
        Just("#fa0".to_string()),
        Just("time".to_string()),
        Just("pi".to_string()),
        Just("p".to_string()),
        Just("x".to_string()),
        Just("w".to_string()),
    ]
}

pub fn expr() -> impl Strategy<Value = String> {
    atom().prop_recursive(3, 16, 3, |inner| {
        prop_oneof![
            (inner.clone(), prop::sample::select(vec!["+", "-", "*", "/", "%", "|", "&"]), inner.clone())
                .prop_map(|(a, o, b)| format!("{a} {o} {b}")),
            (
                prop::sample::select(vec![
                    "sin",
                    "sqrt",
                    "abs",
                    "length",
                    "normalize",
                    "floor",
                    "min",
                    "clamp",
                    "noise",
                    "fbm",
                    "worley",
                    "mod"
                ]),
                prop::collection::vec(inner.clone(), 0..4)
            )
                .prop_map(|(f, a)| format!("{f}({})", a.join(", "))),
            (
                prop::sample::select(vec!["sphere", "box", "torus", "cylinder", "cone", "gyroid", "menger", "plane", "field"]),
                prop::collection::vec(inner.clone(), 0..3)
            )
                .prop_map(|(f, a)| if f == "field" {
                    format!("field {{ {} }}", a.join(" + "))
                } else {
                    format!("{f}({})", a.join(", "))
                }),
            (
                inner.clone(),
                prop::sample::select(vec![
                    "translate",
                    "rotate",
                    "scale",
                    "twist",
                    "repeat",
                    "round",
                    "onion",
                    "displace",
                    "xz",
                    "material"
                ]),
                inner.clone()
            )
                .prop_map(|(r, m, a)| format!("({r}).{m}({a})")),
            (prop::collection::vec(inner.clone(), 0..3), prop::sample::select(vec!["union", "intersection(smooth: 0.1)", "difference"]))
                .prop_map(|(v, b)| format!("{b} {{ {} }}", v.join(" "))),
            (inner.clone(), 0u32..5).prop_map(|(e, n)| format!("union {{ for i in 0..{n} {{ sphere(0.2).translate([i, 0, 0]) {e} }} }}")),
        ]
    })
}

/// Mostly well-formed shapes, so that the compile-and-validate path is exercised.
/// A profile (contract §5b): 2D leaves, their methods and combinations.
pub fn profile() -> impl Strategy<Value = String> {
    let n = || (0.1f64..1.2).prop_map(|v| format!("{v:.2}"));
    let leaf = prop_oneof![
        n().prop_map(|r| format!("circle({r})")),
        (n(), n()).prop_map(|(a, b)| format!("rectangle([{a}, {b}], radius: 0.05)")),
        (n(), n()).prop_map(|(a, b)| format!("segment([-{a}, 0], [{b}, 0.3], 0.1)")),
    ];
    leaf.prop_recursive(2, 6, 3, move |inner| {
        prop_oneof![
            (
                inner.clone(),
                prop::sample::select(vec![
                    ".translate([0.3, w])",
                    ".rotate(30)",
                    ".scale(1.3)",
                    ".mirror([1, 0])",
                    ".round(0.05)",
                    ".onion(0.03)"
                ])
            )
                .prop_map(|(s, m)| format!("{s}{m}")),
            (inner.clone(), inner.clone(), prop::sample::select(vec!["|", "&", "-"])).prop_map(|(a, b, o)| format!("({a} {o} {b})")),
            prop::collection::vec(inner.clone(), 1..3).prop_map(|v| format!("union(smooth: 0.1) {{ {} }}", v.join(" "))),
        ]
    })
}

pub fn shape() -> impl Strategy<Value = String> {
    let n = || (0.1f64..1.5).prop_map(|v| format!("{v:.2}"));
    let prim = prop_oneof![
        n().prop_map(|r| format!("sphere({r})")),
        (n(), n()).prop_map(|(a, b)| format!("box([{a}, {b}, 1], radius: 0.05)")),
        (n(), n()).prop_map(|(a, b)| format!("torus({a}, {b})")),
        (n(), n()).prop_map(|(a, b)| format!("cone({a}, {b}, top: 0.1)")),
        Just("menger(1, 2)".to_string()),
        Just("mandelbulb(8, 4)".to_string()),
        Just("intersection { gyroid(3, 0.2) sphere(1) }".to_string()),
        n().prop_map(|r| format!("field(lipschitz: 2) {{ length(p) - {r} + 0.1 * sin(5 * p.x + time) }}")),
        n().prop_map(|r| format!("sphere({r}).displace(0.05 * sin(9 * p.y), lipschitz: 0.5)")),
        n().prop_map(|r| format!("sphere({r}).displace(0.05 * fbm(p * 3, 3) + 0.02 * worley(p * 4), lipschitz: 1)")),
        // Point-level `let`s sharing values, long enough that the CPU runs them as one
        // expression tape and the WGSL as parts.
        prop::collection::vec((n(), n()), 8..30).prop_map(|balls| {
            let mut body = String::from("field { let v0 = length(p) - 0.3; ");
            for (k, (x, r)) in balls.iter().enumerate() {
                let (a, b) = (format!("v{k}"), format!("v{}", k / 2));
                body.push_str(&format!("let v{} = min({a}, max(length(p - [{x}, 0, {r}]) - {r} * 0.5, -{b})); ", k + 1));
            }
            format!("{body}v{} }}", balls.len())
        }),
        (n(), n()).prop_map(|(r, h)| format!("profile {{ let c = clamp(p.x, -{r}, {r}); length(p - [c, 0]) - 0.2 }}.extrude({h})")),
        (profile(), n()).prop_map(|(f, h)| format!("{f}.extrude({h})")),
        (profile(), n()).prop_map(|(f, o)| format!("{f}.revolve({o})")),
    ];
    // Blocks of several primitives under one warp each: the members' code meets in the block's
    // body (a class of emitter bugs lived there).
    let leaves = prim.clone();
    prim.prop_recursive(3, 12, 3, move |inner| {
        let warps =
            vec![".twist(30)", ".bend(20)", ".repeat_polar(5)", ".elongate([0.2, 0, 0])", ".scale([1, 2, 1])", ".rotate([10, 20, 30])"];
        let blocks = vec!["union", "union(smooth: 0.2)", "intersection(chamfer: 0.1)", "difference(round: 0.05)"];
        prop_oneof![
            (prop::collection::vec((leaves.clone(), prop::sample::select(warps)), 2..4), prop::sample::select(blocks))
                .prop_map(|(v, b)| format!("{b} {{ {} }}", v.iter().map(|(s, w)| format!("{s}{w}")).collect::<Vec<_>>().join(" "))),
            (
                inner.clone(),
                prop::sample::select(vec![
                    ".translate([0.5, 0, w])",
                    ".rotate([10, 20, 30])",
                    ".rotate(45, axis: [1, 1, 0])",
                    ".scale([1, 2, 1])",
                    ".twist(30)",
                    ".bend(20)",
                    ".repeat([2, 0, 0], count: 3)",
                    ".repeat_polar(5)",
                    ".mirror([1, 0, 0])",
                    ".elongate([0.2, 0, 0])",
                    ".round(0.05)",
                    ".onion(0.02)",
                    ".color(#f80)",
                    ".scale(1.5)",
                ])
            )
                .prop_map(|(s, m)| format!("{s}{m}")),
            (
                prop::collection::vec(inner.clone(), 1..4),
                prop::sample::select(vec![
                    "union",
                    "union(smooth: 0.2)",
                    "intersection(chamfer: 0.1)",
                    "difference(round: 0.05)",
                    "union(stairs: 0.2, steps: 3)"
                ])
            )
                .prop_map(|(v, b)| format!("{b} {{ {} }}", v.join(" "))),
            (inner.clone(), inner.clone(), prop::sample::select(vec!["|", "&", "-"])).prop_map(|(a, b, o)| format!("({a} {o} {b})")),
            (inner.clone(), 1u32..4).prop_map(|(e, k)| format!("union {{ for i in 0..{k} {{ ({e}).translate([i * 2, 0, 0]) }} }}")),
        ]
    })
}

pub fn program() -> impl Strategy<Value = String> {
    (shape(), expr(), 0u32..8, prop::sample::select(vec!["}", "{", "let", ")", "scene", "..", "#zz", "1e999"])).prop_map(|(body, e, mutate, junk)| {
        let base = format!("param w = 0.5 in 0..1\nscene {{ {body} }}");
        match mutate {
            // A bad token in the middle.
            0 => {
                let at = base.len() / 2;
                let at = (0..=at).rev().find(|&i| base.is_char_boundary(i)).unwrap_or(0);
                format!("{}{junk}{}", &base[..at], &base[at..])
            }
            // An arbitrary (often ill-typed) expression as a child or a let.
            1 => format!("let x = {e}\n{base}"),
            2 => format!("param w = 0.5 in 0..1\nscene {{ {body} {e} }}"),
            // The environment, the lens and the shutter around a valid body.
            3 => format!("sky {{ color: [abs(d.x), 0.5 + 0.5 * d.y, w] }}\ncamera {{ aperture: 0.05, focus: 4 }}\nrender {{ shutter: 0.1 }}\n{base}"),
            4 => format!("sky {{ zenith: [0.2, 0.3, w], ground: [0.1, 0.1, 0.1] }}\ncamera {{ position: [3, 3, 3], orthographic: 4 }}\n{base}"),
            // A volume (run-time density and colour) through the scene.
            6 => format!("volume {{ shape: ({body}).translate([0, 1, 0]), falloff: 0.1, scattering: 3, step: 0.1 }}\n{base}"),
            5 => format!("volume {{ density: w * (0.5 + 0.5 * noise(p * 3)), scattering: 2, absorption: {e}, color: [1, w, 0.5], anisotropy: 0.3, center: [0, 0, 0], size: [3, 2, 3], falloff: 0.2, step: 0.1 }}\n{base}"),
            _ => base,
        }
    })
}
