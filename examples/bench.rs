//! The optimizer benchmark: compile time (sdfc and naga separately), WGSL size, render time and
//! tracer steps per pixel, at -O0 and -O2, over scenes of N spheres (a `for`-loop grid and a
//! scattered set) and a few examples.
//!
//! ```sh
//! cargo run --release -p sdfc-cli --example bench            # 256x256, on the adapter wgpu picks
//! cargo run --release -p sdfc-cli --example bench -- 512      # another image size
//! cargo run --release -p sdfc-cli --example bench -- 256 grid  # only scenes whose name has "grid"
//! cargo run --release -p sdfc-cli --example bench -- tracer    # the tracer settings table
//! cargo run --release -p sdfc-cli --example bench -- normals   # analytic normals against differences
//! ```
//!
//! It prints a Markdown table (the ones in the book's Performance chapter). The `tracer` table
//! renders every example and conformance scene with each tracer setting (over-relaxation factor,
//! near-miss refinement) and compares steps per pixel and hit masks with the plain sphere tracer.

use sdfc_elaborate::{NoImports, elaborate};
use sdfc_ir::Prepared;
use sdfc_ir::opt::{OptLevel, optimize};
use sdfc_render::{Aov, Backend, CpuBackend, Frame, GpuBackend};
use sdfc_syntax::FileId;
use std::time::Instant;

fn grid(n: usize) -> String {
    // The most cubic a × b × c = n.
    let a = (n as f64).cbrt().round() as usize;
    let (a, b, c) = match n {
        10 => (10, 1, 1),
        100 => (10, 10, 1),
        10000 => (25, 20, 20),
        _ => (a, a, n / (a * a)),
    };
    format!(
        "camera {{ position: [14, 11, 16], target: [0, 0, 0], fov: 45 }}\nscene {{ for i in 0..{a} {{ for j in 0..{b} {{ for k in 0..{c} {{ \
         sphere(0.3).translate([i - {}, j - {}, k - {}]) }} }} }} }}",
        (a - 1) as f64 / 2.0,
        (b - 1) as f64 / 2.0,
        (c - 1) as f64 / 2.0
    )
}

fn scattered(n: usize) -> String {
    format!(
        "camera {{ position: [14, 11, 16], target: [0, 0, 0], fov: 45 }}\nscene {{ for i in 0..{n} {{ \
         sphere(0.15 + 0.1 * fract(i * 0.618)).translate([fract(i * 0.1234) * 10 - 5, fract(i * 0.3571) * 10 - 5, fract(i * 0.7719) * 10 - 5]) }} }}"
    )
}

/// Imports relative to the importing file, for the example and conformance scenes.
struct DirLoader {
    dirs: Vec<std::path::PathBuf>,
}

impl sdfc_elaborate::SourceLoader for DirLoader {
    fn load(&mut self, from: FileId, path: &str) -> Result<(FileId, String), String> {
        let file = self.dirs[from.0 as usize].join(path);
        let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        self.dirs.push(file.parent().unwrap().to_path_buf());
        Ok((FileId(self.dirs.len() as u32 - 1), text))
    }
}

/// Steps per pixel and hit masks of every example and conformance scene under each tracer
/// setting, against the plain sphere tracer (no relaxation, no refinement).
/// The repository root, and every example and conformance scene whose path contains `filter`.
fn scene_files(filter: &str) -> (std::path::PathBuf, Vec<std::path::PathBuf>) {
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = vec![];
    for dir in [here.join("examples"), here.join("../shared/conformance")] {
        let mut v: Vec<_> =
            std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|e| e == "sdf")).collect();
        v.sort();
        files.extend(v.into_iter().filter(|p| p.to_string_lossy().contains(filter)));
    }
    (here, files)
}

