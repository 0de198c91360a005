//! Mesh file formats, chosen by the output's extension: binary STL, OBJ (with its `.mtl`, one
//! group per material), binary PLY (per-vertex normals and colours), GLB (glTF 2.0 binary, one
//! primitive per material with PBR materials, normals included) and 3MF (a colour group, a
//! colour per triangle, `sdfc-3mf`). Each returns bytes; the command line writes them
//! atomically.
//!
//! Crates do the containers where one is well kept: `stl_io` (STL), `ply-rs-bw` (PLY, the
//! maintained fork of `ply-rs`), `gltf-json` and `gltf` (glTF's JSON and the GLB container). OBJ
//! and MTL are a few lines of text each, written here.

mod glb;
mod obj;
mod ply;
mod stl;
mod three_mf;

pub use glb::glb;
pub use obj::obj;
pub use ply::ply;
pub use stl::stl;
pub use three_mf::three_mf;

use sdfc_ir::{MaterialAt, MaterialId, Scene};

/// A material as the files carry it: its name and its values (a moving or textured material
/// at the mesh's time and params, and at p = 0).
#[derive(Clone, Debug, Default)]
pub struct FileMaterial {
    pub name: Option<String>,
    pub values: MaterialAt,
}

/// Every material of `scene`, by id, at `time` with these params.
pub fn file_materials(scene: &Scene, time: f64, params: &[f64]) -> Vec<FileMaterial> {
    (0..scene.materials.len())
        .map(|i| FileMaterial {
            name: scene.materials[i].name.clone(),
            values: scene.material_at(MaterialId(i as u32), [0.0; 3], time, params),
        })
        .collect()
}

/// The formats, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Stl,
    Obj,
    Ply,
    Glb,
    ThreeMf,
}

impl Format {
    pub fn from_extension(ext: &str) -> Option<Format> {
        match ext.to_ascii_lowercase().as_str() {
            "stl" => Some(Format::Stl),
            "obj" => Some(Format::Obj),
            "ply" => Some(Format::Ply),
            "glb" => Some(Format::Glb),
            "3mf" => Some(Format::ThreeMf),
            _ => None,
        }
    }
}

/// A material's name in files: its own, or `color_<id>` for anonymous ones.
pub(crate) fn material_name(materials: &[FileMaterial], id: u32) -> String {
    match materials.get(id as usize).and_then(|m| m.name.clone()) {
        Some(n) => n,
        None if id == 0 => "default".into(),
        None => format!("color_{id}"),
    }
}

/// Linear to sRGB, 8 bits.
pub(crate) fn srgb8(c: f64) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.0031308 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0).round() as u8
}
