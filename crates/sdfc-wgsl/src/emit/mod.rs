//! The WGSL emitter: scene IR and its [`SceneInfo`] to WGSL source text. It only prints: every
//! fact it needs (bounds, Lipschitz bounds, reachability, uniform materials) comes from the
//! analysis, computed once before emission.
//!
//! The distance function is one small WGSL function per IR node (`sdfc_d<N>`, [`nodes`]), so
//! that no function grows long (naga's front end is quadratic in statements per function); large
//! combinations are split into chained chunks that keep the contract's left fold. A parallel set
//! of `sdfc_h<N>` functions returns distance and material; they are used once per pixel, at the
//! hit, never while marching. Nodes whose subtree has one material share the distance function.
//!
//! Modules: [`expr`] (expressions and helpers), [`transform`], [`nodes`] (distance and hit
//! functions), [`cull`] (the grid buffer), [`settings`] (camera, lights, render settings); the
//! tracer, shading and entry points are hand-written WGSL in `src/wgsl/`.

pub mod cull;
pub mod expr;
pub mod gradient;
pub mod nodes;
pub mod settings;
pub mod transform;

pub use expr::{lit, param_field, vec3_lit};
pub use nodes::CHUNK;

use crate::abi::cull::CullLayout;
use expr::{Body, Helper, Helpers, MOD_WGSL};
use sdfc_ir::*;
use std::fmt::Write as _;

const SHADE_WGSL: &str = include_str!("../wgsl/shade.wgsl");
const COMPUTE_WGSL: &str = include_str!("../wgsl/compute.wgsl");
const POINTS_WGSL: &str = include_str!("../wgsl/points.wgsl");
const PREVIEW_WGSL: &str = include_str!("../wgsl/preview.wgsl");

pub use crate::abi::{ABI_MINOR, ABI_VERSION};

/// Whether `name` is an internal helper function of the emitted code (a primitive's or blend's
/// formula, `sdfc_mod`, the culled unions' record evaluators), not part of the library ABI.
pub fn is_helper(name: &str) -> bool {
    name == "sdfc_mod"
        || name == "sdfc_cull_prim"
        || name == "sdfc_cull_child"
        || name == "sdfc_cull_child_hit"
        || sdfc_ir::prim::ALL.iter().any(|d| d.helper() == name)
        || sdfc_ir::blend::BLENDS.iter().any(|b| b.helper() == name)
        || sdfc_ir::warp::ALL.iter().any(|w| w.helper() == name || w.rest_helper().is_some_and(|r| r == name))
}

/// The library part shared by every flavour: inputs struct, distance, hit and material functions.
pub struct Library {
    pub text: String,
}

pub fn emit_library(scene: &Scene, info: &SceneInfo) -> Library {
    emit_library_in(scene, info, &Mode::default())
}

/// How the library is emitted: the plain library by default; the compute tracer may count
/// primitive evaluations and read culled unions' grids from the `sdfc_cull` buffer.
#[derive(Default)]
pub(crate) struct Mode {
    /// Every primitive and field evaluation counts itself in `sdfc_prim_evals`.
    pub count: bool,
    /// The layout of `sdfc_cull`; without it (the library has no bindings), a culled union is
    /// emitted as the plain union it stands for.
    pub cull: Option<CullLayout>,
    /// The culled union camera rays march ([`SceneInfo::march_culled`]), which then reads its
    /// pixel's tile list from `sdfc_screen` ([`screen_data`]) where the frame has one.
    pub screen: Option<NodeId>,
    /// The layout of `sdfc_cull` where only imported meshes read it (the point shader, whose
    /// culled unions stay plain unions: `eval` is the contract's value).
    pub data: Option<CullLayout>,
}

impl Mode {
    /// The word where node `n`'s imported mesh grid starts, where the buffer is bound.
    pub fn mesh_base(&self, n: usize) -> Option<usize> {
        self.cull.as_ref().or(self.data.as_ref()).and_then(|c| c.meshes[n])
    }
}

