//! Meshes in: `mesh(path)` measured against an independent oracle, libigl's signed distance
//! with its winding-number sign (`tests/oracles/libigl_distance.py`), on meshes that trimesh
//! makes (closed and with holes, in every format sdfc reads) and on a mesh `sdfc mesh` made (a
//! round trip, held to the scene within the mesh's own error); and the shapes made from them
//! render, shell and mesh like any other.

use crate::support::*;
use std::path::Path;

/// Points per mesh, as the oracle draws them.
const POINTS: usize = 100_000;

fn numbers(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path).unwrap().lines().map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect()).collect()
}

/// sdfc's distances of the scene at the oracle's points for `name`.
fn sdfc_distances(dir: &Path, scene: &str, name: &str) -> Vec<f64> {
    let path = dir.join(format!("{name}.sdf"));
    std::fs::write(&path, scene).unwrap();
    let points = dir.join(format!("{name}.points"));
    let run = sdfc(&["eval", path.to_str().unwrap(), "--points", points.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{name}: {}", run.stderr);
    run.stdout.lines().map(|l| l.parse().unwrap()).collect()
}

#[test]
fn imported_meshes_measure_what_libigl_measures() {
    let dir = scratch("mesh_in_oracle");
    // trimesh's generators, in each format; the capsule loses a band of triangles (holes).
    let make = r#"
import sys, numpy as np, trimesh
out = sys.argv[1]
trimesh.creation.icosphere(subdivisions=4, radius=0.8).export(out + "/sphere.stl")
trimesh.creation.torus(major_radius=1.0, minor_radius=0.3, major_sections=64, minor_sections=32).export(out + "/torus.obj")
c = trimesh.creation.capsule(height=1.0, radius=0.5, count=[32, 32])
keep = np.abs(c.triangles_center[:, 2]) > 0.12
trimesh.Trimesh(c.vertices, c.faces[keep], process=False).export(out + "/holed.ply")
"#;
    let py = std::process::Command::new("python3").args(["-c", make, dir.to_str().unwrap()]).output().expect("python3 runs");
    assert!(py.status.success(), "trimesh: {}", String::from_utf8_lossy(&py.stderr));
    // The round trip: a scene's mesh, read back.
    let made = sdfc(&[
        "mesh",
        root().join("examples/bracket.sdf").to_str().unwrap(),
        "-o",
        dir.join("bracket.glb").to_str().unwrap(),
        "--resolution",
        "128",
        "--verify",
    ]);
    assert_eq!(made.code, 0, "{}", made.stderr);
    let files = ["sphere.stl", "torus.obj", "holed.ply", "bracket.glb"];
    let mut oracle = std::process::Command::new("python3");
    oracle
        .arg(root().join("tests/oracles/libigl_distance.py"))
        .arg(&dir)
        .args(files.map(|f| dir.join(f)))
        .args(["--points", &POINTS.to_string()]);
    let out = oracle.output().expect("python3 runs");
    assert!(out.status.success(), "libigl: {}", String::from_utf8_lossy(&out.stderr));

    for file in files {
        let name = file.split('.').next().unwrap();
        let ours = sdfc_distances(&dir, &format!("scene {{\n    mesh(\"{file}\")\n}}\n"), name);
        let expected = numbers(&dir.join(format!("{name}.expected")));
        assert_eq!(ours.len(), POINTS, "{name}");
        let (mut worst, mut near_holes) = (0.0f64, 0);
        for (i, (d, e)) in ours.iter().zip(&expected).enumerate() {
            let (s, w) = (e[0], e[1]);
            // Where the exact winding number is near one half (beside a hole) the sign is a
            // coin toss for any approximation: there the size alone is held to libigl.
            let err = if (w - 0.5).abs() < 0.05 {
                near_holes += 1;
                (d.abs() - s.abs()).abs()
            } else {
                (d - s).abs()
            };
            assert!(err <= 1e-6, "{name}: point {i}: sdfc {d}, libigl {s} (winding number {w})");
            worst = worst.max(err);
        }
        if name != "holed" {
            assert_eq!(near_holes, 0, "{name} is closed: its winding number is 0 or 1");
        } else {
            assert!(near_holes < POINTS / 20, "{name}: {near_holes} points beside its holes");
        }
        eprintln!("{name}: largest difference from libigl {worst:e}, {near_holes} points beside holes");
    }

    // The round trip: near its surface the mesh of the bracket evaluates like the bracket
    // within the mesh's own error, the one cell at `--resolution 128` that `sdfc mesh
    // --verify` promises (the bracket's blends make its distance a bound away from the
    // surface, where the two part ways).
    let scene = sdfc_distances(&dir, &std::fs::read_to_string(root().join("examples/bracket.sdf")).unwrap(), "bracket");
    let mesh = sdfc_distances(&dir, "scene {\n    mesh(\"bracket.glb\")\n}\n", "bracket");
    let certificate = format!("{}{}", made.stdout, made.stderr);
    let tolerance: f64 = certificate
        .split(", tolerance ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("the certificate names its tolerance: {certificate}"));
    let near: Vec<f64> = scene.iter().zip(&mesh).filter(|(_, m)| m.abs() < 4.0 * tolerance).map(|(a, b)| (a - b).abs()).collect();
    let worst = near.iter().copied().fold(0.0, f64::max);
    assert!(near.len() > POINTS / 10, "{} points near the bracket", near.len());
    assert!(worst <= tolerance, "the bracket's mesh is {worst} from the bracket somewhere near it; its tolerance is {tolerance}");
    eprintln!("round trip: largest difference {worst:e} at {} points near the surface, tolerance {tolerance:e}", near.len());
}

/// A shelled, cut-open imported mesh renders alike on both backends (the GPU from the sampled
/// grid in the `sdfc_cull` buffer), is refused with a clear message by an output without that
/// buffer, and meshes closed and manifold (the
/// certificate's topology, without the scene: measuring the distance of every sample to a
/// shelled mesh is the slow part of `--verify`).
#[test]
fn an_imported_mesh_is_a_shape_like_any_other() {
    let dir = scratch("mesh_in_shape");
    // The example's mesh of the bracket (`sdfc mesh examples/bracket.sdf --resolution 64`).
    std::fs::copy(root().join("examples/parts/bracket.stl"), dir.join("bracket.stl")).unwrap();
    let scene = dir.join("shell.sdf");
    std::fs::write(
        &scene,
        "camera { position: [2.2, 1.8, 2.6], target: [0, 0.1, 0], fov: 40 }\n\nscene {\n    difference {\n        mesh(\"bracket.stl\").onion(0.03)\n        box([3, 3, 1]).translate([0, 0, 0.6])\n    }\n}\n",
    )
    .unwrap();
    let s = scene.to_str().unwrap();
    let png = dir.join("shell.png");
    let run = sdfc(&["render", s, "-o", png.to_str().unwrap(), "--width", "160", "--height", "90"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let mask = dir.join("shell-mask.png");
    let run = sdfc(&["render", s, "-o", mask.to_str().unwrap(), "--aov", "mask", "--width", "160", "--height", "90"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let (w, h, hits) = load_mask(&mask);
    let covered = hits.iter().filter(|&&h| h).count() as f64 / hits.len() as f64;
    assert_eq!((w, h), (160, 90));
    assert!((0.05..0.6).contains(&covered), "the part covers {covered} of the picture");
    let gpu_mask = dir.join("shell-mask-gpu.png");
    let run =
        sdfc(&["render", s, "-o", gpu_mask.to_str().unwrap(), "--aov", "mask", "--backend", "gpu", "--width", "160", "--height", "90"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let ((_, _, a), (_, _, b)) = (load_mask(&mask), load_mask(&gpu_mask));
    let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert!(differ * 100 <= 160 * 90, "{differ} mask pixels differ between the CPU's exact distance and the GPU's grid");
    let run = sdfc(&["compile", s, "-o", dir.join("shell.wgsl").to_str().unwrap()]);
    assert_ne!(run.code, 0);
    assert!(run.stderr.contains("`sdfc_cull` buffer") && run.stderr.contains("--cull-binding"), "{}", run.stderr);
    assert!(!dir.join("shell.wgsl").exists(), "no partial output");
    let run = sdfc(&["compile", s, "--emit", "library", "--cull-binding", "0:5", "-o", dir.join("shell.wgsl").to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(dir.join("shell.cull").exists(), "the grid's words are written beside the module");
    // The point shader reads the same grid: near the surface within half a cell's diagonal of
    // the exact distance (the grid's cells here are about 0.02).
    let exact = sdfc(&["eval", s, "--at", "0.3,0.2,0.1", "--at", "-0.5,0.1,0.2"]);
    let sampled = sdfc(&["eval", s, "--gpu", "--at", "0.3,0.2,0.1", "--at", "-0.5,0.1,0.2"]);
    assert_eq!((exact.code, sampled.code), (0, 0), "{}{}", exact.stderr, sampled.stderr);
    for (a, b) in exact.stdout.lines().zip(sampled.stdout.lines()) {
        let (a, b): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
        assert!((a - b).abs() < 0.02, "exact {a}, sampled {b}");
    }
    // A finer grid (`render { mesh_cells }`) keeps the GPU's surface nearer the exact one: the
    // largest gap at points near the surface shrinks with the cell.
    let points = dir.join("near.txt");
    let near: String =
        (0..400).map(|i| format!("{} {} {}\n", -1.1 + 2.2 * (i as f64 / 400.0), 0.15 + 0.01 * (i % 7) as f64, 0.3)).collect();
    std::fs::write(&points, near).unwrap();
    let mut gaps = vec![];
    for cells in [40, 320] {
        let fine = dir.join(format!("cells{cells}.sdf"));
        std::fs::write(&fine, format!("render {{ mesh_cells: {cells} }}\n\nscene {{\n    mesh(\"bracket.stl\")\n}}\n")).unwrap();
        let f = fine.to_str().unwrap();
        let (cpu, gpu) =
            (sdfc(&["eval", f, "--points", points.to_str().unwrap()]), sdfc(&["eval", f, "--gpu", "--points", points.to_str().unwrap()]));
        assert_eq!((cpu.code, gpu.code), (0, 0), "{}{}", cpu.stderr, gpu.stderr);
        let gap = cpu
            .stdout
            .lines()
            .zip(gpu.stdout.lines())
            .map(|(a, b)| (a.parse::<f64>().unwrap(), b.parse::<f64>().unwrap()))
            .filter(|(a, _)| a.abs() < 0.05)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        gaps.push(gap);
    }
    assert!(gaps[1] < gaps[0] / 2.0, "the gaps at 40 and 320 cells: {gaps:?}");
    let stl = dir.join("shell.stl");
    let run = sdfc(&["mesh", s, "-o", stl.to_str().unwrap(), "--resolution", "48"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let run = sdfc(&["verify", stl.to_str().unwrap()]);
    assert_eq!(run.code, 0, "the shelled part's mesh is closed and manifold: {}{}", run.stdout, run.stderr);
    assert!(run.stdout.contains("ok  closed") && run.stdout.contains("ok  manifold"), "{}", run.stdout);
}
