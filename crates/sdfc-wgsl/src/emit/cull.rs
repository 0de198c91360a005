//! Culled unions on the GPU: the `sdfc_cull` storage buffer (every grid's cell starts, listed
//! children, far distances and child records, in node order), the walk of one grid, and
//! `sdfc_cull_prim`, the record evaluator, whose cases are generated from the primitives'
//! definitions. A group (a blended union, an intersection or a difference of primitives,
//! `sdfc_ir::opt::cull::CullRecord`) has a record of the same size that points at its members'
//! records, stored after the union's records; `sdfc_cull_child` (and `sdfc_cull_child_hit`)
//! fold them with the combination and its blend, where the scene has groups.
//! [`decode_record`] reads a record back on the CPU, so tests can hold the buffer to the tree
//! evaluator.

use super::Mode;
use super::expr::{lit, vec3_lit};
use sdfc_ir::blend::BlendKind;
use sdfc_ir::builtins::ArgTy;
use sdfc_ir::opt::cull::{CullRecord, PrimRecord};
use sdfc_ir::prim::{MAX_RECORD_SCALARS, PrimKind};
use sdfc_ir::screen::UNLISTED;
use sdfc_ir::*;
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// Words per child in a culled union's record table: the kind (bit 8 set when the record has a
/// rotation), the translation, four scalars, the 3×3 map and the material.
pub const RECORD_WORDS: usize = 18;
/// The record's kind bit that says it has a rotation.
const ROTATED: u32 = 256;
/// The kind word of a group's record, which then holds its member count, the word its members'
/// records start at, `k`, the second argument, the blend ([`HARD`] for none) and the
/// combination ([`op_word`]).
pub const GROUP: u32 = 255;
/// A group's blend word when it has none: the fold's default case, `min`.
pub const HARD: u32 = 255;

/// A group's combination word: 0 union, 1 intersection, 2 difference.
pub fn op_word(op: CombineOp) -> u32 {
    match op {
        CombineOp::Union => 0,
        CombineOp::Intersection => 1,
        CombineOp::Difference => 2,
    }
}

/// The contents of the `sdfc_cull` buffer and where each culled union's tables start in it.
pub(crate) struct CullLayout {
    pub data: Vec<u32>,
    /// By node id, in words: cell starts, the ends of the camera rays' lists, listed
    /// children, far distances, child records.
    pub offsets: Vec<Option<[usize; 5]>>,
    /// The primitive kinds the records hold: the cases `sdfc_cull_prim` needs.
    pub kinds: BTreeSet<PrimKind>,
    /// The blends of the groups: the cases `sdfc_cull_child` needs.
    pub blends: BTreeSet<BlendKind>,
    /// Whether the records hold groups (`sdfc_cull_child` is emitted), and whether any is an
    /// intersection or a difference (its fold then reads the combination word).
    pub groups: bool,
    pub csg: bool,
}

impl CullLayout {
    pub fn new(scene: &Scene) -> CullLayout {
        let mut data = vec![];
        let mut offsets = vec![None; scene.nodes.len()];
        let mut kinds = BTreeSet::new();
        let mut blends = BTreeSet::new();
        let (mut groups, mut csg) = (false, false);
        for (i, n) in scene.nodes.iter().enumerate() {
            let NodeKind::Culled { grid, .. } = &n.kind else { continue };
            let starts = data.len();
            data.extend_from_slice(&grid.starts);
            let camera_ends = data.len();
            data.extend_from_slice(&grid.camera_ends);
            let items = data.len();
            data.extend_from_slice(&grid.items);
            let far = data.len();
            data.extend(grid.far.iter().map(|&f| (f as f32).to_bits()));
            let records = data.len();
            let tabled = &grid.records;
            // Members go after the union's records, which stay one per child.
            let mut members = records + RECORD_WORDS * tabled.len();
            let mut member_words = vec![];
            for r in tabled {
                kinds.extend(r.prims().iter().map(|p| p.kind));
                match r {
                    CullRecord::Prim(p) => data.extend(encode_record(p)),
                    CullRecord::Group { op, blend, k, second, members: m } => {
                        blends.extend(*blend);
                        groups = true;
                        csg |= *op != CombineOp::Union;
                        let blend_word = blend.map_or(HARD, |b| b.0 as u32);
                        let mut w = vec![
                            GROUP,
                            m.len() as u32,
                            members as u32,
                            (*k as f32).to_bits(),
                            (*second as f32).to_bits(),
                            blend_word,
                            op_word(*op),
                        ];
                        w.resize(RECORD_WORDS, 0);
                        data.extend(w);
                        for p in m {
                            member_words.extend(encode_record(p));
                        }
                        members += RECORD_WORDS * m.len();
                    }
                }
            }
            data.extend(member_words);
            offsets[i] = Some([starts, camera_ends, items, far, records]);
        }
        // A binding needs at least one word.
        if data.is_empty() {
            data.push(0);
        }
        CullLayout { data, offsets, kinds, blends, groups, csg }
    }
}

