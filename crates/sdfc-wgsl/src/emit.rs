//! The WGSL emitter: scene IR to WGSL source text.
//!
//! The distance function is emitted as one small WGSL function per IR node (`sdfc_d<N>`), so that
//! no function grows long (naga's front end is quadratic in statements per function); large
//! combinations are split into chained chunks that keep the contract's left fold. A parallel set
//! of `sdfc_h<N>` functions returns distance and material; they are used once per pixel, at the
//! hit, never while marching. Nodes whose subtree has one material share the distance function.

use sdfc_ir::bounds::{Aabb, node_bounds};
use sdfc_ir::expr::{Binary, Expr, ExprId, Ternary, Unary};
use sdfc_ir::lipschitz::node_lipschitz;
use sdfc_ir::*;
use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;

/// Children per emitted function when a combination is split into chunks.
pub const CHUNK: usize = 32;

const PRIMS_WGSL: &str = include_str!("wgsl/prims.wgsl");
const SHADE_WGSL: &str = include_str!("wgsl/shade.wgsl");
const COMPUTE_WGSL: &str = include_str!("wgsl/compute.wgsl");

/// Version of the library ABI: the names, signatures and meaning of everything `emit_library`
/// writes. Bump it with any change a caller could notice (`tests/abi.rs` enforces this).
pub const ABI_VERSION: u32 = 1;

/// Names of the internal helper functions in `prims.wgsl` (not part of the library ABI).
pub const HELPERS: &[&str] = &[
    "sdfc_mod", "sdfc_sphere", "sdfc_box", "sdfc_box_frame", "sdfc_torus", "sdfc_link", "sdfc_cylinder", "sdfc_cone",
    "sdfc_capsule", "sdfc_plane", "sdfc_ellipsoid", "sdfc_octahedron", "sdfc_hex_prism", "sdfc_tri_prism",
    "sdfc_pyramid", "sdfc_gyroid", "sdfc_mandelbulb", "sdfc_menger", "sdfc_sierpinski", "sdfc_smooth_union",
    "sdfc_chamfer_union", "sdfc_round_union", "sdfc_stairs_union", "sdfc_cull_prim",
];

/// The helper functions of `prims.wgsl`, by name.
fn helper(name: &str) -> &'static str {
    let marker = format!("//! {name}\n");
    let start = PRIMS_WGSL.find(&marker).expect("every helper is in prims.wgsl") + marker.len();
    let end = PRIMS_WGSL[start..].find("//! ").map_or(PRIMS_WGSL.len(), |e| start + e);
    &PRIMS_WGSL[start..end]
}

/// Formats an f64 as a WGSL f32 literal, parenthesized when negative.
pub fn lit(x: f64) -> String {
    let f = x as f32;
    let f = if f.is_finite() { f } else { f32::MAX.copysign(f) };
    let s = if f == 0.0 { "0.0".to_string() } else { format!("{f:?}") };
    if f < 0.0 { format!("({s})") } else { s }
}

fn vec3_lit(v: [f64; 3]) -> String {
    format!("vec3<f32>({}, {}, {})", lit(v[0]), lit(v[1]), lit(v[2]))
}

/// WGSL field name of a param in `SdfcInputs`.
pub fn param_field(name: &str) -> String {
    format!("param_{name}")
}

/// Per-function state: `let` statements for run-time subexpressions, shared within the function.
struct Body<'s> {
    scene: &'s Scene,
    mode: &'s Mode,
    lets: String,
    cache: HashMap<ExprId, String>,
    point: String,
}

impl<'s> Body<'s> {
    fn new(scene: &'s Scene, mode: &'s Mode, point: &str) -> Self {
        Body { scene, mode, lets: String::new(), cache: HashMap::new(), point: point.to_string() }
    }

    /// `d`, counted as one primitive evaluation in the counting tracer.
    fn counted(&self, d: String) -> String {
        if self.mode.count { format!("sdfc_counted({d})") } else { d }
    }