fn tracer_table(size: u32, filter: &str) {
    let gpu = sdfc_render::Gpu::new(&Default::default()).expect("a GPU adapter (or lavapipe)");
    println!("Adapter: {}; image {size}x{size}, centre ray per pixel.\n", gpu.describe());
    let (here, files) = scene_files(filter);
    let settings = [(1.0, false), (1.0, true), (1.2, false), (1.2, true)];
    let mut total_steps = vec![0.0; settings.len()];
    let (mut lost, mut gained) = (vec![0usize; settings.len()], vec![0usize; settings.len()]);
    let mut pixels = 0usize;
    println!(
        "| scene | plain steps/px | refine | 1.2 | 1.2 + refine | hits lost (refine / 1.2 / 1.2+r) | hits gained (refine / 1.2 / 1.2+r) |"
    );
    println!("|---|---:|---:|---:|---:|---|---|");
    for file in files {
        let src = std::fs::read_to_string(&file).unwrap();
        let mut loader = DirLoader { dirs: vec![file.parent().unwrap().to_path_buf()] };
        let el = elaborate(FileId(0), &src, &mut loader);
        let Some(scene) = el.scene else { panic!("{} does not compile: {:?}", file.display(), el.diagnostics) };
        let mut scene = optimize(&scene, OptLevel::O2);
        let mut runs = vec![];
        for &(relaxation, refine) in &settings {
            scene.render.relaxation = relaxation;
            scene.render.refine = refine;
            let prepared = Prepared::new(scene.clone());
            let backend = GpuBackend::for_frames(&gpu, &prepared, None).unwrap();
            let frame = Frame::still(&prepared, size, size).with_samples(1);
            let (steps, _) = backend.render(&frame.clone().with_aov(Aov::StepCount)).unwrap();
            let (mask, _) = backend.render(&frame.with_aov(Aov::Mask)).unwrap();
            runs.push((steps, mask));
        }
        pixels += runs[0].0.len();
        let mut row = vec![];
        let (mut l, mut g) = (vec![], vec![]);
        for (k, (steps, mask)) in runs.iter().enumerate() {
            let sum: f64 = steps.iter().map(|&s| s as f64).sum();
            total_steps[k] += sum;
            row.push(format!("{:.1}", sum / steps.len() as f64));
            let lo = mask.iter().zip(&runs[0].1).filter(|(a, b)| **a == 0 && **b != 0).count();
            let ga = mask.iter().zip(&runs[0].1).filter(|(a, b)| **a != 0 && **b == 0).count();
            lost[k] += lo;
            gained[k] += ga;
            if k > 0 {
                l.push(lo.to_string());
                g.push(ga.to_string());
            }
        }
        let name = file.strip_prefix(&here).unwrap_or(&file).display().to_string();
        println!("| {name} | {} | {} | {} |", row.join(" | "), l.join(" / "), g.join(" / "));
    }
    let mean: Vec<String> = total_steps.iter().map(|s| format!("{:.1}", s / pixels as f64)).collect();
    let fmt = |v: &[usize]| v[1..].iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" / ");
    println!("| **all** | {} | {} | {} |", mean.join(" | "), fmt(&lost), fmt(&gained));
}

/// The plane split (`PlaneSplit`): steps per pixel, mean and 99th percentile, with the scene's
/// planes intersected exactly and without (the old march of the whole union), on every example
/// and conformance scene that has a plane, and the hit masks compared.
fn horizon_table(size: u32) {
    let gpu = sdfc_render::Gpu::new(&Default::default()).expect("a GPU adapter (or lavapipe)");
    println!("Adapter: {}; image {size}x{size}, centre ray per pixel.\n", gpu.describe());
    let (here, files) = scene_files("");
    println!("| scene | steps/px, whole union | with planes split off | p99, whole union | split | hits gained / lost |");
    println!("|---|---:|---:|---:|---:|---:|");
    let (mut before, mut after, mut pixels) = (0.0, 0.0, 0usize);
    for file in files {
        let src = std::fs::read_to_string(&file).unwrap();
        let mut loader = DirLoader { dirs: vec![file.parent().unwrap().to_path_buf()] };
        let Some(scene) = elaborate(FileId(0), &src, &mut loader).scene else { continue };
        let split = Prepared::optimized(scene, OptLevel::O2);
        if split.info().planes.is_none() {
            continue;
        }
        let mut whole_info = split.info().clone();
        whole_info.planes = None;
        let whole = Prepared::with_info(split.scene().clone(), whole_info);
        let mut runs = vec![];
        for prepared in [&whole, &split] {
            let backend = GpuBackend::for_frames(&gpu, prepared, None).unwrap();
            let frame = Frame::still(prepared, size, size).with_samples(1);
            let (steps, _) = backend.render(&frame.clone().with_aov(Aov::StepCount)).unwrap();
            let (mask, _) = backend.render(&frame.with_aov(Aov::Mask)).unwrap();
            runs.push((steps, mask));
        }
        let stats = |steps: &[u32]| {
            let mut v: Vec<u32> = steps.to_vec();
            v.sort();
            (v.iter().map(|&s| s as f64).sum::<f64>() / v.len() as f64, v[(v.len() * 99 / 100).min(v.len() - 1)])
        };
        let (m0, p0) = stats(&runs[0].0);
        let (m1, p1) = stats(&runs[1].0);
        let gained = runs[0].1.iter().zip(&runs[1].1).filter(|(a, b)| **a == 0 && **b != 0).count();
        let lost = runs[0].1.iter().zip(&runs[1].1).filter(|(a, b)| **a != 0 && **b == 0).count();
        before += m0 * runs[0].0.len() as f64;
        after += m1 * runs[1].0.len() as f64;
        pixels += runs[0].0.len();
        let name = file.strip_prefix(&here).unwrap_or(&file).display().to_string();
        println!("| {name} | {m0:.1} | {m1:.1} | {p0} | {p1} | {gained} / {lost} |");
    }
    println!("| **all** | {:.1} | {:.1} | | | |", before / pixels as f64, after / pixels as f64);
}