/// An imported mesh's sampled field at `p`, its grid at word `base` of `sdfc_cull`
/// (`abi::cull::mesh_words`): the arithmetic of `sdfc_ir::imported::grid::SampledGrid::value`.
const MESH_GRID_WGSL: &str = "fn sdfc_mesh_grid(base: u32, p: vec3<f32>) -> f32 {
    let origin = vec3<f32>(bitcast<f32>(sdfc_cull[base]), bitcast<f32>(sdfc_cull[base + 1u]), bitcast<f32>(sdfc_cull[base + 2u]));
    let h = bitcast<f32>(sdfc_cull[base + 3u]);
    let n = vec3<u32>(sdfc_cull[base + 4u], sdfc_cull[base + 5u], sdfc_cull[base + 6u]);
    let q = (p - origin) / h;
    let c = clamp(q, vec3<f32>(0.0), vec3<f32>(n * 8u));
    let o = length(q - c) * h;
    let b = min(vec3<u32>(c / 8.0), n - vec3<u32>(1u));
    let entry = sdfc_cull[base + 9u + (b.z * n.y + b.y) * n.x + b.x];
    var v: f32;
    if (entry == 0xffffffffu) {
        let s = n + vec3<u32>(1u);
        v = sdfc_mesh_trilinear(sdfc_cull[base + 7u] + (b.z * s.y + b.y) * s.x + b.x, s.x, s.x * s.y, c / 8.0 - vec3<f32>(b));
    } else {
        let f = c - vec3<f32>(b * 8u);
        let i = min(vec3<u32>(f), vec3<u32>(7u));
        v = sdfc_mesh_trilinear(sdfc_cull[base + 8u] + entry + (i.z * 9u + i.y) * 9u + i.x, 9u, 81u, f - vec3<f32>(i));
    }
    let w = max(v, 0.0);
    return select(v, sqrt(o * o + w * w), o > 0.0);
}

fn sdfc_mesh_trilinear(at: u32, sy: u32, sz: u32, t: vec3<f32>) -> f32 {
    let x00 = mix(bitcast<f32>(sdfc_cull[at]), bitcast<f32>(sdfc_cull[at + 1u]), t.x);
    let x10 = mix(bitcast<f32>(sdfc_cull[at + sy]), bitcast<f32>(sdfc_cull[at + sy + 1u]), t.x);
    let x01 = mix(bitcast<f32>(sdfc_cull[at + sz]), bitcast<f32>(sdfc_cull[at + sz + 1u]), t.x);
    let x11 = mix(bitcast<f32>(sdfc_cull[at + sy + sz]), bitcast<f32>(sdfc_cull[at + sy + sz + 1u]), t.x);
    return mix(mix(x00, x10, t.y), mix(x01, x11, t.y), t.z);
}
";

fn helper_text(h: &Helper, scene: &Scene, mode: &Mode) -> String {
    match h {
        Helper::Mod => MOD_WGSL.to_string(),
        Helper::Prim(k) => k.def().wgsl.to_string(),
        Helper::Blend(b) => b.def().wgsl.to_string(),
        Helper::Warp(w) => w.def().wgsl.to_string(),
        Helper::Hash => sdfc_ir::noise::HASH_WGSL.to_string(),
        Helper::Noise => sdfc_ir::noise::NOISE_WGSL.to_string(),
        Helper::MeshGrid => MESH_GRID_WGSL.to_string(),
        Helper::Parts(root) => expr::Parts::of(scene, *root, &mut Helpers::new()).text,
        Helper::CullPrim => cull::cull_prim_wgsl(mode.cull.as_ref().expect("records only with a grid buffer"), mode.count),
    }
}

