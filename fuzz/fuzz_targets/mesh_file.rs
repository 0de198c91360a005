//! Fuzz target: mesh files in (`sdfc verify`). Any bytes, read as each of the four formats,
//! either give a clear error or a mesh whose certificate is computed; never a panic or a hang.
#![no_main]

use sdfc_mesh::write::Format;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    for format in [Format::Stl, Format::Obj, Format::Ply, Format::Glb] {
        if let Ok(mesh) = sdfc_mesh::read::read(data, format) {
            // Against a unit ball, so that the distance measurement runs too.
            let ball = |pts: &[[f64; 3]]| pts.iter().map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0).collect();
            let surface = sdfc_mesh::certify::Surface { distances: &ball, lipschitz: 1.0 };
            let c = sdfc_mesh::certify::certify(&mesh, Some((&surface, 0.1)));
            assert_eq!(c.report.triangles, mesh.triangles.len());
        }
    }
});
