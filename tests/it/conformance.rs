//! The conformance suite in `tests/conformance/`, scene by scene, through the `sdfc` binary:
//! `eval --points` against `.points` (CPU tolerance), and `render --aov mask` against `.mask.png`
//! (on the GPU adapter in use: lavapipe in CI). A failure names the scene, the point and both values.

use crate::support::*;

/// Every scene, as its path without the extension: the suite's, and `next/`'s (contract additions
/// that sdfc implements: §5b profiles).
fn scenes() -> Vec<String> {
    let mut names = vec![];
    for dir in [conformance_dir(), conformance_dir().join("next")] {
        let mut here: Vec<String> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{} beside the checkout: {e}", dir.display()))
            .filter_map(|e| {
                let p = e.unwrap().path();
                (p.extension()? == "sdf")
                    .then(|| p.with_extension("").strip_prefix(conformance_dir()).unwrap().to_string_lossy().into_owned())
            })
            .collect();
        here.sort();
        names.extend(here);
    }
    assert!(names.len() >= 16, "expected the 15 conformance scenes and next/16_profiles, found {}", names.len());
    assert!(names.iter().any(|n| n == "next/16_profiles"), "next/16_profiles is read");
    names
}

/// Checks `sdfc eval` (CPU, or `--gpu` with the GPU tolerance) on one scene; returns the failures.
fn check_points(name: &str, dir: &std::path::Path, gpu: bool, level: &str) -> Vec<String> {
    let scene = conformance_dir().join(format!("{name}.sdf"));
    let text = std::fs::read_to_string(conformance_dir().join(format!("{name}.points"))).unwrap();
    let rows: Vec<Vec<&str>> =
        text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()).map(|l| l.split_whitespace().collect()).collect();
    let pts: String = rows.iter().map(|r| format!("{} {} {}\n", r[1], r[2], r[3])).collect();
    let pts_file = dir.join(format!("{}.xyz", name.replace('/', "_")));
    std::fs::write(&pts_file, pts).unwrap();
    let mut args = vec![level, "eval", scene.to_str().unwrap(), "--points", pts_file.to_str().unwrap()];
    if gpu {
        args.push("--gpu");
    }
    let run = sdfc(&args);
    let tol = if gpu { 2e-3 } else { 1e-4 };
    if run.code != 0 {
        return vec![format!("{name}: eval exited {}: {}", run.code, run.stderr)];
    }
    let got: Vec<f64> = run.stdout.lines().map(|l| l.parse().unwrap()).collect();
    if got.len() != rows.len() {
        return vec![format!("{name}: {} values for {} points", got.len(), rows.len())];
    }
    let mut failures = vec![];
    for (r, g) in rows.iter().zip(&got) {
        let want: f64 = r[4].parse().unwrap();
        let ok = match r[0] {
            "exact" => (g - want).abs() <= tol * want.abs().max(1.0),
            "sign" => *g != 0.0 && g.signum() == want,
            k => panic!("unknown point kind {k}"),
        };
        if !ok && failures.len() < 10 {
            failures.push(format!(
                "{name} {level}: {} point ({}, {}, {}) on the {}: expected {want}, got {g}",
                r[0],
                r[1],
                r[2],
                r[3],
                if gpu { "GPU" } else { "CPU" }
            ));
        }
    }
    failures
}

#[test]
fn cpu_eval_matches_points() {
    let dir = scratch("conformance-points");
    // The suite passes at every optimization level.
    let mut failures = vec![];
    for level in ["-O0", "-O1", "-O2"] {
        failures.extend(scenes().iter().flat_map(|s| check_points(s, &dir, false, level)));
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn gpu_eval_matches_points() {
    let dir = scratch("conformance-points-gpu");
    let failures: Vec<String> = scenes().iter().flat_map(|s| check_points(s, &dir, true, "-O2")).collect();
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn gpu_masks_match() {
    let dir = scratch("conformance-masks");
    let mut failures = vec![];
    for (level, name) in ["-O0", "-O2"].iter().flat_map(|l| scenes().into_iter().map(move |n| (*l, n))) {
        let scene = conformance_dir().join(format!("{name}.sdf"));
        let out = dir.join(format!("{}{level}.mask.png", name.replace('/', "_")));
        let run = sdfc(&[level, "render", scene.to_str().unwrap(), "--aov", "mask", "-o", out.to_str().unwrap(), "--backend", "gpu"]);
        if run.code != 0 {
            failures.push(format!("{name}: render exited {}: {}", run.code, run.stderr));
            continue;
        }
        if let Err(e) = compare_masks(&conformance_dir().join(format!("{name}.mask.png")), &out) {
            failures.push(format!("{name} {level}: mask: {e}"));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// The comparison itself must be able to fail: two different scenes' masks do not match.
#[test]
fn mask_comparison_rejects_a_different_scene() {
    let a = conformance_dir().join("03_csg_hard.mask.png");
    let b = conformance_dir().join("06_rotation.mask.png");
    assert!(compare_masks(&a, &b).is_err());
    assert_eq!(compare_masks(&a, &a), Ok(0));
}

/// A file of `../shared/` as the repository keeps it: the contract and the suite's README name
/// each other by paths that are relative to where they live, which differ in the repository.
fn localize(text: &str) -> String {
    text.replace("../shared/conformance/", "../tests/conformance/").replace("`../spec/language.md`", "`../../spec/language.md`")
}

/// Every file under `shared` differs from its copy under `copy` (after [`localize`] for text), or
/// is missing there; the differences, one per line.
fn compare_copies(shared: &std::path::Path, copy: &std::path::Path) -> Vec<String> {
    let mut out = vec![];
    let mut entries: Vec<_> = std::fs::read_dir(shared).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for from in entries {
        let to = copy.join(from.file_name().unwrap());
        if from.is_dir() {
            out.extend(compare_copies(&from, &to));
            continue;
        }
        let Ok(have) = std::fs::read(&to) else {
            out.push(format!("{} is not copied to {}", from.display(), to.display()));
            continue;
        };
        let want = std::fs::read(&from).unwrap();
        let want = match String::from_utf8(want) {
            Ok(text) => localize(&text).into_bytes(),
            Err(e) => e.into_bytes(),
        };
        if have != want {
            out.push(format!("{} differs from {}", to.display(), from.display()));
        }
    }
    out
}

/// The repository's contract (`spec/`) and suite (`tests/conformance/`) are the steering copies
/// in `../shared/` when that folder is beside the checkout (new contract additions appear there
/// first); without it, the repository's own copies are the suite.
#[test]
fn the_contract_and_the_suite_are_the_shared_ones() {
    let Some(shared) = shared_dir() else {
        // A clone on its own: nothing to compare with, and the suite above ran on the copies.
        assert!(conformance_dir().join("README.md").exists() && root().join("spec/language.md").exists());
        return;
    };
    let mut diffs = compare_copies(&shared.join("conformance"), &conformance_dir());
    diffs.extend(compare_copies(&shared.join("spec"), &root().join("spec")));
    assert!(diffs.is_empty(), "copy ../shared/ into the repository again:\n{}", diffs.join("\n"));
    // The comparison can fail: a changed copy is found.
    let tmp = scratch("conformance-copies");
    std::fs::copy(shared.join("spec/language.md"), tmp.join("language.md")).unwrap();
    std::fs::write(tmp.join("language.md"), "changed").unwrap();
    assert_eq!(compare_copies(&shared.join("spec"), &tmp).len(), 1);
}