/// The language server's work per keystroke: the whole re-check of each example (parse, imports,
/// elaboration with every diagnostic, the index of names) and a completion on top, median of 21.
fn lsp_table() {
    println!("| scene | bytes | re-check ms (median) | re-check + completion ms (median) |");
    println!("|---|---:|---:|---:|");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").canonicalize().unwrap();
    let mut files: Vec<_> =
        std::fs::read_dir(&root).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|x| x == "sdf")).collect();
    files.sort();
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let mut docs = sdfc_lsp::documents::Documents::default();
        docs.open.insert(path.clone(), text.clone());
        let median = |f: &mut dyn FnMut()| {
            let mut t: Vec<f64> = (0..21)
                .map(|_| {
                    let start = std::time::Instant::now();
                    f();
                    start.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            t.sort_by(f64::total_cmp);
            t[10]
        };
        let check = median(&mut || {
            std::hint::black_box(sdfc_lsp::analysis::analyze(&mut docs, &path));
        });
        let with_completion = median(&mut || {
            let a = sdfc_lsp::analysis::analyze(&mut docs, &path);
            std::hint::black_box(sdfc_lsp::features::completion(&a, a.main, text.len() / 2));
        });
        let name = path.file_name().unwrap().to_string_lossy();
        println!("| {name} | {} | {check:.2} | {with_completion:.2} |", text.len());
    }
}

