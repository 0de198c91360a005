//! Mesh files in: STL (binary or ASCII), OBJ, PLY (ASCII or binary), GLB and 3MF (the build's
//! meshes, placed by their transforms: `sdfc-3mf`), read into a
//! [`Mesh`] of positions and triangles, so that a mesh from any tool can be checked
//! ([`crate::certify`]).
//!
//! Vertices at the same position are welded into one: an STL stores every triangle's corners
//! apart, and a GLB or PLY may split a vertex where two materials meet, and the checks ask
//! whether the surface is closed, not how the file indexed it. Polygons are split into fans.
//! Bytes in; the caller reads the file. [`imported_mesh`] makes a file's mesh the shape
//! `mesh(path)` imports, for every loader.

use crate::Mesh;
use crate::write::Format;
use rustc_hash::FxHashMap;
use sdfc_ir::MaterialId;
use sdfc_ir::imported::ImportedMesh;
use std::hash::Hasher;
use std::sync::{Arc, Mutex};

/// Why a mesh file could not be read.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadError(pub String);

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The shape `mesh(path)` imports from the bytes of the file at `path` (its format by its
/// extension), made ready once per content and path: a watch, a preview or a language server
/// that reloads the scene builds a mesh again only when its file changed.
pub fn imported_mesh(path: &str, bytes: &[u8]) -> Result<Arc<ImportedMesh>, String> {
    let ext = std::path::Path::new(path).extension().and_then(|e| e.to_str()).unwrap_or("");
    let Some(format) = Format::from_extension(ext) else {
        return Err(format!("`.{ext}` is not a mesh format sdfc reads: use .stl, .obj, .ply, .glb or .3mf"));
    };
    let key = {
        let mut h = std::hash::DefaultHasher::new();
        h.write(bytes);
        (h.finish(), path.to_string())
    };
    // The meshes of the last few scenes: enough for a session that edits one scene.
    static BUILT: Mutex<Vec<((u64, String), Arc<ImportedMesh>)>> = Mutex::new(Vec::new());
    if let Some((_, mesh)) = BUILT.lock().unwrap_or_else(|e| e.into_inner()).iter().find(|(k, _)| *k == key) {
        return Ok(mesh.clone());
    }
    // A reader's message may run over lines (PLY's parser quotes its input): the first says it.
    let mesh = read(bytes, format).map_err(|e| e.0.lines().next().unwrap_or_default().trim_end().to_string())?;
    let mesh = Arc::new(ImportedMesh::new(path, &mesh.positions, &mesh.triangles).map_err(|e| e.0)?);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if built.len() >= 8 {
        built.remove(0);
    }
    built.push((key, mesh.clone()));
    Ok(mesh)
}

/// The mesh in `bytes`, a file of `format`.
pub fn read(bytes: &[u8], format: Format) -> Result<Mesh, ReadError> {
    let (positions, polygons) = match format {
        Format::Stl => stl(bytes)?,
        Format::Obj => obj(bytes)?,
        Format::Ply => ply(bytes)?,
        Format::Glb => glb(bytes)?,
        Format::ThreeMf => {
            let (_, mesh) = sdfc_3mf::read::build_mesh(bytes).map_err(|e| ReadError(format!("not a 3MF mesh: {e}")))?;
            (mesh.positions, mesh.triangles.iter().map(|t| t.map(|i| i as usize).to_vec()).collect())
        }
    };
    welded(positions, polygons)
}

type Polygons = (Vec<[f64; 3]>, Vec<Vec<usize>>);

fn stl(bytes: &[u8]) -> Result<Polygons, ReadError> {
    let mesh = stl_io::read_stl(&mut std::io::Cursor::new(bytes)).map_err(|e| ReadError(format!("not an STL file: {e}")))?;
    let positions = mesh.vertices.iter().map(|v| [v[0] as f64, v[1] as f64, v[2] as f64]).collect();
    Ok((positions, mesh.faces.iter().map(|f| f.vertices.to_vec()).collect()))
}

/// `v x y z` and `f a b c …` (each corner `v`, `v/vt`, `v//vn` or `v/vt/vn`; negative indices
/// count back from the last vertex); every other line is skipped.
fn obj(bytes: &[u8]) -> Result<Polygons, ReadError> {
    let text = std::str::from_utf8(bytes).map_err(|_| ReadError("not an OBJ file: it is not UTF-8 text".into()))?;
    let (mut positions, mut polygons) = (vec![], vec![]);
    for (n, line) in text.lines().enumerate() {
        let bad = |what: &str| ReadError(format!("line {}: {what}", n + 1));
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let xyz: Vec<f64> =
                    words.take(3).map(str::parse).collect::<Result<_, _>>().map_err(|_| bad("a vertex needs three numbers"))?;
                let [x, y, z] = xyz[..] else { return Err(bad("a vertex needs three numbers")) };
                positions.push([x, y, z]);
            }
            Some("f") => {
                let mut face = vec![];
                for corner in words {
                    let i: i64 = corner.split('/').next().unwrap_or("").parse().map_err(|_| bad("a face corner is not a vertex index"))?;
                    let index = if i < 0 { positions.len() as i64 + i } else { i - 1 };
                    if index < 0 || index >= positions.len() as i64 {
                        return Err(bad(&format!("vertex {i} is not defined above this face")));
                    }
                    face.push(index as usize);
                }
                polygons.push(face);
            }
            _ => {}
        }
    }
    Ok((positions, polygons))
}

