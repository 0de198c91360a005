//! End-to-end tests of the `sdfc` command line: subcommands, exit codes, outputs and their files.

use crate::support::*;

/// One CLI case: arguments (with `{dir}` replaced by a scratch directory), optional stdin, the
/// expected exit code, and text that stdout and stderr must contain.
struct Case<'a> {
    args: &'a [&'a str],
    stdin: Option<&'a str>,
    code: i32,
    stdout: &'a [&'a str],
    stderr: &'a [&'a str],
}

fn check(name: &str, case: Case) -> Run {
    let dir = scratch(&format!("cli-{name}"));
    let d = dir.to_str().unwrap().to_string();
    let args: Vec<String> = case.args.iter().map(|a| a.replace("{dir}", &d)).collect();
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let run = sdfc_with_stdin(&argv, case.stdin.map(str::as_bytes));
    assert_eq!(run.code, case.code, "{name}: exit code\nstdout: {}\nstderr: {}", run.stdout, run.stderr);
    for s in case.stdout {
        assert!(run.stdout.contains(s), "{name}: stdout lacks {s:?}:\n{}", run.stdout);
    }
    for s in case.stderr {
        assert!(run.stderr.contains(s), "{name}: stderr lacks {s:?}:\n{}", run.stderr);
    }
    run
}

const SPHERE: &str = "scene { sphere(1) }";

#[test]
fn check_accepts_a_good_scene_and_reports_errors() {
    check("check-ok", Case { args: &["check", "-"], stdin: Some(SPHERE), code: 0, stdout: &[], stderr: &[] });
    check(
        "check-bad",
        Case {
            args: &["check", "-"],
            stdin: Some("scene { spere(1) }"),
            code: 1,
            stdout: &[],
            stderr: &["unknown function or shape `spere`", "did you mean `sphere`?", "<stdin>:1:9"],
        },
    );
}

#[test]
fn several_errors_are_reported_in_one_run() {
    let run = check(
        "many-errors",
        Case {
            args: &["check", "--diagnostic-format", "short", "-"],
            stdin: Some("let a = 1 / 0\nscene { sphere(bogus) box(1, 2, 3) torus(1) }"),
            code: 1,
            stdout: &[],
            stderr: &[],
        },
    );
    let errors = run.stderr.lines().filter(|l| l.contains(": error: ")).count();
    assert!(errors >= 4, "expected at least 4 errors, got:\n{}", run.stderr);
}

#[test]
fn compile_writes_validated_wgsl_to_stdout_or_a_file() {
    let run = check(
        "compile-stdout",
        Case { args: &["compile", "-"], stdin: Some(SPHERE), code: 0, stdout: &["fn sdfc_distance", "@compute"], stderr: &[] },
    );
    sdfc_wgsl::validate(&run.stdout).expect("the printed WGSL passes naga");
    check("compile-file", Case { args: &["compile", "-", "-o", "{dir}/out.wgsl"], stdin: Some(SPHERE), code: 0, stdout: &[], stderr: &[] });
    let text = std::fs::read_to_string(root().join("target/test-scratch/cli-compile-file/out.wgsl")).unwrap();
    assert!(text.contains("fn sdfc_distance"));
}

#[test]
fn a_failed_compile_leaves_no_file() {
    check(
        "no-partial",
        Case {
            args: &["compile", "-", "-o", "{dir}/out.wgsl"],
            stdin: Some("scene { nope }"),
            code: 1,
            stdout: &[],
            stderr: &["unknown name `nope`"],
        },
    );
    assert!(!root().join("target/test-scratch/cli-no-partial/out.wgsl").exists());
}

#[test]
fn output_into_a_missing_directory_is_an_error() {
    check(
        "missing-dir",
        Case {
            args: &["compile", "-", "-o", "{dir}/no/such/dir/out.wgsl"],
            stdin: Some(SPHERE),
            code: 1,
            stdout: &[],
            stderr: &["does not exist"],
        },
    );
}

#[test]
fn output_never_overwrites_the_input() {
    let dir = scratch("cli-overwrite");
    let scene = dir.join("scene.sdf");
    std::fs::write(&scene, SPHERE).unwrap();
    let s = scene.to_str().unwrap();
    let run = sdfc(&["compile", s, "-o", s]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("refusing to write the output over the input"));
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), SPHERE);
}

#[test]
fn eval_prints_one_distance_per_point() {
    let run = check(
        "eval-at",
        Case {
            args: &["eval", "-", "--at", "2,0,0", "--at", "0,0,0", "--at", "-1,-1,-1"],
            stdin: Some(SPHERE),
            code: 0,
            stdout: &[],
            stderr: &[],
        },
    );
    let v: Vec<f64> = run.stdout.lines().map(|l| l.parse().unwrap()).collect();
    assert_eq!(v.len(), 3);
    assert!((v[0] - 1.0).abs() < 1e-12 && (v[1] + 1.0).abs() < 1e-12 && (v[2] - (3f64.sqrt() - 1.0)).abs() < 1e-12, "{v:?}");
}

