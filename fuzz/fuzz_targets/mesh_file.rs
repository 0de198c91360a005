//! Fuzz target: mesh files in (`sdfc verify`, `mesh(path)`). Any bytes, read as each of the five
//! formats, either give a clear error or a mesh whose certificate is computed; never a panic or
//! a hang. The bytes are read as a 3MF level set too, and bytes that are text as a 3MF model
//! part (the XML inside the zip).
#![no_main]

use sdfc_mesh::write::Format;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    for format in [Format::Stl, Format::Obj, Format::Ply, Format::Glb, Format::ThreeMf] {
        if let Ok(mesh) = sdfc_mesh::read::read(data, format) {
            // Against a unit ball, so that the distance measurement runs too.
            let ball = |pts: &[[f64; 3]]| pts.iter().map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0).collect();
            let surface = sdfc_mesh::certify::Surface { distances: &ball, lipschitz: 1.0 };
            let c = sdfc_mesh::certify::certify(&mesh, Some((&surface, 0.1)));
            assert_eq!(c.report.triangles, mesh.triangles.len());
        }
    }
    // The same bytes as a level set, and its distance at a point where it reads.
    if let Ok(field) = sdfc_3mf::read::level_set(data, "fuzz.3mf") {
        let _ = field.exprs.eval(field.distance, &sdfc_ir::EvalEnv { point: [0.1, 0.2, 0.3], time: 0.0, params: &[] });
    }
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(doc) = sdfc_3mf::read::parse(text)
        && let Ok(model) = sdfc_3mf::read::Model::of(&doc)
    {
        let _ = model.build_mesh();
    }
});