fn ply(bytes: &[u8]) -> Result<Polygons, ReadError> {
    use ply_rs_bw::ply::{DefaultElement, Property};
    let parser = ply_rs_bw::parser::Parser::<DefaultElement>::new();
    let ply = parser.read_ply(&mut std::io::Cursor::new(bytes)).map_err(|e| ReadError(format!("not a PLY file: {e}")))?;
    let number = |p: Option<&Property>| -> Option<f64> {
        Some(match p? {
            Property::Float(v) => *v as f64,
            Property::Double(v) => *v,
            Property::Int(v) => *v as f64,
            Property::UInt(v) => *v as f64,
            Property::Short(v) => *v as f64,
            Property::UShort(v) => *v as f64,
            Property::Char(v) => *v as f64,
            Property::UChar(v) => *v as f64,
            _ => return None,
        })
    };
    let mut positions = vec![];
    for v in ply.payload.get("vertex").map(Vec::as_slice).unwrap_or(&[]) {
        let [Some(x), Some(y), Some(z)] = ["x", "y", "z"].map(|k| number(v.get(k))) else {
            return Err(ReadError("not a mesh: a PLY vertex without numbers x, y and z".into()));
        };
        positions.push([x, y, z]);
    }
    let mut polygons = vec![];
    for f in ply.payload.get("face").map(Vec::as_slice).unwrap_or(&[]) {
        let list = f.get("vertex_indices").or_else(|| f.get("vertex_index"));
        let face: Vec<usize> = match list {
            Some(Property::ListInt(v)) => v.iter().map(|&i| usize::try_from(i).unwrap_or(usize::MAX)).collect(),
            Some(Property::ListUInt(v)) => v.iter().map(|&i| i as usize).collect(),
            Some(Property::ListShort(v)) => v.iter().map(|&i| usize::try_from(i).unwrap_or(usize::MAX)).collect(),
            Some(Property::ListUShort(v)) => v.iter().map(|&i| i as usize).collect(),
            Some(Property::ListUChar(v)) => v.iter().map(|&i| i as usize).collect(),
            Some(Property::ListChar(v)) => v.iter().map(|&i| usize::try_from(i).unwrap_or(usize::MAX)).collect(),
            _ => return Err(ReadError("not a mesh: a PLY face without a list vertex_indices".into())),
        };
        polygons.push(face);
    }
    Ok((positions, polygons))
}

