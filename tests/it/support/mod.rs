//! Shared helpers of the workspace tests: running the `sdfc` binary, and the conformance folder.

#![allow(dead_code)]

pub mod programs;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// `tests/conformance/`: the repository's copy of the conformance suite (checked against
/// `../shared/conformance/`, where contract additions first appear, when that folder exists).
pub fn conformance_dir() -> PathBuf {
    root().join("tests/conformance")
}

/// `../shared/`, beside the checkout, when it exists: the steering copy of the contract and the suite.
pub fn shared_dir() -> Option<PathBuf> {
    let dir = root().join("../shared");
    dir.is_dir().then_some(dir)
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

/// `sdfc` with stdin and extra environment variables.
pub fn sdfc_full(args: &[&str], stdin: Option<&[u8]>, env: &[(&str, &str)]) -> Run {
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
    Run {
        code: status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&stdout).into(),
        stderr: String::from_utf8_lossy(&stderr).into(),
    }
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

/// Imports resolved beside the importing file, as `sdfc` resolves them.
pub struct DirLoader {
    pub dirs: Vec<std::path::PathBuf>,
}

impl sdfc_elaborate::SourceLoader for DirLoader {
    fn load(&mut self, from: sdfc_syntax::FileId, path: &str) -> Result<(sdfc_syntax::FileId, String), String> {
        let file = self.dirs[from.0 as usize].join(path);
        let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        self.dirs.push(file.parent().unwrap().to_path_buf());
        Ok((sdfc_syntax::FileId(self.dirs.len() as u32 - 1), text))
    }

    fn load_mesh(&mut self, from: sdfc_syntax::FileId, path: &str) -> Result<std::sync::Arc<sdfc_ir::imported::ImportedMesh>, String> {
        let file = self.dirs[from.0 as usize].join(path);
        sdfc_mesh::read::imported_mesh(path, &std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?)
    }

    fn load_field(
        &mut self,
        from: sdfc_syntax::FileId,
        path: &str,
    ) -> Result<std::sync::Arc<sdfc_ir::imported::field::ImportedField>, String> {
        let file = self.dirs[from.0 as usize].join(path);
        let bytes = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        sdfc_3mf::read::level_set(&bytes, path).map(std::sync::Arc::new).map_err(|e| e.0)
    }
}

/// The scene of an example (or any file), its imports resolved beside it as `sdfc` resolves
/// them; a file that does not compile fails the test.
pub fn example_scene(file: &Path) -> sdfc_ir::Scene {
    let src = std::fs::read_to_string(file).unwrap();
    let mut loader = DirLoader { dirs: vec![file.parent().unwrap().to_path_buf()] };
    let el = sdfc_elaborate::elaborate(sdfc_syntax::FileId(0), &src, &mut loader);
    el.scene.unwrap_or_else(|| panic!("{} does not compile: {:?}", file.display(), el.diagnostics))
}

/// A PNG reader written for the tests, independent of the `image`/`png` crates that write the
/// files: 8- or 16-bit greyscale, not interlaced. Returns the size and the samples (16-bit ones
/// read big-endian, as the PNG specification stores them).
pub fn read_grey_png(bytes: &[u8]) -> (u32, u32, u8, Vec<u16>) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let (mut at, mut w, mut h, mut depth, mut idat) = (8, 0, 0, 0, vec![]);
    while at < bytes.len() {
        let len = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        let kind = &bytes[at + 4..at + 8];
        let data = &bytes[at + 8..at + 8 + len];
        match kind {
            b"IHDR" => {
                w = u32::from_be_bytes(data[0..4].try_into().unwrap());
                h = u32::from_be_bytes(data[4..8].try_into().unwrap());
                depth = data[8];
                assert_eq!(data[9], 0, "greyscale");
                assert_eq!(data[12], 0, "not interlaced");
            }
            b"IDAT" => idat.extend_from_slice(data),
            _ => {}
        }
        at += 12 + len;
    }
    let raw = miniz_oxide::inflate::decompress_to_vec_zlib(&idat).expect("zlib data");
    let bpp = (depth as usize).div_ceil(8);
    let stride = w as usize * bpp;
    let mut prev = vec![0u8; stride];
    let mut samples = vec![];
    for row in 0..h as usize {
        let line = &raw[row * (stride + 1)..(row + 1) * (stride + 1)];
        let mut cur = line[1..].to_vec();
        for i in 0..stride {
            let a = if i >= bpp { cur[i - bpp] as i32 } else { 0 };
            let b = prev[i] as i32;
            let c = if i >= bpp { prev[i - bpp] as i32 } else { 0 };
            let pred = match line[0] {
                0 => 0,
                1 => a,
                2 => b,
                3 => (a + b) / 2,
                4 => {
                    let p = a + b - c;
                    let (pa, pb, pc) = ((p - a).abs(), (p - b).abs(), (p - c).abs());
                    if pa <= pb && pa <= pc {
                        a
                    } else if pb <= pc {
                        b
                    } else {
                        c
                    }
                }
                f => panic!("filter type {f}"),
            };
            cur[i] = (cur[i] as i32 + pred) as u8;
        }
        for px in cur.chunks(bpp) {
            samples.push(if bpp == 2 { u16::from_be_bytes([px[0], px[1]]) } else { px[0] as u16 });
        }
        prev = cur;
    }
    (w, h, depth, samples)
}

/// `sdfc preview SCENE --port 0`, started for a test: its port and token read from the URL it
/// prints, and the process stopped (by its PID) when this is dropped.
pub struct PreviewServer {
    child: std::process::Child,
    pub port: u16,
    pub token: String,
}

impl Drop for PreviewServer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn preview_server(scene: &Path) -> PreviewServer {
    preview_server_in(None, scene, Stdio::null())
}

/// [`preview_server`] started in the directory `cwd` (so that `scene` may be relative), its
/// stderr going to `stderr`.
pub fn preview_server_in(cwd: Option<&Path>, scene: &Path, stderr: Stdio) -> PreviewServer {
    use std::io::BufRead;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sdfc"));
    if let Some(dir) = cwd {
        cmd.current_dir(dir);
    }
    let mut child = cmd
        .args(["preview", scene.to_str().unwrap(), "--port", "0"])
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(stderr)
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let url = line.split_whitespace().last().unwrap_or_else(|| panic!("no URL in {line:?}")).to_string();
    let rest = url.strip_prefix("http://127.0.0.1:").unwrap_or_else(|| panic!("not a loopback URL: {url}"));
    let (port, token) = rest.split_once("/?token=").unwrap();
    PreviewServer { child, port: port.parse().unwrap(), token: token.to_string() }
}
