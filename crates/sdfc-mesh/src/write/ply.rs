//! Binary (little-endian) PLY with per-vertex position, normal and colour (the colour of the
//! material of a triangle using the vertex), and the faces.

use super::srgb8;
use crate::Mesh;
use ply_rs_bw::ply::{Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyDef, PropertyType, ScalarType};

pub fn ply(mesh: &Mesh, materials: &[super::FileMaterial]) -> Vec<u8> {
    let mut ply = Ply::<DefaultElement>::new();
    ply.header.encoding = Encoding::BinaryLittleEndian;
    ply.header.comments.push("sdfc mesh".into());
    let mut vertex = ElementDef::new("vertex".into());
    for name in ["x", "y", "z", "nx", "ny", "nz"] {
        vertex.properties.add(PropertyDef::new(name.into(), PropertyType::Scalar(ScalarType::Float)));
    }
    for name in ["red", "green", "blue"] {
        vertex.properties.add(PropertyDef::new(name.into(), PropertyType::Scalar(ScalarType::UChar)));
    }
    ply.header.elements.add(vertex);
    let mut face = ElementDef::new("face".into());
    face.properties.add(PropertyDef::new("vertex_indices".into(), PropertyType::List(ScalarType::UChar, ScalarType::UInt)));
    ply.header.elements.add(face);
    let mut colour = vec![[204u8; 3]; mesh.positions.len()];
    for (t, m) in mesh.triangles.iter().zip(&mesh.materials) {
        let c = materials.get(m.0 as usize).map_or([204; 3], |mat| mat.values.color.map(srgb8));
        for &i in t {
            colour[i as usize] = c;
        }
    }
    let vertices = mesh
        .positions
        .iter()
        .zip(&mesh.normals)
        .zip(&colour)
        .map(|((p, n), c)| {
            let mut e = DefaultElement::new();
            for (k, v) in ["x", "y", "z"].iter().zip(p) {
                e.insert(k.to_string(), Property::Float(*v as f32));
            }
            for (k, v) in ["nx", "ny", "nz"].iter().zip(n) {
                e.insert(k.to_string(), Property::Float(*v as f32));
            }
            for (k, v) in ["red", "green", "blue"].iter().zip(c) {
                e.insert(k.to_string(), Property::UChar(*v));
            }
            e
        })
        .collect();
    ply.payload.insert("vertex".into(), vertices);
    let faces = mesh
        .triangles
        .iter()
        .map(|t| {
            let mut e = DefaultElement::new();
            e.insert("vertex_indices".into(), Property::ListUInt(t.to_vec()));
            e
        })
        .collect();
    ply.payload.insert("face".into(), faces);
    let mut out = vec![];
    ply_rs_bw::writer::Writer::new().write_ply(&mut out, &mut ply).expect("writing to memory cannot fail");
    out
}