fn emit_library_in(scene: &Scene, info: &SceneInfo, mode: &Mode) -> Library {
    let mut used = Helpers::new();
    let mut funcs = String::new();
    let reachable = if mode.cull.is_some() { &info.reachable_past_grids } else { &info.reachable };
    let mut needs = nodes::needs_function(scene, reachable);
    // `sdfc_march_distance` calls the children of the root the planes were split from.
    for c in info.planes.iter().flat_map(|split| &split.rest) {
        needs[c.0 as usize] = true;
    }
    for (i, node) in scene.nodes.iter().enumerate() {
        if reachable[i] && needs[i] {
            nodes::emit_distance_fn(scene, mode, NodeId(i as u32), node, &mut used, &mut funcs);
        }
    }
    for (i, node) in scene.nodes.iter().enumerate() {
        if reachable[i] && info.uniform_material[i].is_none() {
            nodes::emit_hit_fn(scene, info, mode, NodeId(i as u32), node, &mut used, &mut funcs);
        }
    }
    // Materials, camera and lights are printed before the helpers, whose list they add to.
    let mut materials = String::new();
    emit_materials(scene, &mut used, &mut materials);
    let mut settings_text = String::new();
    settings::emit_scene_settings(scene, info, &mut used, &mut settings_text);
    let mut gradient_text = String::new();
    gradient::emit_gradient(scene, info, &mut used, &mut gradient_text);
    if used.contains(&Helper::CullPrim) {
        used.extend(mode.cull.as_ref().into_iter().flat_map(|c| c.kinds.iter().map(|&k| Helper::Prim(k))));
        used.extend(mode.cull.as_ref().into_iter().flat_map(|c| c.blends.iter().map(|&b| Helper::Blend(b))));
    }
    // The shadow jitter of `shade.wgsl` hashes with it.
    used.insert(Helper::Hash);
    let mut out = String::new();
    let _ = writeln!(out, "const SDFC_ABI_VERSION: u32 = {ABI_VERSION}u;");
    let _ = writeln!(
        out,
        "// Additions within the version (names added, none changed): 1 = run-time camera, lights and\n// textured materials; 2 = volumes (sdfc_medium, sdfc_volume_march); 3 = sdfc_planes_distance, SdfcLight, sdfc_light;\n// 4 = sdfc_distance_gradient.\nconst SDFC_ABI_MINOR: u32 = {ABI_MINOR}u;\n"
    );
    out.push_str("// ---- scene inputs --------------------------------------------------------------------------\n");
    out.push_str("// Run-time inputs: `time` in seconds, then one field per `param`, in declaration order.\n");
    out.push_str("struct SdfcInputs {\n    time: f32,\n");
    for p in &scene.params {
        let _ = writeln!(out, "    {}: f32,", param_field(&p.name));
    }
    out.push_str("}\n\n");
    out.push_str("struct SdfcHit {\n    distance: f32,\n    material: u32,\n}\n\n");
    out.push_str("// A hit with the point in the coordinates of the shape its material was given to (where a\n// textured material is evaluated).\nstruct SdfcHitAt {\n    distance: f32,\n    material: u32,\n    point: vec3<f32>,\n}\n\n");
    out.push_str("struct SdfcMaterial {\n    color: vec3<f32>,\n    roughness: f32,\n    metallic: f32,\n    emission: vec3<f32>,\n}\n\n");
    let _ = writeln!(out, "const SDFC_LIPSCHITZ: f32 = {};", lit(info.step_divisor(scene)));
    let bounds = info.root_bounds(scene);
    let _ = writeln!(out, "const SDFC_HAS_BOUNDS: bool = {};", bounds.is_some());
    let (bmin, bmax) = bounds.map_or(([0.0; 3], [0.0; 3]), |b| (b.min, b.max));
    let _ = writeln!(out, "const SDFC_BOUNDS_MIN: vec3<f32> = {};", vec3_lit(bmin));
    let _ = writeln!(out, "const SDFC_BOUNDS_MAX: vec3<f32> = {};", vec3_lit(bmax));
    out.push_str("const SDFC_FAR: f32 = 1e10;\n\n");
    // The planes split off for the tracer (`PlaneSplit`), and the box it marches the rest in.
    let _ = writeln!(
        out,
        "// Whether the scene's floors and walls (planes in its top union) are intersected exactly by\n// sdfc_march, which marches only the rest of the scene, in its own box.\nconst SDFC_PLANES: bool = {};",
        info.planes.is_some()
    );
    let march_bounds = match &info.planes {
        Some(split) => split.rest_bounds,
        None => bounds,
    };
    let _ = writeln!(out, "const SDFC_MARCH_HAS_BOUNDS: bool = {};", march_bounds.is_some());
    let (mmin, mmax) = march_bounds.map_or(([0.0; 3], [0.0; 3]), |b| (b.min, b.max));
    let _ = writeln!(out, "const SDFC_MARCH_BOUNDS_MIN: vec3<f32> = {};", vec3_lit(mmin));
    let _ = writeln!(out, "const SDFC_MARCH_BOUNDS_MAX: vec3<f32> = {};\n", vec3_lit(mmax));
    out.push_str("// ---- helpers ---------------------------------------------------------------------------------\n");
    for h in &used {
        out.push_str(&helper_text(h, scene, mode));
    }
    out.push_str("\n// ---- distance and hit functions, one per IR node ----------------------------------------------\n");
    out.push_str(&funcs);
    let root = scene.root.0;
    let _ = write!(
        out,
        "// The scene's distance at p (unscaled: divide by SDFC_LIPSCHITZ for a safe step).\n\
         fn sdfc_distance(p: vec3<f32>, inp: SdfcInputs) -> f32 {{\n    return sdfc_d{root}(p, inp);\n}}\n\n"
    );
    // The planes' exact hit, and the distance the march follows.
    out.push_str("// Where the ray meets the nearest of the scene's planes (0 from inside one, 3.4e38 for none).\nfn sdfc_planes_hit(ro: vec3<f32>, rd: vec3<f32>) -> f32 {\n    var t = 3.4e38;\n");
    let mut march_distance = format!("sdfc_d{root}(p, inp)");
    if let Some(split) = &info.planes {
        for (n, o) in &split.planes {
            let _ = writeln!(
                out,
                "    {{\n        let s = dot(ro, {nv}) - {o};\n        let v = dot(rd, {nv});\n        if (s <= 0.0) {{\n            t = 0.0;\n        }} else if (v < 0.0) {{\n            t = min(t, s / -v);\n        }}\n    }}",
                nv = vec3_lit(*n),
                o = lit(*o)
            );
        }
        march_distance = split.rest.iter().fold(String::new(), |acc, c| {
            if acc.is_empty() { format!("sdfc_d{}(p, inp)", c.0) } else { format!("min({acc}, sdfc_d{}(p, inp))", c.0) }
        });
        if march_distance.is_empty() {
            march_distance = "SDFC_FAR".into();
        }
    }
    out.push_str("    return t;\n}\n\n");
    // Read by soft shadows that stop where the rest of the scene can no longer shade them.
    out.push_str("// The distance from p to the nearest of the scene's planes (3.4e38 for none).\nfn sdfc_planes_distance(p: vec3<f32>) -> f32 {\n    var d = 3.4e38;\n");
    for (n, o) in info.planes.iter().flat_map(|split| &split.planes) {
        let _ = writeln!(out, "    d = min(d, dot(p, {}) - {});", vec3_lit(*n), lit(*o));
    }
    out.push_str("    return d;\n}\n\n");
    if mode.cull.is_some() {
        // Culled unions read the camera rays' shorter lists while the march asks (`cull.rs`).
        let _ = write!(
            out,
            "// Whether culled unions read their camera rays' lists (set only while sdfc_march asks).\nvar<private> sdfc_cull_camera: bool = false;\n\n\
             // The distance sdfc_march follows: the scene's, without the planes sdfc_planes_hit intersects.\nfn sdfc_march_distance(p: vec3<f32>, inp: SdfcInputs) -> f32 {{\n    sdfc_cull_camera = true;\n    let d = {march_distance};\n    sdfc_cull_camera = false;\n    return d;\n}}\n\n"
        );
    } else {
        let _ = write!(
            out,
            "// The distance sdfc_march follows: the scene's, without the planes sdfc_planes_hit intersects.\nfn sdfc_march_distance(p: vec3<f32>, inp: SdfcInputs) -> f32 {{\n    return {march_distance};\n}}\n\n"
        );
    }
    let at = match info.uniform_material[root as usize] {
        Some(m) => expr::hit_value(scene, &format!("sdfc_d{root}(p, inp)"), &format!("{}u", m.0), "p"),
        None => format!("sdfc_h{root}(p, inp)"),
    };
    let (hit, hit_at) = if scene.has_textures() {
        ("    let h = sdfc_hit_at(p, inp);\n    return SdfcHit(h.distance, h.material);".to_string(), format!("    return {at};"))
    } else {
        (format!("    return {at};"), "    let h = sdfc_hit(p, inp);\n    return SdfcHitAt(h.distance, h.material, p);".to_string())
    };
    let _ = write!(
        out,
        "// Distance and material id at p; evaluate once, at the hit.\n\
         fn sdfc_hit(p: vec3<f32>, inp: SdfcInputs) -> SdfcHit {{\n{hit}\n}}\n\n\
         // The same, with the point a textured material is evaluated at.\n\
         fn sdfc_hit_at(p: vec3<f32>, inp: SdfcInputs) -> SdfcHitAt {{\n{hit_at}\n}}\n\n"
    );
    out.push_str(&materials);
    out.push_str(&settings_text);
    out.push_str(&gradient_text);
    out.push_str(SHADE_WGSL);
    out.push_str(sdfc_ir::volume::MARCH_WGSL);
    Library { text: out }
}