    fn expr(&mut self, e: ExprId, used: &mut BTreeSet<&'static str>) -> String {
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
                        used.insert("sdfc_mod");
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
                };
                format!("{f}({a}, {b}, {c})")
            }
        };
        let name = format!("e{}", e.0);
        let _ = writeln!(self.lets, "    let {name} = {text};");
        self.cache.insert(e, name.clone());
        name
    }

    fn v3(&mut self, v: &[ExprId; 3], used: &mut BTreeSet<&'static str>) -> String {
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

/// Facts about the scene that the emitted code bakes in.
pub struct SceneFacts {
    pub bounds: Aabb,
    pub lipschitz: f64,
}

pub fn scene_facts(scene: &Scene) -> SceneFacts {
    let bounds = node_bounds(scene)[scene.root.0 as usize];
    let lipschitz = node_lipschitz(scene)[scene.root.0 as usize].max(1.0);
    SceneFacts { bounds, lipschitz }
}

/// The library part shared by every flavour: inputs struct, distance, hit and material functions.
pub struct Library {
    pub text: String,
}

pub fn emit_library(scene: &Scene) -> Library {
    emit_library_in(scene, &Mode::default())
}

/// How the library is emitted: the plain library by default; the compute tracer may count
/// primitive evaluations and read culled unions' grids from the `sdfc_cull` buffer.
#[derive(Default)]
struct Mode {
    /// Every primitive and field evaluation counts itself in `sdfc_prim_evals`.
    count: bool,
    /// The layout of `sdfc_cull`; without it (the library has no bindings), a culled union is
    /// emitted as the plain union it stands for.
    cull: Option<CullLayout>,
}

fn emit_library_in(scene: &Scene, mode: &Mode) -> Library {
    let mut used: BTreeSet<&'static str> = BTreeSet::new();
    let mut funcs = String::new();
    let reachable = reachable(scene, mode);
    let uniform = uniform_materials(scene);
    let needs = needs_function(scene, &reachable);
    for (i, node) in scene.nodes.iter().enumerate() {
        if !reachable[i] || !needs[i] {
            continue;
        }
        emit_distance_fn(scene, mode, NodeId(i as u32), node, &mut used, &mut funcs);
    }
    for (i, node) in scene.nodes.iter().enumerate() {
        if reachable[i] && uniform[i].is_none() {
            emit_hit_fn(scene, mode, NodeId(i as u32), node, &uniform, &mut used, &mut funcs);
        }
    }
    let mut out = String::new();
    let _ = writeln!(out, "const SDFC_ABI_VERSION: u32 = {ABI_VERSION}u;\n");
    out.push_str("// ---- scene inputs --------------------------------------------------------------------------\n");
    out.push_str("// Run-time inputs: `time` in seconds, then one field per `param`, in declaration order.\n");
    out.push_str("struct SdfcInputs {\n    time: f32,\n");
    for p in &scene.params {
        let _ = writeln!(out, "    {}: f32,", param_field(&p.name));
    }
    out.push_str("}\n\n");
    out.push_str("struct SdfcHit {\n    distance: f32,\n    material: u32,\n}\n\n");
    out.push_str(
        "struct SdfcMaterial {\n    color: vec3<f32>,\n    roughness: f32,\n    metallic: f32,\n    emission: vec3<f32>,\n}\n\n",
    );
    let facts = scene_facts(scene);
    let _ = writeln!(out, "const SDFC_LIPSCHITZ: f32 = {};", lit(facts.lipschitz));
    let finite = facts.bounds.is_finite() && !facts.bounds.is_empty();
    let _ = writeln!(out, "const SDFC_HAS_BOUNDS: bool = {finite};");
    let (bmin, bmax) = if finite { (facts.bounds.min, facts.bounds.max) } else { ([0.0; 3], [0.0; 3]) };
    let _ = writeln!(out, "const SDFC_BOUNDS_MIN: vec3<f32> = {};", vec3_lit(bmin));
    let _ = writeln!(out, "const SDFC_BOUNDS_MAX: vec3<f32> = {};", vec3_lit(bmax));
    out.push_str("const SDFC_FAR: f32 = 1e10;\n\n");
    out.push_str("// ---- helpers ---------------------------------------------------------------------------------\n");
    for h in &used {
        out.push_str(helper(h));
    }
    out.push_str("\n// ---- distance and hit functions, one per IR node ----------------------------------------------\n");
    out.push_str(&funcs);
    let root = scene.root.0;
    let _ = write!(
        out,
        "// The scene's distance at p (unscaled: divide by SDFC_LIPSCHITZ for a safe step).\n\
         fn sdfc_distance(p: vec3<f32>, inp: SdfcInputs) -> f32 {{\n    return sdfc_d{root}(p, inp);\n}}\n\n"
    );
    let hit = match uniform[root as usize] {
        Some(m) => format!("SdfcHit(sdfc_d{root}(p, inp), {}u)", m.0),
        None => format!("sdfc_h{root}(p, inp)"),
    };
    let _ = write!(
        out,
        "// Distance and material id at p; evaluate once, at the hit.\n\
         fn sdfc_hit(p: vec3<f32>, inp: SdfcInputs) -> SdfcHit {{\n    return {hit};\n}}\n\n"
    );
    out.push_str("// Material table: id to material (0 is the default).\nfn sdfc_material(id: u32) -> SdfcMaterial {\n    switch id {\n");
    for (i, m) in scene.materials.iter().enumerate().skip(1) {
        let _ = writeln!(out, "        case {i}u: {{\n            return {};\n        }}", material_lit(m));
    }
    let _ = writeln!(out, "        default: {{\n            return {};\n        }}\n    }}\n}}\n", material_lit(&scene.materials[0]));
    emit_scene_settings(scene, &mut out);
    out.push_str(SHADE_WGSL);
    Library { text: out }
}

fn material_lit(m: &Material) -> String {
    format!("SdfcMaterial({}, {}, {}, {})", vec3_lit(m.color), lit(m.roughness), lit(m.metallic), vec3_lit(m.emission))
}

/// The nodes the emitted code evaluates: what the root reaches, except the children of culled
/// unions where those are read from the grid buffer's records instead.
fn reachable(scene: &Scene, mode: &Mode) -> Vec<bool> {
    let mut seen = vec![false; scene.nodes.len()];
    let mut stack = vec![scene.root];
    while let Some(n) = stack.pop() {
        if std::mem::replace(&mut seen[n.0 as usize], true) {
            continue;
        }
        let kind = &scene.node(n).kind;
        if !(mode.cull.is_some() && matches!(kind, NodeKind::Culled { .. })) {
            stack.extend(kind.children());
        }
    }
    seen
}

/// For each node, the one material of its whole subtree, if it has only one.
fn uniform_materials(scene: &Scene) -> Vec<Option<MaterialId>> {
    let mut out: Vec<Option<MaterialId>> = Vec::with_capacity(scene.nodes.len());
    for node in &scene.nodes {
        let m = match &node.kind {
            NodeKind::Material { material, .. } => Some(*material),
            NodeKind::Combine { op: CombineOp::Difference, children, .. } => out[children[0].0 as usize],
            NodeKind::Combine { children, .. } | NodeKind::Culled { children, .. } => {
                let first = out[children[0].0 as usize];
                if children.iter().all(|c| out[c.0 as usize] == first) { first } else { None }
            }
            NodeKind::Transform { child, .. } | NodeKind::Round { child, .. } | NodeKind::Onion { child, .. } | NodeKind::Displace { child, .. } => {
                out[child.0 as usize]
            }
            NodeKind::Empty | NodeKind::Prim(_) | NodeKind::Field { .. } => Some(MaterialId(0)),
        };
        out.push(m);
    }
    out
}

const SIG: &str = "(p: vec3<f32>, inp: SdfcInputs) -> f32";

fn combine_expr(op: CombineOp, blend: &Blend, a: &str, b: &str, body: &mut Body, used: &mut BTreeSet<&'static str>) -> String {
    let (sa, sb, flip) = match op {
        CombineOp::Union => (a.to_string(), b.to_string(), false),
        CombineOp::Intersection => (format!("-{a}"), format!("-({b})"), true),
        CombineOp::Difference => (format!("-{a}"), b.to_string(), true),
    };
    if let (Blend::Hard, false) = (blend, flip) {
        return format!("min({sa}, {sb})");
    }
    let u = match blend {
        Blend::Hard => return if op == CombineOp::Intersection { format!("max({a}, {b})") } else { format!("max({a}, -({b}))") },
        Blend::Smooth(k) => {
            used.insert("sdfc_smooth_union");
            format!("sdfc_smooth_union({sa}, {sb}, {})", body.expr(*k, used))
        }
        Blend::Chamfer(k) => {
            used.insert("sdfc_chamfer_union");
            format!("sdfc_chamfer_union({sa}, {sb}, {})", body.expr(*k, used))
        }
        Blend::Round(k) => {
            used.insert("sdfc_round_union");
            format!("sdfc_round_union({sa}, {sb}, {})", body.expr(*k, used))
        }
        Blend::Stairs { radius, steps } => {
            used.insert("sdfc_stairs_union");
            format!("sdfc_stairs_union({sa}, {sb}, {}, {})", body.expr(*radius, used), body.expr(*steps, used))
        }
    };
    if flip { format!("-{u}") } else { u }
}

/// `(point expression, distance factor, correction term)` of a transform, with `p` the input.
fn transform_code(t: &Transform, b: &mut Body, used: &mut BTreeSet<&'static str>) -> (String, String, String) {
    let one = "1.0".to_string();
    let none = String::new();
    match t {
        Transform::Translate(v) => (format!("p - {}", b.v3(v, used)), one, none),
        Transform::Rotate(m) => {
            let c: Vec<String> = m.iter().map(|e| b.expr(*e, used)).collect();
            // WGSL matrices are column-major: this mat3x3 has the rows of R as columns, so it is
            // transpose(R), which is what the child is evaluated at.
            (
                format!(
                    "mat3x3<f32>(vec3<f32>({}, {}, {}), vec3<f32>({}, {}, {}), vec3<f32>({}, {}, {})) * p",
                    c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8]
                ),
                one,
                none,
            )
        }
        Transform::Scale(s) => {
            let s = b.expr(*s, used);
            (format!("p / {s}"), s, none)
        }
        Transform::ScaleVec(v) => {
            let s = b.v3(v, used);
            let _ = writeln!(b.lets, "    let s = {s};");
            ("p / s".into(), "min(s.x, min(s.y, s.z))".into(), none)
        }
        Transform::Mirror(axes) => {
            let c: Vec<String> = (0..3).map(|i| if axes[i] { format!("abs(p.{})", ["x", "y", "z"][i]) } else { format!("p.{}", ["x", "y", "z"][i]) }).collect();
            (format!("vec3<f32>({}, {}, {})", c[0], c[1], c[2]), one, none)
        }
        Transform::Repeat(spacing) => {
            let c: Vec<String> = (0..3)
                .map(|i| {
                    let a = ["x", "y", "z"][i];
                    match spacing[i] {
                        Some(s) => {
                            let s = b.expr(s, used);
                            format!("p.{a} - {s} * round(p.{a} / {s})")
                        }
                        None => format!("p.{a}"),
                    }
                })
                .collect();
            (format!("vec3<f32>({}, {}, {})", c[0], c[1], c[2]), one, none)
        }
        Transform::RepeatCount { spacing, count } => {
            let c: Vec<String> = (0..3)
                .map(|i| {
                    let a = ["x", "y", "z"][i];
                    match spacing[i] {
                        Some(s) => {
                            let s = b.expr(s, used);
                            let n = b.expr(count[i], used);
                            format!("p.{a} - {s} * (clamp(round(p.{a} / {s} + ({n} - 1.0) * 0.5), 0.0, {n} - 1.0) - ({n} - 1.0) * 0.5)")
                        }
                        None => format!("p.{a}"),
                    }
                })
                .collect();
            (format!("vec3<f32>({}, {}, {})", c[0], c[1], c[2]), one, none)
        }
        Transform::RepeatPolar(n) => {
            let n = b.expr(*n, used);
            let _ = writeln!(b.lets, "    let sector = 6.2831853 / {n};");
            let _ = writeln!(b.lets, "    let a0 = atan2(p.z, p.x);");
            let _ = writeln!(b.lets, "    let a = a0 - sector * round(a0 / sector);");
            let _ = writeln!(b.lets, "    let r = length(p.xz);");
            ("vec3<f32>(r * cos(a), p.y, r * sin(a))".into(), one, none)
        }
        Transform::Twist(k) => {
            let k = b.expr(*k, used);
            let _ = writeln!(b.lets, "    let th = radians({k} * p.y);");
            let _ = writeln!(b.lets, "    let c = cos(th);\n    let s = sin(th);");
            ("vec3<f32>(c * p.x - s * p.z, p.y, s * p.x + c * p.z)".into(), one, none)
        }
        Transform::Bend(k) => {
            let k = b.expr(*k, used);
            let _ = writeln!(b.lets, "    let th = radians({k} * p.x);");
            let _ = writeln!(b.lets, "    let c = cos(th);\n    let s = sin(th);");
            ("vec3<f32>(c * p.x - s * p.y, s * p.x + c * p.y, p.z)".into(), one, none)
        }
        Transform::Rigid { rotation, translation } => {
            let c: Vec<String> = rotation.iter().map(|e| b.expr(*e, used)).collect();
            let t = b.v3(translation, used);
            let identity = (0..9).all(|i| c[i] == if i % 4 == 0 { "1.0" } else { "0.0" });
            let shifted = if t == "vec3<f32>(0.0)" { "p".to_string() } else { format!("(p - {t})") };
            if identity {
                (shifted, one, none)
            } else {
                (
                    format!(
                        "mat3x3<f32>(vec3<f32>({}, {}, {}), vec3<f32>({}, {}, {}), vec3<f32>({}, {}, {})) * {shifted}",
                        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8]
                    ),
                    one,
                    none,
                )
            }
        }
        Transform::Elongate(v) => {
            let v = b.v3(v, used);
            let _ = writeln!(b.lets, "    let w = abs(p) - {v} * 0.5;");
            ("sign(p) * max(w, vec3<f32>(0.0))".into(), one, " + min(max(w.x, max(w.y, w.z)), 0.0)".into())
        }
    }
}

