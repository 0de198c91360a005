//! Every example in every flavour and target: naga validates each (inside `sdfc compile`), and
//! SPIR-V also passes `spirv-val`, GLSL `glslangValidator` (Debian's spirv-tools and
//! glslang-tools, installed by `.ci/run`). Output is byte-for-byte deterministic.

mod support;
use std::path::Path;
use std::process::Command;
use support::*;

fn examples() -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "sdf"))
        .collect();
    v.sort();
    v
}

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
    for ex in examples() {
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