fn material_lit(m: &MaterialAt) -> String {
    format!("SdfcMaterial({}, {}, {}, {})", vec3_lit(m.color), lit(m.roughness), lit(m.metallic), vec3_lit(m.emission))
}

/// The material table (`sdfc_material`, constant values: a varying material at time 0, the
/// params' defaults and p = 0), the materials at a point and instant (`sdfc_material_at`) and at
/// a hit (`sdfc_surface_material`).
fn emit_materials(scene: &Scene, used: &mut Helpers, out: &mut String) {
    let defaults = scene.default_params();
    let at_rest = |m: &Material| m.at(&scene.exprs, &EvalEnv { point: [0.0; 3], time: 0.0, params: &defaults });
    out.push_str("// Material table: id to material (0 is the default).\nfn sdfc_material(id: u32) -> SdfcMaterial {\n    switch id {\n");
    for (i, m) in scene.materials.iter().enumerate().skip(1) {
        let _ = writeln!(out, "        case {i}u: {{\n            return {};\n        }}", material_lit(&at_rest(m)));
    }
    let _ =
        writeln!(out, "        default: {{\n            return {};\n        }}\n    }}\n}}\n", material_lit(&at_rest(&scene.materials[0])));
    let varying: Vec<usize> = (1..scene.materials.len()).filter(|&i| scene.materials[i].as_constant(&scene.exprs).is_none()).collect();
    out.push_str("// Material `id` at the point q (in the coordinates of the shape it was given to) and the inputs.\n");
    if varying.is_empty() {
        out.push_str("fn sdfc_material_at(id: u32, q: vec3<f32>, inp: SdfcInputs) -> SdfcMaterial {\n    return sdfc_material(id);\n}\n\n");
    } else {
        out.push_str("fn sdfc_material_at(id: u32, q: vec3<f32>, inp: SdfcInputs) -> SdfcMaterial {\n    switch id {\n");
        let mode = Mode::default();
        for i in varying {
            let m = &scene.materials[i];
            let mut b = Body::new(scene, &mode, "q");
            let color = b.v3(&m.color, used);
            let roughness = b.expr(m.roughness, used);
            let metallic = b.expr(m.metallic, used);
            let emission = b.v3(&m.emission, used);
            let lets = b.lets.replace("\n    ", "\n            ");
            let lets = lets.strip_prefix("    ").map(|l| format!("            {l}")).unwrap_or(lets);
            let _ = writeln!(
                out,
                "        case {i}u: {{\n{lets}            return SdfcMaterial({color}, {roughness}, {metallic}, {emission});\n        }}"
            );
        }
        out.push_str("        default: {\n            return sdfc_material(id);\n        }\n    }\n}\n\n");
    }
    out.push_str(
        "// The material of the surface nearest to p (call at a hit).\n\
         fn sdfc_surface_material(p: vec3<f32>, inp: SdfcInputs) -> SdfcMaterial {\n    let h = sdfc_hit_at(p, inp);\n    return sdfc_material_at(h.material, h.point, inp);\n}\n\n",
    );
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

/// The library whose culled unions read their grids from a storage buffer the embedder binds at
/// `group` and `binding` (`sdfc compile --cull-binding`), filled with the words of
/// the words returned beside it (their number is `SDFC_CULL_WORDS`; [`crate::abi::cull::cull_file`] writes
/// them). A scene without culled unions declares the buffer and leaves it unused.
pub fn emit_library_culled(scene: &Scene, info: &SceneInfo, group: u32, binding: u32) -> (Library, Vec<u32>) {
    let mode = Mode { count: false, cull: Some(CullLayout::new(scene)), screen: None, data: None };
    let mut text = emit_library_in(scene, info, &mode).text;
    let data = mode.cull.map(|c| c.data).unwrap_or_default();
    let words = data.len();
    let _ = write!(
        text,
        "\n// ---- culled unions' grids ------------------------------------------------------------------\n\
         // Bind the words of the `.cull` file written beside this module (after its header; see the\n\
         // book, chapter Embedding) as a read-only storage buffer here.\n\
         @group({group}) @binding({binding}) var<storage, read> sdfc_cull: array<u32>;\n\
         const SDFC_CULL_WORDS: u32 = {words}u;\n"
    );
    (Library { text }, data)
}

/// The compute tracer that `sdfc render` runs: the library plus frame uniforms and `sdfc_main`.
/// Culled unions read their grids from the `sdfc_cull` buffer at binding 2, filled with
/// [`crate::abi::cull::cull_data`].
pub fn emit_compute(scene: &Scene, info: &SceneInfo) -> String {
    emit_render(scene, info).0
}

/// [`emit_compute`] and the contents of its `sdfc_cull` buffer, from one layout.
pub fn emit_render(scene: &Scene, info: &SceneInfo) -> (String, Vec<u32>) {
    let mode = Mode { count: false, cull: Some(CullLayout::new(scene)), screen: info.march_culled, data: None };
    let wgsl = emit_compute_in(scene, info, &mode);
    (wgsl, mode.cull.map(|c| c.data).unwrap_or_default())
}

/// The compute tracer for embedders (`--emit compute`): the same, with culled unions written as
/// plain unions, so that it needs no data beyond its uniforms (`sdfc_cull` is declared, unused).
pub fn emit_compute_plain(scene: &Scene, info: &SceneInfo) -> String {
    emit_compute_in(scene, info, &Mode::default())
}

/// The compute tracer for embedders that bind the grids (`--emit compute --cull-binding 0:2`):
/// culled unions read the `sdfc_cull` buffer at binding 2, whose words come back with it, as in
/// `sdfc render`; camera rays read the grid's short lists, not per-frame screen lists, which only
/// `sdfc render`'s host makes (binding 3 stays unused).
pub fn emit_compute_culled(scene: &Scene, info: &SceneInfo) -> (String, Vec<u32>) {
    let mode = Mode { count: false, cull: Some(CullLayout::new(scene)), screen: None, data: None };
    let mut text = emit_compute_in(scene, info, &mode);
    let data = mode.cull.map(|c| c.data).unwrap_or_default();
    let _ = writeln!(text, "\nconst SDFC_CULL_WORDS: u32 = {}u;", data.len());
    (text, data)
}

/// The compute tracer with every primitive and field evaluation counted, for the benchmark:
/// `Frame::aov` `PrimEvals` (sdfc-render's `Aov`) then gives the evaluations of each pixel's centre
/// ray while marching.
pub fn emit_compute_counting(scene: &Scene, info: &SceneInfo) -> String {
    let mut out =
        emit_compute_in(scene, info, &Mode { count: true, cull: Some(CullLayout::new(scene)), screen: info.march_culled, data: None });
    out.push_str("\nfn sdfc_counted(d: f32) -> f32 {\n    sdfc_prim_evals = sdfc_prim_evals + 1u;\n    return d;\n}\n");
    out
}

fn emit_compute_in(scene: &Scene, info: &SceneInfo, mode: &Mode) -> String {
    let mut out = emit_library_in(scene, info, mode).text;
    let _ = writeln!(out, "const SDFC_PARAM_VEC4S: u32 = {}u;\n", param_vec4s(scene));
    let _ = writeln!(out, "fn sdfc_frame_inputs() -> SdfcInputs {{\n    return {};\n}}\n", inputs_from_uniform(scene, "sdfc_frame"));
    out.push_str(&cull::screen_select_wgsl(mode));
    out.push_str(COMPUTE_WGSL);
    out
}

/// The plain library where the scene imports no mesh; where it does, the library whose meshes
/// (and only they: culled unions stay plain unions) read their grids from `sdfc_cull` at
/// `binding` of group 0, declared after it, and the mode that holds the buffer's layout.
fn library_with_mesh_data(scene: &Scene, info: &SceneInfo, binding: u32) -> (String, Mode) {
    let meshes = scene.imported_meshes().next().is_some();
    let mode = Mode { data: meshes.then(|| CullLayout::new(scene)), ..Mode::default() };
    let mut out = emit_library_in(scene, info, &mode).text;
    if meshes {
        let _ = writeln!(out, "@group(0) @binding({binding}) var<storage, read> sdfc_cull: array<u32>;\n");
    }
    (out, mode)
}

/// A compute shader that evaluates the distance at a list of points (`src/wgsl/points.wgsl`):
/// the GPU side of `sdfc eval --gpu` and of the tests that compare it with the f64 evaluator.
pub fn emit_points(scene: &Scene, info: &SceneInfo) -> String {
    emit_points_with_data(scene, info).0
}

/// [`emit_points`], and where the scene imports a mesh, the words of the `sdfc_cull` buffer
/// it reads the mesh's grid from (binding 3).
pub fn emit_points_with_data(scene: &Scene, info: &SceneInfo) -> (String, Option<Vec<u32>>) {
    let (mut out, mode) = library_with_mesh_data(scene, info, 3);
    let _ = writeln!(out, "const SDFC_PARAM_VEC4S: u32 = {}u;\n", param_vec4s(scene));
    let _ = writeln!(out, "fn sdfc_eval_inputs() -> SdfcInputs {{\n    return {};\n}}\n", inputs_from_uniform(scene, "sdfc_eval"));
    out.push_str(POINTS_WGSL);
    (out, mode.data.map(|c| c.data))
}

/// The shader `sdfc preview` draws with (`src/wgsl/preview.wgsl`): the library plus a full-screen
/// triangle whose fragment shader traces from the camera, time and params in the `SdfcView`
/// uniform (group 0, binding 0), and writes colour or a geometric output (`aov`: 0 colour,
/// 1 mask, 2 depth, 3 normal, 4 steps).
pub fn emit_preview(scene: &Scene, info: &SceneInfo) -> String {
    emit_preview_with_data(scene, info).0
}

/// [`emit_preview`], and where the scene imports a mesh, the words of the `sdfc_cull` buffer
/// it reads the mesh's grid from (binding 2).
pub fn emit_preview_with_data(scene: &Scene, info: &SceneInfo) -> (String, Option<Vec<u32>>) {
    let (mut out, mode) = library_with_mesh_data(scene, info, 2);
    let _ = writeln!(out, "const SDFC_PARAM_VEC4S: u32 = {}u;\n", param_vec4s(scene));
    let _ = writeln!(out, "fn sdfc_preview_inputs() -> SdfcInputs {{\n    return {};\n}}\n", inputs_from_uniform(scene, "sdfc_view"));
    out.push_str(PREVIEW_WGSL);
    (out, mode.data.map(|c| c.data))
}
