//! Models as XML, packaged: a mesh object with per-triangle (or per-vertex) colours, and a
//! scene's distance as an implicit function and a level set.

use crate::implicit::{CHANNEL, COLOR_CHANNEL, Output, escape, function_element, number};
use crate::package::package;
use crate::{Error, Unit, ns};
use sdfc_ir::aabb::Aabb;
use sdfc_ir::as_expr::SceneExpr;
use std::fmt::Write as _;

/// A triangle mesh and its colours: `colors` are sRGB with alpha, `corners` the colour of
/// each triangle's three corners (the same three for a triangle of one colour).
pub struct ColoredMesh<'a> {
    pub name: &'a str,
    pub positions: &'a [[f64; 3]],
    pub triangles: &'a [[u32; 3]],
    pub colors: &'a [[u8; 4]],
    pub corners: &'a [[u32; 3]],
}

fn header(out: &mut String, unit: Unit, extensions: &str, required: &str) {
    let _ = writeln!(out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = write!(out, "<model unit=\"{}\" xml:lang=\"en-US\" xmlns=\"{}\"{extensions}", unit.name(), ns::CORE);
    if !required.is_empty() {
        let _ = write!(out, " requiredextensions=\"{required}\"");
    }
    let _ = writeln!(out, ">\n <metadata name=\"Application\">sdfc</metadata>\n <resources>");
}

fn vertices_and_triangles(out: &mut String, positions: &[[f64; 3]], triangles: &[[u32; 3]], colors: Option<(u32, &[[u32; 3]])>) {
    out.push_str("   <mesh>\n    <vertices>\n");
    for p in positions {
        // The mesher's vertices are f32 already; their shortest text reads back the same.
        let _ = writeln!(out, "     <vertex x=\"{}\" y=\"{}\" z=\"{}\"/>", p[0] as f32, p[1] as f32, p[2] as f32);
    }
    out.push_str("    </vertices>\n    <triangles>\n");
    for (i, t) in triangles.iter().enumerate() {
        let _ = write!(out, "     <triangle v1=\"{}\" v2=\"{}\" v3=\"{}\"", t[0], t[1], t[2]);
        if let Some((group, corners)) = colors {
            let c = corners[i];
            if c[0] == c[1] && c[1] == c[2] {
                let _ = write!(out, " pid=\"{group}\" p1=\"{}\"", c[0]);
            } else {
                let _ = write!(out, " pid=\"{group}\" p1=\"{}\" p2=\"{}\" p3=\"{}\"", c[0], c[1], c[2]);
            }
        }
        out.push_str("/>\n");
    }
    out.push_str("    </triangles>\n   </mesh>\n");
}

/// A package with one coloured mesh object and one build item.
pub fn mesh_package(mesh: &ColoredMesh<'_>, unit: Unit) -> Vec<u8> {
    let mut out = String::with_capacity(mesh.positions.len() * 64 + mesh.triangles.len() * 56);
    header(&mut out, unit, &format!(" xmlns:m=\"{}\"", ns::MATERIAL), "");
    let _ = writeln!(out, "  <m:colorgroup id=\"1\">");
    for c in mesh.colors {
        let _ = writeln!(out, "   <m:color color=\"#{:02X}{:02X}{:02X}{:02X}\"/>", c[0], c[1], c[2], c[3]);
    }
    let _ = writeln!(out, "  </m:colorgroup>");
    let _ = writeln!(out, "  <object id=\"2\" type=\"model\" name=\"{}\" pid=\"1\" pindex=\"0\">", escape(mesh.name));
    vertices_and_triangles(&mut out, mesh.positions, mesh.triangles, Some((1, mesh.corners)));
    out.push_str("  </object>\n </resources>\n <build>\n  <item objectid=\"2\"/>\n </build>\n</model>\n");
    package(&out)
}

/// A package with the scene's distance (and its colour, where it has one) as an implicit
/// function, a box mesh over `bounds` as its evaluation domain and a level set of the function
/// over the box (with the colour as its volume data): the one build item.
pub fn implicit_package(scene: &SceneExpr, bounds: &Aabb, unit: Unit, name: &str) -> Result<Vec<u8>, Error> {
    let mut outputs = vec![(CHANNEL, Output::Scalar(scene.distance))];
    if let Some(c) = scene.color {
        outputs.push((COLOR_CHANNEL, Output::Vector(c)));
    }
    let function = function_element(&scene.exprs, &outputs, 1, name)?;
    let mut out = String::with_capacity(function.len() + 4096);
    header(&mut out, unit, &format!(" xmlns:v=\"{}\" xmlns:i=\"{}\"", ns::VOLUMETRIC, ns::IMPLICIT), "v i");
    out.push_str(&function);
    let (lo, hi) = (bounds.min, bounds.max);
    let corners: Vec<[f64; 3]> = (0..8)
        .map(|k| [if k & 1 == 0 { lo[0] } else { hi[0] }, if k & 2 == 0 { lo[1] } else { hi[1] }, if k & 4 == 0 { lo[2] } else { hi[2] }])
        .collect();
    // The box's faces, wound outwards.
    const FACES: [[u32; 3]; 12] = [
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ];
    let _ = writeln!(out, "  <object id=\"2\" type=\"model\" name=\"{} evaluation box\">", escape(name));
    out.push_str("   <mesh>\n    <vertices>\n");
    for p in &corners {
        let _ = writeln!(out, "     <vertex x=\"{}\" y=\"{}\" z=\"{}\"/>", number(p[0]), number(p[1]), number(p[2]));
    }
    out.push_str("    </vertices>\n    <triangles>\n");
    for t in FACES {
        let _ = writeln!(out, "     <triangle v1=\"{}\" v2=\"{}\" v3=\"{}\"/>", t[0], t[1], t[2]);
    }
    out.push_str("    </triangles>\n   </mesh>\n  </object>\n");
    // The colour, as volume data the level set refers to.
    let volume = if scene.color.is_some() {
        let _ = writeln!(out, "  <v:volumedata id=\"4\"><v:color functionid=\"1\" channel=\"{COLOR_CHANNEL}\"/></v:volumedata>");
        " volumeid=\"4\""
    } else {
        ""
    };
    let _ = writeln!(out, "  <object id=\"3\" type=\"model\" name=\"{}\">", escape(name));
    let _ = writeln!(out, "   <v:levelset functionid=\"1\" channel=\"{CHANNEL}\" meshid=\"2\" meshbboxonly=\"true\"{volume}/>");
    out.push_str("  </object>\n </resources>\n <build>\n  <item objectid=\"3\"/>\n </build>\n</model>\n");
    Ok(package(&out))
}