fn encode_record(r: &PrimRecord) -> Vec<u32> {
    let rotated = r.m != [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let mut w = vec![r.kind.0 as u32 | if rotated { ROTATED } else { 0 }];
    w.extend(r.t.iter().chain(&r.args).chain(&r.m).map(|&x| (x as f32).to_bits()));
    w.push(r.material.0);
    w
}

/// A record read back from the buffer: the primitive, its scalars, the map `m` (row-major) and
/// translation `t` it is evaluated at (`m · (p - t)`), and its material.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodedRecord {
    pub kind: PrimKind,
    pub args: Vec<f64>,
    pub m: [f64; 9],
    pub t: [f64; 3],
    pub material: MaterialId,
}

impl DecodedRecord {
    /// The record's distance at `p`, with the primitive's f64 formula.
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        let d = [p[0] - self.t[0], p[1] - self.t[1], p[2] - self.t[2]];
        let m = &self.m;
        let q = [0, 1, 2].map(|i| m[3 * i] * d[0] + m[3 * i + 1] * d[1] + m[3 * i + 2] * d[2]);
        (self.kind.def().eval)(&self.args, q)
    }
}

/// A culled child's record read back: a primitive's, or a group's combination, blend (`None`
/// for hard) and members.
#[derive(Clone, Debug, PartialEq)]
pub enum DecodedChild {
    Prim(DecodedRecord),
    Group { op: CombineOp, blend: Option<BlendKind>, k: f64, second: f64, members: Vec<DecodedRecord> },
}

impl DecodedChild {
    /// The child's distance at `p`: a group's left fold with its blend's f64 formula.
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        match self {
            DecodedChild::Prim(r) => r.distance(p),
            DecodedChild::Group { op, blend, k, second, members } => members[1..]
                .iter()
                .fold(members[0].distance(p), |d, m| sdfc_ir::eval::tree::combine(*op, blend.map(|b| (b, *k, *second)), d, m.distance(p))),
        }
    }
}

/// Reads the child record at word `at` of a `sdfc_cull` buffer (and a group's members).
pub fn decode_child(words: &[u32], at: usize) -> DecodedChild {
    if words[at] != GROUP {
        return DecodedChild::Prim(decode_record(words, at));
    }
    let f = |i: usize| f32::from_bits(words[at + i]) as f64;
    let (count, start) = (words[at + 1] as usize, words[at + 2] as usize);
    DecodedChild::Group {
        op: match words[at + 6] {
            1 => CombineOp::Intersection,
            2 => CombineOp::Difference,
            _ => CombineOp::Union,
        },
        blend: (words[at + 5] != HARD).then(|| BlendKind(words[at + 5] as u8)),
        k: f(3),
        second: f(4),
        members: (0..count).map(|i| decode_record(words, start + i * RECORD_WORDS)).collect(),
    }
}

/// Reads the primitive's record at word `at` of a `sdfc_cull` buffer.
pub fn decode_record(words: &[u32], at: usize) -> DecodedRecord {
    let f = |i: usize| f32::from_bits(words[at + i]) as f64;
    let kind = PrimKind((words[at] & (ROTATED - 1)) as u16);
    let args = (0..kind.def().scalars()).map(|i| f(4 + i)).collect();
    DecodedRecord {
        kind,
        args,
        t: [f(1), f(2), f(3)],
        m: std::array::from_fn(|i| f(8 + i)),
        material: MaterialId(words[at + RECORD_WORDS - 1]),
    }
}