/// The triangles of every mesh that a node of the default scene (or of every scene) places,
/// in world coordinates.
fn glb(bytes: &[u8]) -> Result<Polygons, ReadError> {
    // `gltf`'s validation indexes a primitive's POSITION accessor before checking that it
    // exists (a panic on a damaged file), so the references are checked here first.
    let container = gltf::Glb::from_slice(bytes).map_err(|e| ReadError(format!("not a GLB file: {e}")))?;
    let root: gltf_json::Root =
        gltf_json::deserialize::from_slice(&container.json).map_err(|e| ReadError(format!("not a GLB file: its JSON: {e}")))?;
    for mesh in &root.meshes {
        for prim in &mesh.primitives {
            let accessors = prim.attributes.values().chain(prim.indices.iter());
            if let Some(a) = accessors.map(|a| a.value()).find(|&a| a >= root.accessors.len()) {
                return Err(ReadError(format!(
                    "not a valid GLB file: a primitive refers to accessor {a}, but there are {}",
                    root.accessors.len()
                )));
            }
        }
    }
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| ReadError(format!("not a GLB file: {e}")))?;
    let blob = gltf.blob.as_deref();
    let (mut positions, mut polygons) = (vec![], vec![]);
    let roots: Vec<gltf::Node> = match gltf.default_scene().or_else(|| gltf.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => vec![],
    };
    let mut stack: Vec<(gltf::Node, glam::DMat4)> = roots.into_iter().map(|n| (n, glam::DMat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let local = glam::Mat4::from_cols_array_2d(&node.transform().matrix()).as_dmat4();
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    return Err(ReadError("a GLB primitive that is not triangles (points, lines or strips) is not read".into()));
                }
                let reader = prim.reader(|b| match b.source() {
                    gltf::buffer::Source::Bin => blob,
                    gltf::buffer::Source::Uri(_) => None,
                });
                let Some(ps) = reader.read_positions() else {
                    return Err(ReadError("a GLB primitive without positions (or with its data outside the file)".into()));
                };
                let base = positions.len();
                positions.extend(ps.map(|p| world.transform_point3(glam::DVec3::from(p.map(f64::from))).to_array()));
                let count = positions.len() - base;
                let indices: Vec<usize> = match reader.read_indices() {
                    Some(ix) => ix.into_u32().map(|i| base + i as usize).collect(),
                    None => (base..base + count).collect(),
                };
                polygons.extend(indices.chunks(3).map(<[usize]>::to_vec));
            }
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    Ok((positions, polygons))
}

/// One vertex per distinct position; polygons as fans of triangles, each index checked.
fn welded(positions: Vec<[f64; 3]>, polygons: Vec<Vec<usize>>) -> Result<Mesh, ReadError> {
    let mut ids: FxHashMap<[u64; 3], u32> = FxHashMap::default();
    let mut mesh = Mesh::default();
    let mut remap = Vec::with_capacity(positions.len());
    for p in &positions {
        if p.iter().any(|c| !c.is_finite()) {
            return Err(ReadError("a vertex whose coordinates are not finite numbers".into()));
        }
        // +0 and -0 are the same point.
        let key = p.map(|c| (c + 0.0).to_bits());
        let id = *ids.entry(key).or_insert_with(|| {
            mesh.positions.push(*p);
            mesh.positions.len() as u32 - 1
        });
        remap.push(id);
    }
    for (k, poly) in polygons.iter().enumerate() {
        if poly.len() < 3 {
            return Err(ReadError(format!("face {} has {} corners; a face needs three or more", k + 1, poly.len())));
        }
        if let Some(&i) = poly.iter().find(|&&i| i >= remap.len()) {
            return Err(ReadError(format!("face {} refers to vertex {i}, but the file has {}", k + 1, remap.len())));
        }
        for j in 1..poly.len() - 1 {
            mesh.triangles.push([remap[poly[0]], remap[poly[j]], remap[poly[j + 1]]]);
        }
    }
    if mesh.triangles.is_empty() {
        return Err(ReadError("the file holds no triangles".into()));
    }
    if mesh.triangles.len() > crate::MAX_TRIANGLES {
        return Err(ReadError(format!("{} triangles is over the limit of {}", mesh.triangles.len(), crate::MAX_TRIANGLES)));
    }
    mesh.materials = vec![MaterialId(0); mesh.triangles.len()];
    Ok(mesh)
}
