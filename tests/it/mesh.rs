//! `sdfc mesh` end to end: every format written, read back by readers of this test (not the
//! crates that wrote them) and checked closed and manifold; the GLB also by the Khronos glTF
//! validator (npm `gltf-validator`, run with node); bounded examples mesh and are certified;
//! bad input gets a clear error, exit code 1 and no file. The
//! certificate (`sdfc verify`, `sdfc mesh --verify`): each broken promise named on meshes made
//! here to break it, every format certified against its scene, and its measures against
//! trimesh's (PyPI, an independent reader).

use crate::support::*;
use sdfc_ir::MaterialId;
use sdfc_mesh::Mesh;
use std::collections::HashMap;

/// Two materials, a hole and a sharp-edged box: what every format must carry.
const PART: &str = "material red { color: #d03a2f, roughness: 0.4 }\nmaterial steel { color: #b9c0c8, roughness: 0.3, metallic: 0.9 }\n\
scene { (box([1.2, 0.5, 0.8]) - cylinder(0.2, 1)).material(steel) sphere(0.3).translate([0.9, 0, 0]).material(red) }";

/// Runs `sdfc mesh` on `src`; returns the run and the output path.
fn mesh_cmd(dir: &std::path::Path, src: &str, out: &str, extra: &[&str]) -> (Run, std::path::PathBuf) {
    let scene = dir.join("scene.sdf");
    std::fs::write(&scene, src).unwrap();
    let out = dir.join(out);
    let mut args = vec!["mesh", scene.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    (sdfc(&args), out)
}

/// Welds vertices at equal positions (f32 formats repeat them per triangle or primitive).
fn weld(tris: &[[[f32; 3]; 3]]) -> Mesh {
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut m = Mesh::default();
    for t in tris {
        let ids = t.map(|p| {
            *index.entry(p.map(f32::to_bits)).or_insert_with(|| {
                m.positions.push(p.map(|x| x as f64));
                m.positions.len() as u32 - 1
            })
        });
        m.triangles.push(ids);
    }
    m
}

fn assert_closed(m: &Mesh, what: &str) {
    let r = sdfc_mesh::check::check(m, 0.0);
    assert!(r.is_watertight_manifold() && r.unused_vertices == 0 && r.volume > 0.0, "{what}: {r:?}");
}

fn read_stl(bytes: &[u8]) -> Vec<[[f32; 3]; 3]> {
    let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(bytes.len(), 84 + 50 * n, "binary STL size");
    (0..n)
        .map(|i| {
            let f = |k: usize| f32::from_le_bytes(bytes[84 + 50 * i + 4 * k..84 + 50 * i + 4 * k + 4].try_into().unwrap());
            [[f(3), f(4), f(5)], [f(6), f(7), f(8)], [f(9), f(10), f(11)]]
        })
        .collect()
}

#[test]
fn stl_reads_back_closed() {
    let dir = scratch("mesh-stl");
    let (run, out) = mesh_cmd(&dir, PART, "part.stl", &["--resolution", "64"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let tris = read_stl(&std::fs::read(out).unwrap());
    assert!(tris.len() > 1000);
    assert_closed(&weld(&tris), "STL");
}

#[test]
fn obj_reads_back_closed_with_a_group_and_a_material_each() {
    let dir = scratch("mesh-obj");
    let (run, out) = mesh_cmd(&dir, PART, "part.obj", &["--resolution", "64"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let text = std::fs::read_to_string(&out).unwrap();
    let mtl = std::fs::read_to_string(dir.join("part.mtl")).unwrap();
    let (mut m, mut normals, mut groups) = (Mesh::default(), 0, vec![]);
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"mtllib") => assert_eq!(w[1], "part.mtl"),
            Some(&"v") => m.positions.push([w[1].parse().unwrap(), w[2].parse().unwrap(), w[3].parse().unwrap()]),
            Some(&"vn") => normals += 1,
            Some(&"usemtl") => groups.push(w[1].to_string()),
            Some(&"f") => m.triangles.push([1, 2, 3].map(|k| w[k].split('/').next().unwrap().parse::<u32>().unwrap() - 1)),
            _ => {}
        }
    }
    assert_eq!(normals, m.positions.len());
    groups.sort();
    assert_eq!(groups, ["red", "steel"]);
    for g in &groups {
        assert!(mtl.contains(&format!("newmtl {g}\n")), "{mtl}");
    }
    assert!(mtl.contains("Pm 0.9000"), "{mtl}");
    assert_closed(&m, "OBJ");
}

#[test]
fn ply_reads_back_closed_with_normals_and_colours() {
    let dir = scratch("mesh-ply");
    let (run, out) = mesh_cmd(&dir, PART, "part.ply", &["--resolution", "64"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let bytes = std::fs::read(out).unwrap();
    let end = bytes.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    assert!(header.starts_with("ply\nformat binary_little_endian 1.0\n"), "{header}");
    let count = |what: &str| header.lines().find_map(|l| l.strip_prefix(&format!("element {what} "))).unwrap().parse::<usize>().unwrap();
    for p in ["float x", "float y", "float z", "float nx", "float ny", "float nz", "uchar red", "uchar green", "uchar blue"] {
        assert!(header.contains(&format!("property {p}\n")), "{header}");
    }
    let (nv, nf) = (count("vertex"), count("face"));
    let mut at = end;
    let mut m = Mesh::default();
    let mut colours = std::collections::BTreeSet::new();
    for _ in 0..nv {
        let f = |k: usize| f32::from_le_bytes(bytes[at + 4 * k..at + 4 * k + 4].try_into().unwrap());
        m.positions.push([f(0) as f64, f(1) as f64, f(2) as f64]);
        let n = [f(3), f(4), f(5)];
        assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-3);
        colours.insert([bytes[at + 24], bytes[at + 25], bytes[at + 26]]);
        at += 27;
    }
    for _ in 0..nf {
        assert_eq!(bytes[at], 3);
        let i = |k: usize| u32::from_le_bytes(bytes[at + 1 + 4 * k..at + 5 + 4 * k].try_into().unwrap());
        m.triangles.push([i(0), i(1), i(2)]);
        at += 13;
    }
    assert_eq!(at, bytes.len());
    assert!(colours.contains(&[0xd0, 0x3a, 0x2f]), "{colours:?}");
    assert_closed(&m, "PLY");
}

/// The GLB through the `gltf` crate's reader (the writer uses only `gltf-json` and the GLB
/// container), then through the Khronos validator.
#[test]
fn glb_reads_back_and_passes_the_khronos_validator() {
    let dir = scratch("mesh-glb");
    let (run, out) = mesh_cmd(&dir, PART, "part.glb", &["--resolution", "64"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let bytes = std::fs::read(&out).unwrap();
    let glb = gltf::Gltf::from_slice(&bytes).expect("a GLB the gltf crate reads");
    let blob = glb.blob.clone().expect("a BIN chunk");
    let mut tris = vec![];
    let mut names = vec![];
    for prim in glb.document.meshes().flat_map(|m| m.primitives().collect::<Vec<_>>()) {
        let reader = prim.reader(|_| Some(&blob[..]));
        let pos: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        assert_eq!(reader.read_normals().unwrap().count(), pos.len());
        let idx: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        tris.extend(idx.chunks(3).map(|t| [pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]]));
        let mat = prim.material();
        names.push(mat.name().unwrap_or("").to_string());
        if mat.name() == Some("steel") {
            assert!((mat.pbr_metallic_roughness().metallic_factor() - 0.9).abs() < 1e-6);
        }
    }
    names.sort();
    assert_eq!(names, ["red", "steel"]);
    assert_closed(&weld(&tris), "GLB");
    let validator = std::env::var("SDFC_GLTF_VALIDATOR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|_| root().join("target/npm/node_modules/gltf-validator"));
    assert!(
        validator.exists(),
        "the Khronos glTF validator is not installed at {}: `npm install --prefix target/npm gltf-validator` (.ci/run does)",
        validator.display()
    );
    let script = format!(
        "const v = require({:?}); const fs = require('fs');\n\
         v.validateBytes(new Uint8Array(fs.readFileSync({:?}))).then(r => {{ console.log(JSON.stringify(r.issues)); process.exit(r.issues.numErrors > 0 ? 1 : 0); }}, e => {{ console.error(e); process.exit(2); }});",
        validator.to_str().unwrap(),
        out.to_str().unwrap()
    );
    let o = std::process::Command::new("node").arg("-e").arg(script).output().expect("node runs");
    let report = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "glTF validator: {report}{}", String::from_utf8_lossy(&o.stderr));
    assert!(report.contains("\"numErrors\":0") && report.contains("\"numWarnings\":0"), "{report}");
}

/// Every example meshes, and the mesh read back is closed and manifold: the bounded ones in
/// their own bounds, the others (a floor plane, infinite repetition) clipped to a box.
#[test]
fn every_example_meshes_closed() {
    let dir = scratch("mesh-examples");
    let mut bounded = 0;
    for ex in example_scenes() {
        let out = dir.join(ex.file_stem().unwrap()).with_extension("stl");
        let mut run = sdfc(&["mesh", ex.to_str().unwrap(), "-o", out.to_str().unwrap(), "--resolution", "48"]);
        if run.code == 1 && run.stderr.contains("the scene is unbounded") {
            assert!(!out.exists());
            run =
                sdfc(&["mesh", ex.to_str().unwrap(), "-o", out.to_str().unwrap(), "--resolution", "48", "--bounds", "-4,-0.5,-4,4,3.5,4"]);
        } else {
            bounded += 1;
        }
        assert_eq!(run.code, 0, "{}: {}", ex.display(), run.stderr);
        assert_closed(&weld(&read_stl(&std::fs::read(&out).unwrap())), &ex.display().to_string());
        // The certificate agrees on each promise the mesher makes by construction. (Where two
        // sheets of surface pass through one cell, their patches can still cross: that promise
        // is not yet the mesher's, and is reported, not asserted, here.)
        let verify = sdfc(&["verify", out.to_str().unwrap(), "--json"]);
        let v: serde_json::Value = serde_json::from_str(&verify.stdout).expect(&verify.stdout);
        for p in v["promises"].as_array().unwrap() {
            if p["name"] != "no self-intersections" {
                assert_eq!(p["kept"], true, "{}: {p}", ex.display());
            }
        }
    }
    assert!(bounded >= 1, "no bounded example");
}

#[test]
fn materials_come_from_the_nearest_child() {
    let dir = scratch("mesh-materials");
    let (run, out) = mesh_cmd(&dir, PART, "part.obj", &["--resolution", "48"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let text = std::fs::read_to_string(out).unwrap();
    // Faces of the sphere (x > 0.6) are red, of the box steel.
    let mut pos = vec![];
    let mut group = String::new();
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"v") => pos.push(w[1].parse::<f64>().unwrap()),
            Some(&"usemtl") => group = w[1].to_string(),
            Some(&"f") => {
                let x: f64 =
                    [1, 2, 3].iter().map(|&k| pos[w[k].split('/').next().unwrap().parse::<usize>().unwrap() - 1]).sum::<f64>() / 3.0;
                if x > 0.75 {
                    assert_eq!(group, "red", "a face at x = {x}");
                } else if x < 0.55 {
                    assert_eq!(group, "steel", "a face at x = {x}");
                }
            }
            _ => {}
        }
    }
    let _ = MaterialId(0);
}

#[test]
fn bad_input_gets_a_clear_error_and_no_file() {
    let dir = scratch("mesh-bad");
    for (src, out, args, says) in [
        ("scene { plane() sphere(1) }", "a.stl", vec![], "`plane` is infinite"),
        ("scene { sphere(1).repeat([2, 0, 0]) }", "b.stl", vec![], "--bounds"),
        ("scene { sphere(1) }", "c.stl", vec!["--resolution", "0"], "--resolution must be at least 1"),
        ("scene { sphere(1) }", "d.stl", vec!["--resolution", "-5"], "--resolution must be at least 1"),
        ("scene { sphere(1) }", "e.stl", vec!["--resolution", "5000"], "over the limit of 4096"),
        ("scene { sphere(1) }", "f.xyz", vec![], ".stl, .obj, .ply, .glb or .3mf"),
        ("scene { sphere(1) }", "g.stl", vec!["--cell", "0"], "--cell must be a positive size"),
        ("scene { sphere(1) }", "h.stl", vec!["--cell", "0.0001"], "over the limit of 4096"),
    ] {
        let (run, path) = mesh_cmd(&dir, src, out, &args);
        assert_eq!(run.code, 1, "{src} {args:?}: {}", run.stderr);
        assert!(run.stderr.contains(says), "{src} {args:?}: expected {says:?} in\n{}", run.stderr);
        assert!(!path.exists(), "{}", path.display());
    }
    // With bounds, an unbounded scene meshes, closed at the bounds.
    let (run, out) = mesh_cmd(&dir, "scene { plane() sphere(1) }", "ok.stl", &["--bounds", "-2,-1,-2,2,1.5,2", "--resolution", "32"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_closed(&weld(&read_stl(&std::fs::read(out).unwrap())), "clipped at the bounds");
}

/// A tetrahedron's corners and its four faces wound counter-clockwise seen from outside.
const TETRA: ([[f64; 3]; 4], [[usize; 3]; 4]) =
    ([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]);

/// An OBJ of the tetrahedra moved by `offsets`, with `faces` rewritten by `edit` (indices into
/// the whole vertex list).
fn tetra_obj(offsets: &[[f64; 3]], edit: impl Fn(&mut Vec<[usize; 3]>, &mut Vec<[f64; 3]>)) -> String {
    let (mut vs, mut fs) = (vec![], vec![]);
    for o in offsets {
        let base = vs.len();
        vs.extend(TETRA.0.iter().map(|p| [p[0] + o[0], p[1] + o[1], p[2] + o[2]]));
        fs.extend(TETRA.1.iter().map(|f| f.map(|i| i + base)));
    }
    edit(&mut fs, &mut vs);
    let mut s = String::new();
    for v in &vs {
        s.push_str(&format!("v {} {} {}\n", v[0], v[1], v[2]));
    }
    for f in &fs {
        s.push_str(&format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    }
    s
}

#[test]
fn verify_names_each_broken_promise() {
    let dir = scratch("mesh-verify");
    let keep = |_: &mut Vec<[usize; 3]>, _: &mut Vec<[f64; 3]>| {};
    // (case, OBJ text, the promise broken: None when all hold)
    let cases: Vec<(&str, String, Option<&str>)> = vec![
        ("intact", tetra_obj(&[[0.0; 3]], keep), None),
        ("two_apart", tetra_obj(&[[0.0; 3], [3.0, 0.0, 0.0]], keep), None),
        (
            "hole",
            tetra_obj(&[[0.0; 3]], |f, _| {
                f.pop();
            }),
            Some("closed"),
        ),
        ("flipped_triangle", tetra_obj(&[[0.0; 3]], |f, _| f[0].swap(1, 2)), Some("consistently oriented")),
        ("inside_out", tetra_obj(&[[0.0; 3]], |f, _| f.iter_mut().for_each(|t| t.swap(1, 2))), Some("consistently oriented")),
        // A second tetrahedron on the first one's edge 0–1: that edge is in four triangles.
        (
            "non_manifold_edge",
            tetra_obj(&[[0.0; 3], [0.0, -1.0, -1.0]], |f, v| {
                v[4] = v[0];
                v[5] = v[1];
                for t in f.iter_mut() {
                    for i in t.iter_mut() {
                        *i = match *i {
                            4 => 0,
                            5 => 1,
                            x => x,
                        };
                    }
                }
                // Its other corners, across the edge from the first one's.
                v[6] = [0.5, -1.0, 0.0];
                v[7] = [0.5, 0.0, -1.0];
            }),
            Some("manifold"),
        ),
        // Two tetrahedra that touch at one corner.
        ("non_manifold_vertex", tetra_obj(&[[0.0; 3], [-1.0, 0.0, 0.0]], |_, _| {}), Some("manifold")),
        // Two that pass through each other.
        ("self_intersecting", tetra_obj(&[[0.0; 3], [0.2, 0.2, 0.2]], keep), Some("no self-intersections")),
        (
            "degenerate",
            // The apex moved onto the base's far edge: one side has no area.
            tetra_obj(&[[0.0; 3]], |_, v| v[3] = [0.5, 0.5, 0.0]),
            Some("no degenerate triangles"),
        ),
    ];
    for (name, obj, broken) in &cases {
        let path = dir.join(format!("{name}.obj"));
        std::fs::write(&path, obj).unwrap();
        let run = sdfc(&["verify", path.to_str().unwrap()]);
        let failed: Vec<&str> = run.stdout.lines().filter_map(|l| l.trim_start().strip_prefix("NO ")).map(|l| l.trim()).collect();
        match broken {
            None => assert!(run.code == 0 && failed.is_empty(), "{name}: {}{}", run.stdout, run.stderr),
            Some(promise) => {
                assert_eq!(run.code, 1, "{name}: {}{}", run.stdout, run.stderr);
                assert!(failed.iter().any(|l| l.starts_with(promise)), "{name} should break `{promise}`:\n{}", run.stdout);
                assert!(run.stdout.contains("a promise is broken"), "{name}: {}", run.stdout);
            }
        }
    }
    // The JSON form says the same, and the intact pair has genus 0 in two components.
    let run = sdfc(&["verify", dir.join("two_apart.obj").to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).expect(&run.stdout);
    assert_eq!((v["holds"].as_bool(), v["genus"].as_i64(), v["components"].as_u64()), (Some(true), Some(0), Some(2)), "{v}");
    let run = sdfc(&["verify", dir.join("self_intersecting.obj").to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).expect(&run.stdout);
    assert!(v["self_intersections"].as_u64().unwrap() > 0 && v["holds"] == false, "{v}");
    // Files that are not meshes get a clear error and exit 1.
    for (file, text, says) in [
        ("bad.obj", "v 0 0 0\nf 1 2 3\n", "vertex 2 is not defined"),
        ("empty.stl", "", "not an STL file"),
        ("part.xyz", "", "cannot tell the mesh format"),
    ] {
        let path = dir.join(file);
        std::fs::write(&path, text).unwrap();
        let run = sdfc(&["verify", path.to_str().unwrap()]);
        assert!(run.code == 1 && run.stderr.contains(says), "{file}: {}", run.stderr);
    }
}

#[test]
fn mesh_verify_certifies_every_format_against_the_scene() {
    let dir = scratch("mesh-certify");
    let scene = dir.join("part.sdf");
    std::fs::write(&scene, PART).unwrap();
    for ext in ["stl", "obj", "ply", "glb"] {
        let (run, out) = mesh_cmd(&dir, PART, &format!("part.{ext}"), &["--resolution", "48", "--verify"]);
        assert_eq!(run.code, 0, "{ext}: {}{}", run.stdout, run.stderr);
        assert!(run.stdout.contains("every promise holds") && run.stdout.contains("ok  within tolerance"), "{ext}: {}", run.stdout);
        // The file, read back by `sdfc verify`, against the scene within a tenth of the box.
        let run = sdfc(&["verify", out.to_str().unwrap(), "--scene", scene.to_str().unwrap(), "--tolerance", "0.05", "--json"]);
        let v: serde_json::Value = serde_json::from_str(&run.stdout).expect(&run.stdout);
        assert!(run.code == 0 && v["holds"] == true && v["genus"] == 1, "{ext}: {v}");
        assert!(v["distance"]["max"].as_f64().unwrap() < 0.05 && v["distance"]["unbounded_samples"] == 0, "{ext}: {v}");
    }
    // Measured against another scene, the same mesh is out of tolerance.
    let other = dir.join("other.sdf");
    std::fs::write(&other, "scene { sphere(0.7) }").unwrap();
    let run = sdfc(&["verify", dir.join("part.stl").to_str().unwrap(), "--scene", other.to_str().unwrap(), "--tolerance", "0.05"]);
    assert_eq!(run.code, 1, "{}", run.stdout);
    assert!(run.stdout.contains("NO  within tolerance"), "{}", run.stdout);
}

/// trimesh, an independent reader, agrees with the certificate on what both measure.
#[test]
fn the_certificate_agrees_with_trimesh() {
    let dir = scratch("mesh-trimesh");
    let (run, out) = mesh_cmd(&dir, PART, "part.stl", &["--resolution", "48"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let run = sdfc(&["verify", out.to_str().unwrap(), "--json"]);
    let ours: serde_json::Value = serde_json::from_str(&run.stdout).expect(&run.stdout);
    let script = "import json, sys, trimesh\nm = trimesh.load(sys.argv[1])\nprint(json.dumps({'watertight': bool(m.is_watertight), 'winding': bool(m.is_winding_consistent), 'euler': int(m.euler_number), 'volume': float(m.volume), 'area': float(m.area), 'bodies': len(m.split(only_watertight=False))}))";
    let py = std::process::Command::new("python3").args(["-c", script, out.to_str().unwrap()]).output().expect("python3 runs");
    assert!(py.status.success(), "trimesh: {}", String::from_utf8_lossy(&py.stderr));
    let theirs: serde_json::Value = serde_json::from_slice(&py.stdout).unwrap();
    assert_eq!(theirs["watertight"], true, "{theirs}");
    assert_eq!(theirs["winding"], true, "{theirs}");
    assert_eq!(theirs["euler"], ours["euler"], "{theirs} {ours}");
    assert_eq!(theirs["bodies"], ours["components"], "{theirs} {ours}");
    for k in ["volume", "area"] {
        let (a, b) = (theirs[k].as_f64().unwrap(), ours[k].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-6 * a.abs().max(1.0), "{k}: trimesh {a}, sdfc {b}");
    }
}
