//! CPU evaluation against the conformance suite's `.points` files, read from
//! the repository's `tests/conformance/`.

use sdfc_elaborate::{SourceLoader, elaborate};
use sdfc_eval::Evaluator;
use sdfc_ir::Grids;
use sdfc_syntax::FileId;
use std::path::{Path, PathBuf};

fn conformance_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/conformance")
}

/// Loads imports from disk relative to the importing file.
#[derive(Default)]
struct DiskLoader {
    paths: Vec<PathBuf>,
}

impl SourceLoader for DiskLoader {
    fn load(&mut self, from: FileId, path: &str) -> Result<(FileId, String), String> {
        let base = self.paths[from.0 as usize].parent().unwrap().to_path_buf();
        let full = base.join(path).canonicalize().map_err(|e| e.to_string())?;
        let text = std::fs::read_to_string(&full).map_err(|e| e.to_string())?;
        let id = match self.paths.iter().position(|p| *p == full) {
            Some(i) => i,
            None => {
                self.paths.push(full);
                self.paths.len() - 1
            }
        };
        Ok((FileId(id as u32), text))
    }
}

#[test]
fn cpu_eval_matches_every_points_file() {
    let mut failures = vec![];
    let mut scenes = 0;
    let mut checked = 0;
    let mut entries: Vec<_> = std::fs::read_dir(conformance_dir()).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for path in entries.iter().filter(|p| p.extension().is_some_and(|e| e == "sdf")) {
        scenes += 1;
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let src = std::fs::read_to_string(path).unwrap();
        let mut loader = DiskLoader { paths: vec![path.canonicalize().unwrap()] };
        let el = elaborate(FileId(0), &src, &mut loader);
        let errors: Vec<_> = el.diagnostics.iter().filter(|d| d.is_error()).collect();
        let Some(scene) = el.scene else {
            failures.push(format!("{name}: does not compile: {errors:#?}"));
            continue;
        };
        let ev = Evaluator::new(&scene);
        let points = std::fs::read_to_string(path.with_extension("points")).unwrap();
        let mut bad = 0;
        checked += points.lines().count() - 1;
        for line in points.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
            let f: Vec<&str> = line.split_whitespace().collect();
            let p = [f[1], f[2], f[3]].map(|s| s.parse::<f64>().unwrap());
            let want: f64 = f[4].parse().unwrap();
            let got = ev.distance(p);
            let ok = match f[0] {
                "exact" => (got - want).abs() <= 1e-4 * want.abs().max(1.0),
                _ => got != 0.0 && got.signum() == want,
            };
            if !ok {
                bad += 1;
                if bad <= 5 {
                    failures.push(format!("{name}: {} at {:?}: expected {want}, got {got}", f[0], p));
                }
            }
        }
        if bad > 5 {
            failures.push(format!("{name}: … {bad} points wrong in all"));
        }
    }
    assert!(scenes >= 15, "found only {scenes} conformance scenes");
    assert!(checked > 1000, "only {checked} points checked");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The tape (the per-frame flat program the CPU renderer, `eval` and the mesher run) agrees
/// with the tree evaluator within 1e-12 on every conformance scene at every `-O`, with culled
/// unions as unions and read through their grids, at the suite's points and around them.
#[test]
fn tape_matches_the_tree_evaluator_on_every_scene() {
    use sdfc_ir::opt::{OptLevel, optimize};
    let mut entries: Vec<_> = std::fs::read_dir(conformance_dir()).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    let mut checked = 0;
    for path in entries.iter().filter(|p| p.extension().is_some_and(|e| e == "sdf")) {
        let src = std::fs::read_to_string(path).unwrap();
        let mut loader = DiskLoader { paths: vec![path.canonicalize().unwrap()] };
        let scene = elaborate(FileId(0), &src, &mut loader).scene.unwrap();
        let text = std::fs::read_to_string(path.with_extension("points")).unwrap();
        let mut pts: Vec<[f64; 3]> = text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .map(|l| {
                let f: Vec<f64> = l.split_whitespace().skip(1).take(3).map(|s| s.parse().unwrap()).collect();
                [f[0], f[1], f[2]]
            })
            .collect();
        let shifted: Vec<[f64; 3]> = pts.iter().map(|p| [p[0] * 1.7 + 0.3, p[1] * 1.3 - 0.2, p[2] * 1.5 + 0.1]).collect();
        pts.extend(shifted);
        for level in [OptLevel::O0, OptLevel::O1, OptLevel::O2] {
            let s = optimize(&scene, level);
            for grids in [Grids::Off, Grids::Camera, Grids::Shadow] {
                let tape = sdfc_eval::Tape::new(&s, &sdfc_ir::SceneInfo::of(&s), 0.0, &s.default_params(), grids).unwrap();
                let mut scratch = tape.scratch();
                let mut got = vec![0.0; pts.len()];
                tape.eval(&mut scratch, &pts, &mut got);
                let ev = Evaluator { grids, ..Evaluator::new(&s) };
                for (p, g) in pts.iter().zip(&got) {
                    let want = ev.distance(*p);
                    assert!(
                        (g - want).abs() <= 1e-12 * want.abs().max(1.0) || (g.is_infinite() && want.is_infinite()),
                        "{} {level:?} grids {grids:?} at {p:?}: tape {g}, tree {want}",
                        path.display()
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 10_000, "only {checked} points");
}
