//! Shared helpers of the workspace tests: running the `sdfc` binary, and the conformance folder.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// `../shared/conformance/`, beside the checkout: the suite is read from there, never copied.
pub fn conformance_dir() -> PathBuf {
    root().join("../shared/conformance")
}

/// Result of one run of `sdfc`.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

pub fn sdfc(args: &[&str]) -> Run {
    sdfc_with_stdin(args, None)
}

pub fn sdfc_with_stdin(args: &[&str], stdin: Option<&[u8]>) -> Run {
    sdfc_full(args, stdin, &[])
}

/// `sdfc` with extra environment variables.
pub fn sdfc_env(args: &[&str], env: &[(&str, &str)]) -> Run {
    sdfc_full(args, None, env)
}

fn sdfc_full(args: &[&str], stdin: Option<&[u8]>, env: &[(&str, &str)]) -> Run {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sdfc"));
    cmd.args(args).env("NO_COLOR", "1").env_remove("CLICOLOR_FORCE");
    cmd.envs(env.iter().copied());
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        // Mesa warns on stderr without it.
        let dir = std::env::temp_dir().join("sdfc-test-xdg");
        let _ = std::fs::create_dir_all(&dir);
        cmd.env("XDG_RUNTIME_DIR", dir);
    }
    cmd.stdin(if stdin.is_some() { Stdio::piped() } else { Stdio::null() });
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = cmd.spawn().expect("the sdfc binary runs");
    if let Some(input) = stdin {
        use std::io::Write;
        // sdfc may stop reading early (input over a limit): a broken pipe is its answer, not a
        // failure of the test.
        if let Err(e) = child.stdin.take().unwrap().write_all(input) {
            assert_eq!(e.kind(), std::io::ErrorKind::BrokenPipe, "writing sdfc's stdin: {e}");
        }
    }
    let Output { status, stdout, stderr } = child.wait_with_output().unwrap();
    Run { code: status.code().unwrap_or(-1), stdout: String::from_utf8_lossy(&stdout).into(), stderr: String::from_utf8_lossy(&stderr).into() }
}

/// A scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = root().join("target/test-scratch").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Loads a greyscale or RGB(A) PNG as a hit mask: `true` where grey ≥ 128 (and alpha ≥ 128).
pub fn load_mask(path: &Path) -> (u32, u32, Vec<bool>) {
    let img = image::open(path).unwrap_or_else(|e| panic!("cannot open {}: {e}", path.display())).to_luma_alpha8();
    let (w, h) = img.dimensions();
    (w, h, img.pixels().map(|p| p.0[0] >= 128 && p.0[1] >= 128).collect())
}

/// The conformance README's mask comparison: at most 1% of pixels differ, and every differing
/// pixel has both hit and miss pixels of the expected mask in its 3×3 neighbourhood.
pub fn compare_masks(expected: &Path, got: &Path) -> Result<usize, String> {
    let (w, h, want) = load_mask(expected);
    let (gw, gh, have) = load_mask(got);
    if (w, h) != (gw, gh) {
        return Err(format!("size {gw}x{gh}, expected {w}x{h}"));
    }
    let mut differing = 0;
    let mut interior = vec![];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let i = (y * w as i64 + x) as usize;
            if want[i] == have[i] {
                continue;
            }
            differing += 1;
            let (mut hit, mut miss) = (false, false);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx >= 0 && ny >= 0 && nx < w as i64 && ny < h as i64 {
                        if want[(ny * w as i64 + nx) as usize] {
                            hit = true;
                        } else {
                            miss = true;
                        }
                    }
                }
            }
            if !(hit && miss) && interior.len() < 5 {
                interior.push((x, y, want[i]));
            }
        }
    }
    if !interior.is_empty() {
        return Err(format!("{differing} pixels differ, some off the silhouettes (x, y, expected hit): {interior:?}"));
    }
    if differing * 100 > (w * h) as usize {
        return Err(format!("{differing} of {} pixels differ (more than 1%)", w * h));
    }
    Ok(differing)
}

/// Every scene in `examples/`, sorted.
pub fn example_scenes() -> Vec<PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "sdf"))
        .collect();
    v.sort();
    v
}
