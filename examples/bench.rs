//! The optimizer benchmark: compile time (sdfc and naga separately), WGSL size, render time and
//! tracer steps per pixel, at -O0 and -O2, over scenes of N spheres (a `for`-loop grid and a
//! scattered set) and a few examples.
//!
//! ```sh
//! cargo run --release -p sdfc-cli --example bench            # 256x256, on the adapter wgpu picks
//! cargo run --release -p sdfc-cli --example bench -- 512      # another image size
//! cargo run --release -p sdfc-cli --example bench -- 256 grid  # only scenes whose name has "grid"
//! ```
//!
//! It prints a Markdown table (the one in the book's Performance chapter).

use sdfc_ir::opt::{OptLevel, optimize};
use sdfc_ir::{NoImports, elaborate};
use sdfc_syntax::FileId;
use std::time::Instant;

fn grid(n: usize) -> String {
    // The most cubic a × b × c = n.
    let a = (n as f64).cbrt().round() as usize;
    let (a, b, c) = match n {
        10 => (10, 1, 1),
        100 => (10, 10, 1),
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

fn main() {
    let size: u32 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(256);
    let filter = std::env::args().nth(2).unwrap_or_default();
    let gpu = sdfc_render::Gpu::new(&Default::default()).expect("a GPU adapter (or lavapipe)");
    println!("Adapter: {}; image {size}x{size}, 1 sample.\n", gpu.describe());
    println!("| scene | level | sdfc ms | naga ms | WGSL KiB | pipeline ms | render ms | mean steps/px |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut scenes: Vec<(String, String)> = vec![];
    for n in [10, 100, 1000, 10000] {
        scenes.push((format!("grid {n}"), grid(n)));
    }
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
            let scene = optimize(&scene, level);
            let wgsl = sdfc_wgsl::emit_compute(&scene);
            let t_sdfc = t.elapsed();
            let t = Instant::now();
            sdfc_wgsl::validate(&wgsl).expect("valid WGSL");
            let t_naga = t.elapsed();
            let (tracer, t_pipe) = gpu.tracer(&wgsl, scene.params.len()).unwrap();
            let mut frame = sdfc_render::Frame { width: size, height: size, time: 0.0, aov: 0, samples: 1, params: scene.default_params().iter().map(|&p| p as f32).collect() };
            let (_, timings) = gpu.render(&tracer, &frame).unwrap();
            frame.aov = 6;
            let (steps, _) = gpu.render(&tracer, &frame).unwrap();
            let mean = steps.iter().map(|&s| s as f64).sum::<f64>() / steps.len() as f64;
            println!(
                "| {name} | -O{} | {:.1} | {:.1} | {:.0} | {:.0} | {:.0} | {mean:.1} |",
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
