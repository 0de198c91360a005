//! 3MF: the mesh as one object with its materials' colours as a colour group (materials
//! extension), one colour per triangle, in the unit given; one build item.

use super::{FileMaterial, srgb8};
use crate::Mesh;
use sdfc_3mf::Unit;
use sdfc_3mf::write::{ColoredMesh, mesh_package};

pub fn three_mf(mesh: &Mesh, materials: &[FileMaterial], name: &str, unit: Unit) -> Vec<u8> {
    // The colour group holds the materials the triangles use, in the order of their ids.
    let mut used: Vec<u32> = mesh.materials.iter().map(|m| m.0).collect();
    used.sort_unstable();
    used.dedup();
    let colors: Vec<[u8; 4]> = used
        .iter()
        .map(|&m| {
            let [r, g, b] = materials.get(m as usize).map_or([204; 3], |mat| mat.values.color.map(srgb8));
            [r, g, b, 255]
        })
        .collect();
    let corners: Vec<[u32; 3]> = mesh.materials.iter().map(|m| [used.binary_search(&m.0).unwrap_or(0) as u32; 3]).collect();
    mesh_package(&ColoredMesh { name, positions: &mesh.positions, triangles: &mesh.triangles, colors: &colors, corners: &corners }, unit)
}
