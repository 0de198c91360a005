//! The evaluators held to each other: the f64 tree evaluator (the contract's reference) against
//! the emitted WGSL evaluated on the GPU (f32, lavapipe in CI), for every primitive, blend and
//! method in the registries (table-driven: a new one joins automatically, or fails until it has
//! an entry), and for generated programs at every optimization level; and the culled unions'
//! record buffer decoded on the CPU against the children it stands for.
//!
//! Many scenes share one GPU pipeline: each scene's distance function is emitted with its own
//! prefix into one module, and each point carries the index of its scene.

use crate::support::programs;
use proptest::strategy::{Strategy, ValueTree};
use sdfc_elaborate::{NoImports, elaborate};
use sdfc_eval::Evaluator;
use sdfc_ir::builtins::{ArgTy, Default as Given, Domain};
use sdfc_ir::opt::{OptLevel, optimize};
use sdfc_ir::{Scene, SceneInfo};
use sdfc_syntax::FileId;

/// A deterministic generator of numbers (the tests must be repeatable).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// One scene to compare, with its run-time inputs and where to sample it.
struct Case {
    name: String,
    scene: Scene,
    time: f64,
    /// Points may be off by this share of outliers: fractals and folding operations have points
    /// where f32 and f64 take different branches of a discontinuous formula.
    outliers: f64,
}

fn compile(name: &str, src: &str, time: f64, outliers: f64) -> Case {
    let el = elaborate(FileId(0), src, &mut NoImports);
    let scene = el.scene.unwrap_or_else(|| panic!("{name}: {src} does not compile: {:?}", el.diagnostics));
    Case { name: name.to_string(), scene, time, outliers }
}

/// Sample points: half uniform in the scene's bounds (grown by a fifth, or a box of side 4 if
/// unbounded), half pulled to the surface by Newton steps on the f64 distance.
fn sample(case: &Case, rng: &mut Rng, n: usize) -> Vec<[f64; 3]> {
    let info = SceneInfo::of(&case.scene);
    let (lo, hi) = match info.root_bounds(&case.scene) {
        Some(b) => {
            let g: [f64; 3] = std::array::from_fn(|i| 0.2 * (b.max[i] - b.min[i]).max(0.5));
            (std::array::from_fn(|i| b.min[i] - g[i]), std::array::from_fn(|i| b.max[i] + g[i]))
        }
        None => ([-2.0; 3], [2.0; 3]),
    };
    let ev = Evaluator::with_inputs(&case.scene, case.time, case.scene.default_params());
    (0..n)
        .map(|k| {
            let mut p: [f64; 3] = std::array::from_fn(|i| rng.range(lo[i], hi[i]));
            if k % 2 == 1 {
                for _ in 0..4 {
                    let d = ev.distance(p);
                    let h = 1e-6;
                    let g: [f64; 3] = std::array::from_fn(|i| {
                        let mut q = p;
                        q[i] += h;
                        (ev.distance(q) - d) / h
                    });
                    let g2 = g.iter().map(|x| x * x).sum::<f64>();
                    if !(g2 > 1e-12) || !d.is_finite() {
                        break;
                    }
                    p = std::array::from_fn(|i| p[i] - d * g[i] / g2);
                }
            }
            p
        })
        .collect()
}

/// The distance functions of `cases` in one WGSL module, the point-evaluation entry point
/// choosing the scene by the point's fourth component.
fn module(cases: &[Case]) -> String {
    let mut wgsl = String::new();
    let mut switch = String::new();
    for (i, c) in cases.iter().enumerate() {
        let info = SceneInfo::of(&c.scene);
        let lib = sdfc_wgsl::emit_library(&c.scene, &info).text;
        // The distance needs nothing from the settings and shading that follow.
        let end = lib.find("// ---- the scene's render settings").unwrap();
        let prefix = format!("c{i}");
        wgsl.push_str(&sdfc_wgsl::flavour::apply_prefix(&lib[..end], &prefix));
        let params: String = c.scene.default_params().iter().map(|p| format!(", {}", sdfc_wgsl::emit::lit(*p))).collect();
        switch.push_str(&format!(
            "        case {i}u: {{\n            d = c{i}_distance(q.xyz, C{i}Inputs({}{params}));\n        }}\n",
            sdfc_wgsl::emit::lit(c.time)
        ));
    }
    wgsl.push_str(&format!(
        "struct SdfcEvalFrame {{\n    count: u32,\n    time: f32,\n    _pad0: u32,\n    _pad1: u32,\n    params: array<vec4<f32>, 1>,\n}}\n\
         @group(0) @binding(0) var<uniform> sdfc_eval: SdfcEvalFrame;\n\
         @group(0) @binding(1) var<storage, read> sdfc_points: array<vec4<f32>>;\n\
         @group(0) @binding(2) var<storage, read_write> sdfc_out: array<f32>;\n\
         @compute @workgroup_size(64, 1, 1)\n\
         fn sdfc_eval_main(@builtin(global_invocation_id) gid: vec3<u32>) {{\n    if (gid.x >= sdfc_eval.count) {{\n        return;\n    }}\n    \
         let q = sdfc_points[gid.x];\n    var d = 0.0;\n    switch u32(q.w) {{\n{switch}        default: {{}}\n    }}\n    sdfc_out[gid.x] = d;\n}}\n"
    ));
    wgsl
}