/// A culled union as the plain hard union it stands for, where no grid buffer is bound.
fn uncull(kind: &NodeKind, mode: &Mode) -> Option<NodeKind> {
    match kind {
        NodeKind::Culled { children, .. } if mode.cull.is_none() => {
            Some(NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children: children.clone() })
        }
        _ => None,
    }
}

/// Words per child in a culled union's record table: kind (and a rotation flag), the
/// translation, four arguments, the 3×3 map and the material (`sdfc_cull_prim` in prims.wgsl
/// reads them).
const RECORD_WORDS: usize = 18;

/// The contents of the `sdfc_cull` buffer and where each culled union's tables start in it.
struct CullLayout {
    data: Vec<u32>,
    /// By node id, in words: cell starts, listed children, far distances, child records.
    offsets: Vec<Option<[usize; 4]>>,
}

impl CullLayout {
    fn new(scene: &Scene) -> CullLayout {
        let mut data = vec![];
        let mut offsets = vec![None; scene.nodes.len()];
        for (i, n) in scene.nodes.iter().enumerate() {
            let NodeKind::Culled { children, grid } = &n.kind else { continue };
            let starts = data.len();
            data.extend_from_slice(&grid.starts);
            let items = data.len();
            data.extend_from_slice(&grid.items);
            let far = data.len();
            data.extend(grid.far.iter().map(|&f| (f as f32).to_bits()));
            let records = data.len();
            for &c in children {
                let r = sdfc_ir::opt::cull::prim_record(scene, c).expect("the cull pass culls only tabled primitives");
                let rotated = r.m != [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
                data.push(r.kind | if rotated { 256 } else { 0 });
                data.extend(r.t.iter().chain(&r.args).chain(&r.m).map(|&x| (x as f32).to_bits()));
                data.push(r.material.0);
            }
            offsets[i] = Some([starts, items, far, records]);
        }
        // A binding needs at least one word.
        if data.is_empty() {
            data.push(0);
        }
        CullLayout { data, offsets }
    }
}

/// The contents of the compute tracer's `sdfc_cull` buffer: every culled union's cell starts,
/// listed children, far distances (f32 bits) and child records, in node order.
pub fn cull_data(scene: &Scene) -> Vec<u32> {
    CullLayout::new(scene).data
}

fn prim_code(prim: &Prim, b: &mut Body, used: &mut BTreeSet<&'static str>, pt: &str) -> String {
    let (name, args) = prim_args(prim, b, used, pt);
    used.insert(name);
    b.counted(format!("{name}({args})"))
}

/// The helper and its arguments for a primitive evaluated at the point `pt`.
fn prim_args(prim: &Prim, b: &mut Body, u: &mut BTreeSet<&'static str>, pt: &str) -> (&'static str, String) {
    let mut e = |x: &ExprId| b.expr(*x, u);
    match prim {
        Prim::Sphere { radius } => ("sdfc_sphere", format!("{pt}, {}", e(radius))),
        Prim::Box { size, radius } => {
            let r = e(radius);
            let s = b.v3(size, u);
            ("sdfc_box", format!("{pt}, {s} * 0.5, {r}"))
        }
        Prim::BoxFrame { size, thickness } => {
            let t = e(thickness);
            let s = b.v3(size, u);
            ("sdfc_box_frame", format!("{pt}, {s} * 0.5, {t} * 0.5"))
        }
        Prim::Torus { major, minor } => ("sdfc_torus", format!("{pt}, {}, {}", e(major), e(minor))),
        Prim::Link { length, major, minor } => ("sdfc_link", format!("{pt}, {} * 0.5, {}, {}", e(length), e(major), e(minor))),
        Prim::Cylinder { radius, height } => ("sdfc_cylinder", format!("{pt}, {}, {} * 0.5", e(radius), e(height))),
        Prim::Cone { radius, height, top } => ("sdfc_cone", format!("{pt}, {} * 0.5, {}, {}", e(height), e(radius), e(top))),
        Prim::Capsule { radius, height } => ("sdfc_capsule", format!("{pt}, {}, {} * 0.5", e(radius), e(height))),
        Prim::Plane { normal, offset } => {
            let o = e(offset);
            let n = b.v3(normal, u);
            ("sdfc_plane", format!("{pt}, {n}, {o}"))
        }
        Prim::Ellipsoid { radii } => ("sdfc_ellipsoid", format!("{pt}, {}", b.v3(radii, u))),
        Prim::Octahedron { radius } => ("sdfc_octahedron", format!("{pt}, {}", e(radius))),
        Prim::HexPrism { radius, height } => ("sdfc_hex_prism", format!("{pt}, {}, {} * 0.5", e(radius), e(height))),
        Prim::TriPrism { radius, height } => ("sdfc_tri_prism", format!("{pt}, {}, {} * 0.5", e(radius), e(height))),
        Prim::Pyramid { base, height } => {
            let bs = e(base);
            let h = e(height);
            // Scaled to the helper's unit base; the distance scales back.
            return ("sdfc_pyramid", format!("{pt} / {bs}, {h} / {bs}) * ({bs}"));
        }
        Prim::Gyroid { scale, thickness } => ("sdfc_gyroid", format!("{pt}, {}, {}", e(scale), e(thickness))),
        Prim::Mandelbulb { power, iterations } => ("sdfc_mandelbulb", format!("{pt}, {}, {iterations}", e(power))),
        Prim::Menger { size, iterations } => {
            let h = e(size);
            return ("sdfc_menger", format!("{pt} / ({h} * 0.5), {iterations}) * ({h} * 0.5"));
        }
        Prim::Sierpinski { size, iterations } => {
            let s = e(size);
            return ("sdfc_sierpinski", format!("{pt} / {s}, {iterations}) * ({s}"));
        }
    }
}

/// The distance of `child` at the point `pt`: a call of its function, or a primitive inlined.
fn child_distance(scene: &Scene, child: NodeId, pt: &str, b: &mut Body, used: &mut BTreeSet<&'static str>) -> String {
    match &scene.node(child).kind {
        NodeKind::Prim(prim) => prim_code(prim, b, used, pt),
        _ => format!("sdfc_d{}({pt}, inp)", child.0),
    }
}

/// Which reachable nodes need a function of their own: all but primitives that every parent
/// inlines.
fn needs_function(scene: &Scene, reachable: &[bool]) -> Vec<bool> {
    let mut needs: Vec<bool> = scene.nodes.iter().map(|n| !matches!(n.kind, NodeKind::Prim(_))).collect();
    needs[scene.root.0 as usize] = true;
    for (i, node) in scene.nodes.iter().enumerate() {
        if !reachable[i] {
            continue;
        }
        // Parents that inline a primitive child; combinations call functions.
        let inlines = matches!(
            node.kind,
            NodeKind::Transform { .. } | NodeKind::Round { .. } | NodeKind::Onion { .. } | NodeKind::Displace { .. } | NodeKind::Material { .. }
        );
        if !inlines {
            for c in node.kind.children() {
                needs[c.0 as usize] = true;
            }
        }
    }
    needs
}

fn emit_distance_fn(scene: &Scene, mode: &Mode, id: NodeId, node: &Node, used: &mut BTreeSet<&'static str>, out: &mut String) {
    if let Some(kind) = uncull(&node.kind, mode) {
        return emit_distance_fn(scene, mode, id, &Node { kind, span: node.span }, used, out);
    }
    let n = id.0;
    let mut b = Body::new(scene, mode, "p");
    let ret = match &node.kind {
        NodeKind::Empty => "SDFC_FAR".to_string(),
        NodeKind::Prim(prim) => prim_code(prim, &mut b, used, "p"),
        NodeKind::Field { expr, .. } => {
            let e = b.expr(*expr, used);
            b.counted(e)
        }
        NodeKind::Round { radius, child } => {
            let r = b.expr(*radius, used);
            format!("{} - {r}", child_distance(scene, *child, "p", &mut b, used))
        }
        NodeKind::Onion { thickness, child } => {
            let t = b.expr(*thickness, used);
            format!("abs({}) - {t}", child_distance(scene, *child, "p", &mut b, used))
        }
        NodeKind::Displace { expr, child, .. } => {
            let e = b.expr(*expr, used);
            format!("{} + {e}", child_distance(scene, *child, "p", &mut b, used))
        }
        NodeKind::Material { child, .. } => child_distance(scene, *child, "p", &mut b, used),
        NodeKind::Transform { transform, child } => {
            let (q, scale, corr) = transform_code(transform, &mut b, used);
            let _ = writeln!(b.lets, "    let q = {q};");
            let d = child_distance(scene, *child, "q", &mut b, used);
            if scale == "1.0" { format!("{d}{corr}") } else { format!("{scale} * {d}{corr}") }
        }
        NodeKind::Culled { grid, .. } => {
            used.extend(["sdfc_cull_prim", "sdfc_box", "sdfc_torus", "sdfc_cylinder", "sdfc_capsule"]);
            let walk = cull_walk(grid, mode, n, false);
            b.lets.push_str(&walk);
            "d".into()
        }
        NodeKind::Combine { op, blend, children } => {
            // Chunks chain the fold: chunk i takes the running distance from chunk i - 1.
            let chunks: Vec<&[NodeId]> = children[1..].chunks(CHUNK).collect();
            for (ci, chunk) in chunks.iter().enumerate().skip(1) {
                let mut cb = Body::new(scene, mode, "p");
                let mut s = String::new();
                for c in chunk.iter() {
                    let e = combine_expr(*op, blend, "d", &format!("sdfc_d{}(p, inp)", c.0), &mut cb, used);
                    let _ = writeln!(s, "    d = {e};");
                }
                let _ = write!(
                    out,
                    "fn sdfc_d{n}_{ci}(p: vec3<f32>, inp: SdfcInputs, d0: f32) -> f32 {{\n{}    var d = d0;\n{s}    return d;\n}}\n\n",
                    cb.lets
                );
            }
            let mut s = format!("    var d = sdfc_d{}(p, inp);\n", children[0].0);
            if let Some(first) = chunks.first() {
                for c in first.iter() {
                    let e = combine_expr(*op, blend, "d", &format!("sdfc_d{}(p, inp)", c.0), &mut b, used);
                    let _ = writeln!(s, "    d = {e};");
                }
            }
            for ci in 1..chunks.len() {
                let _ = writeln!(s, "    d = sdfc_d{n}_{ci}(p, inp, d);");
            }
            b.lets.push_str(&s);
            "d".into()
        }
    };
    let _ = write!(out, "fn sdfc_d{n}{SIG} {{\n{}    return {ret};\n}}\n\n", b.lets);
}

fn emit_hit_fn(scene: &Scene, mode: &Mode, id: NodeId, node: &Node, uniform: &[Option<MaterialId>], used: &mut BTreeSet<&'static str>, out: &mut String) {
    if let Some(kind) = uncull(&node.kind, mode) {
        return emit_hit_fn(scene, mode, id, &Node { kind, span: node.span }, uniform, used, out);
    }
    let n = id.0;
    let hit_of = |c: NodeId, pt: &str, b: &mut Body, used: &mut BTreeSet<&'static str>| match uniform[c.0 as usize] {
        Some(m) => format!("SdfcHit({}, {}u)", child_distance(scene, c, pt, b, used), m.0),
        None => format!("sdfc_h{}({pt}, inp)", c.0),
    };
    let mut b = Body::new(scene, mode, "p");
    let ret = match &node.kind {
        NodeKind::Transform { transform, child } => {
            let (q, scale, corr) = transform_code(transform, &mut b, used);
            let _ = writeln!(b.lets, "    let q = {q};");
            let h = hit_of(*child, "q", &mut b, used);
            let _ = writeln!(b.lets, "    let h = {h};");
            format!("SdfcHit({scale} * h.distance{corr}, h.material)")
        }
        NodeKind::Round { child, .. } | NodeKind::Onion { child, .. } | NodeKind::Displace { child, .. } => {
            let h = hit_of(*child, "p", &mut b, used);
            let _ = writeln!(b.lets, "    let h = {h};");
            format!("SdfcHit(sdfc_d{n}(p, inp), h.material)")
        }
        NodeKind::Culled { grid, .. } => {
            let walk = cull_walk(grid, mode, n, true);
            b.lets.push_str(&walk);
            "h".into()
        }
        NodeKind::Combine { op, blend, children } => {
            let h0 = hit_of(children[0], "p", &mut b, used);
            let _ = writeln!(b.lets, "    var h = {h0};");
            for (i, c) in children[1..].iter().enumerate() {
                let hc = hit_of(*c, "p", &mut b, used);
                let _ = writeln!(b.lets, "    let c{i} = {hc};");
                let d = combine_expr(*op, blend, "h.distance", &format!("c{i}.distance"), &mut b, used);
                let m = match op {
                    CombineOp::Union => format!("select(h.material, c{i}.material, c{i}.distance < h.distance)"),
                    CombineOp::Intersection => format!("select(h.material, c{i}.material, c{i}.distance > h.distance)"),
                    CombineOp::Difference => "h.material".into(),
                };
                let _ = writeln!(b.lets, "    h = SdfcHit({d}, {m});");
            }
            "h".into()
        }
        // Material nodes, primitives and fields always have a uniform material.
        _ => unreachable!("only combinations and wrappers can mix materials"),
    };
    let _ = write!(out, "fn sdfc_h{n}(p: vec3<f32>, inp: SdfcInputs) -> SdfcHit {{\n{}    return {ret};\n}}\n\n", b.lets);
}

