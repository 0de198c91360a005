//! 3MF out, read back by lib3mf (the 3MF Consortium's library, `tests/oracles/lib3mf_read.py`):
//! coloured meshes (`sdfc mesh -o x.3mf`) with their triangles and colour group, and every
//! example as a procedural 3MF (`sdfc export`), whose implicit function, as lib3mf reads it and
//! as an evaluator written from the specification computes it, is the scene's distance; and
//! 3MF in: `levelset(path)` of those exports and of files lib3mf's own API wrote
//! (`tests/oracles/lib3mf_make.py`), held to the same evaluator, and `mesh(path)` of a 3MF.

use crate::support::*;
use serde_json::Value;
use std::path::Path;

/// Points per exported scene.
const POINTS: usize = 10_000;

/// lib3mf's report of each file (with the level sets' values at `points`, if given).
fn lib3mf(files: &[&Path], points: Option<&Path>) -> Vec<Value> {
    let mut cmd = std::process::Command::new("python3");
    cmd.arg(root().join("tests/oracles/lib3mf_read.py")).args(files);
    if let Some(p) = points {
        cmd.arg("--points").arg(p);
    }
    let out = cmd.output().expect("python3 runs");
    assert!(out.status.success(), "lib3mf: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

/// One file's report, held to what a reader must find: no error, no warning.
fn check_read(report: &Value) {
    assert!(report.get("error").is_none(), "lib3mf refuses {}: {}", report["file"], report["error"]);
    assert_eq!(report["warnings"], Value::Array(vec![]), "lib3mf warns on {}", report["file"]);
}

#[test]
fn coloured_meshes_read_back_in_lib3mf() {
    let dir = scratch("three_mf_meshes");
    let scene = dir.join("two.sdf");
    std::fs::write(
        &scene,
        "material red { color: #e02020 }\nmaterial blue { color: #2040e0 }\nscene {\n    sphere(0.6).material(red)\n    box(0.8).translate([0.9, 0, 0]).material(blue)\n}\n",
    )
    .unwrap();
    // (scene, colours in its colour group)
    let cases = [(root().join("examples/bracket.sdf"), 1), (scene, 2)];
    for (i, (input, colours)) in cases.iter().enumerate() {
        for unit in ["millimeter", "inch"] {
            let out = dir.join(format!("mesh{i}_{unit}.3mf"));
            let run = sdfc(&[
                "mesh",
                input.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--resolution",
                "64",
                "--unit",
                unit,
                "--stats",
                "json",
            ]);
            assert_eq!(run.code, 0, "{}", run.stderr);
            let stats: Value = serde_json::from_str(run.stderr.lines().last().unwrap()).unwrap();
            let report = &lib3mf(&[&out], None)[0];
            check_read(report);
            assert_eq!(report["unit"].as_str().unwrap().to_lowercase(), unit, "{}", out.display());
            let meshes = report["meshes"].as_array().unwrap();
            assert_eq!(meshes.len(), 1, "one object");
            assert_eq!(meshes[0]["triangles"], stats["triangles"], "{}: the triangles", out.display());
            let groups = report["color_groups"].as_array().unwrap();
            assert_eq!(groups.len(), 1, "one colour group");
            assert_eq!(groups[0].as_array().unwrap().len(), *colours, "{}: the colours", out.display());
            if *colours == 2 {
                // sRGB of the scene's colours, as written in the scene.
                let colours: Vec<Vec<u64>> = groups[0]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c.as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect())
                    .collect();
                assert_eq!(colours, vec![vec![0xe0, 0x20, 0x20, 255], vec![0x20, 0x40, 0xe0, 255]]);
            }
        }
    }
}

/// Every example meshes to a 3MF that lib3mf reads without a warning: one object of the
/// triangles sdfc made, and a colour group with a colour per material the mesh uses (as many
/// as the OBJ of the same mesh has groups).
#[test]
fn every_example_meshes_to_a_3mf_lib3mf_reads() {
    let dir = scratch("three_mf_every_mesh");
    let mut files = vec![];
    for ex in example_scenes() {
        let name = ex.file_stem().unwrap().to_string_lossy().into_owned();
        let out = dir.join(format!("{name}.3mf"));
        let obj = dir.join(format!("{name}.obj"));
        let mut args = vec![
            "mesh".to_string(),
            ex.to_string_lossy().into_owned(),
            "-o".into(),
            String::new(),
            "--resolution".into(),
            "40".into(),
            "--stats".into(),
            "json".into(),
        ];
        let mut triangles = None;
        for (k, target) in [&out, &obj].into_iter().enumerate() {
            args[3] = target.to_string_lossy().into_owned();
            let argv: Vec<&str> = args.iter().map(String::as_str).collect();
            let mut run = sdfc(&argv);
            if run.code != 0 && run.stderr.contains("unbounded") {
                let mut with = argv.clone();
                with.extend(["--bounds", "-3,-1,-3,3,3,3"]);
                run = sdfc(&with);
            }
            assert_eq!(run.code, 0, "{name}: {}", run.stderr);
            if k == 0 {
                let stats: Value = serde_json::from_str(run.stderr.lines().last().unwrap()).unwrap();
                triangles = stats["triangles"].as_u64();
            }
        }
        let groups = std::fs::read_to_string(&obj).unwrap().lines().filter(|l| l.starts_with("usemtl ")).count();
        files.push((name, out, triangles, groups));
    }
    let paths: Vec<&Path> = files.iter().map(|(_, p, _, _)| p.as_path()).collect();
    let reports = lib3mf(&paths, None);
    for ((name, _, triangles, groups), report) in files.iter().zip(&reports) {
        check_read(report);
        let meshes = report["meshes"].as_array().unwrap();
        assert_eq!(meshes.len(), 1, "{name}: one object");
        assert_eq!(meshes[0]["triangles"].as_u64(), *triangles, "{name}: the triangles");
        let colours = report["color_groups"][0].as_array().unwrap();
        assert_eq!(colours.len(), *groups, "{name}: a colour per material used");
    }
}

/// A 3MF is a mesh sdfc reads too: `sdfc verify` and `mesh("part.3mf")` take one.
#[test]
fn a_coloured_mesh_3mf_is_a_mesh_sdfc_reads() {
    let dir = scratch("three_mf_mesh_in");
    let part = dir.join("bracket.3mf");
    let run = sdfc(&["mesh", root().join("examples/bracket.sdf").to_str().unwrap(), "-o", part.to_str().unwrap(), "--resolution", "64"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let verify = sdfc(&["verify", part.to_str().unwrap()]);
    assert_eq!(verify.code, 0, "{}{}", verify.stdout, verify.stderr);
    let scene = dir.join("again.sdf");
    std::fs::write(&scene, "scene {\n    mesh(\"bracket.3mf\")\n}\n").unwrap();
    let inside = sdfc(&["eval", scene.to_str().unwrap(), "--at", "10,10,10"]);
    assert_eq!(inside.code, 0, "{}", inside.stderr);
    assert!(inside.stdout.trim().parse::<f64>().unwrap() > 1.0, "{}", inside.stdout);
}

/// The distance of a box `[x0, y0, z0, x1, y1, z1]` at `p`.
fn box_distance(b: &[f64], p: [f64; 3]) -> f64 {
    let q: Vec<f64> = (0..3).map(|a| (p[a] - (b[a] + b[a + 3]) / 2.0).abs() - (b[a + 3] - b[a]) / 2.0).collect();
    let outside = q.iter().map(|c| c.max(0.0).powi(2)).sum::<f64>().sqrt();
    outside + q[0].max(q[1]).max(q[2]).min(0.0)
}

fn read_points(path: &Path) -> Vec<[f64; 3]> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|w| w.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// `sdfc eval` of a scene that is `shape` alone, written beside the files it reads.
fn eval_shape(dir: &Path, name: &str, shape: &str, points: &Path) -> Vec<f64> {
    let scene = dir.join(format!("{name}.sdf"));
    std::fs::write(&scene, format!("scene {{\n    {shape}\n}}\n")).unwrap();
    let run = sdfc(&["eval", scene.to_str().unwrap(), "--points", points.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{name}: {}", run.stderr);
    run.stdout.lines().map(|l| l.parse().unwrap()).collect()
}

fn close(got: f64, want: f64) -> bool {
    (got - want).abs() <= 1e-6 * want.abs().max(1.0) || (got.is_infinite() && want.is_infinite() && got.signum() == want.signum())
}

/// Files lib3mf's own API made are read: the level set as the distance the specification's
/// evaluator gives (through the build item's transform, cut to the evaluation box), the meshes
/// as a closed mesh of both build items.
#[test]
fn files_lib3mf_made_are_read() {
    let dir = scratch("three_mf_made");
    let py =
        std::process::Command::new("python3").arg(root().join("tests/oracles/lib3mf_make.py")).arg(&dir).output().expect("python3 runs");
    assert!(py.status.success(), "lib3mf: {}", String::from_utf8_lossy(&py.stderr));
    let mut rng = 7u64;
    let mut next = move || {
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    // The level set is moved by (0.25, 0, 0): the points in build coordinates, and the same
    // points in the function's.
    let pts: Vec<[f64; 3]> = (0..POINTS).map(|_| [next() * 3.0 - 1.25, next() * 2.4 - 1.2, next() * 2.4 - 1.2]).collect();
    let (build, local) = (dir.join("build.points"), dir.join("local.points"));
    std::fs::write(&build, pts.iter().map(|p| format!("{} {} {}", p[0], p[1], p[2])).collect::<Vec<_>>().join("\n")).unwrap();
    std::fs::write(&local, pts.iter().map(|p| format!("{} {} {}", p[0] - 0.25, p[1], p[2])).collect::<Vec<_>>().join("\n")).unwrap();
    let report = &lib3mf(&[&dir.join("made_levelset.3mf")], Some(&local))[0];
    check_read(report);
    let set = &report["level_sets"][0];
    let f: Vec<f64> = set["values"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let b: Vec<f64> = set["box"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let got = eval_shape(&dir, "levelset", "levelset(\"made_levelset.3mf\")", &build);
    let local_pts = read_points(&local);
    let bad: Vec<String> = (0..POINTS)
        .filter_map(|k| {
            let want = f[k].max(box_distance(&b, local_pts[k]));
            (!close(got[k], want)).then(|| format!("{:?}: {} against {want}", pts[k], got[k]))
        })
        .take(5)
        .collect();
    assert!(bad.is_empty(), "the level set lib3mf wrote is not read as its distance:\n{}", bad.join("\n"));
    // The meshes: a tetrahedron and a box moved to x = 3, closed, in two pieces.
    let verify = sdfc(&["verify", dir.join("made_mesh.3mf").to_str().unwrap(), "--json"]);
    assert_eq!(verify.code, 0, "{}{}", verify.stdout, verify.stderr);
    let c: Value = serde_json::from_str(&verify.stdout).unwrap();
    assert_eq!((c["triangles"].as_u64(), c["components"].as_u64()), (Some(16), Some(2)), "{c}");
    let at = sdfc(&[
        "eval",
        eval_scene(&dir, "mesh(\"made_mesh.3mf\")").to_str().unwrap(),
        "--at",
        "3.5,0.5,0.5",
        "--at",
        "0.1,0.1,0.1",
        "--at",
        "2,0.5,0.5",
    ]);
    let d: Vec<f64> = at.stdout.lines().map(|l| l.parse().unwrap()).collect();
    assert!(close(d[0], -0.5) && d[1] < 0.0 && close(d[2], 1.0), "{d:?}");
}

fn eval_scene(dir: &Path, shape: &str) -> std::path::PathBuf {
    let scene = dir.join("at.sdf");
    std::fs::write(&scene, format!("scene {{\n    {shape}\n}}\n")).unwrap();
    scene
}

/// Every example is exported as a procedural 3MF, or refused with a diagnostic that names the
/// shape a 3MF implicit function cannot hold; lib3mf reads each export without a warning, and
/// its function evaluated from the specification at 10 000 points is `sdfc eval`'s distance.
#[test]
fn every_example_exports_as_its_own_distance() {
    let dir = scratch("three_mf_export");
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let points = dir.join("points");
    let text: Vec<String> = (0..POINTS).map(|_| format!("{} {} {}", next() * 6.0 - 3.0, next() * 4.0 - 1.0, next() * 6.0 - 3.0)).collect();
    std::fs::write(&points, text.join("\n")).unwrap();
    let (mut exported, mut refused) = (vec![], vec![]);
    for ex in example_scenes() {
        let name = ex.file_stem().unwrap().to_string_lossy().into_owned();
        let out = dir.join(format!("{name}.3mf"));
        let mut run = sdfc(&["export", ex.to_str().unwrap(), "-o", out.to_str().unwrap()]);
        if run.code != 0 && run.stderr.contains("unbounded") {
            run = sdfc(&["export", ex.to_str().unwrap(), "-o", out.to_str().unwrap(), "--bounds", "-3,-1,-3,3,3,3"]);
        }
        if run.code != 0 {
            assert!(
                run.stderr.contains("has no formula") || run.stderr.contains("no formula in the 3MF implicit"),
                "{name}: refused without saying which shape: {}",
                run.stderr
            );
            assert!(!out.exists(), "{name}: a refused export leaves no file");
            refused.push(name);
            continue;
        }
        let eval = sdfc(&["eval", ex.to_str().unwrap(), "--points", points.to_str().unwrap()]);
        assert_eq!(eval.code, 0, "{name}: {}", eval.stderr);
        let want: Vec<f64> = eval.stdout.lines().map(|l| l.parse().unwrap()).collect();
        exported.push((name, out, want));
    }
    assert!(exported.len() >= 12, "only {} examples export ({} refused: {refused:?})", exported.len(), refused.len());
    let files: Vec<&Path> = exported.iter().map(|(_, p, _)| p.as_path()).collect();
    let reports = lib3mf(&files, Some(&points));
    for ((name, _, want), report) in exported.iter().zip(&reports) {
        check_read(report);
        let sets = report["level_sets"].as_array().unwrap();
        assert_eq!(sets.len(), 1, "{name}: one level set");
        assert_eq!(sets[0]["channel"], "distance");
        let got: Vec<f64> = sets[0]["values"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect();
        assert_eq!(got.len(), want.len());
        let bad: Vec<String> = got
            .iter()
            .zip(want)
            .enumerate()
            .filter(|(_, (g, w))| {
                !((*g - *w).abs() <= 1e-6 * w.abs().max(1.0) || (g.is_infinite() && w.is_infinite() && g.signum() == w.signum()))
            })
            .take(5)
            .map(|(k, (g, w))| format!("point {k}: {g} against sdfc's {w}"))
            .collect();
        assert!(bad.is_empty(), "{name}: the 3MF's function is not the scene's distance:\n{}", bad.join("\n"));
    }
    // And back in: `levelset(path)` of each export is the scene's distance, cut to its box.
    let pts = read_points(&points);
    for ((name, out, want), report) in exported.iter().zip(&reports) {
        let b: Vec<f64> = report["level_sets"][0]["box"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let shape = format!("levelset(\"{}\")", out.file_name().unwrap().to_string_lossy());
        let got = eval_shape(&dir, &format!("{name}_in"), &shape, &points);
        let bad: Vec<String> = (0..POINTS)
            .filter_map(|k| {
                let w = want[k].max(box_distance(&b, pts[k]));
                (!close(got[k], w)).then(|| format!("point {k}: {} against {w}", got[k]))
            })
            .take(5)
            .collect();
        assert!(bad.is_empty(), "{name}: its export read back is not its distance:\n{}", bad.join("\n"));
    }
}

/// The colour goes with the distance: the level set's volume data is the material of the
/// nearest surface, each point one of the scene's colours, the sphere's red by the sphere and
/// the box's blue by the box.
#[test]
fn a_procedural_export_carries_its_colours() {
    let dir = scratch("three_mf_colour");
    let scene = dir.join("two.sdf");
    std::fs::write(
        &scene,
        "material red { color: #e02020 }\nmaterial blue { color: #2040e0 }\nscene {\n    union(smooth: 0.1) {\n        sphere(0.6).material(red)\n        box(0.8).translate([0.9, 0, 0]).material(blue)\n    }\n}\n",
    )
    .unwrap();
    let out = dir.join("two.3mf");
    let run = sdfc(&["export", scene.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let pts = [[-0.65, 0.0, 0.0], [0.0, 0.62, 0.0], [1.35, 0.0, 0.0], [0.9, 0.0, 0.45], [0.2, -0.3, 0.1]];
    let points = dir.join("points");
    std::fs::write(&points, pts.iter().map(|p| format!("{} {} {}", p[0], p[1], p[2])).collect::<Vec<_>>().join("\n")).unwrap();
    let report = &lib3mf(&[&out], Some(&points))[0];
    check_read(report);
    let set = &report["level_sets"][0];
    assert_eq!(set["color_channel"], "color", "{set}");
    let linear = |c: u8| {
        let s = c as f64 / 255.0;
        if s <= 0.04045 { s / 12.92 } else { ((s + 0.055) / 1.055).powf(2.4) }
    };
    let (red, blue) = ([0xe0, 0x20, 0x20].map(linear), [0x20, 0x40, 0xe0].map(linear));
    let colours: Vec<Vec<f64>> =
        set["colors"].as_array().unwrap().iter().map(|c| c.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()).collect();
    let is = |c: &[f64], want: [f64; 3]| c.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-9);
    for (k, want) in [red, red, blue, blue, red].into_iter().enumerate() {
        assert!(is(&colours[k], want), "at {:?}: {:?}, not {want:?}", pts[k], colours[k]);
    }
}

/// What a 3MF implicit function cannot hold is refused, naming it, and writes nothing.
#[test]
fn shapes_without_a_formula_are_refused_by_name() {
    let dir = scratch("three_mf_refused");
    let cases = [
        ("noise", "scene {\n    sphere(1).displace(noise(p * 3) * 0.1)\n}\n", "`noise` has no formula"),
        ("bad_unit", "scene {\n    sphere(1)\n}\n", "is not a 3MF unit"),
    ];
    for (name, src, says) in cases {
        let scene = dir.join(format!("{name}.sdf"));
        std::fs::write(&scene, src).unwrap();
        let out = dir.join(format!("{name}.3mf"));
        let mut args = vec!["export", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--bounds", "-2,-2,-2,2,2,2"];
        if name == "bad_unit" {
            args.extend(["--unit", "furlong"]);
        }
        let run = sdfc(&args);
        assert_ne!(run.code, 0, "{name}");
        assert!(run.stderr.contains(says), "{name}: {}", run.stderr);
        assert!(!out.exists(), "{name}: nothing is written");
    }
}