#[test]
fn eval_reads_points_files_and_params() {
    let dir = scratch("cli-eval-points");
    std::fs::write(dir.join("pts.txt"), "# x y z\n3 0 0\n0 0 0\n").unwrap();
    std::fs::write(dir.join("s.sdf"), "param r = 1 in 0..2\nscene { sphere(r) }").unwrap();
    let s = dir.join("s.sdf");
    let p = dir.join("pts.txt");
    let run = sdfc(&["eval", s.to_str().unwrap(), "--points", p.to_str().unwrap(), "--set", "r=1.5"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_eq!(run.stdout, "1.5\n-1.5\n");
    let run = sdfc(&["eval", s.to_str().unwrap(), "--at", "0,0,0", "--set", "r=3"]);
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("outside its range"), "{}", run.stderr);
    let run = sdfc(&["eval", s.to_str().unwrap(), "--at", "0,0,0", "--set", "radius=1"]);
    assert_eq!(run.code, 2);
}

#[test]
fn usage_errors_exit_2() {
    check("usage-none", Case { args: &[], stdin: None, code: 2, stdout: &[], stderr: &["Usage"] });
    check("usage-flag", Case { args: &["render", "x.sdf"], stdin: None, code: 2, stdout: &[], stderr: &["--output"] });
    check("usage-point", Case { args: &["eval", "-", "--at", "1,2"], stdin: Some(SPHERE), code: 2, stdout: &[], stderr: &["x,y,z"] });
}

#[test]
fn unreadable_inputs_get_a_clear_error() {
    check(
        "missing-input",
        Case { args: &["check", "{dir}/nope.sdf"], stdin: None, code: 1, stdout: &[], stderr: &["cannot read", "no such file"] },
    );
    let dir = scratch("cli-binary");
    std::fs::write(dir.join("bin.sdf"), [0u8, 159, 146, 150, 0, 1, 2]).unwrap();
    let run = sdfc(&["check", dir.join("bin.sdf").to_str().unwrap()]);
    assert_eq!(run.code, 1);
    assert!(run.stderr.contains("binary"), "{}", run.stderr);
    std::fs::write(dir.join("latin1.sdf"), b"scene { sphere(1) } // caf\xe9").unwrap();
    let run = sdfc(&["check", dir.join("latin1.sdf").to_str().unwrap()]);
    assert_eq!(run.code, 1);
    assert!(run.stderr.contains("UTF-8"), "{}", run.stderr);
    check("empty", Case { args: &["check", "-"], stdin: Some(""), code: 1, stdout: &[], stderr: &["no `scene` block"] });
}

#[test]
fn render_writes_a_png_of_the_requested_size() {
    let run = check(
        "render",
        Case {
            args: &["render", "-", "-o", "{dir}/out.png", "--width", "40", "--height", "24", "--stats"],
            stdin: Some(SPHERE),
            code: 0,
            stdout: &[],
            stderr: &["adapter:"],
        },
    );
    let img = image::open(root().join("target/test-scratch/cli-render/out.png")).unwrap();
    assert_eq!((img.width(), img.height()), (40, 24), "{}", run.stderr);
    // The sphere is in the middle of the default camera's view; the corner is background.
    let rgb = img.to_rgb8();
    assert_ne!(rgb.get_pixel(20, 12), rgb.get_pixel(0, 0));
}

#[test]
fn render_mask_is_greyscale_hits() {
    check(
        "mask",
        Case {
            args: &["render", "-", "-o", "{dir}/m.png", "--aov", "mask", "--width", "32", "--height", "32"],
            stdin: Some(SPHERE),
            code: 0,
            stdout: &[],
            stderr: &[],
        },
    );
    let img = image::open(root().join("target/test-scratch/cli-mask/m.png")).unwrap();
    assert_eq!(img.color(), image::ColorType::L8);
    let l = img.to_luma8();
    assert_eq!(l.get_pixel(16, 16).0[0], 255);
    assert_eq!(l.get_pixel(0, 0).0[0], 0);
    assert!(l.pixels().all(|p| p.0[0] == 0 || p.0[0] == 255));
}

#[test]
fn render_with_errors_leaves_no_png() {
    check(
        "render-bad",
        Case {
            args: &["render", "-", "-o", "{dir}/out.png"],
            stdin: Some("scene { box() }"),
            code: 1,
            stdout: &[],
            stderr: &["missing its argument `size`"],
        },
    );
    assert!(!root().join("target/test-scratch/cli-render-bad/out.png").exists());
}

#[test]
fn imports_resolve_relative_to_the_importing_file() {
    let dir = scratch("cli-import");
    std::fs::create_dir_all(dir.join("lib/deep")).unwrap();
    std::fs::write(dir.join("lib/a.sdf"), "import \"deep/b.sdf\"\nlet a = sphere(b_radius)").unwrap();
    std::fs::write(dir.join("lib/deep/b.sdf"), "let b_radius = 0.5").unwrap();
    std::fs::write(dir.join("main.sdf"), "import \"lib/a.sdf\"\nscene { a }").unwrap();
    let run = sdfc(&["eval", dir.join("main.sdf").to_str().unwrap(), "--at", "1,0,0"]);
    assert_eq!((run.code, run.stdout.as_str()), (0, "0.5\n"), "{}", run.stderr);
    // A cycle and a missing file are errors with the chain shown.
    std::fs::write(dir.join("lib/deep/b.sdf"), "import \"../a.sdf\"\nlet b_radius = 0.5").unwrap();
    let run = sdfc(&["check", dir.join("main.sdf").to_str().unwrap()]);
    assert_eq!(run.code, 1);
    assert!(run.stderr.contains("import cycle") && run.stderr.contains("imported from here"), "{}", run.stderr);
    std::fs::write(dir.join("lib/deep/b.sdf"), "import \"gone.sdf\"\nlet b_radius = 0.5").unwrap();
    let run = sdfc(&["check", dir.join("main.sdf").to_str().unwrap()]);
    assert_eq!(run.code, 1);
    assert!(run.stderr.contains("cannot import \"gone.sdf\""), "{}", run.stderr);
}

#[test]
fn diagnostics_as_json_lines() {
    let run = check(
        "json",
        Case { args: &["check", "--diagnostic-format", "json", "-"], stdin: Some("scene { spere(1) }"), code: 1, stdout: &[], stderr: &[] },
    );
    let line = run.stderr.lines().next().unwrap();
    let v: serde_json::Value = serde_json::from_str(line).expect("one JSON object per line");
    assert_eq!(v["severity"], "error");
    assert_eq!(v["code"], "unknown-name");
    assert_eq!(v["labels"][0]["line"], 1);
    assert_eq!(v["labels"][0]["column"], 9);
    assert_eq!(v["notes"][0], "help: did you mean `sphere`?");
}

#[test]
fn color_always_and_never() {
    let run = sdfc_with_stdin(&["check", "--color", "always", "-"], Some(b"scene { spere(1) }"));
    assert!(run.stderr.contains("\u{1b}["), "no ANSI colour with --color always");
    let run = sdfc_with_stdin(&["check", "--color", "never", "-"], Some(b"scene { spere(1) }"));
    assert!(!run.stderr.contains("\u{1b}["), "ANSI colour with --color never");
}

#[test]
fn long_operator_and_method_chains_do_not_overflow_the_stack() {
    let chain = format!("scene {{ {} }}", vec!["sphere(1)"; 20_000].join(" | "));
    let run = sdfc_with_stdin(&["-O0", "eval", "-", "--at", "0,0,0"], Some(chain.as_bytes()));
    assert_eq!((run.code, run.stdout.as_str()), (0, "-1\n"), "{}", run.stderr);
    let methods = format!("scene {{ sphere(1){} }}", ".translate([0.001, 0, 0])".repeat(20_000));
    let run = sdfc_with_stdin(&["eval", "-", "--at", "0,0,0"], Some(methods.as_bytes()));
    assert_eq!(run.code, 0, "{}", run.stderr);
    let run = sdfc_with_stdin(&["compile", "-", "-o", "-"], Some(chain.as_bytes()));
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]
fn animation_frames_follow_the_pattern_and_time() {
    let dir = scratch("cli-anim");
    let ex = root().join("examples/params.sdf");
    let pattern = dir.join("f_%03d.png");
    let run = sdfc(&[
        "render",
        ex.to_str().unwrap(),
        "-o",
        pattern.to_str().unwrap(),
        "--frames",
        "3",
        "--fps",
        "2",
        "--width",
        "48",
        "--height",
        "32",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let frames: Vec<_> = (0..3).map(|i| image::open(dir.join(format!("f_{i:03}.png"))).unwrap().to_rgb8()).collect();
    assert_ne!(frames[0], frames[1], "time does not advance between frames");
    assert!(run.stderr.contains("frame 2 (3/3)"), "the absolute frame number and the count: {}", run.stderr);
    let run = sdfc(&["render", ex.to_str().unwrap(), "-o", dir.join("plain.png").to_str().unwrap(), "--frames", "2"]);
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("pattern"), "{}", run.stderr);
}

#[test]
fn stats_as_json() {
    let run = check(
        "stats-json",
        Case {
            args: &["render", "-", "-o", "{dir}/s.png", "--width", "16", "--height", "16", "--stats", "json"],
            stdin: Some(SPHERE),
            code: 0,
            stdout: &[],
            stderr: &[],
        },
    );
    let line = run.stderr.lines().last().unwrap();
    let v: serde_json::Value = serde_json::from_str(line).expect("one JSON object");
    assert!(v["render_ms"].as_f64().unwrap() >= 0.0 && v["adapter"].is_string());
    for stage in ["parse_and_elaborate", "optimize", "emit", "naga", "adapter", "pipeline", "render", "readback", "png", "total"] {
        assert!(v[format!("{stage}_ms")].is_number(), "no {stage}_ms in {v}");
    }
    let (mean, p99, max) = (v["steps_mean"].as_f64().unwrap(), v["steps_p99"].as_f64().unwrap(), v["steps_max"].as_f64().unwrap());
    assert!(mean > 0.0 && mean <= p99 + 1e-9 && p99 <= max && max <= 256.0, "{v}");
}

#[test]
fn every_aov_has_its_format() {
    let dir = scratch("cli-aovs");
    for (aov, color) in [
        ("color", image::ColorType::Rgb8),
        ("mask", image::ColorType::L8),
        ("depth", image::ColorType::L16),
        ("normal", image::ColorType::Rgb8),
        ("steps", image::ColorType::Rgb8),
        ("material", image::ColorType::Rgb8),
    ] {
        let out = dir.join(format!("{aov}.png"));
        let run = sdfc_with_stdin(
            &["render", "-", "-o", out.to_str().unwrap(), "--aov", aov, "--width", "32", "--height", "32"],
            Some(SPHERE.as_bytes()),
        );
        assert_eq!(run.code, 0, "{aov}: {}", run.stderr);
        let img = image::open(&out).unwrap();
        assert_eq!(img.color(), color, "{aov}");
        if aov == "depth" {
            let d = img.to_luma16();
            // The sphere is nearer than the background (65535 = max_distance).
            assert!(d.get_pixel(16, 16).0[0] < 65535 && d.get_pixel(0, 0).0[0] == 65535);
        }
        if aov == "normal" {
            // At the centre the normal faces the camera (+Z): blue is high.
            assert!(img.to_rgb8().get_pixel(16, 16).0[2] > 200);
        }
    }
}

/// Images wider and taller than one tile are stitched from several dispatches; they match the
/// CPU backend, which renders in one piece.
#[test]
fn tiled_gpu_render_matches_the_untiled_cpu_render() {
    let dir = scratch("cli-tiles");
    let ex = root().join("examples/snowman.sdf");
    let mut imgs = vec![];
    for backend in ["gpu", "cpu"] {
        let out = dir.join(format!("{backend}.png"));
        let run = sdfc(&[
            "render",
            ex.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "300",
            "--height",
            "24",
            "--samples",
            "1",
            "--aov",
            "normal",
            "--backend",
            backend,
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        imgs.push(image::open(&out).unwrap().to_rgb8());
    }
    let off = imgs[0].pixels().zip(imgs[1].pixels()).filter(|(a, b)| (0..3).any(|c| (a.0[c] as i32 - b.0[c] as i32).abs() > 8)).count();
    assert!(off * 100 <= 300 * 24, "{off} pixels differ");
}

/// The tracer's near-miss refinement: with a field whose declared Lipschitz bound is too low
/// (true bound about 4, declared 1), plain sphere tracing jumps over the tips of the bumps; the
/// refinement finds most of them again. The reference is the same field declared with a safe
/// bound. Over-relaxation (`--relaxation`) keeps the silhouette of an exact scene.
#[test]
fn refinement_recovers_thin_parts_and_relaxation_keeps_silhouettes() {
    let dir = scratch("cli-tracer");
    let bumpy = |l: u32| {
        format!(
            "camera {{ position: [0, 1.5, 4], target: [0, 0, 0], fov: 40 }}\n\
             scene {{ field(lipschitz: {l}) {{ length(p) - 1 + 0.15 * sin(12 * p.x) * sin(12 * p.y) * sin(12 * p.z) }} }}\n"
        )
    };
    let mask = |name: &str, src: &str, extra: &[&str]| {
        let scene = dir.join(format!("{name}.sdf"));
        std::fs::write(&scene, src).unwrap();
        let out = dir.join(format!("{name}.png"));
        let mut args =
            vec!["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--aov", "mask", "--width", "320", "--height", "180"];
        args.extend_from_slice(extra);
        let run = sdfc(&args);
        assert_eq!(run.code, 0, "{}", run.stderr);
        load_mask(&out).2
    };
    let lost = |want: &[bool], got: &[bool]| want.iter().zip(got).filter(|(w, g)| **w && !**g).count();
    let safe = mask("safe", &bumpy(5), &[]);
    let plain = lost(&safe, &mask("plain", &bumpy(1), &["--no-refine"]));
    let refined = lost(&safe, &mask("refined", &bumpy(1), &[]));
    assert!(plain >= 10, "the test scene should make plain tracing miss thin parts (lost {plain})");
    assert!(refined * 4 <= plain, "refinement should find most missed parts: lost {refined} of {plain}");

    let exact = "scene { sphere(1) box([3, 0.05, 3]).translate([0, -1.2, 0]) torus(1.4, 0.02) }\n";
    let unrelaxed = mask("unrelaxed", exact, &["--no-refine"]);
    let relaxed = mask("relaxed", exact, &["--no-refine", "--relaxation", "1.5"]);
    assert_eq!(lost(&unrelaxed, &relaxed), 0, "over-relaxation lost hits on an exact scene");
    let bad =
        sdfc(&["render", dir.join("relaxed.sdf").to_str().unwrap(), "-o", dir.join("x.png").to_str().unwrap(), "--relaxation", "2.5"]);
    assert_eq!(bad.code, 2, "{}", bad.stderr);
    assert!(bad.stderr.contains("--relaxation must be from 1 to 1.9"), "{}", bad.stderr);
}

/// The lens and the shutter, on both backends alike: an orthographic camera draws two equal
/// spheres at different depths the same size (a perspective one does not); depth of field keeps
/// the sphere in focus as the pinhole draws it and blurs the one out of focus; a shutter smears
/// a moving sphere along its path.
#[test]
fn lens_and_shutter_render_alike_on_both_backends() {
    let dir = scratch("cli-lens");
    let render = |name: &str, src: &str, aov: &str, backend: &str| {
        let scene = dir.join(format!("{name}.sdf"));
        std::fs::write(&scene, src).unwrap();
        let out = dir.join(format!("{name}.{aov}.{backend}.png"));
        let run = sdfc(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--aov",
            aov,
            "--width",
            "160",
            "--height",
            "90",
            "--backend",
            backend,
            "--time",
            "0.5",
        ]);
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        image::open(&out).unwrap().to_rgb8()
    };
    // Widths of the two spheres' silhouettes along the row through their centres.
    let widths = |camera: &str| {
        let src = format!("camera {{ {camera} }}\nscene {{ sphere(0.5).translate([-1, 0, 0]) sphere(0.5).translate([1, 0, -3]) }}\n");
        let m = render("widths", &src, "mask", "gpu");
        let row: Vec<bool> = (0..m.width()).map(|x| (0..m.height()).any(|y| m.get_pixel(x, y).0[0] > 127)).collect();
        let mut runs = vec![];
        let mut x = 0;
        while x < row.len() {
            if row[x] {
                let start = x;
                while x < row.len() && row[x] {
                    x += 1;
                }
                runs.push(x - start);
            }
            x += 1;
        }
        runs
    };
    let ortho = widths("position: [0, 0, 6], target: [0, 0, 0], orthographic: 4");
    assert_eq!(ortho.len(), 2, "{ortho:?}");
    assert!(ortho[0].abs_diff(ortho[1]) <= 1, "orthographic: equal spheres, equal widths: {ortho:?}");
    let persp = widths("position: [0, 0, 6], target: [0, 0, 0], fov: 40");
    assert!(persp.len() == 2 && persp[0] > persp[1] + 3, "perspective: the far sphere is smaller: {persp:?}");

    let lens = |aperture: f64| {
        format!(
            "camera {{ position: [0, 0, 6], target: [0, 0, 0], fov: 40, aperture: {aperture}, focus: 6 }}\nrender {{ samples: 16, background: #000000 }}\n\
             scene {{ sphere(0.6).translate([-0.9, 0, 0]).color(#ffffff) sphere(0.6).translate([3, 0, -6]).color(#ffffff) }}\n"
        )
    };
    let sharp = render("pinhole", &lens(0.0), "color", "gpu");
    let blurred = render("lens", &lens(0.4), "color", "gpu");
    let differ = |x0: u32, x1: u32| {
        (0..sharp.height())
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| (0..3).any(|c| sharp.get_pixel(x, y).0[c].abs_diff(blurred.get_pixel(x, y).0[c]) > 40))
            .count()
    };
    let (near, far) = (differ(45, 78), differ(95, 130));
    assert!(near * 10 < far && far > 40, "depth of field: in focus {near} pixels changed, out of focus {far}");

    let moving = |shutter: f64| {
        format!(
            "camera {{ position: [0, 0, 5], target: [0, 0, 0] }}\nrender {{ samples: 16, shutter: {shutter}, background: #000000 }}\nscene {{ sphere(0.4).translate([4 * time - 2, 0, 0]).color(#ffffff) }}\n"
        )
    };
    let still = render("still", &moving(0.0), "color", "gpu");
    let smear = render("smear", &moving(0.25), "color", "gpu");
    let lit = |img: &image::RgbImage| (0..img.width()).filter(|&x| (0..img.height()).any(|y| img.get_pixel(x, y).0[0] > 20)).count();
    assert!(lit(&smear) > lit(&still) + 10, "the shutter smears the sphere along x: {} columns, {} still", lit(&smear), lit(&still));

    for (name, src) in [
        ("lens", lens(0.4)),
        ("smear", moving(0.25)),
        (
            "ortho",
            "camera { position: [6, 5, 6], target: [0, 0, 0], orthographic: 5 }\nscene { plane() box(1).translate([0, 0.5, 0]) }\n"
                .to_string(),
        ),
    ] {
        let (g, c) = (render(name, &src, "color", "gpu"), render(name, &src, "color", "cpu"));
        let off = g.pixels().zip(c.pixels()).filter(|(a, b)| (0..3).any(|k| a.0[k].abs_diff(b.0[k]) > 16)).count();
        assert!(off * 50 <= (160 * 90), "{name}: {off} pixels differ between the GPU and the CPU");
    }
}

/// The tour's `--set radius=0.8` render had one dark pixel on the GPU and none on the CPU: where
/// the light is along the surface normal, a shadow ray's distance doubles after its first step,
/// so the closest-approach triangulation gave `y = h` and a zero penumbra, on whichever side of
/// that the f32 rounding fell. It triangulates only while the distance falls now. No pixel of
/// the sphere is much darker than all its neighbours, on either backend.
#[test]
fn no_shadow_acne_where_the_light_is_along_the_normal() {
    let dir = scratch("cli-acne");
    let scene = dir.join("tour.sdf");
    std::fs::write(&scene, "param radius = 0.5 in 0.1..1\nscene { sphere(radius + 0.1 * sin(time)) }\n").unwrap();
    for backend in ["gpu", "cpu"] {
        let out = dir.join(format!("tour.{backend}.png"));
        let run = sdfc(&[
            "render",
            scene.to_str().unwrap(),
            "--time",
            "2",
            "--set",
            "radius=0.8",
            "-o",
            out.to_str().unwrap(),
            "--width",
            "480",
            "--height",
            "270",
            "--backend",
            backend,
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let img = image::open(&out).unwrap().to_rgb8();
        let lum = |x: u32, y: u32| img.get_pixel(x, y).0.iter().map(|&c| c as i32).sum::<i32>();
        let mut dark = vec![];
        for y in 1..img.height() - 1 {
            for x in 1..img.width() - 1 {
                let around = (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dx, dy))).filter(|&d| d != (0, 0));
                let least = around.map(|(dx, dy)| lum((x as i32 + dx) as u32, (y as i32 + dy) as u32)).min().unwrap();
                if lum(x, y) < least - 40 {
                    dark.push((x, y));
                }
            }
        }
        assert!(dark.is_empty(), "{backend}: isolated dark pixels at {dark:?}");
    }
}

/// A floor (a plane of the scene's top union) is hit wherever the ray meets it within
/// `max_distance`, grazing rays towards the horizon included: the tracer intersects it exactly
/// instead of crawling towards it until its steps run out (the old tracer missed a band of floor
/// below the horizon, the "jagged arc"). Both backends, every optimization level.
#[test]
fn floors_are_hit_up_to_max_distance() {
    let dir = scratch("cli-floor");
    let scene = dir.join("floor.sdf");
    std::fs::write(
        &scene,
        "camera { position: [0, 1, 0], target: [0, 1, -10], fov: 40 }\n\
         render { max_distance: 60, max_steps: 64 }\n\
         scene { plane() sphere(0.5).translate([0.8, 0.5, -4]) }\n",
    )
    .unwrap();
    let (w, h) = (64u32, 48u32);
    let tan_half = (20f64).to_radians().tan();
    for (level, backend) in [("-O0", "gpu"), ("-O2", "gpu"), ("-O2", "cpu")] {
        let out = dir.join(format!("floor{level}{backend}.png"));
        let run = sdfc(&[
            level,
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--aov",
            "mask",
            "--width",
            "64",
            "--height",
            "48",
            "--backend",
            backend,
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let mask = load_mask(&out).2;
        let mut wrong = vec![];
        for j in 0..h {
            for i in 0..w {
                // The contract's ray: y = (1 - 2 (j + 0.5) / H) tan(fov / 2), forward -Z.
                let x = (2.0 * (i as f64 + 0.5) / w as f64 - 1.0) * (w as f64 / h as f64) * tan_half;
                let y = (1.0 - 2.0 * (j as f64 + 0.5) / h as f64) * tan_half;
                let len = (x * x + y * y + 1.0).sqrt();
                let t_floor = if y < 0.0 { len / -y } else { f64::INFINITY };
                // Away from the sphere's silhouette and from the cut at max_distance itself.
                let (sx, sy) = (0.8 / 4.0 / tan_half * (h as f64 / w as f64), -0.5 / 4.0 / tan_half);
                let (u, v) = (2.0 * (i as f64 + 0.5) / w as f64 - 1.0, 1.0 - 2.0 * (j as f64 + 0.5) / h as f64);
                if ((u - sx).powi(2) + (v - sy).powi(2)).sqrt() < 0.45 || (t_floor - 60.0).abs() < 6.0 {
                    continue;
                }
                if mask[(j * w + i) as usize] != (t_floor <= 60.0) {
                    wrong.push((i, j, t_floor));
                }
            }
        }
        assert!(wrong.is_empty(), "{level} {backend}: {} floor pixels wrong, e.g. {:?}", wrong.len(), &wrong[..wrong.len().min(4)]);
    }
}

/// A soft shadow ray ends as soon as it is past the solids' box and nothing but the planes can
/// darken it any more (`sdfc_shadow`). That must not change a shadow: the same scene with two
/// specks far off (which stretch the box so that no ray ends early) renders alike, under a low
/// light whose penumbrae reach far outside the solids' box. Both backends.
#[test]
fn shadow_rays_that_end_early_shade_as_the_whole_walk() {
    let dir = scratch("cli-shadow-end");
    let scene = |specks: &str| {
        format!(
            "camera {{ position: [1, 2.5, 4.5], target: [1, 0.3, 0], fov: 50 }}\n\
             light {{ direction: [-1, 0.35, 0.3], shadow: 10 }}\n\
             material matte {{ color: #b0b0b0, roughness: 0.9 }}\n\
             scene {{\n    plane().material(matte)\n    box(0.4).rotate([0, 30, 0]).translate([-1, 0.4, 0]).material(matte)\n    \
             sphere(0.5).translate([0.8, 0.5, 0.3]).material(matte)\n    torus(0.4, 0.12).translate([0.2, 0.12, -1]).material(matte)\n{specks}}}\n"
        )
    };
    let specks =
        "    sphere(0.01).translate([-300, 300, -300]).material(matte)\n    sphere(0.01).translate([300, 300, 300]).material(matte)\n";
    for backend in ["cpu", "gpu"] {
        let mut imgs = vec![];
        for (name, src) in [("near", scene("")), ("far", scene(specks))] {
            let path = dir.join(format!("{name}.sdf"));
            std::fs::write(&path, src).unwrap();
            let out = dir.join(format!("{name}.{backend}.png"));
            let run = sdfc(&[
                "render",
                path.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--width",
                "160",
                "--height",
                "90",
                "--samples",
                "1",
                "--backend",
                backend,
            ]);
            assert_eq!(run.code, 0, "{name} on {backend}: {}", run.stderr);
            imgs.push(image::open(&out).unwrap().to_rgb8());
        }
        let off = imgs[0].pixels().zip(imgs[1].pixels()).filter(|(a, b)| (0..3).any(|c| a.0[c].abs_diff(b.0[c]) > 8)).count();
        assert!(off * 200 <= 160 * 90, "{backend}: {off} pixels differ by more than 8 levels where the shadow rays walk on");
    }
}

/// A glossy surface's mirror ray that leaves the rest of the scene's box meets the floor
/// exactly, however far off (`sdfc_reflection`): a chrome ball on a red floor under the blue
/// default sky shows red wherever its mirror direction points down, grazing directions near its
/// equator included, whose rays used to crawl towards the floor until their 64 steps ran out
/// and show the sky. Both backends.
#[test]
fn mirror_rays_meet_the_floor_however_far() {
    let dir = scratch("cli-mirror");
    let scene = dir.join("mirror.sdf");
    std::fs::write(
        &scene,
        "camera { position: [0, 0.5, 3], target: [0, 0.5, 0], fov: 30 }\n\
         material chrome { color: #ffffff, roughness: 0, metallic: 1 }\n\
         material red { color: #ff0000, roughness: 1 }\n\
         scene { plane().material(red) sphere(0.5).translate([0, 0.5, 0]).material(chrome) }\n",
    )
    .unwrap();
    let (w, h) = (96u32, 96u32);
    let tan_half = (15f64).to_radians().tan();
    for backend in ["cpu", "gpu"] {
        let out = dir.join(format!("mirror.{backend}.png"));
        let run = sdfc(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "96",
            "--height",
            "96",
            "--samples",
            "1",
            "--backend",
            backend,
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let img = image::open(&out).unwrap().to_rgb8();
        let (mut checked, mut wrong) = (0, vec![]);
        for j in 0..h {
            for i in 0..w {
                // The contract's ray from (0, 0.5, 3) along -Z, and where it meets the ball.
                let x = (2.0 * (i as f64 + 0.5) / w as f64 - 1.0) * tan_half;
                let y = (1.0 - 2.0 * (j as f64 + 0.5) / h as f64) * tan_half;
                let len = (x * x + y * y + 1.0).sqrt();
                let d = [x / len, y / len, -1.0 / len];
                let b = 3.0 * d[2];
                let disc = b * b - 9.0 + 0.25;
                if disc < 0.0 {
                    continue;
                }
                let t = -b - disc.sqrt();
                let n = [d[0] * t / 0.5, d[1] * t / 0.5, (3.0 + d[2] * t) / 0.5];
                let dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
                let ry = d[1] - 2.0 * dn * n[1];
                let height = 0.5 + d[1] * t;
                // Facing the camera (not the silhouette), above the dark of the contact,
                // mirroring down to a floor within max_distance (100).
                if -dn < 0.3 || height < 0.15 || ry > -0.02 || height / -ry > 90.0 {
                    continue;
                }
                checked += 1;
                let p = img.get_pixel(i, j).0;
                if p[0] < p[2].saturating_add(20) {
                    wrong.push((i, j, ry, p));
                }
            }
        }
        assert!(checked > 500, "{backend}: only {checked} pixels checked");
        assert!(wrong.is_empty(), "{backend}: {} of {checked} pixels show no floor, e.g. {:?}", wrong.len(), &wrong[..wrong.len().min(4)]);
    }
}

/// A scattered set of 400 shapes is culled at -O2 (`opt/cull.rs`): the GPU tracer reads the
/// grid and the shapes' records from a storage buffer, groups among them (a blended union, a
/// box with a hole, a blended intersection). Its silhouettes match -O0's and the CPU
/// backend's, and the shaded images agree with -O0's within a per-channel tolerance.
#[test]
fn culled_unions_render_like_the_plain_union() {
    let dir = scratch("cli-culled");
    let scene = dir.join("scattered.sdf");
    let mut src = String::from(
        "camera { position: [9, 7, 11], target: [0, 0, 0], fov: 45 }\nmaterial red { color: #c03020 }\nscene {\n    plane([0, 1, 0], -4)\n",
    );
    for i in 0..400 {
        let f = |a: f64| (i as f64 * a).fract() * 8.0 - 4.0;
        let shape = [
            "sphere(0.3)",
            "box([0.5, 0.3, 0.4], radius: 0.05)",
            "torus(0.3, 0.08)",
            "capsule(0.12, 0.4)",
            "cylinder(0.2, 0.5)",
            "union(smooth: 0.1) { sphere(0.2) box(0.25).translate([0.2, 0, 0]) }",
            "difference { box(0.5) sphere(0.32) cylinder(0.12, 0.8).rotate([90, 0, 0]) }",
            "intersection(smooth: 0.05) { box(0.45) sphere(0.3) }",
        ][i % 8];
        let mat = if i % 3 == 0 { ".material(red)" } else { "" };
        src += &format!(
            "    {shape}.rotate([{}, {}, 0]).translate([{:.3}, {:.3}, {:.3}]){mat}\n",
            i * 37 % 360,
            i * 53 % 360,
            f(0.1234),
            f(0.3571),
            f(0.7719)
        );
    }
    src += "}\n";
    std::fs::write(&scene, &src).unwrap();
    let ir = sdfc(&["compile", scene.to_str().unwrap(), "--emit", "ir-opt"]);
    assert!(ir.stdout.contains("culled union"), "not culled:\n{}", ir.stdout);
    let render = |name: &str, args: &[&str]| {
        let out = dir.join(format!("{name}.png"));
        let mut a = vec!["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--width", "200", "--height", "150"];
        a.extend_from_slice(args);
        let run = sdfc(&a);
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        out
    };
    let o0 = render("mask-o0", &["-O0", "--aov", "mask", "--backend", "gpu"]);
    let o2 = render("mask-o2", &["--aov", "mask", "--backend", "gpu"]);
    let cpu = render("mask-cpu", &["--aov", "mask", "--backend", "cpu"]);
    compare_masks(&o0, &o2).unwrap();
    compare_masks(&o0, &cpu).unwrap();
    let (a, b) = (
        image::open(render("o0", &["-O0", "--backend", "gpu"])).unwrap().to_rgb8(),
        image::open(render("o2", &["--backend", "gpu"])).unwrap().to_rgb8(),
    );
    let off = a.pixels().zip(b.pixels()).filter(|(x, y)| (0..3).any(|c| (x.0[c] as i32 - y.0[c] as i32).abs() > 12)).count();
    assert!(off * 100 <= 200 * 150, "{off} pixels differ between -O0 and -O2");
    // Materials come through the records: red shapes are there.
    assert!(b.pixels().any(|p| p.0[0] as i32 > 2 * p.0[1] as i32 + 40), "no red in the culled image");
}

/// Mesa warns on stderr when `XDG_RUNTIME_DIR` is missing (containers, CI); sdfc gives it a
/// private directory, so a render without the variable prints nothing.
#[test]
fn a_render_without_xdg_runtime_dir_is_quiet() {
    let dir = scratch("cli-no-xdg");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sdfc"))
        .args(["render", root().join("examples/snowman.sdf").to_str().unwrap(), "-o", dir.join("s.png").to_str().unwrap()])
        .args(["--width", "32", "--height", "18", "--backend", "gpu"])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(String::from_utf8_lossy(&out.stderr), "", "a successful render printed something");
}

/// GPU faults, caused for real through the `SDFC_SIMULATE_GPU_FAULT` hook: a lost device is
/// one error line and exit code 3; a shader the driver rejects is an internal error (exit 4)
/// with the WGSL saved. Neither leaves a PNG behind.
#[test]
fn gpu_faults_are_one_clear_error_and_leave_no_file() {
    let dir = scratch("cli-gpu-faults");
    let ex = root().join("examples/snowman.sdf");
    for (fault, code, says) in [("device-lost", 3, "the GPU device was lost"), ("pipeline", 4, "internal compiler error")] {
        let out = dir.join(format!("{fault}.png"));
        let run = crate::support::sdfc_env(
            &["render", ex.to_str().unwrap(), "-o", out.to_str().unwrap(), "--backend", "gpu", "--width", "64", "--height", "64"],
            &[("SDFC_SIMULATE_GPU_FAULT", fault)],
        );
        assert_eq!(run.code, code, "{fault}: {}", run.stderr);
        assert!(run.stderr.contains(says), "{fault}: {}", run.stderr);
        assert!(!out.exists(), "{fault}: a PNG was left behind");
        if fault == "device-lost" {
            assert_eq!(run.stderr.trim().lines().count(), 1, "not one line: {}", run.stderr);
        } else {
            let saved = run.stderr.split("saved in ").nth(1).and_then(|s| s.split(')').next()).expect("the WGSL path");
            assert!(std::fs::read_to_string(saved).unwrap().contains("fn sdfc_main"));
        }
    }
}

/// `sdfc watch` re-renders when the scene or an import changes, keeps the last good image on an
/// error, and does not exit.
#[test]
fn watch_rerenders_on_save_and_survives_errors() {
    use std::time::{Duration, Instant};
    let dir = scratch("cli-watch");
    let scene = dir.join("scene.sdf");
    let lib = dir.join("lib.sdf");
    let out = dir.join("out.png");
    std::fs::write(&lib, "let r = 0.8").unwrap();
    std::fs::write(&scene, "import \"lib.sdf\"\nscene { sphere(r).color(#ff0000) }").unwrap();
    /// Stops the watcher however the test ends.
    struct Watcher(std::process::Child);
    impl Drop for Watcher {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_sdfc"))
        .args(["watch", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--width", "32", "--height", "32"])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut guard = Watcher(child);
    let child = &mut guard.0;
    let wait_for = |pred: &dyn Fn() -> bool| {
        let start = Instant::now();
        while !pred() {
            assert!(start.elapsed() < Duration::from_secs(30), "watch did not react in time");
            std::thread::sleep(Duration::from_millis(50));
        }
    };
    let centre = || image::open(&out).ok().map(|i| i.to_rgb8().get_pixel(16, 16).0);
    wait_for(&|| centre().is_some_and(|c| c[0] > c[2]));
    // Edit the scene: the sphere turns blue.
    std::fs::write(&scene, "import \"lib.sdf\"\nscene { sphere(r).color(#0000ff) }").unwrap();
    wait_for(&|| centre().is_some_and(|c| c[2] > c[0]));
    // Edit the import: the sphere grows, so the image changes.
    let blue = std::fs::read(&out).unwrap();
    std::fs::write(&lib, "let r = 1.6").unwrap();
    wait_for(&|| std::fs::read(&out).is_ok_and(|b| b != blue));
    // An error keeps the last image and the watcher alive.
    let before = std::fs::read(&out).unwrap();
    std::fs::write(&scene, "scene { sphere( }").unwrap();
    std::thread::sleep(Duration::from_millis(800));
    assert!(child.try_wait().unwrap().is_none(), "watch exited on an error");
    assert_eq!(std::fs::read(&out).unwrap(), before);
}

/// Without a Vulkan driver: `--backend gpu` fails with exit code 3 and says how to get lavapipe;
/// the default `auto` renders on the CPU with a one-line warning.
#[test]
fn no_adapter_is_a_clear_error_or_a_cpu_fallback() {
    let dir = scratch("cli-no-adapter");
    let run_without_driver = |backend: &str, out: &str| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_sdfc"))
            .args(["render", "-", "-o", dir.join(out).to_str().unwrap(), "--width", "8", "--height", "8", "--backend", backend])
            .env("VK_ICD_FILENAMES", "/nonexistent.json")
            .env("VK_DRIVER_FILES", "/nonexistent.json")
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .stdin(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .and_then(|mut c| {
                use std::io::Write;
                c.stdin.take().unwrap().write_all(SPHERE.as_bytes())?;
                c.wait_with_output()
            })
            .unwrap();
        (o.status.code().unwrap(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (code, stderr) = run_without_driver("gpu", "gpu.png");
    assert_eq!(code, 3, "{stderr}");
    assert!(stderr.contains("mesa-vulkan-drivers"), "{stderr}");
    assert!(!dir.join("gpu.png").exists());
    let (code, stderr) = run_without_driver("auto", "auto.png");
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(stderr.lines().filter(|l| l.starts_with("warning:")).count(), 1, "{stderr}");
    assert!(dir.join("auto.png").exists());
    let run = sdfc_with_stdin(
        &["render", "-", "-o", dir.join("x.png").to_str().unwrap(), "--adapter", "no-such-adapter"],
        Some(SPHERE.as_bytes()),
    );
    assert_eq!(run.code, 3);
    assert!(run.stderr.contains("no adapter matches"), "{}", run.stderr);
}

/// Each limit is reported with its value (see the book's Limits chapter).
#[test]
fn limits_are_reported_with_their_value() {
    let dir = scratch("cli-limits");
    // Source size: 16 MiB.
    let big = dir.join("big.sdf");
    std::fs::write(&big, vec![b' '; 16 * 1024 * 1024 + 1]).unwrap();
    let run = sdfc(&["check", big.to_str().unwrap()]);
    assert_eq!(run.code, 1);
    assert!(run.stderr.contains("16777216"), "{}", run.stderr);
    // Image size: 16384 per side, checked before any work.
    let run = sdfc_with_stdin(
        &["render", "-", "-o", dir.join("x.png").to_str().unwrap(), "--width", "16385", "--height", "8"],
        Some(SPHERE.as_bytes()),
    );
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("16384"), "{}", run.stderr);
    // Frame count.
    let run =
        sdfc_with_stdin(&["render", "-", "-o", dir.join("f_%d.png").to_str().unwrap(), "--frames", "100001"], Some(SPHERE.as_bytes()));
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("100000"), "{}", run.stderr);
    // Import depth: 64 nested imports.
    for i in 0..70 {
        std::fs::write(dir.join(format!("i{i}.sdf")), format!("import \"i{}.sdf\"\nlet v{i} = 1", i + 1)).unwrap();
    }
    std::fs::write(dir.join("i70.sdf"), "let v70 = 1").unwrap();
    std::fs::write(dir.join("main.sdf"), "import \"i0.sdf\"\nscene { sphere(v0) }").unwrap();
    let run = sdfc(&["check", dir.join("main.sdf").to_str().unwrap()]);
    assert_eq!(run.code, 1);
    assert!(run.stderr.contains("imports nested deeper than 64"), "{}", run.stderr);
    // Bracket nesting: 256.
    let deep = format!("scene {{ sphere({}1{}) }}", "(".repeat(300), ")".repeat(300));
    let run = sdfc_with_stdin(&["check", "-"], Some(deep.as_bytes()));
    assert_eq!(run.code, 1);
    assert!(run.stderr.contains("nested deeper than 256"), "{}", run.stderr);
    // The rest, each with the limit's value in the message.
    let t = ".translate([1, 0, 0])".repeat(12);
    let nodes = format!("scene {{ for i in 0..90000 {{ sphere(1){t} }} }}");
    let cases: &[(&[&str], String, &str)] = &[
        (&["check", "-"], "scene { for i in 0..400 { for j in 0..400 { sphere(1) } } }".into(), "100000"),
        (&["check", "-"], nodes, "more than 1000000 shapes"),
        (
            &["check", "-"],
            (0..300).map(|i| format!("fn f{i}() = f{}()\n", i + 1)).collect::<String>() + "fn f300() = sphere(1)\nscene { f0() }",
            "deeper than 256",
        ),
        (&["check", "-"], "scene { menger(1, 65) }".into(), "from 0 to 64"),
        (&["check", "-"], "render { samples: 1025 }\nscene { sphere(1) }".into(), "from 1 to 1024"),
        (&["check", "-"], "render { max_steps: 100001 }\nscene { sphere(1) }".into(), "from 1 to 100000"),
        (
            &["-O0", "compile", "-"],
            "scene { for i in 0..100000 { sphere(0.1).rotate([i, 2 * i, 3 * i]).translate([i, 0, 0]) } }".into(),
            "over the limit of 16 MiB",
        ),
    ];
    for (args, src, says) in cases {
        let run = sdfc_with_stdin(args, Some(src.as_bytes()));
        assert_eq!(run.code, 1, "{says}: {}", run.stderr);
        assert!(run.stderr.contains(says), "{says}: {}", run.stderr);
        assert!(run.stdout.is_empty(), "{says}: partial output");
    }
    // A fit's points: 10 000 000.
    let run = sdfc_with_stdin(
        &["fit", "-", "--mesh", dir.join("part.stl").to_str().unwrap(), "--samples", "10000001"],
        Some(b"param r = 1 in 0.5..2\nscene { sphere(r) }\n"),
    );
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("10000000"), "{}", run.stderr);
    let run = sdfc_with_stdin(&["render", "-", "-o", dir.join("s.png").to_str().unwrap(), "--samples", "1025"], Some(SPHERE.as_bytes()));
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("1 to 1024"), "{}", run.stderr);
}

/// `sdfc eval` prints the contract's distance at every optimization level, also where `-O2`
/// culls a big union through a grid (whose stand-in distance is only a bound for tracing): it
/// printed 0.2185 for 0.3214 here before.
#[test]
fn eval_is_the_same_at_every_level_on_culled_scenes() {
    let dir = scratch("eval-levels");
    let scene = dir.join("spheres.sdf");
    std::fs::write(
        &scene,
        "scene { for i in 0..1000 { sphere(0.05 + 0.1 * fract(i * 0.618)).translate([fract(i * 0.1234) * 8 - 4, fract(i * 0.3571) * 8 - 4, fract(i * 0.7719) * 8 - 4]) } }",
    )
    .unwrap();
    let pts: String = (0..200)
        .map(|k| format!("{} {} {}\n", (k as f64 * 0.37) % 9.0 - 4.5, (k as f64 * 0.73) % 9.0 - 4.5, (k as f64 * 0.11) % 9.0 - 4.5))
        .collect();
    let pts_file = dir.join("pts.txt");
    std::fs::write(&pts_file, pts).unwrap();
    let ir = sdfc(&["compile", scene.to_str().unwrap(), "--emit", "ir-opt"]);
    assert!(ir.stdout.contains("culled union"), "the scene is culled at -O2:\n{}", ir.stdout);
    let outputs: Vec<String> = ["-O0", "-O1", "-O2"]
        .iter()
        .map(|l| {
            let run = sdfc(&[l, "eval", scene.to_str().unwrap(), "--points", pts_file.to_str().unwrap()]);
            assert_eq!(run.code, 0, "{l}: {}", run.stderr);
            run.stdout
        })
        .collect();
    assert_eq!(outputs[0].lines().count(), 200);
    assert_eq!(outputs[0], outputs[1]);
    assert_eq!(outputs[0], outputs[2]);
}

/// A points file is data: a million points stream through in batches, and a file over the
/// 16 MiB source limit is fine; both separators work.
#[test]
fn eval_streams_large_point_files_with_either_separator() {
    let dir = scratch("eval-stream");
    let scene = dir.join("s.sdf");
    std::fs::write(&scene, "scene { sphere(1) }").unwrap();
    let mut text = String::with_capacity(24_000_000);
    for k in 0..1_000_000u32 {
        let x = (k % 1000) as f64 * 0.001;
        if k % 2 == 0 {
            text.push_str(&format!("{x:.6} 0.000000 2.000000\n"));
        } else {
            text.push_str(&format!("{x:.6},0.000000,2.000000\n"));
        }
    }
    assert!(text.len() as u64 > 16 << 20);
    let file = dir.join("pts.txt");
    std::fs::write(&file, text).unwrap();
    let run = sdfc(&["eval", scene.to_str().unwrap(), "--points", file.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let lines: Vec<&str> = run.stdout.lines().collect();
    assert_eq!(lines.len(), 1_000_000);
    assert_eq!(lines[0], "1");
    let d: f64 = lines[1].parse().unwrap();
    assert!((d - ((0.001f64).powi(2) + 4.0).sqrt() + 1.0).abs() < 1e-9, "{d}");
}

/// `--aov depth` writes 16-bit samples as PNG stores them (big-endian): read back by the tests'
/// own PNG reader, every pixel of a wall straight ahead is its distance along the ray over
/// `max_distance`, on both backends (the bytes were swapped before, and PIL showed rings).
#[test]
fn depth_pngs_hold_the_distance_in_png_byte_order() {
    let dir = scratch("depth-png");
    let scene = dir.join("wall.sdf");
    std::fs::write(
        &scene,
        "camera { position: [0, 0, 0], target: [0, 0, -1], fov: 60 }\nrender { max_distance: 20 }\nscene { plane([0, 0, 1], -5) }",
    )
    .unwrap();
    for backend in ["gpu", "cpu"] {
        let out = dir.join(format!("depth-{backend}.png"));
        let run = sdfc(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--aov",
            "depth",
            "--width",
            "32",
            "--height",
            "24",
            "--backend",
            backend,
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let (w, h, depth, samples) = read_grey_png(&std::fs::read(&out).unwrap());
        assert_eq!((w, h, depth), (32, 24, 16));
        let tan_half = (30f64).to_radians().tan();
        for j in 0..h {
            for i in 0..w {
                let x = (2.0 * (i as f64 + 0.5) / w as f64 - 1.0) * (w as f64 / h as f64) * tan_half;
                let y = (1.0 - 2.0 * (j as f64 + 0.5) / h as f64) * tan_half;
                // The ray (x, y, -1) normalized reaches z = -5 after 5 · |(x, y, -1)|.
                let t = 5.0 * (x * x + y * y + 1.0).sqrt();
                let want = t / 20.0 * 65535.0;
                let got = samples[(j * w + i) as usize] as f64;
                assert!((got - want).abs() < 40.0, "{backend}: pixel ({i}, {j}) holds {got}, expected {want:.0}");
            }
        }
    }
}

/// The pipeline cache (`crates/sdfc-render/src/pipeline_cache.rs`): written after a GPU render
/// (lavapipe has `PIPELINE_CACHE`); a damaged, truncated or foreign file in its place is
/// ignored and replaced, never fatal, and the image does not change.
#[test]
fn a_damaged_pipeline_cache_is_ignored_and_replaced() {
    let dir = scratch("cli-pipeline-cache");
    let cache = dir.join("cache");
    let _ = std::fs::remove_dir_all(&cache);
    let env = [("SDFC_CACHE_DIR", cache.to_str().unwrap())];
    let out = dir.join("a.png");
    let args = ["render", "-", "-o", out.to_str().unwrap(), "--width", "24", "--height", "16", "--backend", "gpu"];
    let render = || {
        let run = sdfc_full(&args, Some(SPHERE.as_bytes()), &env);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let files: Vec<std::path::PathBuf> = std::fs::read_dir(&cache).unwrap().map(|e| e.unwrap().path()).collect();
        assert_eq!(files.len(), 1, "one cache file (no temporary left): {files:?}");
        let bytes = std::fs::read(&files[0]).unwrap();
        assert!(sdfc_render::pipeline_cache::decode(&bytes).is_some(), "{} is not a whole cache file", files[0].display());
        (std::fs::read(&out).unwrap(), files[0].clone(), bytes)
    };
    let (first, file, good) = render();
    let foreign = sdfc_render::pipeline_cache::encode(&(0..4096u32).map(|i| (i * 31 % 256) as u8).collect::<Vec<_>>());
    for damaged in [b"not a pipeline cache".to_vec(), good[..good.len() / 2].to_vec(), foreign, vec![]] {
        std::fs::write(&file, &damaged).unwrap();
        let (image, again, _) = render();
        assert_eq!(again, file);
        assert_eq!(image, first, "the image changed with a damaged cache");
    }
}

/// `--backend auto` takes the GPU adapter, except that on a software adapter (lavapipe) the CPU
/// backend takes a scene with a culled union (several times faster there) and a still of at most
/// 2^19 samples without volumes that is not a farm's shard or region (where lavapipe's compile
/// costs more than the CPU's frame); the same image either way (CPU and GPU images agree,
/// `tests/it/examples.rs`).
#[test]
fn auto_takes_the_faster_backend_on_a_software_adapter() {
    let dir = scratch("auto-backend");
    let adapter = |scene: &str, backend: &str, extra: &[&str]| {
        let frames = if extra.contains(&"--frames") { ".%02d" } else { "" };
        let out = dir.join(format!("{scene}.{backend}{frames}.png"));
        let path = root().join(format!("examples/{scene}.sdf"));
        let mut args = vec!["render", path.to_str().unwrap(), "-o", out.to_str().unwrap(), "--backend", backend, "--stats"];
        if !extra.contains(&"--width") {
            args.extend_from_slice(&["--width", "32", "--height", "18"]);
        }
        args.extend_from_slice(extra);
        let run = sdfc(&args);
        assert_eq!(run.code, 0, "{scene} on {backend}: {}", run.stderr);
        let line = run.stderr.lines().find(|l| l.starts_with("adapter: ") && !l.ends_with(" ms")).expect("an adapter line").to_string();
        line.trim_start_matches("adapter:").trim().to_string()
    };
    let gpu = adapter("molecules", "gpu", &[]);
    let software = gpu.ends_with("Cpu)");
    let cpu_if_software = |got: String, what: &str| {
        assert_eq!(got.starts_with("CPU ("), software, "{what} on auto, with the GPU adapter {gpu}");
        if !software {
            assert_eq!(got, gpu, "{what} on auto");
        }
    };
    cpu_if_software(adapter("molecules", "auto", &[]), "molecules (culled)");
    cpu_if_software(adapter("molecules", "auto", &["--frames", "2"]), "two frames of the molecules (culled)");
    cpu_if_software(adapter("snowman", "auto", &[]), "a small still of the snowman");
    cpu_if_software(adapter("snowman", "auto", &["--width", "512", "--height", "512", "--samples", "2"]), "the snowman at 2^19 samples");
    // The adapter keeps animations, bigger stills, volumes, and a farm's regions and shards
    // (every task of a job on the same backend).
    assert_eq!(adapter("snowman", "auto", &["--frames", "2"]), gpu, "two frames of the snowman on auto");
    assert_eq!(adapter("snowman", "auto", &["--region", "0,0,16,9"]), gpu, "a region of the snowman on auto");
    assert_eq!(adapter("snowman", "auto", &["--frames", "0-3", "--shard", "0/4"]), gpu, "a one-frame shard of the snowman on auto");
    assert_eq!(adapter("snowman", "auto", &["--width", "800", "--height", "700"]), gpu, "the snowman at 800×700 on auto");
    assert_eq!(adapter("fog_valley", "auto", &[]), gpu, "fog_valley (volumes) on auto");
}

/// Every read is bounded, whatever the file is: a device that never ends is refused at the
/// limit (the scene, an import, a points file), quickly and with a message.
#[test]
fn endless_inputs_are_refused_at_the_limit() {
    let dir = scratch("cli-endless");
    std::fs::write(dir.join("imports.sdf"), "import \"/dev/zero\"\nscene { sphere(1) }\n").unwrap();
    std::fs::write(dir.join("ok.sdf"), "scene { sphere(1) }\n").unwrap();
    let imports = dir.join("imports.sdf");
    let ok = dir.join("ok.sdf");
    for (args, said) in [
        (vec!["check", "/dev/zero"], "the limit"),
        (vec!["check", "/dev/urandom"], "the limit"),
        (vec!["check", imports.to_str().unwrap()], "the limit"),
        (vec!["eval", ok.to_str().unwrap(), "--points", "/dev/zero"], "longer than 4096 bytes"),
    ] {
        let started = std::time::Instant::now();
        let run = sdfc(&args);
        assert_eq!(run.code, 1, "{args:?}: {}", run.stderr);
        assert!(run.stderr.contains(said), "{args:?}: {}", run.stderr);
        assert!(started.elapsed() < std::time::Duration::from_secs(60), "{args:?} took {:?}", started.elapsed());
    }
}

/// `--time`, `--fps` and the other numbers of the command line are refused when they are not
/// finite, as `--set` is.
#[test]
fn non_finite_numbers_on_the_command_line_are_refused() {
    let dir = scratch("cli-non-finite");
    let scene = dir.join("s.sdf");
    std::fs::write(&scene, "scene { sphere(1) }\n").unwrap();
    let out = dir.join("out.png");
    let (s, o) = (scene.to_str().unwrap(), out.to_str().unwrap());
    for value in ["nan", "inf", "-inf", "1e400"] {
        for flag in ["--time", "--fps", "--relaxation", "--fov"] {
            let run = sdfc(&["render", s, "-o", o, flag, value]);
            assert_eq!(run.code, 2, "{flag} {value}: {}", run.stderr);
            assert!(run.stderr.contains("is not a finite number"), "{flag} {value}: {}", run.stderr);
        }
        for (cmd, flag) in [("eval", "--time"), ("mesh", "--cell"), ("mesh", "--time")] {
            let mut args = vec![cmd, s, flag, value];
            args.extend(if cmd == "mesh" { ["-o", o] } else { ["--at", "0,0,0"] });
            let run = sdfc(&args);
            assert_eq!(run.code, 2, "{cmd} {flag} {value}: {}", run.stderr);
        }
        assert!(!out.exists());
    }
}

/// A shape's argument that is not a number with the render's inputs (`sqrt` of a negative
/// param) is warned about once per render, naming the shape and the inputs.
#[test]
fn a_shape_argument_that_is_not_a_number_is_warned_about_once() {
    let dir = scratch("cli-undefined");
    let scene = dir.join("s.sdf");
    std::fs::write(&scene, "param r = 1 in -2..2\nscene { sphere(sqrt(r)) box(1).translate([2, 0, 0]) }\n").unwrap();
    let out = dir.join("out.gif");
    let (s, o) = (scene.to_str().unwrap(), out.to_str().unwrap());
    let run = sdfc(&["render", s, "-o", o, "--set", "r=-1", "--frames", "3", "--width", "16", "--height", "16", "--backend", "cpu"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert_eq!(run.stderr.matches("warning:").count(), 1, "{}", run.stderr);
    assert!(
        run.stderr.contains("`sphere`'s radius is NaN") && run.stderr.contains("r = -1") && run.stderr.contains("s.sdf:2:9"),
        "{}",
        run.stderr
    );
    let run = sdfc(&["render", s, "-o", o, "--set", "r=0.5", "--frames", "3", "--width", "16", "--height", "16", "--backend", "cpu"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(!run.stderr.contains("warning"), "{}", run.stderr);
}

/// `sdfc render -h` says what it writes and where, and keeps the global options apart; `sdfc
/// mesh` of an empty scene says it is empty, not unbounded.
#[test]
fn help_and_messages_say_what_is_true() {
    let run = sdfc(&["render", "--help"]);
    assert_eq!(run.code, 0);
    assert!(!run.stdout.contains("to a PNG on the GPU") && !run.stdout.contains("The PNG to write"), "{}", run.stdout);
    assert!(run.stdout.contains("the CPU backend") && run.stdout.contains(".mp4"), "{}", run.stdout);
    let global = run.stdout.find("Global options:").expect("a Global options section");
    for flag in ["--diagnostic-format", "--color", "-O <OPT_LEVEL>"] {
        assert!(run.stdout.rfind(flag).unwrap() > global, "{flag} is not under Global options:\n{}", run.stdout);
    }
    assert!(run.stdout.find("--frame-end").unwrap() < global);
    let dir = scratch("cli-empty-mesh");
    let scene = dir.join("empty.sdf");
    std::fs::write(&scene, "scene { }\n").unwrap();
    let out = dir.join("empty.stl");
    let run = sdfc(&["mesh", scene.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("is empty") && !run.stderr.contains("unbounded"), "{}", run.stderr);
    assert!(!out.exists());
}

/// `render --section`: the plane's pixel centres, counted inside exactly, on the CPU's pruned
/// path for a scene that is one field, its path through points for other scenes, and the GPU's;
/// the distance picture's colours; bad sections refused with usage errors.
#[test]
fn sections_draw_the_plane_on_both_backends() {
    // Pixel centres of a 64 × 64 image of [-1, 1]² within radius 0.5 of (0.2, 0).
    let inside = |x: f64, y: f64| ((x - 0.2) * (x - 0.2) + y * y).sqrt() <= 0.5;
    let want: usize =
        (0..64 * 64).filter(|k| inside(-1.0 + (k % 64) as f64 / 32.0 + 1.0 / 64.0, 1.0 - (k / 64) as f64 / 32.0 - 1.0 / 64.0)).count();
    let field = "scene { field { let q = p.xy - [0.2, 0]; length(q) - 0.5 } }";
    let ball = "scene { sphere(0.5).translate([0.2, 0, 0]) }";
    let slab = "scene { profile { let q = p - [0.2, 0]; length(q) - 0.5 }.extrude(1) }";
    for (name, src, section, backend, want, slack) in [
        ("field-cpu", field, "z=0.3", "cpu", want, 0),
        ("ball-cpu", ball, "z=0", "cpu", want, 0),
        ("ball-above", ball, "y=0", "cpu", want, 0),
        ("slab-cpu", slab, "z=0.3", "cpu", want, 0),
        ("slab-missed", slab, "z=0.6", "cpu", 0, 0),
        ("field-gpu", field, "z=0", "gpu", want, 4),
    ] {
        check(
            &format!("section-{name}"),
            Case {
                args: &[
                    "render",
                    "-",
                    "-o",
                    "{dir}/s.png",
                    "--section",
                    section,
                    "--window=-1,-1,1,1",
                    "--aov",
                    "mask",
                    "--width",
                    "64",
                    "--height",
                    "64",
                    "--backend",
                    backend,
                ],
                stdin: Some(src),
                code: 0,
                stdout: &[],
                stderr: &[],
            },
        );
        let img = image::open(root().join(format!("target/test-scratch/cli-section-{name}/s.png"))).unwrap().to_luma8();
        let got = img.pixels().filter(|p| p.0[0] == 255).count();
        assert!(got.abs_diff(want) <= slack, "{name}: {got} pixels inside, {want} wanted");
    }
    // The distance picture: white on the surface, orange outside, blue inside.
    check(
        "section-colour",
        Case {
            args: &[
                "render",
                "-",
                "-o",
                "{dir}/c.png",
                "--section",
                "z=0",
                "--window=-1,-1,1,1",
                "--width",
                "64",
                "--height",
                "64",
                "--backend",
                "cpu",
            ],
            stdin: Some(field),
            code: 0,
            stdout: &[],
            stderr: &[],
        },
    );
    let img = image::open(root().join("target/test-scratch/cli-section-colour/c.png")).unwrap().to_rgb8();
    let (outside, centre) = (img.get_pixel(2, 2).0, img.get_pixel(38, 32).0);
    assert!(outside[0] > outside[2], "outside is not orange: {outside:?}");
    assert!(centre[2] > centre[0], "inside is not blue: {centre:?}");
    for (args, message) in [
        (&["--section", "w=1"][..], "--section takes AXIS=VALUE"),
        (&["--section", "z=inf"][..], "--section takes AXIS=VALUE"),
        (&["--section", "z=0", "--window", "1,1,0,0"][..], "--window takes U0,V0,U1,V1"),
        (&["--section", "z=0", "--aov", "depth"][..], "a section is drawn as the distance picture"),
    ] {
        let mut all = vec!["render", "-", "-o", "{dir}/bad.png"];
        all.extend_from_slice(args);
        let run = check("section-bad", Case { args: &all, stdin: Some(field), code: 2, stdout: &[], stderr: &[message] });
        assert!(!root().join("target/test-scratch/cli-section-bad/bad.png").exists(), "{}", run.stderr);
    }
}