/// The body of culled union `n`'s distance function (or, with `hit`, of its hit function), its
/// tables read from `sdfc_cull`: outside the grid, the distance to it plus the margin stands
/// in; inside, the stand-in of the point's cell, lowered by each child the cell lists. The hit
/// keeps the material of the nearest listed child.
fn cull_walk(grid: &CullGrid, mode: &Mode, n: u32, hit: bool) -> String {
    let layout = mode.cull.as_ref().expect("culled unions are walked only with a grid buffer");
    let [starts, items, far, records] = layout.offsets[n as usize].expect("every culled union has tables");
    let [dx, dy, dz] = grid.dims;
    let margin = lit(grid.margin);
    let mut s = String::new();
    if hit {
        s.push_str("    var h = SdfcHit(SDFC_FAR, 0u);\n");
    }
    let _ = writeln!(s, "    let lo = {};\n    let cell = {};\n    let dims = vec3<i32>({dx}, {dy}, {dz});", vec3_lit(grid.lo), vec3_lit(grid.cell));
    let _ = writeln!(s, "    let outside = length(max(max(lo - p, p - (lo + cell * vec3<f32>(dims))), vec3<f32>(0.0)));");
    let _ = writeln!(s, "    if (outside > 0.0) {{\n        return {};\n    }}", if hit { format!("SdfcHit(outside + {margin}, 0u)") } else { format!("outside + {margin}") });
    let _ = writeln!(s, "    let c = clamp(vec3<i32>(floor((p - lo) / cell)), vec3<i32>(0), dims - vec3<i32>(1));");
    let _ = writeln!(s, "    let ci = u32(c.x + dims.x * (c.y + dims.y * c.z));");
    let _ = writeln!(s, "    let cmin = lo + vec3<f32>(c) * cell;\n    let w = min(p - cmin, cmin + cell - p);");
    let _ = writeln!(s, "    var d = max(bitcast<f32>(sdfc_cull[{far}u + ci]), {margin} + max(min(w.x, min(w.y, w.z)), 0.0));");
    let _ = writeln!(s, "    let end = sdfc_cull[{starts}u + ci + 1u];\n    for (var k = sdfc_cull[{starts}u + ci]; k < end; k = k + 1u) {{");
    let _ = writeln!(s, "        let r = {records}u + sdfc_cull[{items}u + k] * {RECORD_WORDS}u;");
    let _ = writeln!(s, "        let dc = {};", if mode.count { "sdfc_counted(sdfc_cull_prim(r, p))" } else { "sdfc_cull_prim(r, p)" });
    if hit {
        let _ = writeln!(s, "        if (dc < d) {{\n            h.material = sdfc_cull[r + {}u];\n        }}", RECORD_WORDS - 1);
    }
    s.push_str("        d = min(d, dc);\n    }\n");
    if hit {
        s.push_str("    h.distance = d;\n");
    }
    s
}

