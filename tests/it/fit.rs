//! `sdfc fit` recovers known dimensions from targets made without sdfc
//! (`tests/oracles/fit_targets.py`: points on exact surfaces, trimesh's and manifold3d's
//! meshes): from a start 20% off, within 1e-3 relative from clean points and meshes, within
//! 1e-2 from points with 1% noise and 5% outliers. And a fit's bad inputs get a diagnostic.

use crate::support::*;
use std::path::{Path, PathBuf};

/// Points per target.
const POINTS: usize = 100_000;

/// Each target's scene: its params as the text of a `param` item (at `start`) and its body.
fn scene(name: &str, start: &[(&str, f64)]) -> String {
    let params: String = start.iter().map(|(n, v)| format!("param {n} = {v} in 0.05..3\n")).collect();
    let body = match name {
        "capsule" => "capsule(radius, height)".to_string(),
        "torus" => "torus(major, minor)".to_string(),
        "holed_box" => "difference {\n        box([width, 0.6, 1])\n        cylinder(hole, 2)\n    }".to_string(),
        _ => unreachable!(),
    };
    format!("{params}scene {{\n    {body}\n}}\n")
}

fn targets() -> (PathBuf, serde_json::Value) {
    let dir = scratch("fit_targets");
    let run = std::process::Command::new("python3")
        .arg(root().join("tests/oracles/fit_targets.py"))
        .arg(&dir)
        .args(["--points", &POINTS.to_string()])
        .output()
        .expect("python3 runs");
    assert!(run.status.success(), "the targets: {}", String::from_utf8_lossy(&run.stderr));
    let truth = serde_json::from_str(&std::fs::read_to_string(dir.join("targets.json")).unwrap()).unwrap();
    (dir, truth)
}

