//! The binary layout of culled unions as a host sees it: the `sdfc_cull` storage buffer (every
//! grid's cell starts, listed children, far distances and child records, in node order), its
//! records (a primitive, or a group pointing at its members' records), the decoder that reads a
//! record back on the CPU (so tests hold the buffer to the tree evaluator), and the `.cull` file
//! that carries the words beside a library module. The WGSL that reads them is in `emit/cull.rs`.

use sdfc_ir::blend::BlendKind;
use sdfc_ir::prim::PrimKind;
use sdfc_ir::records::{CullRecord, PrimRecord};
use sdfc_ir::*;
use std::collections::BTreeSet;

/// Words per child in a culled union's record table: the kind (bit 8 set when the record has a
/// rotation), the translation, four scalars, the 3×3 map and the material.
pub const RECORD_WORDS: usize = 18;
/// The record's kind bit that says it has a rotation.
pub const ROTATED: u32 = 256;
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
pub struct CullLayout {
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
    /// By node id, the word where an imported mesh's sampled grid starts ([`mesh_words`]).
    pub meshes: Vec<Option<usize>>,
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
        let mut meshes = vec![None; scene.nodes.len()];
        let bands = mesh_bands(scene);
        for (i, n) in scene.nodes.iter().enumerate() {
            let NodeKind::ImportedMesh(mesh) = &n.kind else { continue };
            let b = mesh.bounds;
            let ext = (0..3).map(|k| b.max[k] - b.min[k]).fold(0.0, f64::max);
            let cells = scene.render.mesh_cells;
            let band = bands[i] + MESH_BAND_CELLS * ext / cells as f64;
            meshes[i] = Some(data.len());
            let grid = mesh.sampled(cells, band);
            let at = data.len();
            data.extend(mesh_words(&grid, at));
        }
        // A binding needs at least one word.
        if data.is_empty() {
            data.push(0);
        }
        CullLayout { data, offsets, kinds, blends, groups, csg, meshes }
    }
}

/// Cells of exact samples an imported mesh's grid keeps on each side of the surface, beyond
/// the offsets the scene applies to it.
pub const MESH_BAND_CELLS: f64 = 4.0;
/// Words before an imported mesh's brick table: the origin (3 f32), the cell side (f32), the
/// bricks along each axis (3 u32), and the words where the coarse and the fine samples start.
pub const MESH_HEADER_WORDS: usize = 9;

/// An imported mesh's sampled grid (`sdfc_ir::imported::grid`) as words of the buffer, the
/// first at word `at`: the header, the brick table (a fine brick's first sample, or `u32::MAX`
/// for a coarse one), the coarse samples, the fine samples (f32 bits). `sdfc_mesh_grid` reads
/// them.
pub fn mesh_words(grid: &sdfc_ir::imported::grid::SampledGrid, at: usize) -> Vec<u32> {
    let mut w: Vec<u32> = grid.origin.iter().map(|&c| (c as f32).to_bits()).collect();
    w.push((grid.cell as f32).to_bits());
    w.extend(grid.bricks);
    let coarse = at + MESH_HEADER_WORDS + grid.table.len();
    w.push(coarse as u32);
    w.push((coarse + grid.coarse.len()) as u32);
    w.extend(&grid.table);
    w.extend(grid.coarse.iter().map(|v| v.to_bits()));
    w.extend(grid.fine.iter().map(|v| v.to_bits()));
    w
}

/// By node, how far from an imported mesh's surface its distance still shapes the scene: the
/// radii of `.round`, the thicknesses of `.onion`, the blends' widths and displacements above
/// it, summed along the way from the root (the most over its parents), in its own units. Its
/// grid keeps exact samples that far out.
pub fn mesh_bands(scene: &Scene) -> Vec<f64> {
    let b = |e: sdfc_ir::ExprId| sdfc_ir::bounds::abs_bound(&scene.exprs, &scene.params, e).unwrap_or(0.0);
    let mut above = vec![0.0f64; scene.nodes.len()];
    for i in (0..scene.nodes.len()).rev() {
        let here = above[i];
        let (extra, scale) = match &scene.nodes[i].kind {
            NodeKind::Round { radius, .. } => (b(*radius), 1.0),
            NodeKind::Onion { thickness, .. } => (b(*thickness), 1.0),
            NodeKind::Combine { blend: Blend::Soft { k, .. }, .. } => (b(*k), 1.0),
            NodeKind::Displace { expr, .. } => (b(*expr), 1.0),
            NodeKind::Transform { transform: Transform::Scale(s), .. } => (0.0, scene.exprs.as_const(*s).map_or(1.0, f64::abs)),
            _ => (0.0, 1.0),
        };
        let child = (here + extra) / if scale > 0.0 { scale } else { 1.0 };
        for c in scene.nodes[i].kind.children() {
            above[c.0 as usize] = above[c.0 as usize].max(child);
        }
    }
    above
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
                .fold(members[0].distance(p), |d, m| sdfc_ir::blend::combine(*op, blend.map(|b| (b, *k, *second)), d, m.distance(p))),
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

/// The first bytes of a `.cull` file.
pub const CULL_FILE_MAGIC: [u8; 8] = *b"SDFCCULL";
/// The version of the `.cull` file's layout (header and words); a change of either is a new one.
pub const CULL_FILE_VERSION: u32 = 1;
/// The bytes before the words.
pub const CULL_FILE_HEADER: usize = 40;

/// A `.cull` file: the data of the library flavours' `sdfc_cull` buffer
/// (`emit::emit_library_culled`), written beside the module. Little-endian: the magic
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
