//! Every example in every flavour and target: naga validates each (inside `sdfc compile`), and
//! SPIR-V also passes `spirv-val`, GLSL `glslangValidator` (Debian's spirv-tools and
//! glslang-tools, installed by `.ci/run`). Output is byte-for-byte deterministic.

use crate::support::*;
use std::path::Path;
use std::process::Command;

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
    assert!(
        out.status.success(),
        "{cmd} rejects {}:\n{}{}",
        what.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every `--emit` flavour with every `--target` it can be translated to.
const FLAVOURS_AND_TARGETS: &[(&str, &str)] = &[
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

#[test]
fn every_flavour_and_target_validates() {
    let dir = scratch("embedding");
    let spirv_val = tool("spirv-val");
    let glslang = tool("glslangValidator");
    let combos = FLAVOURS_AND_TARGETS;
    for ex in example_scenes() {
        let stem = ex.file_stem().unwrap().to_string_lossy().to_string();
        for (flavour, target) in combos {
            let out = dir.join(format!("{stem}.{flavour}.{target}"));
            let mut run = sdfc(&["compile", ex.to_str().unwrap(), "--emit", flavour, "--target", target, "-o", out.to_str().unwrap()]);
            // A scene that imports a mesh needs the buffer its grid is in: refused without
            // `--cull-binding`, with it where the flavour takes one, and by Shadertoy always.
            if run.code != 0 && run.stderr.contains("`sdfc_cull` buffer") {
                assert!(!out.exists(), "{stem} --emit {flavour}: a refused output was written");
                if *flavour == "shadertoy" {
                    continue;
                }
                let binding = if *flavour == "compute" { "0:2" } else { "1:0" };
                run = sdfc(&[
                    "compile",
                    ex.to_str().unwrap(),
                    "--emit",
                    flavour,
                    "--target",
                    target,
                    "--cull-binding",
                    binding,
                    "-o",
                    out.to_str().unwrap(),
                ]);
            }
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
    assert!(
        a.stdout.contains("fn scene2_distance(") && a.stdout.contains("struct Scene2Inputs") && a.stdout.contains("SCENE2_ABI_VERSION")
    );
    assert!(!a.stdout.contains("sdfc_"), "an unprefixed symbol is left");
    // Two scenes with different prefixes live in one module.
    let c = sdfc(&["compile", root().join("examples/snowman.sdf").to_str().unwrap(), "--emit", "library"]);
    let strip = |s: &str| s.lines().filter(|l| !l.starts_with("//")).collect::<Vec<_>>().join("\n");
    sdfc_wgsl::validate(&format!("{}\n{}", strip(&a.stdout), strip(&c.stdout))).expect("two prefixed libraries in one module");
    let bad = sdfc(&["compile", ex.to_str().unwrap(), "--emit", "library", "--prefix", "Bad-Name"]);
    assert_eq!(bad.code, 2);
}

/// `examples/embed_wgpu.rs` renders the library output with its own entry point and camera; its
/// image matches `sdfc render` of the same scene and view: the snowman as plain functions, and
/// the scattered molecules with their culled union read from the `.cull` file's buffer, bound
/// where `--cull-binding` put it, and an imported mesh's sampled grid read from the same.
#[test]
fn the_embedding_example_matches_sdfc_render() {
    let dir = scratch("embed-wgpu");
    // cargo builds examples with the tests; the binary sits beside the test binaries' folder.
    let exe = std::env::current_exe().unwrap().parent().unwrap().parent().unwrap().join("examples/embed_wgpu");
    if !exe.exists() {
        // `cargo test --test it embedding::` alone does not build examples; `cargo test` does.
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let st = Command::new(cargo).args(["build", "-p", "sdfc-cli", "--example", "embed_wgpu"]).status().unwrap();
        assert!(st.success(), "cannot build the embed_wgpu example");
    }
    let cases: &[(&str, &[&str], Option<&str>)] = &[
        ("snowman", &["--camera", "2.2,2.2,5.2", "--target", "0,1.25,0", "--fov", "40"], None),
        ("molecules", &["--camera", "8.5,6,10", "--target", "0,0.6,0", "--fov", "42"], Some("1:0")),
        ("imported_part", &["--camera", "2.2,1.8,2.6", "--target", "0,0.1,0", "--fov", "40"], Some("1:0")),
    ];
    for (name, view, cull) in cases {
        let scene = root().join(format!("examples/{name}.sdf"));
        let lib = dir.join(format!("{name}.wgsl"));
        let mut args = vec!["compile", scene.to_str().unwrap(), "--emit", "library", "-o", lib.to_str().unwrap()];
        if let Some(c) = cull {
            args.extend(["--cull-binding", c]);
        }
        let run = sdfc(&args);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let ours = dir.join(format!("{name}.embedded.png"));
        let data = dir.join(format!("{name}.cull"));
        let mut args = vec![lib.to_str().unwrap(), ours.to_str().unwrap(), "160", "90"];
        args.extend(view.iter());
        if cull.is_some() {
            // The file says where the module reads it, and holds as many words as the module says.
            let file = sdfc_wgsl::abi::cull::read_cull_file(&std::fs::read(&data).unwrap()).unwrap();
            assert_eq!((file.group, file.binding, file.abi_version), (1, 0, sdfc_wgsl::ABI_VERSION));
            let text = std::fs::read_to_string(&lib).unwrap();
            assert!(text.contains(&format!("const SDFC_CULL_WORDS: u32 = {}u;", file.words.len())), "{name}: word count");
            assert!(file.words.len() > 1000, "{name}: no culled union or mesh grid in the data");
            args.extend(["--cull", data.to_str().unwrap()]);
        } else {
            assert!(!data.exists(), "{name}: a .cull file without --cull-binding");
        }
        let out = Command::new(&exe).args(&args).output().unwrap_or_else(|e| panic!("{}: {e}", exe.display()));
        assert!(out.status.success(), "embed_wgpu failed on {name}: {}", String::from_utf8_lossy(&out.stderr));
        let reference = dir.join(format!("{name}.reference.png"));
        let run = sdfc(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            reference.to_str().unwrap(),
            "--width",
            "160",
            "--height",
            "90",
            "--samples",
            "1",
            "--backend",
            "gpu",
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let a = image::open(&ours).unwrap().to_rgb8();
        let b = image::open(&reference).unwrap().to_rgb8();
        let off = a.pixels().zip(b.pixels()).filter(|(x, y)| (0..3).any(|c| (x.0[c] as i32 - y.0[c] as i32).abs() > 8)).count();
        assert!(off * 100 <= (160 * 90), "{name}: {off} pixels differ by more than 8 levels");
    }
}

/// `--cull-binding` in every library flavour and target naga translates to (a storage buffer
/// beside the standalone flavour's uniforms), for a scene with a culled union and one without;
/// and the uses it refuses, each with its reason and no file written.
#[test]
fn cull_bindings_validate_in_every_library_flavour() {
    let dir = scratch("embedding-cull");
    // Every library flavour with every target it has (the GLSL of a module with a storage
    // buffer is ES 3.10).
    let combos: Vec<(&str, &str)> = FLAVOURS_AND_TARGETS.iter().copied().filter(|(f, _)| !matches!(*f, "compute" | "shadertoy")).collect();
    for name in ["molecules", "snowman"] {
        let scene = root().join(format!("examples/{name}.sdf"));
        for &(flavour, target) in &combos {
            let out = dir.join(format!("{name}.{flavour}.{target}"));
            let run = sdfc(&[
                "compile",
                scene.to_str().unwrap(),
                "--emit",
                flavour,
                "--target",
                target,
                "--cull-binding",
                "0:3",
                "-o",
                out.to_str().unwrap(),
            ]);
            assert_eq!(run.code, 0, "{name} --emit {flavour} --target {target}: {}", run.stderr);
            let file = sdfc_wgsl::abi::cull::read_cull_file(&std::fs::read(out.with_extension("cull")).unwrap()).unwrap();
            assert_eq!((file.group, file.binding), (0, 3));
            match (target, tool("spirv-val"), tool("glslangValidator")) {
                ("spirv", Some(t), _) => run_tool(t, &[out.to_str().unwrap()], &out),
                ("glsl", _, Some(t)) => run_tool(t, &["-S", "frag", out.to_str().unwrap()], &out),
                _ => {}
            }
        }
    }
    // A damaged file is refused, not read short.
    let whole = std::fs::read(dir.join("molecules.library.wgsl").with_extension("cull")).unwrap();
    let mut other_version = whole.clone();
    other_version[8] = 2;
    for (bad, why) in [(&whole[..whole.len() - 4], "header says"), (&whole[..20], "not a .cull"), (&other_version[..], "version 2")] {
        let err = sdfc_wgsl::abi::cull::read_cull_file(bad).unwrap_err();
        assert!(err.contains(why), "{err}");
    }
    let scene = root().join("examples/molecules.sdf");
    let s = scene.to_str().unwrap();
    let out = dir.join("refused.wgsl");
    let o = out.to_str().unwrap();
    let data_as_output = dir.join("x.cull");
    let refused: &[(&[&str], &str)] = &[
        (&["compile", s, "--emit", "library", "--cull-binding", "1:0"], "give -o FILE"),
        (&["compile", s, "--emit", "shadertoy", "--cull-binding", "1:0", "-o", o], "library flavours"),
        (&["compile", s, "--emit", "compute", "--cull-binding", "1:0", "-o", o], "--cull-binding 0:2"),
        (&["compile", s, "--emit", "manifest", "--cull-binding", "1:0", "-o", o], "library flavours"),
        (&["compile", s, "--emit", "standalone", "--cull-binding", "0:0", "-o", o], "standalone flavour's uniforms"),
        (&["compile", s, "--emit", "library", "--cull-binding", "1", "-o", o], "GROUP:BINDING"),
        (&["compile", s, "--emit", "library", "--cull-binding", "1:0", "-o", data_as_output.to_str().unwrap()], "cannot be a .cull file"),
    ];
    for (args, why) in refused {
        let run = sdfc(args);
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
        assert!(run.stderr.contains(why), "{args:?}: {}", run.stderr);
    }
    assert!(!out.exists() && !out.with_extension("cull").exists(), "a refused compile wrote a file");
}

/// The compute tracer with its grids (`--emit compute --cull-binding 0:2`): a module of a few
/// dozen KB that reads the `.cull` file's words at binding 2, where `sdfc render` binds them,
/// instead of the megabyte of a plain union. Run by a host of our own (sdfc-render's `Gpu`, with
/// the words read back from the file), the 400 molecules look as `sdfc render` draws them.
#[test]
fn the_compute_tracer_reads_its_grids_where_sdfc_render_binds_them() {
    let dir = scratch("embedding-compute-cull");
    let scene = root().join("examples/molecules.sdf");
    let (culled, plain) = (dir.join("culled.wgsl"), dir.join("plain.wgsl"));
    let run = sdfc(&["compile", scene.to_str().unwrap(), "--emit", "compute", "--cull-binding", "0:2", "-o", culled.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let run = sdfc(&["compile", scene.to_str().unwrap(), "--emit", "compute", "-o", plain.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let wgsl = std::fs::read_to_string(&culled).unwrap();
    let file = sdfc_wgsl::abi::cull::read_cull_file(&std::fs::read(culled.with_extension("cull")).unwrap()).unwrap();
    assert_eq!((file.group, file.binding), (0, 2));
    assert!(wgsl.contains(&format!("const SDFC_CULL_WORDS: u32 = {}u;", file.words.len())) && file.words.len() > 1000);
    let plain_len = std::fs::metadata(&plain).unwrap().len();
    assert!(wgsl.len() as u64 * 10 < plain_len, "the culled module is {} bytes, the plain one {plain_len}", wgsl.len());
    let gpu = sdfc_render::Gpu::new(&sdfc_render::AdapterChoice { name: None }).expect("a GPU adapter (lavapipe in CI)");
    let (tracer, _) = gpu.tracer(&wgsl, 0, &file.words).expect("the module builds a pipeline");
    let view =
        sdfc_ir::View { position: [8.5, 6.0, 10.0], target: [0.0, 0.6, 0.0], up: [0.0, 1.0, 0.0], fov: 42.0, lens: Default::default() };
    let frame = sdfc_render::Frame::new(160, 90, view);
    let (pixels, _) = gpu.render(&tracer, &frame).unwrap();
    let reference = dir.join("reference.png");
    let run = sdfc(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        reference.to_str().unwrap(),
        "--width",
        "160",
        "--height",
        "90",
        "--samples",
        "1",
        "--backend",
        "gpu",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let want = image::open(&reference).unwrap().to_rgb8();
    let off = pixels
        .iter()
        .zip(want.pixels())
        .filter(|(p, q)| (0..3).any(|c| (((**p >> (8 * c)) & 0xff) as i32 - q.0[c] as i32).abs() > 8))
        .count();
    assert!(off * 100 <= 160 * 90, "{off} pixels differ by more than 8 levels from sdfc render's");
}