/// Where each culled union's records start in the buffer, by node id.
pub fn record_offsets(scene: &Scene) -> Vec<Option<usize>> {
    CullLayout::new(scene).offsets.iter().map(|o| o.map(|o| o[4])).collect()
}

/// The record evaluators: `sdfc_cull_prim` ([`prim_cases_wgsl`]), and where the scene has
/// groups, `sdfc_cull_child` and `sdfc_cull_child_hit` ([`group_wgsl`]).
pub(crate) fn cull_prim_wgsl(layout: &CullLayout, count: bool) -> String {
    let mut s = prim_cases_wgsl(&layout.kinds);
    if layout.groups {
        s.push_str(&group_wgsl(layout, count));
    }
    s
}

/// `sdfc_cull_child(r, p)`, the distance of the child whose record is at word `r` (its
/// primitive's, or a group's members' left fold with its blend), and `sdfc_cull_child_hit(r, p)`,
/// its distance and material (a group's as the fold picks it: for a union the last member nearer
/// than the fold so far, for an intersection the last farther one, for a difference the
/// first). With intersections or differences among the groups, the fold negates its operands
/// by the combination word (contract §6); without, it is the union's alone. A primitive's
/// record is read as a group of one, so that each function calls `sdfc_cull_prim` (a switch
/// over the kinds) once: lavapipe's LLVM inlines every call, and three calls per function made
/// its first frame of a scene with groups take seconds longer. With `count`, each member's
/// evaluation counts.
fn group_wgsl(layout: &CullLayout, count: bool) -> String {
    // Without intersections and differences the operands are `d` and `dm` and the result `d`;
    // with them, `a = ±d`, `b = ±dm` and `d = ±u`.
    let (a, b, u) = if layout.csg { ("a", "b", "u") } else { ("d", "dm", "d") };
    let mut fold = if layout.csg {
        String::from("        let a = select(d, -d, op != 0u);\n        let b = select(dm, -dm, op == 1u);\n        var u: f32;\n")
    } else {
        String::new()
    };
    fold.push_str("        switch blend {\n");
    for blend in &layout.blends {
        let def = blend.def();
        let args = if def.second.is_some() { format!("{a}, {b}, k, second") } else { format!("{a}, {b}, k") };
        let _ = writeln!(fold, "            case {}u: {{\n                {u} = {}({args});\n            }}", blend.0, def.helper());
    }
    fold.push_str(&format!("            default: {{\n                {u} = min({a}, {b});\n            }}\n        }}\n"));
    if layout.csg {
        fold.push_str("        d = select(u, -u, op != 0u);\n");
    }
    let eval = if count { "sdfc_counted(sdfc_cull_prim(ri, p))" } else { "sdfc_cull_prim(ri, p)" };
    let material = RECORD_WORDS - 1;
    let function = |hit: bool| {
        let (name, ret) = if hit { ("sdfc_cull_child_hit", "SdfcCullHit") } else { ("sdfc_cull_child", "f32") };
        let mut s = format!(
            "fn {name}(r: u32, p: vec3<f32>) -> {ret} {{\n    let group = sdfc_cull[r] == {GROUP}u;\n    let count = select(1u, sdfc_cull[r + 1u], group);\n    let at = select(r, sdfc_cull[r + 2u], group);\n    \
             let k = bitcast<f32>(sdfc_cull[r + 3u]);\n    let second = bitcast<f32>(sdfc_cull[r + 4u]);\n    let blend = sdfc_cull[r + 5u];\n{}    var d = SDFC_FAR;\n",
            if layout.csg { "    let op = sdfc_cull[r + 6u];\n" } else { "" }
        );
        if hit {
            s.push_str("    var m = 0u;\n");
        }
        let _ = writeln!(
            s,
            "    for (var i = 0u; i < count; i = i + 1u) {{\n        let ri = at + i * {RECORD_WORDS}u;\n        let dm = {eval};"
        );
        let first_material = if hit { format!("\n            m = sdfc_cull[ri + {material}u];") } else { String::new() };
        let _ = writeln!(s, "        if (i == 0u) {{\n            d = dm;{first_material}\n            continue;\n        }}");
        if hit {
            // `sdfc_ir::eval::tree::picks_child`.
            let picks = if layout.csg { "op != 2u && select((dm < d), (dm > d), op == 1u)" } else { "dm < d" };
            let _ = writeln!(s, "        if ({picks}) {{\n            m = sdfc_cull[ri + {material}u];\n        }}");
        }
        s.push_str(&fold);
        s.push_str(if hit { "    }\n    return SdfcCullHit(d, m);\n}\n\n" } else { "    }\n    return d;\n}\n\n" });
        s
    };
    format!(
        "// A culled child's distance and material.\nstruct SdfcCullHit {{\n    distance: f32,\n    material: u32,\n}}\n\n{}{}",
        function(false),
        function(true)
    )
}