/// The scene's render settings, camera and lights as library constants and functions.
fn emit_scene_settings(scene: &Scene, out: &mut String) {
    let r = &scene.render;
    let c = &scene.camera;
    let fwd = normalize(sub(c.target, c.position));
    let right = normalize(cross(fwd, c.up));
    let up = cross(right, fwd);
    out.push_str("// ---- the scene's render settings and camera ------------------------------------------------\n");
    let _ = writeln!(out, "const SDFC_MAX_STEPS: u32 = {}u;", r.max_steps);
    let _ = writeln!(out, "const SDFC_MAX_DISTANCE: f32 = {};", lit(r.max_distance));
    let _ = writeln!(out, "const SDFC_EPSILON: f32 = {};", lit(r.epsilon));
    let _ = writeln!(out, "const SDFC_NORMAL_STEP: f32 = {};", lit((r.epsilon * 0.5).max(1e-5)));
    let _ = writeln!(out, "const SDFC_BACKGROUND: vec3<f32> = {};", vec3_lit(r.background));
    let _ = writeln!(out, "const SDFC_AO: bool = {};", r.ao);
    let _ = writeln!(out, "const SDFC_FOG: f32 = {};", lit(r.fog));
    let _ = writeln!(out, "const SDFC_RELAXATION: f32 = {};", lit(r.relaxation));
    let _ = writeln!(out, "const SDFC_RELAX_MIN_DISTANCE: f32 = {};", lit(r.epsilon * sdfc_ir::scene::RELAX_MIN_DISTANCE_EPSILONS));
    let _ = writeln!(out, "const SDFC_REFINE: bool = {};", scene.refines_near_misses());
    let _ = writeln!(out, "const SDFC_REFINE_DISTANCE: f32 = {};", lit(r.epsilon * sdfc_ir::scene::REFINE_DISTANCE_EPSILONS));
    let _ = writeln!(out, "const SDFC_REFINE_STEPS: u32 = {}u;", sdfc_ir::scene::REFINE_STEPS);
    let _ = writeln!(out, "const SDFC_SAMPLES: u32 = {}u;", r.samples);
    let _ = writeln!(out, "const SDFC_IMAGE_SIZE: vec2<u32> = vec2<u32>({}u, {}u);", r.width, r.height);
    let _ = writeln!(out, "const SDFC_CAMERA_POSITION: vec3<f32> = {};", vec3_lit(c.position));
    let _ = writeln!(out, "const SDFC_CAMERA_TARGET: vec3<f32> = {};", vec3_lit(c.target));
    let _ = writeln!(out, "const SDFC_CAMERA_FORWARD: vec3<f32> = {};", vec3_lit(fwd));
    let _ = writeln!(out, "const SDFC_CAMERA_RIGHT: vec3<f32> = {};", vec3_lit(right));
    let _ = writeln!(out, "const SDFC_CAMERA_UP: vec3<f32> = {};", vec3_lit(up));
    let _ = writeln!(out, "const SDFC_TAN_HALF_FOV: f32 = {};\n", lit((c.fov.to_radians() / 2.0).tan()));
    // Lights, baked.
    out.push_str("// Direct light from the scene's lights at p (normal n, view direction v), shadows included.\n");
    out.push_str("fn sdfc_lights(p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: SdfcMaterial, inp: SdfcInputs) -> vec3<f32> {\n    var col = vec3<f32>(0.0);\n");
    for light in &scene.lights {
        let radiance = vec3_lit(light.color.map(|x| x * light.intensity));
        out.push_str("    {\n");
        match light.kind {
            LightKind::Directional(d) => {
                let _ = writeln!(out, "        let l = {};\n        let dist = SDFC_MAX_DISTANCE;\n        let falloff = 1.0;", vec3_lit(normalize(d)));
            }
            LightKind::Point(pos) => {
                let _ = writeln!(
                    out,
                    "        let to = {} - p;\n        let dist = length(to);\n        let l = to / dist;\n        let falloff = 1.0 / max(dist * dist, 1e-4);",
                    vec3_lit(pos)
                );
            }
        }
        out.push_str("        let ndl = dot(n, l);\n        if (ndl > 0.0) {\n");
        if light.shadow > 0.0 {
            let _ = writeln!(out, "            let sh = sdfc_shadow(p, l, dist, {}, inp);", lit(light.shadow));
        } else {
            out.push_str("            let sh = 1.0;\n");
        }
        let _ = writeln!(out, "            col = col + {radiance} * falloff * sh * sdfc_brdf(n, v, l, m);\n        }}\n    }}");
    }
    out.push_str("    return col;\n}\n\n");
}

