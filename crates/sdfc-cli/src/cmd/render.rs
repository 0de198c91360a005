//! `sdfc render`: a frame (or an animation) to PNG, on the GPU or on the CPU backend, with
//! `--stats` for time per stage; the frame lists, shards, regions and manifest a render farm
//! drives it with (book, Rendering on a farm).

use crate::args::{AovArg, RenderArgs, StatsFormat};
use crate::failure::{Failure, backend_failure, compile_failure, device_failure};
use crate::image::{AnimationFormat, AnimationWriter, Kind, StillFormat, encode_png, encode_still, frame_path, kind_of};
use crate::output;
use crate::session::{Session, run_inputs};
use sdfc_ir::Prepared;
use sdfc_ir::limits::{MAX_FRAMES, MAX_IMAGE_SIDE, MAX_SAMPLES};
use sdfc_render::Aov;
use sdfc_render::backend::{Backend, Chosen, CpuBackend, GpuBackend, Picking, Workload};
use sdfc_render::section::Section;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The frames to draw, in order: `--frames`, or `--frame-start/--frame-end/--frame-step`, then
/// `--shard`; and whether they make an animation (more than one frame, or a range asked for).
fn frame_list(args: &RenderArgs) -> Result<(Vec<u64>, bool), Failure> {
    let range = args.frame_start.is_some() || args.frame_end.is_some() || args.frame_step.is_some();
    let all = match (&args.frames, range) {
        (Some(_), true) => return Err(Failure::usage("give --frames or --frame-start/--frame-end, not both")),
        (Some(spec), false) => crate::frames::parse_spec(spec).map_err(Failure::usage)?,
        (None, true) => {
            let (Some(s), Some(e)) = (args.frame_start, args.frame_end) else {
                return Err(Failure::usage("a frame range needs both --frame-start and --frame-end"));
            };
            crate::frames::range(s, e, args.frame_step.unwrap_or(1)).map_err(Failure::usage)?
        }
        (None, false) => vec![0],
    };
    let animation = all.len() > 1 || range || args.frames.as_deref().is_some_and(|s| s.contains(['-', ',', 'x']));
    if all.len() as u64 > MAX_FRAMES as u64 {
        return Err(Failure::usage(format!("--frames must be from 1 to {MAX_FRAMES} frames")));
    }
    let frames = match &args.shard {
        Some(s) => {
            let (i, n) = crate::frames::parse_shard(s).map_err(Failure::usage)?;
            crate::frames::shard(&all, i, n)
        }
        None => all,
    };
    Ok((frames, animation || args.shard.is_some()))
}

/// `--section AXIS=VALUE` and `--window U0,V0,U1,V1` for a `w × h` frame of `prepared`.
fn parse_section(section: &str, window: Option<&str>, prepared: &Prepared, w: u32, h: u32) -> Result<Section, Failure> {
    let bad = || Failure::usage(format!("--section takes AXIS=VALUE, such as z=0 or y=0.5, found `{section}`"));
    let (axis, at) = section.split_once('=').ok_or_else(bad)?;
    let axis = match axis.trim() {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        _ => return Err(bad()),
    };
    let at: f64 = at.trim().parse().map_err(|_| bad())?;
    if !at.is_finite() {
        return Err(bad());
    }
    let window = match window {
        None => Section::default_window(axis, Some(prepared.info().bounds[prepared.scene().root.0 as usize]), w, h),
        Some(text) => {
            let bad = || Failure::usage(format!("--window takes U0,V0,U1,V1 with U0 < U1 and V0 < V1, found `{text}`"));
            let v: Vec<f64> = text.split(',').map(|c| c.trim().parse()).collect::<Result<_, _>>().map_err(|_| bad())?;
            let window = <[f64; 4]>::try_from(v).map_err(|_| bad())?;
            if !window.iter().all(|x| x.is_finite()) || window[0] >= window[2] || window[1] >= window[3] {
                return Err(bad());
            }
            window
        }
    };
    Ok(Section { axis, at, window })
}