/// `sdfc_cull_prim`: the distance of the record at word `r` of `sdfc_cull` at `p`, with a case
/// per kind the scene's records hold. Only the words a record needs are read: on lavapipe every
/// read is a gather.
fn prim_cases_wgsl(kinds: &BTreeSet<PrimKind>) -> String {
    let word = |i: usize| format!("bitcast<f32>(sdfc_cull[r + {i}u])");
    let mut s = String::from("fn sdfc_cull_prim(r: u32, p: vec3<f32>) -> f32 {\n    let head = sdfc_cull[r];\n");
    let _ = writeln!(s, "    var q = p - vec3<f32>({}, {}, {});", word(1), word(2), word(3));
    let _ = writeln!(s, "    if ((head & {ROTATED}u) != 0u) {{");
    for row in 0..3 {
        let _ = writeln!(s, "        let m{row} = vec3<f32>({}, {}, {});", word(8 + 3 * row), word(9 + 3 * row), word(10 + 3 * row));
    }
    s.push_str("        q = vec3<f32>(dot(m0, q), dot(m1, q), dot(m2, q));\n    }\n");
    let _ = writeln!(s, "    switch head & {}u {{", ROTATED - 1);
    for kind in kinds {
        let def = kind.def();
        let mut args = vec!["q".to_string()];
        let mut at = 4;
        for p in def.params {
            args.push(if p.ty == ArgTy::Vec3 {
                at += 3;
                format!("vec3<f32>({}, {}, {})", word(at - 3), word(at - 2), word(at - 1))
            } else {
                at += 1;
                word(at - 1)
            });
        }
        debug_assert!(at - 4 <= MAX_RECORD_SCALARS);
        let _ = writeln!(s, "        case {}u: {{\n            return {}({});\n        }}", kind.0, def.helper(), args.join(", "));
    }
    s.push_str("        default: {\n            return SDFC_FAR;\n        }\n    }\n}\n");
    s
}