/// Fits `name`'s scene, started 20% off (up for the first param, down for the second), to
/// `target` (`--points` or `--mesh` and the file) and returns the fitted values by name.
fn fit(dir: &Path, name: &str, truth: &serde_json::Value, target: [&str; 2], tag: &str) -> Vec<(String, f64, f64)> {
    let dims: Vec<(String, f64)> = truth[name].as_object().unwrap().iter().map(|(k, v)| (k.clone(), v.as_f64().unwrap())).collect();
    let start: Vec<(&str, f64)> =
        dims.iter().enumerate().map(|(i, (n, v))| (n.as_str(), if i % 2 == 0 { v * 1.2 } else { v * 0.8 })).collect();
    let path = dir.join(format!("{name}_{tag}.sdf"));
    std::fs::write(&path, scene(name, &start)).unwrap();
    let json = dir.join(format!("{name}_{tag}.json"));
    let run = sdfc(&["fit", path.to_str().unwrap(), target[0], target[1], "--json", json.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{name} {tag}: {}", run.stderr);
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["converged"], true, "{name} {tag}: {}", run.stderr);
    // The values printed as `--set` lines are the JSON's (to serde_json's reading of the
    // last digit).
    for (n, _) in &dims {
        let json = report["params"][n].as_f64().unwrap();
        let printed = run.stdout.lines().find_map(|l| l.strip_prefix(&format!("--set {n}="))).and_then(|v| v.parse::<f64>().ok());
        assert!(printed.is_some_and(|v| (v - json).abs() <= 1e-14 * json.abs()), "{name} {tag}: no `--set {n}={json}` in\n{}", run.stdout);
    }
    dims.iter().map(|(n, v)| (n.clone(), *v, report["params"][n].as_f64().unwrap())).collect()
}

#[test]
fn fits_recover_known_dimensions() {
    let (dir, truth) = targets();
    let mut worst = vec![];
    for name in ["capsule", "torus", "holed_box"] {
        let cases = [
            (["--points", &format!("{name}.xyz")], "points", 1e-3),
            (["--mesh", &format!("{name}.stl")], "mesh", 1e-3),
            (["--points", &format!("{name}_noisy.xyz")], "noisy", 1e-2),
        ];
        for (target, tag, tolerance) in cases {
            let file = dir.join(target[1]);
            for (param, want, got) in fit(&dir, name, &truth, [target[0], file.to_str().unwrap()], tag) {
                let error = (got - want).abs() / want;
                assert!(error <= tolerance, "{name} from {tag}: {param} = {got}, the truth {want} (relative error {error:.2e})");
                worst.push(format!("{name} {tag} {param}: {error:.1e}"));
            }
        }
    }
    eprintln!("relative errors:\n{}", worst.join("\n"));
}

/// From a silhouette `sdfc render --aov mask` drew at the true dimensions, a fit started 20%
/// off recovers them within 1e-3 relative: a capsule seen from the side and a torus from above
/// through orthographic cameras, and a box with a hole through a perspective one, turned so that
/// no edge runs along the pixels' rows.
#[test]
fn fits_recover_known_dimensions_from_a_silhouette() {
    let dir = scratch("fit_silhouette");
    let cases = [
        (
            "capsule",
            "capsule(radius, height)",
            "position: [0, 0, 4], target: [0, 0, 0], up: [0.3, 1, 0], orthographic: 2.4",
            [("radius", 0.4), ("height", 1.0)],
        ),
        (
            "torus",
            "torus(major, minor)",
            "position: [0, 4.5, 0], target: [0, 0, 0], up: [0.35, 0, -1], orthographic: 2.8",
            [("major", 0.9), ("minor", 0.28)],
        ),
        (
            "holed_box",
            "difference {\n        box([width, 0.6, 1])\n        cylinder(hole, 2)\n    }",
            "position: [0, 4, 0], target: [0, 0, 0], up: [0.35, 0, -1], fov: 45",
            [("width", 1.4), ("hole", 0.3)],
        ),
    ];
    let mut errors = vec![];
    for (name, body, camera, truth) in cases {
        let params: String = truth
            .iter()
            .enumerate()
            .map(|(i, (n, v))| format!("param {n} = {} in 0.05..3\n", if i == 0 { v * 1.2 } else { v * 0.8 }))
            .collect();
        let path = dir.join(format!("{name}.sdf"));
        std::fs::write(&path, format!("{params}render {{ width: 320, height: 240 }}\ncamera {{ {camera} }}\nscene {{\n    {body}\n}}\n"))
            .unwrap();
        let mask = dir.join(format!("{name}_mask.png"));
        let mut render = vec!["render", path.to_str().unwrap(), "--aov", "mask", "--backend", "cpu", "-o", mask.to_str().unwrap()];
        let sets: Vec<String> = truth.iter().map(|(n, v)| format!("{n}={v}")).collect();
        for s in &sets {
            render.extend(["--set", s.as_str()]);
        }
        let run = sdfc(&render);
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let json = dir.join(format!("{name}.json"));
        let run = sdfc(&["fit", path.to_str().unwrap(), "--mask", mask.to_str().unwrap(), "--json", json.to_str().unwrap()]);
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(report["converged"], true, "{name}: {}", run.stderr);
        for (param, want) in truth {
            let got = report["params"][param].as_f64().unwrap();
            let error = (got - want).abs() / want;
            assert!(error <= 1e-3, "{name} from its silhouette: {param} = {got}, the truth {want} (relative error {error:.2e})");
            errors.push(format!("{name} {param}: {error:.1e}"));
        }
    }
    eprintln!("relative errors:\n{}", errors.join("\n"));
}

/// From a depth image `sdfc render --aov depth` drew at the true values (16-bit, over a
/// `max_distance` of 10), a fit started 20% off recovers a ball's radius and place within 1e-3
/// relative: the renderer's hit lies within its `epsilon` of the surface, which bounds what a
/// depth image can tell.
#[test]
fn fits_recover_known_dimensions_from_a_depth_image() {
    let dir = scratch("fit_depth");
    let path = dir.join("ball.sdf");
    std::fs::write(
        &path,
        "param r = 0.6 in 0.05..3\nparam x = 0.16 in -1..1\nrender { width: 160, height: 120, max_distance: 10 }\ncamera { position: [0.5, 1, 4], target: [0, 0, 0], fov: 45 }\nscene {\n    sphere(r).translate([x, 0, 0])\n}\n",
    )
    .unwrap();
    let depth = dir.join("depth.png");
    let run = sdfc(&[
        "render",
        path.to_str().unwrap(),
        "--aov",
        "depth",
        "--backend",
        "cpu",
        "--set",
        "r=0.5",
        "--set",
        "x=0.2",
        "-o",
        depth.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let json = dir.join("fit.json");
    let run = sdfc(&["fit", path.to_str().unwrap(), "--depth", depth.to_str().unwrap(), "--json", json.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["converged"], true, "{}", run.stderr);
    for (param, want) in [("r", 0.5), ("x", 0.2)] {
        let got = report["params"][param].as_f64().unwrap();
        let error = (got - want).abs() / want;
        assert!(error <= 1e-3, "from the depth image: {param} = {got}, the truth {want} (relative error {error:.2e})");
    }
    // A mask is not a depth image, and one that sees nothing has nothing to fit to.
    let mask = dir.join("mask.png");
    let run = sdfc(&["render", path.to_str().unwrap(), "--aov", "mask", "--backend", "cpu", "-o", mask.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let run = sdfc(&["fit", path.to_str().unwrap(), "--depth", mask.to_str().unwrap()]);
    assert!(run.code == 1 && run.stderr.contains("is not a 16-bit grey PNG"), "{}", run.stderr);
    let empty = dir.join("empty.png");
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_pixel(160, 120, image::Luma([u16::MAX])).save(&empty).unwrap();
    let run = sdfc(&["fit", path.to_str().unwrap(), "--depth", empty.to_str().unwrap()]);
    assert!(run.code == 1 && run.stderr.contains("sees nothing"), "{}", run.stderr);
}

/// `--write` makes the fitted values the params' defaults, the rest of the file (its comments)
/// as it was, formatted; `--plot` and `--picture` draw the loss and the fit.
#[test]
fn a_fit_writes_its_values_into_the_scene() {
    let dir = scratch("fit_write");
    let points = dir.join("sphere.xyz");
    // Points on a sphere of radius 0.7 about (0.2, 0, 0).
    let text: Vec<String> = (0..500)
        .map(|k| {
            let (t, u) = (k as f64 * 2.399_963, (k as f64 + 0.5) / 500.0 * 2.0 - 1.0);
            let s = (1.0 - u * u).sqrt();
            format!("{} {} {}", 0.2 + 0.7 * s * t.cos(), 0.7 * u, 0.7 * s * t.sin())
        })
        .collect();
    std::fs::write(&points, text.join("\n")).unwrap();
    let scene = dir.join("ball.sdf");
    std::fs::write(&scene, "// The ball's size, from a scan.\nparam r = 0.5 in 0.1..2 // radius\nparam x = 0 in -1..1\nscene {\n    sphere(r).translate([x, 0, 0])\n}\n")
        .unwrap();
    let (plot, picture) = (dir.join("loss.svg"), dir.join("fit.png"));
    let run = sdfc(&[
        "fit",
        scene.to_str().unwrap(),
        "--points",
        points.to_str().unwrap(),
        "--loss",
        "squared",
        "--write",
        "--plot",
        plot.to_str().unwrap(),
        "--picture",
        picture.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    // The plot is an SVG with its legend; the picture the start and the fit side by side, which
    // differ (the ball grew).
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("mean squared residual") && svg.contains("</svg>"), "{svg}");
    let image = image::open(&picture).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), (960, 480));
    let differ =
        (0..480).flat_map(|y| (0..480).map(move |x| (x, y))).filter(|&(x, y)| image.get_pixel(x, y) != image.get_pixel(x + 480, y)).count();
    assert!(differ > 1000, "the start and the fit look alike: {differ} pixels differ");
    let written = std::fs::read_to_string(&scene).unwrap();
    assert!(written.starts_with("// The ball's size, from a scan.\nparam r = 0.7"), "{written}");
    assert!(written.contains("// radius") && written.contains("param x = 0.2"), "{written}");
    let check = sdfc(&["fmt", "--check", scene.to_str().unwrap()]);
    assert_eq!(check.code, 0, "the written scene is formatted: {}", check.stderr);
}

/// `sdfc eval --gradient` prints the distance and its partials: for a ball of radius `r` at
/// `(x, 0, 0)`, the unit direction from the centre, −1 in `r` and minus that direction's x in `x`.
#[test]
fn eval_prints_the_exact_partials() {
    let scene = "param r = 0.5 in 0.1..2\nparam x = 0.25 in -1..1\nscene {\n    sphere(r).translate([x, 0, 0])\n}\n";
    let run = sdfc_with_stdin(&["eval", "-", "--gradient", "--at", "1.25,0,0", "--at", "0.25,0,-2"], Some(scene.as_bytes()));
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_eq!(run.stdout, "0.5 1 0 0 -1 -1\n1.5 0 0 -1 -1 0\n");
    let run = sdfc_with_stdin(&["eval", "-", "--gradient", "--gpu", "--at", "1,0,0"], Some(scene.as_bytes()));
    assert_eq!(run.code, 2, "--gradient is on the CPU: {}", run.stderr);
}

/// Bad targets and scenes without params are refused with a message that says why, and
/// `--write` leaves the file as it was.
#[test]
fn fits_refuse_bad_input() {
    let dir = scratch("fit_bad");
    let scene = dir.join("s.sdf");
    let original = "param r = 0.5 in 0.1..2\nscene {\n    sphere(r)\n}\n";
    std::fs::write(&scene, original).unwrap();
    let no_params = dir.join("fixed.sdf");
    std::fs::write(&no_params, "scene {\n    sphere(0.5)\n}\n").unwrap();
    let nan = dir.join("nan.xyz");
    std::fs::write(&nan, "0.5 0 0\nnan 0 0\n").unwrap();
    let empty = dir.join("empty.xyz");
    std::fs::write(&empty, "# nothing\n").unwrap();
    // A mask of the scene's size that is all black, and one of another size.
    let black = dir.join("black.png");
    image::GrayImage::new(640, 360).save(&black).unwrap();
    let small = dir.join("small.png");
    image::GrayImage::from_pixel(8, 6, image::Luma([255])).save(&small).unwrap();
    let bad_mesh = dir.join("bad.stl");
    std::fs::write(&bad_mesh, b"solid x\nfacet oops\n").unwrap();
    let s = scene.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![no_params.to_str().unwrap(), "--points", nan.to_str().unwrap()], "has no params to fit"),
        (vec![s, "--points", nan.to_str().unwrap(), "--write"], "nan.xyz:2: `nan` is not a finite number"),
        (vec![s, "--points", empty.to_str().unwrap()], "the target has no points"),
        (vec![s, "--mesh", bad_mesh.to_str().unwrap()], "cannot read"),
        (vec![s], "fit needs one target"),
        (vec![s, "--mask", black.to_str().unwrap()], "is all black"),
        (vec![s, "--mask", small.to_str().unwrap()], "is 8×6 pixels but the scene's camera renders 640×360"),
        (vec![s, "--mask", bad_mesh.to_str().unwrap()], "cannot read"),
        (vec![s, "--points", empty.to_str().unwrap(), "--param", "radius"], "unknown param `radius`"),
        (vec![s, "--points", empty.to_str().unwrap(), "--set", "r=1"], "nothing is left to fit"),
        (vec![s, "--points", empty.to_str().unwrap(), "--loss", "l1"], "not a loss"),
    ];
    let run = sdfc_with_stdin(&["fit", "-", "--points", nan.to_str().unwrap(), "--write"], Some(original.as_bytes()));
    assert!(run.code == 2 && run.stderr.contains("give the scene as a file"), "{}", run.stderr);
    for (args, want) in cases {
        let mut all = vec!["fit"];
        all.extend(&args);
        let run = sdfc(&all);
        assert_ne!(run.code, 0, "{args:?} succeeded");
        assert!(run.stderr.contains(want), "{args:?}: expected `{want}` in:\n{}", run.stderr);
        assert!(!run.stderr.contains("panicked"), "{args:?}: {}", run.stderr);
    }
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), original, "a failed fit leaves the scene file alone");
}
