//! Every scene in `examples/` compiles to naga-valid WGSL and renders; a few are compared with
//! small golden images (per-channel tolerance, not byte equality).

use crate::support::*;

fn examples() -> Vec<std::path::PathBuf> {
    let v = example_scenes();
    assert!(v.len() >= 8, "examples/ has only {} scenes", v.len());
    v
}

#[test]
fn every_example_compiles_to_valid_wgsl() {
    let dir = scratch("examples-compile");
    for ex in examples() {
        let mut run = sdfc(&["compile", ex.to_str().unwrap()]);
        // A scene that imports a mesh reads its grid from the buffer, which the plain compute
        // flavour does not bind: refused, and compiled with the binding.
        if run.code != 0 && run.stderr.contains("`sdfc_cull` buffer") {
            let out = dir.join(ex.file_name().unwrap()).with_extension("wgsl");
            run = sdfc(&["compile", ex.to_str().unwrap(), "--cull-binding", "0:2", "-o", out.to_str().unwrap()]);
            run.stdout = std::fs::read_to_string(&out).unwrap_or_default();
        }
        assert_eq!(run.code, 0, "{}: {}", ex.display(), run.stderr);
        assert!(run.stderr.is_empty(), "{} has warnings:\n{}", ex.display(), run.stderr);
        sdfc_wgsl::validate(&run.stdout).unwrap_or_else(|e| panic!("{}: {e}", ex.display()));
    }
}

#[test]
fn every_example_renders() {
    let dir = scratch("examples-render");
    for ex in examples() {
        let out = dir.join(ex.file_name().unwrap()).with_extension("png");
        let run = sdfc(&[
            "render",
            ex.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "96",
            "--height",
            "54",
            "--samples",
            "1",
            "--backend",
            "gpu",
        ]);
        assert_eq!(run.code, 0, "{}: {}", ex.display(), run.stderr);
        let img = image::open(&out).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (96, 54));
        // Not a flat image: something was shaded.
        let first = img.get_pixel(0, 0);
        assert!(img.pixels().any(|p| p != first), "{} renders a flat image", ex.display());
        // And something was hit (a sky gradient alone is not flat).
        let mask = dir.join(ex.file_name().unwrap()).with_extension("mask.png");
        let run = sdfc(&[
            "render",
            ex.to_str().unwrap(),
            "-o",
            mask.to_str().unwrap(),
            "--width",
            "96",
            "--height",
            "54",
            "--samples",
            "1",
            "--aov",
            "mask",
            "--backend",
            "gpu",
        ]);
        assert_eq!(run.code, 0, "{}: {}", ex.display(), run.stderr);
        let (_, _, hits) = load_mask(&mask);
        assert!(hits.iter().any(|&h| h), "{}: no pixel hits a surface", ex.display());
    }
}

/// Golden images in `tests/golden/`, rendered at 160×90, 1 sample. Each was looked at when it was
/// made (`SDFC_BLESS=1 cargo test --test it examples::golden` rewrites them).
#[test]
fn golden_images_match() {
    let dir = scratch("golden");
    let bless = std::env::var_os("SDFC_BLESS").is_some();
    let mut failures = vec![];
    for name in ["showcase", "csg_blends", "fractals", "snowman", "fog_valley", "light_shafts"] {
        let ex = root().join("examples").join(format!("{name}.sdf"));
        let out = dir.join(format!("{name}.png"));
        let run = sdfc(&[
            "render",
            ex.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "160",
            "--height",
            "90",
            "--samples",
            "1",
            "--backend",
            "gpu",
        ]);
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let golden = root().join("tests/golden").join(format!("{name}.png"));
        if bless {
            std::fs::create_dir_all(golden.parent().unwrap()).unwrap();
            std::fs::copy(&out, &golden).unwrap();
            continue;
        }
        let want = image::open(&golden).unwrap_or_else(|e| panic!("{}: {e}", golden.display())).to_rgb8();
        let got = image::open(&out).unwrap().to_rgb8();
        assert_eq!(want.dimensions(), got.dimensions());
        // A pixel is off when a channel differs by more than 24 levels; allow 1% such pixels
        // (silhouettes move with float noise between adapters), and a small mean difference.
        let mut off = 0;
        let mut total = 0u64;
        for (a, b) in want.pixels().zip(got.pixels()) {
            let d = (0..3).map(|c| (a.0[c] as i32 - b.0[c] as i32).unsigned_abs()).max().unwrap();
            total += d as u64;
            if d > 24 {
                off += 1;
            }
        }
        let n = (want.width() * want.height()) as u64;
        let mean = total as f64 / n as f64;
        if off as u64 * 100 > n || mean > 3.0 {
            failures.push(format!("{name}: {off} pixels off, mean difference {mean:.2} levels"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The CPU backend (f64, the oracle) and the GPU tracer render the same images, within a
/// per-channel tolerance that catches a wrong shader but not float noise.
#[test]
fn cpu_and_gpu_images_agree() {
    let dir = scratch("cpu-vs-gpu");
    for ex in examples() {
        let name = ex.file_stem().unwrap().to_string_lossy().into_owned();
        let mut imgs = vec![];
        for backend in ["cpu", "gpu"] {
            let out = dir.join(format!("{name}.{backend}.png"));
            let run = sdfc(&[
                "render",
                ex.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--width",
                "96",
                "--height",
                "54",
                "--samples",
                "1",
                "--backend",
                backend,
            ]);
            assert_eq!(run.code, 0, "{name} on {backend}: {}", run.stderr);
            imgs.push(image::open(&out).unwrap().to_rgb8());
        }
        let off =
            imgs[0].pixels().zip(imgs[1].pixels()).filter(|(a, b)| (0..3).any(|c| (a.0[c] as i32 - b.0[c] as i32).abs() > 16)).count();
        assert!(off * 50 <= 96 * 54, "{name}: {off} pixels differ by more than 16 levels between CPU and GPU");
    }
}

/// With no Vulkan driver at all (the loader pointed at no ICD), the README's example renders on
/// the CPU backend with one warning, and the picture is the golden one the GPU made.
#[test]
fn renders_the_showcase_without_a_vulkan_driver() {
    let dir = scratch("no-driver");
    let out = dir.join("showcase.png");
    let ex = root().join("examples/showcase.sdf");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_sdfc"))
        .args(["render", ex.to_str().unwrap(), "-o", out.to_str().unwrap(), "--width", "160", "--height", "90", "--samples", "1"])
        .env("VK_ICD_FILENAMES", "/nonexistent.json")
        .env("VK_DRIVER_FILES", "/nonexistent.json")
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert_eq!(
        stderr.lines().collect::<Vec<_>>(),
        ["warning: no GPU adapter found; rendering on the CPU (install mesa-vulkan-drivers for lavapipe, or pass --backend cpu)"]
    );
    let want = image::open(root().join("tests/golden/showcase.png")).unwrap().to_rgb8();
    let got = image::open(&out).unwrap().to_rgb8();
    let off = want.pixels().zip(got.pixels()).filter(|(a, b)| (0..3).any(|c| (a.0[c] as i32 - b.0[c] as i32).abs() > 24)).count();
    assert!(off * 100 <= 160 * 90, "{off} pixels differ from the golden image");
}