/// The body of culled union `n`'s distance function (or, with `hit`, of its hit function), its
/// tables read from `sdfc_cull`: outside the grid, the distance to it plus the margin stands
/// in; inside, the stand-in of the point's cell, lowered by each child the cell lists: the
/// camera rays' list while `sdfc_cull_camera` is set (by `sdfc_march_distance`), the whole list
/// otherwise. The hit keeps the material of the nearest listed child.
pub(crate) fn cull_walk(scene: &Scene, grid: &CullGrid, mode: &Mode, n: u32, hit: bool) -> String {
    let layout = mode.cull.as_ref().expect("culled unions are walked only with a grid buffer");
    let [starts, camera_ends, items, far, records] = layout.offsets[n as usize].expect("every culled union has tables");
    let [dx, dy, dz] = grid.dims;
    let margin = lit(grid.margin);
    let camera_margin = lit(grid.camera_margin);
    let mut s = String::new();
    if hit {
        let _ = writeln!(s, "    var h = {};", super::nodes::hit_value(scene, "SDFC_FAR", "0u", "p"));
    }
    if !hit && mode.screen == Some(NodeId(n)) {
        // A camera ray evaluates its tile's list, by depth (`sdfc_ir::screen`).
        let _ = writeln!(s, "    if (sdfc_cull_camera && sdfc_screen_count != {UNLISTED}u) {{");
        s.push_str("        let z = dot(p - sdfc_frame.camera_position, sdfc_frame.camera_forward);\n        var d = SDFC_FAR;\n");
        s.push_str("        for (var k = 0u; k < sdfc_screen_count; k = k + 1u) {\n            let at = sdfc_screen_start + 3u * k;\n");
        s.push_str("            if (bitcast<f32>(sdfc_screen[at + 1u]) - z >= d) {\n                break;\n            }\n");
        s.push_str("            if (SDFC_RELAXATION <= 1.0 && bitcast<f32>(sdfc_screen[at + 2u]) < z) {\n                continue;\n            }\n");
        let r = format!("{records}u + sdfc_screen[at] * {RECORD_WORDS}u");
        let _ = writeln!(s, "            d = min(d, {});", child_eval(layout, mode, &r));
        s.push_str("        }\n        return d;\n    }\n");
    }
    let _ = writeln!(
        s,
        "    let lo = {};\n    let cell = {};\n    let dims = vec3<i32>({dx}, {dy}, {dz});",
        vec3_lit(grid.lo),
        vec3_lit(grid.cell)
    );
    let _ = writeln!(s, "    let outside = length(max(max(lo - p, p - (lo + cell * vec3<f32>(dims))), vec3<f32>(0.0)));");
    let _ = writeln!(
        s,
        "    if (outside > 0.0) {{\n        return {};\n    }}",
        if hit { super::nodes::hit_value(scene, &format!("outside + {margin}"), "0u", "p") } else { format!("outside + {margin}") }
    );
    let _ = writeln!(s, "    let c = clamp(vec3<i32>(floor((p - lo) / cell)), vec3<i32>(0), dims - vec3<i32>(1));");
    let _ = writeln!(s, "    let ci = u32(c.x + dims.x * (c.y + dims.y * c.z));");
    let _ = writeln!(s, "    let cmin = lo + vec3<f32>(c) * cell;\n    let w = min(p - cmin, cmin + cell - p);");
    let _ = writeln!(s, "    let listed_margin = select({margin}, {camera_margin}, sdfc_cull_camera);");
    let _ = writeln!(s, "    var d = max(bitcast<f32>(sdfc_cull[{far}u + ci]), listed_margin + max(min(w.x, min(w.y, w.z)), 0.0));");
    let _ = writeln!(s, "    let end = select(sdfc_cull[{starts}u + ci + 1u], sdfc_cull[{camera_ends}u + ci], sdfc_cull_camera);");
    let _ = writeln!(s, "    for (var k = sdfc_cull[{starts}u + ci]; k < end; k = k + 1u) {{");
    let _ = writeln!(s, "        let r = {records}u + sdfc_cull[{items}u + k] * {RECORD_WORDS}u;");
    if hit && layout.groups {
        s.push_str("        let ch = sdfc_cull_child_hit(r, p);\n        let dc = ch.distance;\n        if (dc < d) {\n            h.material = ch.material;\n        }\n");
    } else {
        let _ = writeln!(s, "        let dc = {};", child_eval(layout, mode, "r"));
        if hit {
            let _ = writeln!(s, "        if (dc < d) {{\n            h.material = sdfc_cull[r + {}u];\n        }}", RECORD_WORDS - 1);
        }
    }
    s.push_str("        d = min(d, dc);\n    }\n");
    if hit {
        s.push_str("    h.distance = d;\n");
    }
    s
}

/// The distance of the child whose record is at word `r`: a primitive's, or where the scene has
/// groups, `sdfc_cull_child`'s (which counts its members itself).
fn child_eval(layout: &CullLayout, mode: &Mode, r: &str) -> String {
    match (!layout.groups, mode.count) {
        (false, _) => format!("sdfc_cull_child({r}, p)"),
        (true, true) => format!("sdfc_counted(sdfc_cull_prim({r}, p))"),
        (true, false) => format!("sdfc_cull_prim({r}, p)"),
    }
}

