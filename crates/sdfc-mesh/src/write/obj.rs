//! OBJ with per-vertex normals and one group (`g`, `usemtl`) per material, and its `.mtl`.

use super::FileMaterial;
use super::{material_name, srgb8};
use crate::Mesh;
use std::fmt::Write as _;

/// The OBJ text and the MTL text it refers to as `mtl_name`.
pub fn obj(mesh: &Mesh, materials: &[FileMaterial], mtl_name: &str) -> (String, String) {
    let mut o = String::with_capacity(mesh.positions.len() * 60 + mesh.triangles.len() * 30);
    let _ = writeln!(o, "# sdfc mesh: {} vertices, {} triangles\nmtllib {mtl_name}", mesh.positions.len(), mesh.triangles.len());
    for p in &mesh.positions {
        let _ = writeln!(o, "v {} {} {}", p[0] as f32, p[1] as f32, p[2] as f32);
    }
    for n in &mesh.normals {
        let _ = writeln!(o, "vn {} {} {}", n[0] as f32, n[1] as f32, n[2] as f32);
    }
    let mut used: Vec<u32> = mesh.materials.iter().map(|m| m.0).collect();
    used.sort_unstable();
    used.dedup();
    for &m in &used {
        let name = material_name(materials, m);
        let _ = writeln!(o, "g {name}\nusemtl {name}");
        for (t, mat) in mesh.triangles.iter().zip(&mesh.materials) {
            if mat.0 == m {
                let [a, b, c] = t.map(|i| i + 1);
                let _ = writeln!(o, "f {a}//{a} {b}//{b} {c}//{c}");
            }
        }
    }
    let mut mtl = String::from("# sdfc materials: base colour (Kd, sRGB), roughness (Pr), metallic (Pm), emission (Ke)\n");
    for &m in &used {
        let mat = materials.get(m as usize).cloned().unwrap_or_default();
        let c = mat.values.color.map(|x| srgb8(x) as f64 / 255.0);
        let e = mat.values.emission.map(|x| srgb8(x) as f64 / 255.0);
        let _ = writeln!(
            mtl,
            "newmtl {}\nKd {:.4} {:.4} {:.4}\nKe {:.4} {:.4} {:.4}\nPr {:.4}\nPm {:.4}\nillum 2\n",
            material_name(materials, m),
            c[0],
            c[1],
            c[2],
            e[0],
            e[1],
            e[2],
            mat.values.roughness,
            mat.values.metallic
        );
    }
    (o, mtl)
}