/// `X,Y,W,H` inside a `w × h` frame.
fn parse_region(s: &str, w: u32, h: u32) -> Result<[u32; 4], Failure> {
    let bad = || Failure::usage(format!("--region takes X,Y,W,H in pixels inside the {w}x{h} frame, found `{s}`"));
    let v: Vec<u32> = s.split(',').map(|c| c.trim().parse()).collect::<Result<_, _>>().map_err(|_| bad())?;
    let [x, y, rw, rh] = <[u32; 4]>::try_from(v).map_err(|_| bad())?;
    if rw == 0 || rh == 0 || x as u64 + rw as u64 > w as u64 || y as u64 + rh as u64 > h as u64 {
        return Err(bad());
    }
    Ok([x, y, rw, rh])
}

pub fn run(session: &mut Session, args: RenderArgs) -> Result<(), Failure> {
    let t0 = Instant::now();
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(Failure::usage("--fps must be a positive number"));
    }
    let (frame_numbers, is_animation) = frame_list(&args)?;
    let sink = plan_output(&args, &frame_numbers, is_animation)?;
    if (args.skip_existing || args.shard.is_some() || args.region.is_some()) && !matches!(sink, Sink::Files(..)) {
        return Err(Failure::usage(
            "--shard, --skip-existing and --region write files: give -o a file (or a frame pattern such as out_%04d.png), not an animation file or -",
        ));
    }
    if args.region.is_some() && matches!(&sink, Sink::Files(_, f) if *f != StillFormat::Png) {
        return Err(Failure::usage("--region writes PNGs (they carry their place in the frame for `sdfc stitch`)"));
    }
    let outputs: Vec<PathBuf> = match &sink {
        Sink::Stdout => vec![],
        Sink::Files(files, _) => files.clone(),
        Sink::Animation(path, _) => vec![path.clone()],
    };
    if let Some(first) = outputs.first() {
        output::check_writable(first, &[]).map_err(Failure::user)?;
    }
    // The adapter is picked on a thread while the scene compiles.
    let picking = Picking::start(args.backend.request(), args.adapter.clone());
    let elaborated = session.elaborate(&args.input)?;
    let t_front = t0.elapsed();
    let t = Instant::now();
    let mut scene = sdfc_ir::opt::optimize_owned(elaborated, session.opt_level);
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
    let (full_w, full_h) = (r.width, r.height);
    if full_w == 0 || full_h == 0 || full_w > MAX_IMAGE_SIDE || full_h > MAX_IMAGE_SIDE {
        return Err(Failure::usage(format!("image size {full_w}x{full_h} is outside 1..={MAX_IMAGE_SIDE} pixels per side")));
    }
    let region = args.region.as_deref().map(|s| parse_region(s, full_w, full_h)).transpose()?;
    // What each file holds: the region, or the whole frame.
    let (w, h) = region.map_or((full_w, full_h), |r| (r[2], r[3]));
    if r.samples == 0 || r.samples > MAX_SAMPLES {
        return Err(Failure::usage(format!("samples must be from 1 to {MAX_SAMPLES}, found {}", r.samples)));
    }
    let t = Instant::now();
    let prepared = Prepared::new(scene);
    let scene = prepared.scene();
    let t_analysis = t.elapsed();
    // The WGSL is made while the adapter is picked, unless the backend may turn out to be the
    // CPU's (which needs none): then after, and only for the GPU.
    let mut source =
        if picking.may_choose_cpu(&prepared) { None } else { Some(sdfc_wgsl::tracer_source(&prepared).map_err(compile_failure)?) };
    let mut t_source = source.as_ref().map_or((Duration::ZERO, Duration::ZERO), |s| (s.emit, s.naga));
    let mut frame =
        sdfc_render::Frame { view: camera.view(scene, time, &params)?, region, ..sdfc_render::Frame::of(&prepared, time, &params) }
            .with_aov(args.aov.aov());
    let section = args.section.as_deref().map(|s| parse_section(s, args.window.as_deref(), &prepared, full_w, full_h)).transpose()?;
    if section.is_some() && !matches!(args.aov, AovArg::Color | AovArg::Mask) {
        return Err(Failure::usage("a section is drawn as the distance picture (`--aov color`) or the mask (`--aov mask`)"));
    }
    // A moving camera is checked at every frame before any is drawn.
    for &f in &frame_numbers {
        camera.view(scene, time + f as f64 / args.fps, &params)?;
    }
    // --skip-existing: a file that exists is whole (every file is written atomically).
    let mut todo: Vec<usize> = vec![];
    for k in 0..frame_numbers.len() {
        match &sink {
            Sink::Files(files, _) if args.skip_existing && files[k].exists() => {
                eprintln!("frame {}: {} exists, skipped", frame_numbers[k], files[k].display());
            }
            _ => todo.push(k),
        }
    }
    let workload = Workload {
        frames: frame_numbers.len(),
        samples_per_frame: w as u64 * h as u64 * scene.render.samples as u64,
        farm_task: args.shard.is_some() || args.region.is_some(),
    };
    let t = Instant::now();
    let (chosen, warning) = picking.choose(&prepared, &workload).map_err(device_failure)?;
    if let Some(w) = warning {
        eprintln!("warning: {w}");
    }
    let t_adapter = t.elapsed();
    // A test hook: `SDFC_SIMULATE_GPU_FAULT=pipeline|device-lost` makes the GPU fail for real
    // (book, For contributors), so that tests see what users see.
    let fault = std::env::var("SDFC_SIMULATE_GPU_FAULT").ok().and_then(|v| sdfc_render::SimulatedFault::parse(&v));
    let mut t_pipeline = Duration::ZERO;
    let gpu;
    let backend: Box<dyn Backend + '_> = match chosen {
        Chosen::Cpu => Box::new(CpuBackend::new(&prepared)),
        Chosen::Gpu(g) => {
            gpu = g;
            let source = match source.take() {
                Some(s) => s,
                None => sdfc_wgsl::tracer_source(&prepared).map_err(compile_failure)?,
            };
            t_source = (source.emit, source.naga);
            if let Some(f @ sdfc_render::SimulatedFault::Pipeline) = fault {
                gpu.simulate_fault(f);
            }
            let backend = GpuBackend::for_frames(&gpu, &prepared, Some(source)).map_err(backend_failure)?;
            if let Some(f @ sdfc_render::SimulatedFault::DeviceLost) = fault {
                gpu.simulate_fault(f);
            }
            t_pipeline = backend.pipeline_time();
            Box::new(backend)
        }
    };
    let (t_emit, t_naga) = t_source;
    let adapter = backend.describe();
    let count = todo.len();
    let progress = if count > 1 && std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(count as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut manifest = match &args.manifest {
        Some(path) => Some(
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(path)
                .map_err(|e| Failure::user(format!("cannot open the manifest {}: {e}", path.display())))?,
        ),
        None => None,
    };
    let mut timings = sdfc_render::Timings::default();
    let mut t_png = Duration::ZERO;
    let mut animation = match &sink {
        Sink::Animation(path, format) => {
            Some(AnimationWriter::new(path, *format, w, h, count as u32, args.fps, frame.aov).map_err(Failure::user)?)
        }
        _ => None,
    };
    // A shape whose argument is not a number with these inputs is said once per render.
    let mut undefined_checked = false;
    for (done, &i) in todo.iter().enumerate() {
        let started = Instant::now();
        let t = time + frame_numbers[i] as f64 / args.fps;
        if !undefined_checked && (done == 0 || scene.uses_time) {
            if let Some(d) = sdfc_ir::undefined::undefined_value(scene, t, &params) {
                session.report(&[d]);
                undefined_checked = true;
            }
            // Past the first frames a time-dependent scan costs more than it tells.
            undefined_checked |= done >= 64;
        }
        let frame_time = t;
        frame.time = t as f32;
        frame.view = camera.view(scene, t, &params)?;
        let (pixels, tm) = match &section {
            Some(s) => backend.section(s, &frame, frame_time, &params),
            None => backend.render(&frame),
        }
        .map_err(backend_failure)?;
        timings.render += tm.render;
        timings.readback += tm.readback;
        let t = Instant::now();
        match (&sink, &mut animation) {
            (Sink::Stdout, _) => {
                let png = encode_png(&pixels, w, h, frame.aov).map_err(Failure::user)?;
                output::write(&output::Target::Stdout, &png).map_err(Failure::user)?;
            }
            (Sink::Files(files, format), _) => {
                let mut bytes = encode_still(&pixels, w, h, frame.aov, *format).map_err(Failure::user)?;
                if let Some([x, y, rw, rh]) = region {
                    let text = format!("{x},{y},{rw},{rh} of {full_w},{full_h}");
                    bytes = crate::cmd::stitch::with_text_chunk(&bytes, crate::cmd::stitch::REGION_KEY, &text);
                }
                output::write_file(&files[i], &bytes).map_err(Failure::user)?;
                if let Some(m) = &mut manifest {
                    use sha2::Digest;
                    let mut hash = sha2::Sha256::new();
                    for p in &pixels {
                        hash.update(p.to_le_bytes());
                    }
                    let line = serde_json::json!({
                        "frame": frame_numbers[i],
                        "time": frame_time,
                        "file": files[i].display().to_string(),
                        "bytes": bytes.len(),
                        "sha256": hash.finalize().iter().map(|b| format!("{b:02x}")).collect::<String>(),
                        "region": region,
                        "adapter": adapter,
                        "seconds": started.elapsed().as_secs_f64(),
                    });
                    // One write of one line: appends from several workers stay whole lines.
                    std::io::Write::write_all(m, format!("{line}\n").as_bytes())
                        .map_err(|e| Failure::user(format!("cannot write the manifest: {e}")))?;
                }
            }
            (Sink::Animation(..), Some(writer)) => writer.add(&pixels).map_err(Failure::user)?,
            (Sink::Animation(..), None) => unreachable!("an animation sink has its writer"),
        }
        t_png += t.elapsed();
        if is_animation {
            if progress.is_hidden() {
                let to = match &sink {
                    Sink::Files(files, _) => files[i].display().to_string(),
                    _ => args.output.display().to_string(),
                };
                eprintln!("frame {} ({}/{count}): {to}", frame_numbers[i], done + 1);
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
    // The total is the render's own: the pass below is for the statistics only.
    let t_total = t0.elapsed();
    // Steps per pixel of the last frame, from one more pass that returns raw step counts.
    // A section marches no rays.
    let steps = if args.stats.is_some() && section.is_none() {
        frame.aov = Aov::StepCount;
        let counts = backend.render(&frame).map_err(backend_failure)?.0;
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
        ("total", t_total),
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
            eprintln!("{{\"adapter\":\"{}\",\"frames\":{},{}}}", adapter.replace('"', "'"), count, fields.join(","));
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

fn plan_output(args: &RenderArgs, frames: &[u64], animation: bool) -> Result<Sink, Failure> {
    if args.output.as_os_str() == "-" {
        if animation {
            return Err(Failure::usage(
                "an animation cannot go to standard output: give -o a frame pattern (out_%04d.png) or an animation file (.gif, .apng, .mp4, .webm)",
            ));
        }
        return Ok(Sink::Stdout);
    }
    match kind_of(&args.output).map_err(Failure::usage)? {
        Kind::Animation(format) => Ok(Sink::Animation(args.output.clone(), format)),
        Kind::Still(format) if !animation => Ok(Sink::Files(vec![args.output.clone()], format)),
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
                std::fs::create_dir_all(dir)
                    .map_err(|e| Failure::user(format!("cannot create the folder {} for the frames: {e}", dir.display())))?;
            }
            Ok(Sink::Files(frames.iter().map(|&f| frame_path(&args.output, f).unwrap()).collect(), format))
        }
    }
}