/// `sdfc_screen_select(x, y)`, which `sdfc_main` calls per pixel: the pixel's tile list from
/// `sdfc_screen`, where the scene has a culled union for camera rays and the frame lists.
pub(crate) fn screen_select_wgsl(mode: &Mode) -> String {
    let mut s = format!(
        "// The tile list of pixel (x, y) camera rays read (sdfc_screen, binding 3).\nvar<private> sdfc_screen_start: u32;\nvar<private> sdfc_screen_count: u32;\n\nfn sdfc_screen_select(x: u32, y: u32) {{\n    sdfc_screen_count = {UNLISTED}u;\n"
    );
    if mode.screen.is_some() && mode.cull.is_some() {
        let tile = sdfc_ir::screen::TILE;
        let _ = writeln!(
            s,
            "    let across = sdfc_screen[0];\n    if (across != 0u) {{\n        let at = 1u + 2u * ((y / {tile}u) * across + x / {tile}u);"
        );
        s.push_str("        sdfc_screen_start = sdfc_screen[at];\n        sdfc_screen_count = sdfc_screen[at + 1u];\n    }\n");
    }
    s.push_str("}\n\n");
    s
}

/// The first bytes of a `.cull` file.
pub const CULL_FILE_MAGIC: [u8; 8] = *b"SDFCCULL";
/// The version of the `.cull` file's layout (header and words); a change of either is a new one.
pub const CULL_FILE_VERSION: u32 = 1;
/// The bytes before the words.
pub const CULL_FILE_HEADER: usize = 40;

/// A `.cull` file: the data of the library flavours' `sdfc_cull` buffer
/// ([`super::emit_library_culled`]), written beside the module. Little-endian: the magic
/// `SDFCCULL`, then as u32 the file's version ([`CULL_FILE_VERSION`]) and the library ABI
/// version, as u64 the source hash the module's header names, as u32 the group and binding the
/// module declares the buffer at, the number of words and a zero; then the words, which are the
/// buffer's contents as they are ([`crate::Compiled::cull_words`]).
pub fn cull_file(words: &[u32], source_hash: u64, group: u32, binding: u32) -> Vec<u8> {
    let mut out = Vec::with_capacity(CULL_FILE_HEADER + 4 * words.len());
    out.extend_from_slice(&CULL_FILE_MAGIC);
    for w in [CULL_FILE_VERSION, super::ABI_VERSION] {
        out.extend_from_slice(&w.to_le_bytes());
    }
    out.extend_from_slice(&source_hash.to_le_bytes());
    for w in [group, binding, words.len() as u32, 0] {
        out.extend_from_slice(&w.to_le_bytes());
    }
    for w in words {
        out.extend_from_slice(&w.to_le_bytes());
    }
    out
}

/// A `.cull` file read back: what its header says, and its words.
#[derive(Clone, Debug, PartialEq)]
pub struct CullFile {
    pub version: u32,
    pub abi_version: u32,
    pub source_hash: u64,
    pub group: u32,
    pub binding: u32,
    pub words: Vec<u32>,
}

/// Reads a `.cull` file, refusing anything but a whole one of this version.
pub fn read_cull_file(bytes: &[u8]) -> Result<CullFile, String> {
    if bytes.len() < CULL_FILE_HEADER || bytes[..8] != CULL_FILE_MAGIC {
        return Err("not a .cull file (no SDFCCULL header)".into());
    }
    let u = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
    let version = u(8);
    if version != CULL_FILE_VERSION {
        return Err(format!(".cull file version {version}; this build reads version {CULL_FILE_VERSION}"));
    }
    let count = u(32) as usize;
    if bytes.len() != CULL_FILE_HEADER + 4 * count {
        return Err(format!(".cull file of {} bytes, its header says {count} words", bytes.len()));
    }
    Ok(CullFile {
        version,
        abi_version: u(12),
        source_hash: u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes")),
        group: u(24),
        binding: u(28),
        words: (0..count).map(|i| u(CULL_FILE_HEADER + 4 * i)).collect(),
    })
}

/// The contents of the compute tracer's `sdfc_cull` buffer: every culled union's cell starts,
/// the ends of its camera rays' lists, listed children, far distances (f32 bits) and child
/// records, in node order.
pub fn cull_data(scene: &Scene) -> Vec<u32> {
    CullLayout::new(scene).data
}