/// `SdfcInputs` built from an array of vec4 params in a uniform (`{uniform}.time`, `{uniform}.params`).
pub(crate) fn inputs_from_uniform(scene: &Scene, uniform: &str) -> String {
    let mut s = format!("SdfcInputs({uniform}.time");
    for i in 0..scene.params.len() {
        let _ = write!(s, ", {uniform}.params[{}].{}", i / 4, ["x", "y", "z", "w"][i % 4]);
    }
    s.push(')');
    s
}

/// Length of the params array in uniforms, in vec4s (at least 1: WGSL has no empty arrays).
pub fn param_vec4s(scene: &Scene) -> usize {
    scene.params.len().div_ceil(4).max(1)
}

/// The compute tracer that `sdfc render` runs: the library plus frame uniforms and `sdfc_main`.
/// Culled unions read their grids from the `sdfc_cull` buffer at binding 2, filled with
/// [`cull_data`].
pub fn emit_compute(scene: &Scene) -> String {
    emit_render(scene).0
}

/// [`emit_compute`] and the contents of its `sdfc_cull` buffer, from one layout.
pub fn emit_render(scene: &Scene) -> (String, Vec<u32>) {
    let mode = Mode { count: false, cull: Some(CullLayout::new(scene)) };
    let wgsl = emit_compute_in(scene, &mode);
    (wgsl, mode.cull.map(|c| c.data).unwrap_or_default())
}

