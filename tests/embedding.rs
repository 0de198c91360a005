//! Every example in every flavour and target: naga validates each (inside `sdfc compile`), and
//! SPIR-V also passes `spirv-val`, GLSL `glslangValidator` (Debian's spirv-tools and
//! glslang-tools, installed by `.ci/run`). Output is byte-for-byte deterministic.

mod support;
use std::path::Path;
use std::process::Command;
use support::*;

/// An external validator; in CI its absence is a failure, elsewhere the check says it is missing.
fn tool(name: &str) -> Option<&str> {
    let found = Command::new(name).arg("--version").output().is_ok();
    if !found {
        assert!(std::env::var_os("CI").is_none(), "{name} is missing: .ci/run installs it (apt-get install spirv-tools glslang-tools)");
        eprintln!("note: {name} not installed; its check is not run here");
        return None;
    }
    Some(name)
}

fn run_tool(cmd: &str, args: &[&str], what: &Path) {
    let out = Command::new(cmd).args(args).output().unwrap();
    assert!(out.status.success(), "{cmd} rejects {}:\n{}{}", what.display(), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
}

#[test]
fn every_flavour_and_target_validates() {
    let dir = scratch("embedding");
    let spirv_val = tool("spirv-val");
    let glslang = tool("glslangValidator");
    let combos: &[(&str, &str)] = &[
        ("library", "wgsl"),
        ("library", "msl"),
        ("library", "hlsl"),
        ("library", "spirv"),
        ("standalone", "wgsl"),
        ("standalone", "spirv"),
        ("standalone", "glsl"),
        ("standalone", "msl"),
        ("standalone", "hlsl"),
        ("compute", "wgsl"),
        ("compute", "spirv"),
        ("compute", "glsl"),
        ("compute", "msl"),
        ("compute", "hlsl"),
        ("naga-oil", "wgsl"),
        ("wesl", "wgsl"),
        ("shadertoy", "wgsl"),
    ];
    for ex in example_scenes() {
        let stem = ex.file_stem().unwrap().to_string_lossy().to_string();
        for (flavour, target) in combos {
            let out = dir.join(format!("{stem}.{flavour}.{target}"));
            let run = sdfc(&["compile", ex.to_str().unwrap(), "--emit", flavour, "--target", target, "-o", out.to_str().unwrap()]);
            assert_eq!(run.code, 0, "{stem} --emit {flavour} --target {target}: {}", run.stderr);
            match (*flavour, *target) {
                (_, "spirv") => {
                    if let Some(t) = spirv_val {
                        run_tool(t, &[out.to_str().unwrap()], &out);
                    }
                }
                (f, "glsl") => {
                    if let Some(t) = glslang {
                        let stage = if f == "compute" { "comp" } else { "frag" };
                        run_tool(t, &["-S", stage, out.to_str().unwrap()], &out);
                    }
                }
                ("shadertoy", _) => {
                    if let Some(t) = glslang {
                        // Shadertoy's own prelude and main around the pasted code.
                        let body = std::fs::read_to_string(&out).unwrap();
                        let full = format!(
                            "#version 300 es\nprecision highp float;\nprecision highp int;\nuniform vec3 iResolution;\nuniform float iTime;\nout vec4 st_out;\n{body}\nvoid main() {{ mainImage(st_out, gl_FragCoord.xy); }}\n"
                        );
                        let f = dir.join(format!("{stem}.shadertoy.frag"));
                        std::fs::write(&f, full).unwrap();
                        run_tool(t, &[f.to_str().unwrap()], &f);
                    }
                }
                ("naga-oil", _) => {
                    let text = std::fs::read_to_string(&out).unwrap();
                    assert!(text.contains("#define_import_path sdfc::scene"), "{stem}: no import path");
                }
                _ => {}
            }
        }
    }
}

#[test]
fn output_is_deterministic_and_prefixed() {
    let ex = root().join("examples/showcase.sdf");
    let a = sdfc(&["compile", ex.to_str().unwrap(), "--emit", "library", "--prefix", "scene2"]);
    let b = sdfc(&["compile", ex.to_str().unwrap(), "--emit", "library", "--prefix", "scene2"]);
    assert_eq!(a.code, 0, "{}", a.stderr);
    assert_eq!(a.stdout, b.stdout);
    assert!(a.stdout.contains("fn scene2_distance(") && a.stdout.contains("struct Scene2Inputs") && a.stdout.contains("SCENE2_ABI_VERSION"));
    assert!(!a.stdout.contains("sdfc_"), "an unprefixed symbol is left");
    // Two scenes with different prefixes live in one module.
    let c = sdfc(&["compile", root().join("examples/snowman.sdf").to_str().unwrap(), "--emit", "library"]);
    let strip = |s: &str| s.lines().filter(|l| !l.starts_with("//")).collect::<Vec<_>>().join("\n");
    sdfc_wgsl::validate(&format!("{}\n{}", strip(&a.stdout), strip(&c.stdout))).expect("two prefixed libraries in one module");
    let bad = sdfc(&["compile", ex.to_str().unwrap(), "--emit", "library", "--prefix", "Bad-Name"]);
    assert_eq!(bad.code, 2);
}

/// `examples/embed_wgpu.rs` renders the library output with its own entry point and camera; its
/// image matches `sdfc render` of the same scene and view.
#[test]
fn the_embedding_example_matches_sdfc_render() {
    let dir = scratch("embed-wgpu");
    let scene = root().join("examples/snowman.sdf");
    let lib = dir.join("snowman.wgsl");
    let run = sdfc(&["compile", scene.to_str().unwrap(), "--emit", "library", "-o", lib.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    // cargo builds examples with the tests; the binary sits beside the test binaries' folder.
    let exe = std::env::current_exe().unwrap().parent().unwrap().parent().unwrap().join("examples/embed_wgpu");
    if !exe.exists() {
        // `cargo test --test embedding` alone does not build examples; `cargo test` does.
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let st = Command::new(cargo).args(["build", "-p", "sdfc-cli", "--example", "embed_wgpu"]).status().unwrap();
        assert!(st.success(), "cannot build the embed_wgpu example");
    }
    let ours = dir.join("embedded.png");
    let out = Command::new(&exe)
        .args([lib.to_str().unwrap(), ours.to_str().unwrap(), "160", "90", "--camera", "2.2,2.2,5.2", "--target", "0,1.25,0", "--fov", "40"])
        .output()
        .unwrap_or_else(|e| panic!("{}: {e}", exe.display()));
    assert!(out.status.success(), "embed_wgpu failed: {}", String::from_utf8_lossy(&out.stderr));
    let reference = dir.join("reference.png");
    let run = sdfc(&["render", scene.to_str().unwrap(), "-o", reference.to_str().unwrap(), "--width", "160", "--height", "90", "--samples", "1", "--backend", "gpu"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let a = image::open(&ours).unwrap().to_rgb8();
    let b = image::open(&reference).unwrap().to_rgb8();
    let off = a.pixels().zip(b.pixels()).filter(|(x, y)| (0..3).any(|c| (x.0[c] as i32 - y.0[c] as i32).abs() > 8)).count();
    assert!(off * 100 <= (160 * 90), "{off} pixels differ by more than 8 levels");
}
