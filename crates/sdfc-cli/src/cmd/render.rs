//! `sdfc render`: a frame (or an animation) to PNG, on the GPU or on the CPU backend, with
//! `--stats` for time per stage.

use crate::args::{Backend, RenderArgs, StatsFormat};
use crate::failure::{Failure, exit, internal_error};
use crate::image::{AnimationFormat, AnimationWriter, Kind, StillFormat, encode_png, encode_still, frame_path, kind_of};
use crate::output;
use crate::session::{Session, compile_wgsl, run_inputs};
use sdfc_ir::SceneInfo;
use sdfc_ir::limits::{MAX_FRAMES, MAX_IMAGE_SIDE, MAX_SAMPLES};
use sdfc_render::Aov;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

pub fn run(session: &mut Session, args: RenderArgs) -> Result<(), Failure> {
    let t0 = Instant::now();
    if args.frames == 0 || args.frames > MAX_FRAMES {
        return Err(Failure::usage(format!("--frames must be from 1 to {MAX_FRAMES}")));
    }
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(Failure::usage("--fps must be a positive number"));
    }
    let sink = plan_output(&args)?;
    let outputs: Vec<PathBuf> = match &sink {
        Sink::Stdout => vec![],
        Sink::Files(files, _) => files.clone(),
        Sink::Animation(path, _) => vec![path.clone()],
    };
    if let Some(first) = outputs.first() {
        output::check_writable(first, &[]).map_err(Failure::user)?;
    }
    let elaborated = session.elaborate(&args.input)?;
    let t_front = t0.elapsed();
    let t = Instant::now();
    let mut scene = sdfc_ir::opt::optimize(&elaborated, session.opt_level);
    let t_opt = t.elapsed();
    for o in &outputs {
        output::check_writable(o, &session.input_paths()).map_err(Failure::user)?;
    }
    let (time, params) = run_inputs(&scene, &args.inputs)?;
    let r = &mut scene.render;
    if let Some(w) = args.width {
        r.width = w;
    }
    if let Some(h) = args.height {
        r.height = h;
    }
    if let Some(s) = args.samples {
        r.samples = s;
    }
    if !(1.0..=1.9).contains(&args.relaxation) {
        return Err(Failure::usage(format!("--relaxation must be from 1 to 1.9, found {}", args.relaxation)));
    }
    r.relaxation = args.relaxation;
    r.refine = !args.no_refine;
    if let Some(fov) = args.fov
        && !(fov > 0.0 && fov < 180.0)
    {
        return Err(Failure::usage(format!("--fov must be between 0 and 180 degrees, found {fov}")));
    }
    let camera = CameraOverride { position: args.camera_position, target: args.camera_target, up: args.camera_up, fov: args.fov };
    let (w, h) = (r.width, r.height);
    if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(Failure::usage(format!("image size {w}x{h} is outside 1..={MAX_IMAGE_SIDE} pixels per side")));
    }
    if r.samples == 0 || r.samples > MAX_SAMPLES {
        return Err(Failure::usage(format!("samples must be from 1 to {MAX_SAMPLES}, found {}", r.samples)));
    }
    let t = Instant::now();
    let info = SceneInfo::of(&scene);
    let t_analysis = t.elapsed();
    let (wgsl, cull, t_emit, t_naga) = compile_wgsl(&scene, &info)?;
    let gpu_fail = |e: sdfc_render::RenderError| match e {
        sdfc_render::RenderError::Pipeline(m) => internal_error("the GPU driver rejected the generated shader", &m, &wgsl),
        sdfc_render::RenderError::Limits(m) => Failure::usage(m),
        other => Failure { code: exit::GPU, message: Some(format!("error: {other}")) },
    };
    let mut frame = sdfc_render::Frame {
        width: w,
        height: h,
        time: time as f32,
        aov: args.aov.aov(),
        samples: scene.render.samples,
        params: params.iter().map(|&p| p as f32).collect(),
        view: camera.view(&scene, time, &params)?,
    };
    // A moving camera is checked at every frame before any is drawn.
    for i in 1..outputs.len() {
        camera.view(&scene, time + i as f64 / args.fps, &params)?;
    }
    let t = Instant::now();
    let gpu = match args.backend {
        Backend::Cpu => None,
        Backend::Gpu => Some(sdfc_render::Gpu::new(&sdfc_render::AdapterChoice { name: args.adapter.clone() }).map_err(gpu_fail)?),
        Backend::Auto => match sdfc_render::Gpu::new(&sdfc_render::AdapterChoice { name: args.adapter.clone() }) {
            Ok(g) => Some(g),
            Err(sdfc_render::RenderError::NoAdapter(_)) if args.adapter.is_none() => {
                eprintln!("warning: no GPU adapter found; rendering on the CPU (install mesa-vulkan-drivers for lavapipe, or pass --backend cpu)");
                None
            }
            Err(e) => return Err(gpu_fail(e)),
        },
    };
    let t_adapter = t.elapsed();
    // A test hook: `SDFC_SIMULATE_GPU_FAULT=pipeline|device-lost` makes the GPU fail for real
    // (book, For contributors), so that tests see what users see.
    let fault = std::env::var("SDFC_SIMULATE_GPU_FAULT").ok().and_then(|v| sdfc_render::SimulatedFault::parse(&v));
    if let (Some(g), Some(f @ sdfc_render::SimulatedFault::Pipeline)) = (&gpu, fault) {
        g.simulate_fault(f);
    }
    let (tracer, t_pipeline) = match &gpu {
        Some(g) => {
            let (tr, d) = g.tracer(&wgsl, scene.params.len(), &cull).map_err(gpu_fail)?;
            (Some(tr), d)
        }
        None => (None, Duration::ZERO),
    };
    if let (Some(g), Some(f @ sdfc_render::SimulatedFault::DeviceLost)) = (&gpu, fault) {
        g.simulate_fault(f);
    }
    let adapter = match &gpu {
        Some(g) => g.describe(),
        None => format!("CPU ({} threads)", std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    let progress = if args.frames > 1 && std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(args.frames as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut timings = sdfc_render::Timings::default();
    let mut t_png = Duration::ZERO;
    let mut animation = match &sink {
        Sink::Animation(path, format) => Some(AnimationWriter::new(path, *format, w, h, args.frames, args.fps, frame.aov).map_err(Failure::user)?),
        _ => None,
    };
    for i in 0..args.frames as usize {
        let t = time + i as f64 / args.fps;
        frame.time = t as f32;
        frame.view = camera.view(&scene, t, &params)?;
        let (pixels, tm) = match (&gpu, &tracer) {
            (Some(g), Some(tr)) => g.render(tr, &frame).map_err(gpu_fail)?,
            _ => {
                let t = Instant::now();
                let px = sdfc_render::cpu::render(&scene, &info, &frame);
                (px, sdfc_render::Timings { render: t.elapsed(), ..Default::default() })
            }
        };
        timings.render += tm.render;
        timings.readback += tm.readback;
        let t = Instant::now();
        match (&sink, &mut animation) {
            (Sink::Stdout, _) => {
                let png = encode_png(&pixels, w, h, frame.aov).map_err(Failure::user)?;
                output::write(&output::Target::Stdout, &png).map_err(Failure::user)?;
            }
            (Sink::Files(files, format), _) => {
                let bytes = encode_still(&pixels, w, h, frame.aov, *format).map_err(Failure::user)?;
                output::write_atomic(&files[i], &bytes).map_err(Failure::user)?;
            }
            (Sink::Animation(..), Some(writer)) => writer.add(&pixels).map_err(Failure::user)?,
            (Sink::Animation(..), None) => unreachable!("an animation sink has its writer"),
        }
        t_png += t.elapsed();
        if args.frames > 1 {
            if progress.is_hidden() {
                let to = match &sink {
                    Sink::Files(files, _) => files[i].display().to_string(),
                    _ => args.output.display().to_string(),
                };
                eprintln!("frame {}/{}: {to}", i + 1, args.frames);
            }
            progress.inc(1);
        }
    }
    if let Some(writer) = animation {
        let t = Instant::now();
        writer.finish().map_err(Failure::user)?;
        t_png += t.elapsed();
    }
    progress.finish_and_clear();
    // Steps per pixel of the last frame, from one more pass that returns raw step counts.
    let steps = if args.stats.is_some() {
        frame.aov = Aov::StepCount;
        let counts = match (&gpu, &tracer) {
            (Some(g), Some(tr)) => g.render(tr, &frame).map_err(gpu_fail)?.0,
            _ => sdfc_render::cpu::render(&scene, &info, &frame),
        };
        let mut sorted = counts.clone();
        sorted.sort_unstable();
        let mean = counts.iter().map(|&c| c as f64).sum::<f64>() / counts.len() as f64;
        let p99 = sorted[((sorted.len() as f64 * 0.99) as usize).min(sorted.len() - 1)];
        Some((mean, p99, *sorted.last().unwrap()))
    } else {
        None
    };
    let stages = [
        ("parse_and_elaborate", t_front),
        ("optimize", t_opt),
        ("analysis", t_analysis),
        ("emit", t_emit),
        ("naga", t_naga),
        ("adapter", t_adapter),
        ("pipeline", t_pipeline),
        ("render", timings.render),
        ("readback", timings.readback),
        ("png", t_png),
        ("total", t0.elapsed()),
    ];
    match args.stats {
        Some(StatsFormat::Text) => {
            eprintln!("adapter:   {adapter}");
            for (name, d) in stages {
                eprintln!("{:<14} {:>9.2} ms", format!("{name}:"), ms(d));
            }
            if let Some((mean, p99, max)) = steps {
                eprintln!("steps per pixel: mean {mean:.1}, p99 {p99}, max {max}");
            }
        }
        Some(StatsFormat::Json) => {
            let mut fields: Vec<String> = stages.iter().map(|(n, d)| format!("\"{n}_ms\":{:.3}", ms(*d))).collect();
            if let Some((mean, p99, max)) = steps {
                fields.push(format!("\"steps_mean\":{mean:.3},\"steps_p99\":{p99},\"steps_max\":{max}"));
            }
            eprintln!("{{\"adapter\":\"{}\",\"frames\":{},{}}}", adapter.replace('"', "'"), args.frames, fields.join(","));
        }
        None => {}
    }
    Ok(())
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1000.0
}

/// The command line's `--camera-*` and `--fov`, which replace the scene camera's fields.
pub(crate) struct CameraOverride {
    pub position: Option<[f64; 3]>,
    pub target: Option<[f64; 3]>,
    pub up: Option<[f64; 3]>,
    pub fov: Option<f64>,
}

impl CameraOverride {
    /// The camera at `time`: the scene's, with the overridden fields replaced.
    pub fn view(&self, scene: &sdfc_ir::Scene, time: f64, params: &[f64]) -> Result<sdfc_ir::View, Failure> {
        let mut v = scene.view_at(time, params);
        v.position = self.position.unwrap_or(v.position);
        v.target = self.target.unwrap_or(v.target);
        v.up = self.up.unwrap_or(v.up);
        v.fov = self.fov.unwrap_or(v.fov);
        if v.is_degenerate() {
            let when = if scene.camera.moves(&scene.exprs) { format!(" at time {time}") } else { String::new() };
            return Err(Failure::user(format!(
                "the camera's position, target and up do not define a view{when}: target must differ from position, and up must not be parallel to the view direction"
            )));
        }
        Ok(v)
    }
}

/// Where the frames go.
enum Sink {
    /// `-o -`: one PNG on standard output.
    Stdout,
    /// One file per frame: a still, or numbered frames from a `%04d` pattern.
    Files(Vec<PathBuf>, StillFormat),
    /// One animation file.
    Animation(PathBuf, AnimationFormat),
}

fn plan_output(args: &RenderArgs) -> Result<Sink, Failure> {
    if args.output.as_os_str() == "-" {
        if args.frames > 1 {
            return Err(Failure::usage("an animation cannot go to standard output: give -o a frame pattern (out_%04d.png) or an animation file (.gif, .apng, .mp4, .webm)"));
        }
        return Ok(Sink::Stdout);
    }
    match kind_of(&args.output).map_err(Failure::usage)? {
        Kind::Animation(format) => Ok(Sink::Animation(args.output.clone(), format)),
        Kind::Still(format) if args.frames == 1 => Ok(Sink::Files(vec![args.output.clone()], format)),
        Kind::Still(format) => {
            if frame_path(&args.output, 0).is_none() {
                return Err(Failure::usage(format!(
                    "with --frames, -o needs a frame-number pattern such as out_%04d.png, or an animation file (.gif, .apng, .mp4, .webm), found {}",
                    args.output.display()
                )));
            }
            // A render farm's shot folder: made if missing, before any frame is drawn.
            let first = frame_path(&args.output, 0).unwrap();
            if let Some(dir) = first.parent().filter(|d| !d.as_os_str().is_empty() && !d.exists()) {
                std::fs::create_dir_all(dir).map_err(|e| Failure::user(format!("cannot create the folder {} for the frames: {e}", dir.display())))?;
            }
            Ok(Sink::Files((0..args.frames).map(|i| frame_path(&args.output, i).unwrap()).collect(), format))
        }
    }
}