/// The compute tracer for embedders (`--emit compute`): the same, with culled unions written as
/// plain unions, so that it needs no data beyond its uniforms (`sdfc_cull` is declared, unused).
pub fn emit_compute_plain(scene: &Scene) -> String {
    emit_compute_in(scene, &Mode::default())
}

/// The compute tracer with every primitive and field evaluation counted, for the benchmark:
/// `Frame::aov` 7 then gives the evaluations of each pixel's centre ray while marching.
pub fn emit_compute_counting(scene: &Scene) -> String {
    let mut out = emit_compute_in(scene, &Mode { count: true, cull: Some(CullLayout::new(scene)) });
    out.push_str("\nfn sdfc_counted(d: f32) -> f32 {\n    sdfc_prim_evals = sdfc_prim_evals + 1u;\n    return d;\n}\n");
    out
}

fn emit_compute_in(scene: &Scene, mode: &Mode) -> String {
    let mut out = emit_library_in(scene, mode).text;
    let _ = writeln!(out, "const SDFC_PARAM_VEC4S: u32 = {}u;\n", param_vec4s(scene));
    let _ = writeln!(out, "fn sdfc_frame_inputs() -> SdfcInputs {{\n    return {};\n}}\n", inputs_from_uniform(scene, "sdfc_frame"));
    out.push_str(COMPUTE_WGSL);
    out
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn normalize(a: [f64; 3]) -> [f64; 3] {
    let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    a.map(|x| x / l)
}

/// A compute shader that evaluates the distance at a list of points: the GPU side of
/// `sdfc eval --gpu` and of the conformance tests' GPU tolerance check.
pub fn emit_points(scene: &Scene) -> String {
    let mut out = emit_library(scene).text;
    let _ = write!(
        out,
        "\n// ---- point evaluation --------------------------------------------------------------------\n\
         struct SdfcEvalFrame {{\n    count: u32,\n    time: f32,\n    _pad0: u32,\n    _pad1: u32,\n    params: array<vec4<f32>, {}>,\n}}\n\n\
         @group(0) @binding(0) var<uniform> sdfc_eval: SdfcEvalFrame;\n\
         @group(0) @binding(1) var<storage, read> sdfc_points: array<vec4<f32>>;\n\
         @group(0) @binding(2) var<storage, read_write> sdfc_out: array<f32>;\n\n\
         @compute @workgroup_size(64, 1, 1)\n\
         fn sdfc_eval_main(@builtin(global_invocation_id) gid: vec3<u32>) {{\n    \
             if (gid.x >= sdfc_eval.count) {{\n        return;\n    }}\n    \
             sdfc_out[gid.x] = sdfc_distance(sdfc_points[gid.x].xyz, {});\n}}\n",
        param_vec4s(scene),
        inputs_from_uniform(scene, "sdfc_eval")
    );
    out
}
