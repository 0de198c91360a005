//! Mesh files in: each format that sdfc writes reads back to the same welded mesh, and damaged
//! files (bytes changed, cut short, headers that promise more than there is) give an error or a
//! mesh whose certificate is computed, never a panic or a runaway allocation.

use proptest::prelude::*;
use sdfc_ir::MaterialId;
use sdfc_mesh::Mesh;
use sdfc_mesh::write::{FileMaterial, Format};

/// A tetrahedron, closed and facing out.
fn tetra() -> Mesh {
    Mesh {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        normals: vec![[0.0, 1.0, 0.0]; 4],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        materials: vec![MaterialId(0); 4],
    }
}

fn files() -> Vec<(Format, Vec<u8>)> {
    let m = tetra();
    let mats = [FileMaterial::default()];
    vec![
        (Format::Stl, sdfc_mesh::write::stl(&m)),
        (Format::Obj, sdfc_mesh::write::obj(&m, &mats, "t.mtl").0.into_bytes()),
        (Format::Ply, sdfc_mesh::write::ply(&m, &mats)),
        (Format::Glb, sdfc_mesh::write::glb(&m, &mats)),
    ]
}

#[test]
fn every_format_reads_back_the_same_closed_mesh() {
    for (format, bytes) in files() {
        let m = sdfc_mesh::read::read(&bytes, format).unwrap_or_else(|e| panic!("{format:?}: {e}"));
        assert_eq!((m.positions.len(), m.triangles.len()), (4, 4), "{format:?}");
        let c = sdfc_mesh::certify::certify(&m, None);
        assert!(c.holds(None), "{format:?}: {:?}", c.promises(None));
        assert!((c.report.volume - 1.0 / 6.0).abs() < 1e-6, "{format:?}: {}", c.report.volume);
    }
    // ASCII STL and ASCII PLY, as other tools write them.
    let stl = "solid t\n facet normal 0 0 -1\n  outer loop\n   vertex 0 0 0\n   vertex 0 1 0\n   vertex 1 0 0\n  endloop\n endfacet\nendsolid t\n";
    assert_eq!(sdfc_mesh::read::read(stl.as_bytes(), Format::Stl).unwrap().triangles.len(), 1);
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    assert_eq!(sdfc_mesh::read::read(ply.as_bytes(), Format::Ply).unwrap().triangles.len(), 1);
}

fn read_and_certify(format: Format, bytes: &[u8]) {
    if let Ok(m) = sdfc_mesh::read::read(bytes, format) {
        let c = sdfc_mesh::certify::certify(&m, None);
        assert_eq!(c.report.triangles, m.triangles.len());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn damaged_files_never_panic(which in 0usize..4, edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6), cut in any::<prop::sample::Index>()) {
        let (format, mut bytes) = files().swap_remove(which);
        for (at, b) in &edits {
            let i = at.index(bytes.len());
            bytes[i] = *b;
        }
        read_and_certify(format, &bytes);
        let n = cut.index(bytes.len());
        read_and_certify(format, &bytes[..n]);
    }
}

#[test]
fn headers_that_promise_more_than_there_is() {
    let mut stl = vec![0u8; 84];
    stl[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
    read_and_certify(Format::Stl, &stl);
    let ply = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 4000000000\nproperty list uchar int vertex_indices\nend_header\n";
    read_and_certify(Format::Ply, ply.as_bytes());
    let ply_ascii = ply.replace("binary_little_endian", "ascii");
    read_and_certify(Format::Ply, ply_ascii.as_bytes());
}