/// Evaluates every case on the CPU (f64) and on the GPU (f32) at its sample points; returns
/// the cases whose share of points off by more than 1e-3 × max(1, |d|) exceeds their allowance.
fn compare(cases: &[Case], points_per_case: usize, seed: u64) -> Vec<String> {
    let gpu = sdfc_render::Gpu::new(&Default::default()).expect("a GPU adapter (lavapipe in CI)");
    let mut rng = Rng(seed);
    let mut pts4 = vec![];
    let mut want = vec![];
    for (i, c) in cases.iter().enumerate() {
        let ev = Evaluator::with_inputs(&c.scene, c.time, c.scene.default_params());
        for p in sample(c, &mut rng, points_per_case) {
            pts4.push([p[0] as f32, p[1] as f32, p[2] as f32, i as f32]);
            // The reference at the point the GPU sees, rounded to f32.
            want.push(ev.distance([p[0] as f32 as f64, p[1] as f32 as f64, p[2] as f32 as f64]));
        }
    }
    let wgsl = module(cases);
    sdfc_wgsl::validate(&wgsl).unwrap_or_else(|e| panic!("the comparison module does not validate: {e}"));
    let got = gpu.eval_points4(&wgsl, &[], 0.0, &pts4).unwrap();
    let mut failures = vec![];
    for (i, c) in cases.iter().enumerate() {
        let range = i * points_per_case..(i + 1) * points_per_case;
        let mut bad = vec![];
        for k in range {
            let (w, g) = (want[k], got[k] as f64);
            let ok = if w.is_finite() { (g - w).abs() <= 1e-3 * w.abs().max(1.0) } else { g.abs() > 1e9 || g.is_infinite() };
            if !ok {
                bad.push(format!("({:.4}, {:.4}, {:.4}): f64 {w}, GPU {g}", pts4[k][0], pts4[k][1], pts4[k][2]));
            }
        }
        if bad.len() as f64 > c.outliers * points_per_case as f64 {
            failures.push(format!(
                "{}: {} of {points_per_case} points differ, e.g. {}",
                c.name,
                bad.len(),
                bad[..bad.len().min(3)].join("; ")
            ));
        }
    }
    failures
}

/// Random valid arguments for a primitive: around each default, in each domain.
fn random_call(def: &sdfc_ir::prim::PrimDef, rng: &mut Rng) -> String {
    let args: Vec<String> = def
        .params
        .iter()
        .map(|p| {
            let num = |rng: &mut Rng| match (p.default, p.domain) {
                (Given::Num(d), Domain::Any) => d + rng.range(-0.5, 0.5) * d.abs().max(0.5),
                (_, Domain::Any) => rng.range(-0.5, 1.0),
                (Given::Num(d), _) if d > 0.0 => d * rng.range(0.5, 1.5),
                _ => rng.range(0.15, 1.0),
            };
            let value = match p.ty {
                ArgTy::Int => {
                    let max = match p.default {
                        Given::Num(d) => d,
                        _ => 4.0,
                    };
                    format!("{}", 1 + (rng.next() * max) as u32)
                }
                ArgTy::Vec2 if p.domain == Domain::Any => format!("[{:.3}, {:.3}]", rng.range(-0.8, 0.8), rng.range(-0.8, 0.8)),
                ArgTy::Vec2 => format!("[{:.3}, {:.3}]", rng.range(0.3, 1.4), rng.range(0.3, 1.4)),
                ArgTy::Vec3 if p.default == Given::Required => {
                    format!("[{:.3}, {:.3}, {:.3}]", rng.range(0.3, 1.4), rng.range(0.3, 1.4), rng.range(0.3, 1.4))
                }
                ArgTy::Vec3 => format!("[{:.3}, {:.3}, {:.3}]", rng.range(-1.0, 1.0), rng.range(0.2, 1.0), rng.range(-1.0, 1.0)),
                _ => format!("{:.3}", num(rng)),
            };
            format!("{}: {value}", p.name)
        })
        .collect();
    format!("{}({})", def.name, args.join(", "))
}