/// The volume examples at 640×360, one sample: the time of a frame on the GPU (pipeline warm:
/// the median of three) and on the CPU backend, and the samples per pixel (the surface march's
/// steps and the volume's samples together, as the steps AOV counts them).
fn volume_table() {
    let gpu = sdfc_render::Gpu::new(&Default::default()).expect("a GPU adapter (or lavapipe)");
    println!("Adapter: {}; 640x360, 1 sample.\n", gpu.describe());
    println!("| scene | GPU frame ms | CPU frame ms | steps + volume samples per pixel |");
    println!("|---|---:|---:|---:|");
    let (here, files) = scene_files("");
    for file in files {
        let src = std::fs::read_to_string(&file).unwrap();
        let mut loader = DirLoader { dirs: vec![file.parent().unwrap().to_path_buf()] };
        let Some(scene) = elaborate(FileId(0), &src, &mut loader).scene else { continue };
        if scene.volumes.is_empty() {
            continue;
        }
        let prepared = Prepared::optimized(scene, OptLevel::O2);
        let backend = GpuBackend::for_frames(&gpu, &prepared, None).unwrap();
        let frame = Frame::still(&prepared, 640, 360).with_samples(1);
        let (steps, _) = backend.render(&frame.clone().with_aov(Aov::StepCount)).unwrap();
        let mean = steps.iter().map(|&s| s as f64).sum::<f64>() / steps.len() as f64;
        let _ = backend.render(&frame).unwrap();
        let mut times: Vec<f64> = (0..3)
            .map(|_| {
                let t = std::time::Instant::now();
                backend.render(&frame).unwrap();
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let t = std::time::Instant::now();
        let _ = CpuBackend::new(&prepared).render(&frame).unwrap();
        let cpu = t.elapsed().as_secs_f64() * 1e3;
        let name = file.strip_prefix(&here).unwrap_or(&file).display().to_string();
        println!("| {name} | {:.0} | {cpu:.0} | {mean:.1} |", times[1]);
    }
}

/// Frame times of every example with the normals it gets and with central differences forced
/// (`SceneInfo::with_normals`), on the GPU adapter and the CPU backend: medians of three frames
/// after a first one. `bench -- normals NAME` measures only the examples whose name has NAME.
fn normals_table(filter: &str) {
    use sdfc_ir::normals::Normals;
    let gpu = sdfc_render::Gpu::new(&Default::default()).expect("a GPU adapter (or lavapipe)");
    let (width, height) = (480, 270);
    println!("Adapter: {}; {width}x{height}, 1 sample; seconds a frame, median of 3.\n", gpu.describe());
    println!("| example | GPU | GPU, differences | CPU | CPU, differences |");
    println!("|---|---:|---:|---:|---:|");
    let (here, files) = scene_files(filter);
    for file in files.into_iter().filter(|f| f.starts_with(here.join("examples"))) {
        let src = std::fs::read_to_string(&file).unwrap();
        let mut loader = DirLoader { dirs: vec![file.parent().unwrap().to_path_buf()] };
        let Some(scene) = elaborate(FileId(0), &src, &mut loader).scene else { continue };
        let prepared = Prepared::optimized(scene, OptLevel::O2);
        let normals = prepared.info().normals(prepared.scene());
        if !normals.is_analytic() {
            continue;
        }
        let differences = Prepared::with_info(
            prepared.scene().clone(),
            sdfc_ir::SceneInfo::of(prepared.scene()).with_normals(Normals::Differences("the benchmark's comparison".into())),
        );
        // Each method's frame once, then three rounds taking them in turn, so that neither
        // pays for what ran before it (lavapipe's threads winding down, the machine's drift).
        let medians = |backends: [&dyn Backend; 2], frames: [&Frame; 2]| {
            let mut times = [vec![], vec![]];
            for k in 0..2 {
                let _ = backends[k].render(frames[k]).unwrap();
            }
            for _ in 0..3 {
                for k in 0..2 {
                    let t = Instant::now();
                    backends[k].render(frames[k]).unwrap();
                    times[k].push(t.elapsed().as_secs_f64());
                }
            }
            times.map(|mut t| {
                t.sort_by(f64::total_cmp);
                t[1]
            })
        };
        let frames = [&prepared, &differences].map(|p| Frame::still(p, width, height).with_samples(1));
        let gpus = [&prepared, &differences].map(|p| GpuBackend::for_frames(&gpu, p, None).unwrap());
        let cpus = [&prepared, &differences].map(CpuBackend::new);
        let on_gpu = medians([&gpus[0], &gpus[1]], [&frames[0], &frames[1]]);
        let on_cpu = medians([&cpus[0], &cpus[1]], [&frames[0], &frames[1]]);
        let row = [on_gpu[0], on_gpu[1], on_cpu[0], on_cpu[1]];
        let name = file.file_stem().unwrap().to_string_lossy().into_owned();
        println!("| {name} | {:.4} | {:.4} | {:.3} | {:.3} |", row[0], row[1], row[2], row[3]);
    }
}

fn main() {
    if std::env::args().nth(1).as_deref() == Some("normals") {
        normals_table(&std::env::args().nth(2).unwrap_or_default());
        return;
    }
    if std::env::args().nth(1).as_deref() == Some("volumes") {
        volume_table();
        return;
    }
    if std::env::args().nth(1).as_deref() == Some("lsp") {
        lsp_table();
        return;
    }
    if std::env::args().nth(1).as_deref() == Some("horizon") {
        horizon_table(256);
        return;
    }
    if std::env::args().nth(1).as_deref() == Some("tracer") {
        tracer_table(std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(256), &std::env::args().nth(3).unwrap_or_default());
        return;
    }
    let size: u32 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(256);
    let filter = std::env::args().nth(2).unwrap_or_default();
    let gpu = sdfc_render::Gpu::new(&Default::default()).expect("a GPU adapter (or lavapipe)");
    println!("Adapter: {}; image {size}x{size}, 1 sample.\n", gpu.describe());
    println!("| scene | level | sdfc ms | naga ms | WGSL KiB | pipeline + first frame ms | render ms | mean steps/px | prim evals/px |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut scenes: Vec<(String, String)> = vec![];
    for n in [10, 100, 1000, 10000] {
        scenes.push((format!("grid {n}"), grid(n)));
    }
    scenes.push((
        "grid 1000, hand-written .repeat".into(),
        "camera { position: [14, 11, 16], target: [0, 0, 0], fov: 45 }\nscene { sphere(0.3).repeat(1, count: 10) }".into(),
    ));
    for n in [10, 100, 1000, 10000] {
        scenes.push((format!("scattered {n}"), scattered(n)));
    }
    for ex in ["showcase", "columns", "fractals"] {
        scenes.push((format!("examples/{ex}"), std::fs::read_to_string(root.join(format!("{ex}.sdf"))).unwrap()));
    }
    for (name, src) in scenes.into_iter().filter(|(n, _)| n.contains(&filter)) {
        for level in [OptLevel::O0, OptLevel::O2] {
            let t = Instant::now();
            let el = elaborate(FileId(0), &src, &mut NoImports);
            let Some(scene) = el.scene else { panic!("{name} does not compile: {:?}", el.diagnostics) };
            let prepared = Prepared::optimized(scene, level);
            let t_front = t.elapsed();
            let source = sdfc_wgsl::tracer_source(&prepared).expect("valid WGSL");
            let (t_sdfc, t_naga, wgsl) = (t_front + source.emit, source.naga, source.wgsl.clone());
            let scene = prepared.scene();
            let frame = Frame::still(&prepared, size, size).with_samples(1);
            let prims = scene.nodes.iter().filter(|n| matches!(n.kind, sdfc_ir::NodeKind::Prim(_))).count();
            // The -O0 tracer of 10 000 shapes takes minutes to build on lavapipe: its steps come
            // from the CPU backend, which traces the same -O0 distance, and its primitive
            // evaluations from the rule that -O0 evaluates every primitive at every step (the
            // counting build confirms the rule on every smaller row).
            if level == OptLevel::O0 && prims >= 5_000 {
                let t = Instant::now();
                let (steps, _) = CpuBackend::new(&prepared).render(&frame.clone().with_aov(Aov::StepCount)).unwrap();
                let mean = steps.iter().map(|&s| s as f64).sum::<f64>() / steps.len() as f64;
                println!(
                    "| {name} | -O0 | {:.1} | {:.1} | {:.0} | — | — (CPU backend: {:.0} s) | {mean:.1} | {:.0} (= {prims} × steps) |",
                    t_sdfc.as_secs_f64() * 1e3,
                    t_naga.as_secs_f64() * 1e3,
                    wgsl.len() as f64 / 1024.0,
                    t.elapsed().as_secs_f64(),
                    mean * prims as f64
                );
                continue;
            }
            let backend = GpuBackend::for_frames(&gpu, &prepared, Some(source)).unwrap();
            // lavapipe compiles the shader at its first dispatch: time the second frame.
            let (_, first) = backend.render(&frame).unwrap();
            let t_pipe = backend.pipeline_time() + first.render;
            let (_, timings) = backend.render(&frame).unwrap();
            let (steps, _) = backend.render(&frame.clone().with_aov(Aov::StepCount)).unwrap();
            let mean = steps.iter().map(|&s| s as f64).sum::<f64>() / steps.len() as f64;
            drop(backend);
            // Primitive evaluations, from the counting build of the same tracer.
            let counting = sdfc_wgsl::counting_tracer_source(&prepared).expect("valid WGSL");
            let counting = GpuBackend::for_frames(&gpu, &prepared, Some(counting)).unwrap();
            let (evals, _) = counting.render(&frame.with_aov(Aov::PrimEvals)).unwrap();
            let evals = evals.iter().map(|&s| s as f64).sum::<f64>() / evals.len() as f64;
            println!(
                "| {name} | -O{} | {:.1} | {:.1} | {:.0} | {:.0} | {:.0} | {mean:.1} | {evals:.1} |",
                level as u8,
                t_sdfc.as_secs_f64() * 1e3,
                t_naga.as_secs_f64() * 1e3,
                wgsl.len() as f64 / 1024.0,
                t_pipe.as_secs_f64() * 1e3,
                timings.render.as_secs_f64() * 1e3
            );
        }
    }
}