#[test]
fn every_registered_primitive_agrees_on_cpu_and_gpu() {
    let mut rng = Rng(1);
    let mut cases = vec![];
    for def in sdfc_ir::prim::ALL {
        let iterates = def.params.iter().any(|p| p.ty == ArgTy::Int);
        for k in 0..3 {
            // Random arguments may break a check beyond the domains (a rectangle's radius).
            let mut call = random_call(def, &mut rng);
            while elaborate(FileId(0), &format!("scene {{ {call}{} }}", if def.profile { ".extrude(1)" } else { "" }), &mut NoImports)
                .scene
                .is_none()
            {
                call = random_call(def, &mut rng);
            }
            // A profile is lifted, both ways (contract §5b).
            if def.profile {
                let lift = if k == 1 { ".revolve(0.6)" } else { ".extrude(0.8)" };
                let src = format!("scene {{ {call}{lift} }}");
                cases.push(compile(&format!("{} #{k}: {src}", def.name), &src, 0.0, 0.0));
                continue;
            }
            // Infinite shapes are intersected with a ball, as scenes use them.
            let alone = compile(def.name, &format!("scene {{ {call} }}"), 0.0, 0.0);
            let bounded = SceneInfo::of(&alone.scene).root_bounds(&alone.scene).is_some();
            let src = if bounded { format!("scene {{ {call} }}") } else { format!("scene {{ intersection {{ {call} sphere(1.5) }} }}") };
            cases.push(compile(&format!("{} #{k}: {src}", def.name), &src, 0.0, if iterates { 0.03 } else { 0.0 }));
        }
    }
    let failures = compare(&cases, 256, 7);
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// `polygon` (lowered to an expression by the elaborator) agrees on the CPU and the GPU,
/// extruded and revolved, with constant and run-time vertices.
#[test]
fn polygons_agree_on_cpu_and_gpu() {
    let cases = vec![
        compile(
            "polygon extruded",
            "scene { polygon([0, 1], [0.3, 0.3], [1, 0.2], [0.4, -0.2], [0.6, -1], [0, -0.4], [-0.6, -1], [-0.4, -0.2], [-1, 0.2], [-0.3, 0.3]).extrude(0.4) }",
            0.0,
            0.0,
        ),
        compile("polygon revolved", "scene { polygon([0, -0.5], [0.6, -0.5], [0.2, 0], [0.5, 0.6], [0, 0.6]).revolve(0.3) }", 0.0, 0.0),
        compile(
            "polygon at run time",
            "param w = 0.5 in 0..1\nscene { polygon([-w, -0.5], [w, -0.5], [0, 0.4 + w]).extrude(0.5) }",
            0.0,
            0.0,
        ),
    ];
    let failures = compare(&cases, 256, 17);
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// A field written as `lets` that share values, as a model exported from another tool is: `n`
/// values, each the one before combined with a circle around a point of the plane or with an
/// earlier value (the recent ones more often), the distance the minimum of the last few.
fn shared_lets_field(n: usize, seed: u64) -> String {
    let mut rng = Rng(seed);
    let circle = |rng: &mut Rng| {
        let (x, y, r) = (rng.range(-1.5, 1.5), rng.range(-1.5, 1.5), rng.range(0.05, 0.4));
        format!("(length(p.xy - [{x:.3}, {y:.3}]) - {r:.3})")
    };
    let mut body = format!("field {{\n    let v0 = {}\n", circle(&mut rng));
    for i in 1..n {
        let b = if rng.next() < 0.3 {
            circle(&mut rng)
        } else {
            let back = ((rng.next() * rng.next()) * i as f64) as usize + 1;
            format!("v{}", i.saturating_sub(back))
        };
        let a = format!("v{}", i - 1);
        let value = match (rng.next() * 4.0) as u32 {
            0 => format!("min({a}, {b})"),
            1 => format!("max({a}, -{b})"),
            2 => format!("max({a}, {b} - 0.05)"),
            _ => format!("0.5 * ({a} + {b})"),
        };
        body.push_str(&format!("    let v{i} = {value}\n"));
    }
    body.push_str(&format!("    min(min(v{}, v{}), max(v{}, abs(p.z) - 0.5))\n}}", n - 1, n - 2, n - 3));
    format!("scene {{\n{body}\n}}")
}

/// Point-level `let`s: fields written as DAGs of shared values agree on the CPU and the GPU.
/// The big one is printed as several parts (functions handing values over), the chain as 31
/// `let`s that each read the one before twice (a tree of two billion nodes, a DAG of ninety),
/// a profile written as an expression is extruded like any profile, and `value { … }` blocks
/// name values in a function's body and a displacement.
#[test]
fn fields_of_shared_lets_agree_on_cpu_and_gpu() {
    let chain: String = (0..30).map(|i| format!("let a{} = 0.5 * (a{i} + a{i} * a{i})\n", i + 1)).collect();
    let big = shared_lets_field(3 * sdfc_wgsl::emit::expr::PART_STATEMENTS, 23);
    let cases = vec![
        compile("a field of shared lets", &big, 0.0, 0.0),
        compile(
            "a chain of lets",
            &format!("scene {{ field {{\nlet a0 = clamp(abs(p.x) * 0.5, 0, 0.9)\n{chain}length(p) - 1 + 0.1 * a30 }} }}"),
            0.0,
            0.0,
        ),
        compile(
            "value blocks in a function and a displacement",
            "fn ring(q, r = 1) = value {\nlet d = length(q.xz) - r\nlength([d, q.y]) - 0.2\n}\n\
             scene { field { ring(p) } sphere(0.5).displace(value { let n = sin(9 * p.x) * sin(9 * p.z); 0.05 * n * n }, lipschitz: 1) }",
            0.0,
            0.0,
        ),
        compile(
            "a profile of lets",
            "param w = 0.5 in 0..1\nscene { profile { let q = abs(p) - [0.5, 0.3 * w]; length(max(q, 0)) + min(max(q.x, q.y), 0) }.extrude(0.4) }",
            0.0,
            0.0,
        ),
    ];
    let lib = sdfc_wgsl::emit_library(&cases[0].scene, &SceneInfo::of(&cases[0].scene)).text;
    assert!(lib.matches("fn sdfc_part").count() >= 3, "the big field is not printed as parts");
    let failures = compare(&cases, 512, 29);
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// The noise functions (`sdfc_ir::noise`: the same integer hash and formulas in f64 and in
/// WGSL) agree on the CPU and the GPU, in fields, displacements and under run-time inputs.
#[test]
fn noise_agrees_on_cpu_and_gpu() {
    let cases = vec![
        compile("noise field", "scene { field(lipschitz: 3) { length(p) - 1 + 0.3 * noise(p * 3) } }", 0.0, 0.0),
        compile(
            "fbm displace",
            "param w = 0.5 in 0..1\nscene { box(1.2).displace(0.1 * fbm(p * 2 + [time, 0, w], 5, 2.1, 0.45), lipschitz: 2) }",
            0.7,
            0.0,
        ),
        compile("worley field", "scene { intersection { field(lipschitz: 2) { worley(p * 2.5) - 0.3 } sphere(1.3) } }", 0.0, 0.0),
    ];
    let failures = compare(&cases, 512, 19);
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// Cases of the methods beyond each warp's own example ([`method_cases`]), applied to a shape
/// they can be tested on.
const METHOD_CASES: &[(&str, &str)] = &[
    ("translate", "box([0.6, 0.8, 0.5]).translate([0.3, -0.2, 0.1])"),
    ("rotate", "box([0.6, 0.8, 0.5]).rotate([20, 35, -50])"),
    ("rotate", "box([0.6, 0.8, 0.5]).rotate(40, axis: [1, 2, 0.5])"),
    ("scale", "box([0.6, 0.8, 0.5]).scale(1.3)"),
    ("scale", "box([0.6, 0.8, 0.5]).scale([1.3, 0.7, 1])"),
    ("repeat", "intersection { box([0.6, 0.8, 0.5]).repeat([1.5, 0, 1.2]) sphere(3) }"),
    // Copies without end on one axis and counted on another.
    ("repeat", "intersection { box([0.6, 0.8, 0.5]).repeat([1.5, 1.4, 0], count: [0, 2, 1]) sphere(3) }"),
    // Spacings that are ≤ 0 at run time do not repeat (`w` is 0.5).
    ("repeat", "intersection { box([0.6, 0.8, 0.5]).repeat([w - 1, 1.4 * w + 0.8, 0]) sphere(3) }"),
    ("repeat", "box([0.6, 0.8, 0.5]).repeat([w - 1, 1.4 * w + 0.8, 0], count: 3)"),
    ("shear", "sphere(0.6).shear(-1.5 * w)"),
    ("round", "box([0.6, 0.8, 0.5]).round(0.1)"),
    ("onion", "sphere(0.7).onion(0.05)"),
    ("displace", "sphere(0.7).displace(0.05 * sin(7 * p.x) * cos(5 * p.z), lipschitz: 0.5)"),
    ("extrude", "(rectangle([0.9, 0.6], radius: 0.1) - circle(0.15)).extrude(w + 0.3)"),
    // The 2D methods on profiles (contract §5b).
    ("translate", "circle(0.3).translate([0.4, -0.2]).extrude(0.5)"),
    ("rotate", "segment([-0.4, 0], [0.4, 0.1], 0.2).rotate(35 * w).extrude(0.5)"),
    ("scale", "rectangle([0.5, 0.3]).scale(1.4).revolve(0.5)"),
    ("mirror", "circle(0.25).translate([0.4, 0.3]).mirror([1, 1]).extrude(0.4)"),
    ("round", "rectangle([0.5, 0.3]).round(0.1).extrude(0.4)"),
    ("onion", "circle(0.5).onion(0.05).extrude(0.4)"),
    ("material", "box([0.6, 0.8, 0.5]).material(red)"),
    ("color", "box([0.6, 0.8, 0.5]).color(#40c0ff)"),
];

/// Every method's cases: each warp's example from its definition first, then [`METHOD_CASES`];
/// every method of `builtins::METHODS` has one.
fn method_cases() -> Vec<(&'static str, &'static str)> {
    let mut cases: Vec<(&str, &str)> = sdfc_ir::warp::ALL.iter().map(|w| (w.name, w.example)).collect();
    cases.extend(METHOD_CASES.iter().copied());
    for m in sdfc_ir::builtins::METHODS.iter() {
        assert!(cases.iter().any(|(n, _)| *n == m.name), "method `.{}` has no case in METHOD_CASES", m.name);
    }
    cases
}

#[test]
fn every_blend_and_method_agrees_on_cpu_and_gpu() {
    let method_cases = method_cases();
    let mut rng = Rng(2);
    let mut cases = vec![];
    for b in sdfc_ir::blend::BLENDS {
        for op in ["union", "intersection", "difference"] {
            let k = rng.range(0.05, 0.4);
            let second = b.second.map_or(String::new(), |(name, _)| format!(", {name}: {}", 1 + (rng.next() * 5.0) as u32));
            let src =
                format!("scene {{ {op}({}: {k:.3}{second}) {{ sphere(0.6) box([0.8, 0.5, 0.7]).translate([0.3, 0.1, 0]) }} }}", b.name);
            cases.push(compile(&format!("{op}({}:)", b.name), &src, 0.0, 0.0));
        }
    }
    for (name, shape) in &method_cases {
        let src = format!("material red {{ color: #ff2020 }}\nparam w = 0.5 in 0..1\nscene {{ {shape} }}");
        cases.push(compile(&format!(".{name}: {shape}"), &src, 0.0, 0.0));
    }
    let failures = compare(&cases, 256, 11);
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// Generated programs (the robustness test's generator): the f64 distance is the same at every
/// optimization level (the contract's value; culled unions included), and the GPU agrees.
#[test]
fn generated_programs_agree_at_every_level_and_on_the_gpu() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut rng = Rng(3);
    let mut cases = vec![];
    let mut tried = 0;
    while cases.len() < 48 && tried < 2000 {
        tried += 1;
        let body = programs::shape().new_tree(&mut runner).unwrap().current();
        let src = format!("param w = 0.5 in 0..1\nscene {{ {body} }}");
        let el = elaborate(FileId(0), &src, &mut NoImports);
        let Some(scene) = el.scene else { continue };
        let time = 0.7;
        let levels: Vec<Scene> = [OptLevel::O0, OptLevel::O1, OptLevel::O2].iter().map(|&l| optimize(&scene, l)).collect();
        let case = Case { name: src.clone(), scene: levels[0].clone(), time, outliers: 0.0 };
        for p in sample(&case, &mut rng, 64) {
            let d: Vec<f64> = levels.iter().map(|s| Evaluator::with_inputs(s, time, s.default_params()).distance(p)).collect();
            for (l, dl) in d.iter().enumerate().skip(1) {
                let same = (dl - d[0]).abs() <= 1e-9 * d[0].abs().max(1.0) || (dl.is_infinite() && d[0].is_infinite());
                assert!(same, "-O{l} gives {dl}, -O0 {} at {p:?}:\n{src}", d[0]);
            }
        }
        // Twist, bend and folding operations make discontinuous or fast-varying distances in
        // generated programs: a few points may fall on different sides in f32.
        cases.push(Case { name: src, scene: levels[2].clone(), time, outliers: 0.05 });
    }
    assert!(cases.len() >= 40, "only {} of {tried} generated programs compile", cases.len());
    let failures = compare(&cases, 128, 13);
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// Every stage a user reaches: a generated program that compiles also renders a tiny image on
/// the CPU backend, in every output, at -O0 and -O2, without a panic.
#[test]
fn generated_programs_render_a_tiny_image_on_the_cpu() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut rendered = 0;
    for _ in 0..300 {
        let src = programs::program().new_tree(&mut runner).unwrap().current();
        let Some(scene) = elaborate(FileId(0), &src, &mut NoImports).scene else { continue };
        for level in [OptLevel::O0, OptLevel::O2] {
            let prepared = sdfc_ir::Prepared::optimized(scene.clone(), level);
            let backend = sdfc_render::CpuBackend::new(&prepared);
            for aov in sdfc_render::Aov::ALL {
                let frame =
                    sdfc_render::Frame::of(&prepared, 0.4, &prepared.default_params()).with_size(8, 6).with_samples(2).with_aov(aov);
                let pixels = std::panic::catch_unwind(|| sdfc_render::Backend::render(&backend, &frame))
                    .unwrap_or_else(|_| panic!("the CPU backend panics ({aov:?}):\n{src}"))
                    .unwrap()
                    .0;
                assert_eq!(pixels.len(), 48);
            }
        }
        rendered += 1;
    }
    assert!(rendered >= 30, "only {rendered} generated programs compiled");
}

/// The culled unions' records, read back from the buffer the GPU gets, evaluate like the
/// children they stand for (to f32 rounding of the stored numbers), for every cullable
/// primitive under random rigid motions, and for groups of them with every blend, moved whole:
/// blended unions, and intersections and differences, blended or hard.
#[test]
fn cull_records_decode_to_their_children() {
    let mut rng = Rng(4);
    let mut body = String::new();
    for def in sdfc_ir::prim::ALL.iter().filter(|d| d.cullable) {
        for _ in 0..40 {
            let call = random_call(def, &mut rng);
            let t: Vec<String> = (0..3).map(|_| format!("{:.3}", rng.range(-6.0, 6.0))).collect();
            let r: Vec<String> = (0..3).map(|_| format!("{:.1}", rng.range(-180.0, 180.0))).collect();
            body.push_str(&format!("{call}.rotate([{}]).translate([{}])\n", r.join(", "), t.join(", ")));
        }
    }
    let cullable: Vec<_> = sdfc_ir::prim::ALL.iter().filter(|d| d.cullable).collect();
    let mut groups = 0;
    let blends: Vec<Option<&sdfc_ir::blend::BlendDef>> = sdfc_ir::blend::BLENDS.iter().map(|b| Some(*b)).chain([None]).collect();
    for (op, blend) in ["union", "intersection", "difference"].into_iter().flat_map(|op| blends.iter().map(move |b| (op, *b))) {
        // A hard union is flattened into the scene's: no group.
        if op == "union" && blend.is_none() {
            continue;
        }
        for g in 0..4 {
            let members: Vec<String> = (0..2 + g % 3)
                .map(|m| {
                    let t: Vec<String> = (0..3).map(|_| format!("{:.3}", rng.range(-0.8, 0.8))).collect();
                    format!("{}.translate([{}])", random_call(cullable[(g + m) % cullable.len()], &mut rng), t.join(", "))
                })
                .collect();
            let t: Vec<String> = (0..3).map(|_| format!("{:.3}", rng.range(-6.0, 6.0))).collect();
            let r: Vec<String> = (0..3).map(|_| format!("{:.1}", rng.range(-180.0, 180.0))).collect();
            let k = rng.range(0.05, 0.5);
            let how = match blend {
                Some(blend) => {
                    let second = blend.second.map_or(String::new(), |(name, _)| format!(", {name}: {}", 1 + g % 5));
                    format!("{op}({}: {k:.3}{second})", blend.name)
                }
                None => op.to_string(),
            };
            body.push_str(&format!("{how} {{ {} }}.rotate([{}]).translate([{}])\n", members.join(" "), r.join(", "), t.join(", ")));
            groups += 1;
        }
    }
    let src = format!("material a {{ color: #ff0000 }}\nscene {{ {body} }}");
    let scene = optimize(&compile("records", &src, 0.0, 0.0).scene, OptLevel::O2);
    let data = sdfc_wgsl::abi::cull::cull_data(&scene);
    let offsets = sdfc_wgsl::abi::cull::record_offsets(&scene);
    let ev = Evaluator::new(&scene);
    let (mut checked, mut groups_checked) = (0, 0);
    for (i, node) in scene.nodes.iter().enumerate() {
        let sdfc_ir::NodeKind::Culled { children, .. } = &node.kind else { continue };
        let start = offsets[i].expect("a culled union has records");
        for (k, &child) in children.iter().enumerate() {
            let rec = sdfc_wgsl::abi::cull::decode_child(&data, start + k * sdfc_wgsl::abi::cull::RECORD_WORDS);
            if matches!(rec, sdfc_wgsl::abi::cull::DecodedChild::Group { .. }) {
                groups_checked += 1;
            }
            for _ in 0..16 {
                let p = [rng.range(-8.0, 8.0), rng.range(-8.0, 8.0), rng.range(-8.0, 8.0)];
                let (want, got) = (ev.node(child, p), rec.distance(p));
                assert!((want - got).abs() <= 1e-5 * want.abs().max(1.0), "record {k} ({rec:?}) at {p:?}: {got}, child {want}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 16 * 40 * 5, "only {checked} record evaluations: are all cullable primitives culled?");
    assert_eq!(groups_checked, groups, "every group is culled and has a group record");
}

/// The method's own text in a [`METHOD_CASES`] entry that applies it last to a shape
/// (`.twist(40)` of `box(…).twist(40)`), which can then be applied to any solid; `None` where
/// the entry applies it inside a block or to a profile.
fn method_suffix(name: &str, shape: &str) -> Option<String> {
    let at = shape.rfind(&format!(".{name}("))?;
    let suffix = &shape[at..];
    let mut depth = 0i32;
    for (i, ch) in suffix.char_indices() {
        match ch {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => {
                depth -= 1;
                if depth < 0 || (depth == 0 && ch == ')' && i != suffix.len() - 1 && !suffix[i + 1..].trim().is_empty()) {
                    return None;
                }
            }
            _ => {}
        }
    }
    let base = &shape[..at];
    // Profiles take 2D arguments; the method's text would not apply to a solid.
    (depth == 0 && !["circle", "rectangle", "segment", "polygon"].iter().any(|p| base.contains(p))).then(|| suffix.to_string())
}

/// Every block kind of the language from the registries: each block shape (`union`,
/// `intersection`, `difference`) hard and with every blend.
fn block_kinds() -> Vec<String> {
    let mut out = vec![];
    for b in sdfc_ir::builtins::BLOCK_SHAPES.iter().filter(|b| ["union", "intersection", "difference"].contains(&b.name)) {
        out.push(b.name.to_string());
        for blend in sdfc_ir::blend::BLENDS {
            let second = blend.second.map_or(String::new(), |(name, _)| format!(", {name}: 3"));
            out.push(format!("{}({}: 0.15{second})", b.name, blend.name));
        }
    }
    assert!(out.len() >= 3 * (1 + sdfc_ir::blend::BLENDS.len()), "a block shape is missing: {out:?}");
    out
}

/// The programs that enumerate the language, from the registries: every method with every
/// method as the two members of every block kind; every method on a block of warped members;
/// every primitive under every method; chains of three methods. A new primitive, method or
/// blend is enumerated the day it is registered ([`METHOD_CASES`] must have its case).
fn enumeration() -> Vec<(String, String)> {
    let method_cases = method_cases();
    // One member per method: its first case.
    let mut members: Vec<(&str, &str)> = vec![];
    for (name, shape) in &method_cases {
        if !members.iter().any(|(n, _)| n == name) {
            members.push((name, shape));
        }
    }
    let suffixes: Vec<(&str, String)> = members
        .iter()
        .filter_map(|(n, _)| method_cases.iter().filter(|(m, _)| m == n).find_map(|(_, s)| method_suffix(n, s)).map(|s| (*n, s)))
        .collect();
    let blocks = block_kinds();
    let mut out = vec![];
    for (a, sa) in &members {
        for (b, sb) in &members {
            for (k, block) in blocks.iter().enumerate() {
                // Each member as it is: a primitive under one transform is inlined into the
                // block's body, where the two members' code meets.
                out.push((format!("{block} {{ .{a} .{b} }} #{k}"), format!("{block} {{ {sa} {sb} }}")));
            }
        }
    }
    // Primitives under one warp each, all inlined into the block's body.
    let mut warped: Vec<&str> = sdfc_ir::warp::ALL.iter().filter(|w| !w.lifts_profile).map(|w| w.example).collect();
    warped.push("box(0.5).scale([1.2, 0.8, 1])");
    let warped = warped.join(" ");
    for block in &blocks {
        for (m, s) in &suffixes {
            out.push((format!("{block} of warped members .{m}"), format!("{block} {{ {warped} }}{s}")));
        }
    }
    let mut rng = Rng(5);
    for def in sdfc_ir::prim::ALL {
        let lift = if def.profile { ".extrude(0.5)" } else { "" };
        // Random arguments may break a check beyond the domains (a rectangle's radius).
        let mut base = format!("{}{lift}", random_call(def, &mut rng));
        while elaborate(FileId(0), &format!("scene {{ {base} }}"), &mut NoImports).scene.is_none() {
            base = format!("{}{lift}", random_call(def, &mut rng));
        }
        for (m, s) in &suffixes {
            out.push((format!("{} .{m}", def.name), format!("{base}{s}")));
        }
    }
    for (a, s1) in &suffixes {
        for (b, s2) in &suffixes {
            for (c, s3) in &suffixes {
                out.push((format!(".{a}.{b}.{c}"), format!("box([0.6, 0.8, 0.5]){s1}{s2}{s3}")));
            }
        }
    }
    out
}

/// Every program of the enumeration compiles to WGSL that naga accepts at -O0 and -O2, and its
/// f64 distance is the same at every level, by the tree, by the tape and as the scene's one
/// expression (`sdfc_ir::as_expr`); its partials in the point and in a param are the tree's
/// central differences where it is smooth; a sample of them
/// agrees on the GPU within f32 tolerance, and bounded ones of a sample mesh closed.
#[test]
fn every_combination_of_the_language_compiles_and_agrees() {
    use rayon::prelude::*;
    let programs = enumeration();
    assert!(programs.len() > 4000, "only {} programs", programs.len());
    let prelude = "material red { color: #ff2020 }\nparam w = 0.5 in 0..1\n";
    let failures: Vec<String> = programs
        .par_iter()
        .enumerate()
        .filter_map(|(i, (name, body))| {
            let src = format!("{prelude}scene {{ {body} }}");
            let el = elaborate(FileId(0), &src, &mut NoImports);
            let Some(scene) = el.scene else {
                return Some(format!(
                    "{name}: does not compile: {:?}\n{src}",
                    el.diagnostics.iter().map(|d| &d.message).collect::<Vec<_>>()
                ));
            };
            let levels: Vec<Scene> = [OptLevel::O0, OptLevel::O1, OptLevel::O2].iter().map(|&l| optimize(&scene, l)).collect();
            for (l, s) in levels.iter().enumerate() {
                if l == 1 {
                    continue;
                }
                let info = SceneInfo::of(s);
                if let Err(e) = sdfc_wgsl::validate(&sdfc_wgsl::emit_library(s, &info).text) {
                    return Some(format!("{name} at -O{l}: naga rejects the WGSL: {e}\n{src}"));
                }
            }
            let mut rng = Rng(i as u64 + 1);
            let pts: Vec<[f64; 3]> = (0..12).map(|_| [rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)]).collect();
            let (time, params) = (0.7, vec![0.5]);
            let reference: Vec<f64> = pts.iter().map(|&p| Evaluator::with_inputs(&levels[0], time, params.clone()).distance(p)).collect();
            let same = |g: f64, want: f64| (g - want).abs() <= 1e-9 * want.abs().max(1.0) || (g.is_infinite() && want.is_infinite());
            for (l, s) in levels.iter().enumerate() {
                let ev = Evaluator::with_inputs(s, time, params.clone());
                let tape = sdfc_eval::Tape::new(s, &SceneInfo::of(s), time, &params, sdfc_ir::Grids::Off).ok();
                let mut by_tape = vec![0.0; pts.len()];
                if let Some(t) = &tape {
                    t.eval(&mut t.scratch(), &pts, &mut by_tape);
                }
                // The scene as one expression (what 3MF exports carry).
                let expr = match sdfc_ir::as_expr::scene_expr(s, time, &params) {
                    Ok(e) => e,
                    Err(e) => return Some(format!("{name} at -O{l}: no expression: {}\n{src}", e.what)),
                };
                for (k, &p) in pts.iter().enumerate() {
                    let tree = ev.distance(p);
                    if !same(tree, reference[k]) {
                        return Some(format!("{name}: -O{l} gives {tree}, -O0 {} at {p:?}\n{src}", reference[k]));
                    }
                    if tape.is_some() && !same(by_tape[k], tree) {
                        return Some(format!("{name}: the tape gives {} and the tree {tree} at -O{l}, {p:?}\n{src}", by_tape[k]));
                    }
                    let by_expr = expr.exprs.eval(expr.distance, &sdfc_ir::EvalEnv { point: p, time: 0.0, params: &[] });
                    if !same(by_expr, tree) {
                        return Some(format!("{name}: the scene's expression gives {by_expr} and the tree {tree} at -O{l}, {p:?}\n{src}"));
                    }
                }
            }
            // The partials in the point and in `w` (`sdfc_eval::gradient`) are the central
            // differences of the tree where the distance is smooth.
            let tape = match sdfc_eval::gradient::GradientTape::new(&levels[0], time, &params, &[0]) {
                Ok(t) => t,
                Err(e) => return Some(format!("{name}: no partials: {}\n{src}", e.what)),
            };
            let g = tape.eval(&pts);
            let tree = |q: [f64; 3], w: f64| Evaluator::with_inputs(&levels[0], time, vec![w]).distance(q);
            for (k, &p) in pts.iter().enumerate() {
                for a in 0..4 {
                    let at = |h: f64| {
                        let mut q = p;
                        if a < 3 {
                            q[a] += h;
                            tree(q, params[0])
                        } else {
                            tree(q, params[0] + h)
                        }
                    };
                    let Some(want) = smooth_derivative(at) else { continue };
                    let got = if a < 3 { g.point[a][k] } else { g.params[0][k] };
                    if (got - want).abs() > 1e-4 * (1.0 + want.abs()) {
                        let wrt = ["x", "y", "z", "w"][a];
                        return Some(format!("{name}: ∂d/∂{wrt} is {got}, the central difference {want} at {p:?}\n{src}"));
                    }
                }
            }
            None
        })
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} programs fail:\n{}",
        failures.len(),
        programs.len(),
        failures[..failures.len().min(12)].join("\n")
    );
    // The GPU on every 23rd program (every pair of methods meets several block kinds in it).
    let mut cases = vec![];
    for (name, body) in programs.iter().step_by(23) {
        let src = format!("{prelude}scene {{ {body} }}");
        let mut case = compile(name, &src, 0.7, 0.05);
        case.scene = optimize(&case.scene, OptLevel::O2);
        cases.push(case);
    }
    let mut failures = vec![];
    for chunk in cases.chunks(64) {
        failures.extend(compare(chunk, 48, 29));
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// The central difference at 0 of `f`, where its one-sided differences agree (the function is
/// smooth there at this scale); `None` at a crease, a jump or a non-finite value.
fn smooth_derivative(f: impl Fn(f64) -> f64) -> Option<f64> {
    let h = 1e-6;
    let (lo, mid, hi) = (f(-h), f(0.0), f(h));
    let (back, fwd) = ((mid - lo) / h, (hi - mid) / h);
    let tolerance = 1e-5 * (1.0 + back.abs().max(fwd.abs()));
    (mid.is_finite() && (back - fwd).abs() < tolerance).then_some((hi - lo) / (2.0 * h))
}
