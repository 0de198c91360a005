//! `sdfc`: the command line of the sdfc compiler. The only part of sdfc that touches files, the
//! terminal, the GPU driver and exit codes; everything else is the pure crates' work.

mod loader;
mod output;
mod report;

use clap::{Args, Parser, Subcommand, ValueEnum};
use loader::Files;
use output::Target;
use report::{Format, Reporter};
use sdfc_ir::{Evaluator, Scene};
use sdfc_syntax::{Diagnostic, FileId};
use std::io::{IsTerminal, Read};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Exit codes (documented in the README's table).
pub mod exit {
    pub const OK: u8 = 0;
    /// The program has errors, or an input or output file cannot be used.
    pub const ERRORS: u8 = 1;
    /// The command line is wrong.
    pub const USAGE: u8 = 2;
    /// No GPU adapter, or the GPU failed.
    pub const GPU: u8 = 3;
    /// A bug in sdfc: it produced WGSL that naga or the driver rejected.
    pub const INTERNAL: u8 = 4;
}

#[derive(Parser)]
#[command(name = "sdfc", version, about = "Compile signed-distance-field scenes (.sdf) to validated WGSL, and render them.")]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// How diagnostics are printed.
    #[arg(long, global = true, value_enum, default_value = "human")]
    diagnostic_format: Format,
    /// Colour in diagnostics (`auto` honours NO_COLOR and whether stderr is a terminal).
    #[arg(long, global = true, value_enum, default_value = "auto")]
    color: ColorChoice,
    /// Optimization level: 0 (straight lowering), 1 (flatten, fold transforms), 2 (also
    /// limited repetition of regular grids).
    #[arg(short = 'O', global = true, default_value_t = 2, value_parser = clap::value_parser!(u8).range(0..=2))]
    opt_level: u8,
}

#[derive(Clone, Copy, ValueEnum)]
enum ColorChoice {
    Auto,
    Always,
    Never,
}

#[derive(Subcommand)]
enum Command {
    /// Check a scene and print its diagnostics.
    Check {
        /// The scene (`-` for stdin).
        input: PathBuf,
    },
    /// Compile a scene to WGSL (validated by naga).
    Compile {
        input: PathBuf,
        /// Output file (`-` or none: stdout).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// What to print: a shader flavour, or an earlier stage.
        #[arg(long, value_enum, default_value = "wgsl")]
        emit: Emit,
        /// Shading language of the output (through naga's back ends).
        #[arg(long, value_enum, default_value = "wgsl")]
        target: TargetArg,
        /// Prefix of every emitted symbol (lower-case letters and digits).
        #[arg(long, default_value = "sdfc")]
        prefix: String,
        /// Bind group of the standalone flavour's uniforms.
        #[arg(long, default_value_t = 0)]
        group: u32,
        /// Binding of the standalone flavour's uniforms.
        #[arg(long, default_value_t = 0)]
        binding: u32,
    },
    /// Render a scene to a PNG on the GPU (or lavapipe).
    Render(RenderArgs),
    /// Render, then render again on every save of the scene or of any file it imports. Errors
    /// are printed and the last good image kept; stop with Ctrl-C.
    Watch(RenderArgs),
    /// Evaluate the scene's distance at points on the CPU; one distance per line.
    Eval {
        input: PathBuf,
        /// A point `x,y,z` (repeatable).
        #[arg(long = "at", value_parser = parse_point, allow_hyphen_values = true)]
        at: Vec<[f64; 3]>,
        /// A file of points, one `x y z` per line (`-` for stdin).
        #[arg(long)]
        points: Option<PathBuf>,
        /// Evaluate with the emitted WGSL on the GPU (f32) instead of on the CPU (f64).
        #[arg(long)]
        gpu: bool,
        /// With `--gpu`: use the adapter whose name contains this text.
        #[arg(long, requires = "gpu")]
        adapter: Option<String>,
        #[command(flatten)]
        inputs: InputArgs,
    },
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum Emit {
    /// The compute tracer that `sdfc render` runs (same as `compute`).
    Wgsl,
    /// Functions, constants and structs only, to paste or include in any WGSL module.
    Library,
    /// Vertex + fragment shader with one documented uniform struct.
    Standalone,
    /// The compute tracer that `sdfc render` runs.
    Compute,
    /// The library as a naga_oil module (`#define_import_path`), for Bevy.
    NagaOil,
    /// The library as a WESL module.
    Wesl,
    /// GLSL `mainImage` for Shadertoy.
    Shadertoy,
    /// The parsed syntax tree.
    Ast,
    /// The scene IR as elaborated.
    Ir,
    /// The scene IR after the optimizer.
    IrOpt,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum TargetArg {
    Wgsl,
    Spirv,
    Glsl,
    Msl,
    Hlsl,
}

#[derive(Args, Clone)]
struct InputArgs {
    /// Value of `time`, in seconds.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    time: f64,
    /// Set a param: `name=value` (repeatable).
    #[arg(long = "set", value_parser = parse_set)]
    set: Vec<(String, f64)>,
}

#[derive(Args, Clone)]
struct RenderArgs {
    input: PathBuf,
    /// The PNG to write.
    #[arg(short, long)]
    output: PathBuf,
    /// Image width (overrides the render block).
    #[arg(long)]
    width: Option<u32>,
    /// Image height (overrides the render block).
    #[arg(long)]
    height: Option<u32>,
    /// Samples per pixel (overrides the render block).
    #[arg(long)]
    samples: Option<u32>,
    /// What to write: the shaded image, or a geometric output.
    #[arg(long, value_enum, default_value = "color")]
    aov: Aov,
    /// Use the adapter whose name contains this text.
    #[arg(long)]
    adapter: Option<String>,
    /// Where to render: `auto` uses a GPU adapter and falls back to the CPU (with a warning)
    /// when there is none; `gpu` requires an adapter; `cpu` uses all cores.
    #[arg(long, value_enum, default_value = "auto")]
    backend: Backend,
    /// Print time per stage and the adapter used (`--stats json` for one JSON object).
    #[arg(long, num_args = 0..=1, default_missing_value = "text", value_enum)]
    stats: Option<StatsFormat>,
    /// Render an animation of this many frames; `-o` then holds a `%d` or `%04d` pattern.
    #[arg(long, default_value_t = 1)]
    frames: u32,
    /// Frames per second of an animation (`time` advances by 1/fps per frame).
    #[arg(long, default_value_t = 30.0)]
    fps: f64,
    /// Over-relaxation factor of the tracer's steps, from 1 (off) to 1.9; a relaxed step that
    /// overshoots falls back to the safe one.
    #[arg(long, default_value_t = sdfc_ir::scene::DEFAULT_RELAXATION)]
    relaxation: f64,
    /// Do not march near misses again with half steps.
    #[arg(long)]
    no_refine: bool,
    #[command(flatten)]
    inputs: InputArgs,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Debug)]
enum StatsFormat {
    Text,
    Json,
}

/// The file name of frame `i` from a pattern with `%d` or `%0Nd`.
fn frame_path(pattern: &Path, i: u32) -> Option<PathBuf> {
    let s = pattern.to_str()?;
    let start = s.find('%')?;
    let rest = &s[start + 1..];
    let end = rest.find('d')?;
    let spec = &rest[..end];
    if !spec.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    let width: usize = spec.parse().unwrap_or(0);
    Some(PathBuf::from(format!("{}{:0width$}{}", &s[..start], i, &rest[end + 1..])))
}

/// Largest animation sdfc renders in one run.
const MAX_FRAMES: u32 = 100_000;

#[derive(Clone, Copy, ValueEnum, PartialEq, Debug)]
enum Backend {
    Auto,
    Gpu,
    Cpu,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Debug)]
enum Aov {
    /// The shaded image (RGB).
    Color,
    /// 255 where the camera ray hits the scene, 0 elsewhere (8-bit grey).
    Mask,
    /// Distance along the ray / max_distance (16-bit grey).
    Depth,
    /// Surface normal as RGB.
    Normal,
    /// Tracer steps as a heat map.
    Steps,
    /// A flat colour per material id.
    Material,
}

impl Aov {
    fn code(self) -> u32 {
        match self {
            Aov::Color => 0,
            Aov::Mask => 1,
            Aov::Depth => 2,
            Aov::Normal => 3,
            Aov::Steps => 4,
            Aov::Material => 5,
        }
    }
}

fn parse_point(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected `x,y,z`, found `{s}`"));
    }
    let mut p = [0.0; 3];
    for (i, part) in parts.iter().enumerate() {
        p[i] = part.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("`{part}` is not a finite number"))?;
    }
    Ok(p)
}

fn parse_set(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s.split_once('=').ok_or_else(|| format!("expected `name=value`, found `{s}`"))?;
    let v = value.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("`{value}` is not a finite number"))?;
    Ok((name.trim().to_string(), v))
}

/// A failure that ends the command: what to print and the exit code.
struct Failure {
    code: u8,
    message: Option<String>,
}

impl Failure {
    fn errors() -> Failure {
        Failure { code: exit::ERRORS, message: None }
    }
    fn user(message: impl Into<String>) -> Failure {
        Failure { code: exit::ERRORS, message: Some(message.into()) }
    }
}

struct Session {
    files: Files,
    reporter: Reporter,
    opt_level: sdfc_ir::opt::OptLevel,
}

impl Session {
    fn report(&self, diags: &[Diagnostic]) {
        let mut err = std::io::stderr().lock();
        self.reporter.emit(&self.files, diags, &mut err);
    }

    /// Reads the main file (or stdin).
    fn read_main(&mut self, input: &Path) -> Result<FileId, Failure> {
        if input.as_os_str() == "-" {
            let mut bytes = vec![];
            std::io::stdin()
                .take(loader::MAX_SOURCE_BYTES + 1)
                .read_to_end(&mut bytes)
                .map_err(|e| Failure::user(format!("cannot read stdin: {e}")))?;
            let text = loader::decode_source(bytes).map_err(|e| Failure::user(format!("cannot read stdin: {e}")))?;
            return Ok(self.files.add("<stdin>".into(), None, text));
        }
        let text = loader::read_source(input).map_err(|e| Failure::user(format!("cannot read {}: {e}", input.display())))?;
        let canon = input.canonicalize().ok();
        Ok(self.files.add(input.display().to_string(), canon, text))
    }

    /// Parses, elaborates and reports; the scene if there were no errors.
    fn elaborate(&mut self, input: &Path) -> Result<Scene, Failure> {
        let main = self.read_main(input)?;
        let text = self.files.get(main).text.clone();
        let el = sdfc_ir::elaborate(main, &text, &mut self.files);
        self.report(&el.diagnostics);
        el.scene.ok_or_else(Failure::errors)
    }

    /// The elaborated scene after the optimizer at the session's level.
    fn scene(&mut self, input: &Path) -> Result<Scene, Failure> {
        let scene = self.elaborate(input)?;
        Ok(sdfc_ir::opt::optimize(&scene, self.opt_level))
    }

    fn input_paths(&self) -> Vec<PathBuf> {
        self.files.files.iter().filter_map(|f| f.path.clone()).collect()
    }
}

/// Run-time inputs from the command line, checked against the scene's params.
fn run_inputs(scene: &Scene, args: &InputArgs) -> Result<(f64, Vec<f64>), Failure> {
    let mut params = scene.default_params();
    for (name, value) in &args.set {
        let Some(i) = scene.params.iter().position(|p| p.name == *name) else {
            let names: Vec<&str> = scene.params.iter().map(|p| p.name.as_str()).collect();
            let hint = match sdfc_syntax::diagnostic::did_you_mean(name, names.iter().copied()) {
                Some(s) => format!("; did you mean `{s}`?"),
                None if names.is_empty() => "; the scene has no params".into(),
                None => format!("; the scene's params are {}", names.join(", ")),
            };
            return Err(Failure { code: exit::USAGE, message: Some(format!("--set: unknown param `{name}`{hint}")) });
        };
        let p = &scene.params[i];
        if *value < p.min || *value > p.max {
            return Err(Failure {
                code: exit::USAGE,
                message: Some(format!("--set: {name} = {value} is outside its range {}..{}", p.min, p.max)),
            });
        }
        params[i] = *value;
    }
    Ok((args.time, params))
}

/// The compute tracer, validated; with the time spent emitting and in naga.
/// The compute tracer and its `sdfc_cull` buffer, validated, with the time to emit and to
/// validate.
fn compile_wgsl(scene: &Scene) -> Result<(String, Vec<u32>, Duration, Duration), Failure> {
    let start = Instant::now();
    let (wgsl, cull) = sdfc_wgsl::emit::emit_render(scene);
    let t_emit = start.elapsed();
    let start = Instant::now();
    match sdfc_wgsl::check(wgsl) {
        Ok((wgsl, _)) => Ok((wgsl, cull, t_emit, start.elapsed())),
        Err(e) => Err(compile_failure(e)),
    }
}

/// A shader over the size limit is the scene's problem; one naga rejects is ours.
fn compile_failure(e: sdfc_wgsl::CompileError) -> Failure {
    match e {
        sdfc_wgsl::CompileError::TooLarge { bytes } => Failure::user(format!("error: {}", sdfc_wgsl::CompileError::too_large_message(bytes))),
        sdfc_wgsl::CompileError::Internal(e) => internal_error("naga rejected the shader that sdfc generated", &e.message, &e.wgsl),
    }
}

/// Saves the WGSL for a bug report and says so.
fn internal_error(what: &str, detail: &str, wgsl: &str) -> Failure {
    let path = std::env::temp_dir().join(format!("sdfc-internal-error-{}.wgsl", std::process::id()));
    let saved = match std::fs::write(&path, wgsl) {
        Ok(()) => format!("the WGSL is saved in {}", path.display()),
        Err(e) => format!("the WGSL could not be saved ({e})"),
    };
    Failure {
        code: exit::INTERNAL,
        message: Some(format!(
            "internal compiler error: {what}.\nThis is a bug in sdfc, not in your scene; please report it with the scene and the saved WGSL ({saved}).\n\n{detail}"
        )),
    }
}

fn run(cli: Cli) -> Result<(), Failure> {
    let color = match cli.color {
        ColorChoice::Always => true,
        ColorChoice::Never => false,
        ColorChoice::Auto => std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()) && std::io::stderr().is_terminal(),
    };
    let opt_level = match cli.opt_level {
        0 => sdfc_ir::opt::OptLevel::O0,
        1 => sdfc_ir::opt::OptLevel::O1,
        _ => sdfc_ir::opt::OptLevel::O2,
    };
    let mut session = Session { files: Files::default(), reporter: Reporter { format: cli.diagnostic_format, color }, opt_level };
    match cli.command {
        Command::Check { input } => {
            session.scene(&input)?;
            Ok(())
        }
        Command::Compile { input, output, emit, target, prefix, group, binding } => {
            if !sdfc_wgsl::flavour::is_valid_prefix(&prefix) {
                return Err(Failure {
                    code: exit::USAGE,
                    message: Some(format!("--prefix must be lower-case letters and digits, starting with a letter; found `{prefix}`")),
                });
            }
            let target_out = Target::from_arg(output.as_deref());
            if let Target::File(p) = &target_out {
                output::check_writable(p, &[]).map_err(Failure::user)?;
            }
            let text = match emit {
                Emit::Ast => {
                    let main = session.read_main(&input)?;
                    let (ast, diags) = sdfc_syntax::parse(main, &session.files.get(main).text);
                    session.report(&diags);
                    if sdfc_syntax::diagnostic::has_errors(&diags) {
                        return Err(Failure::errors());
                    }
                    format!("{ast:#?}\n")
                }
                Emit::Ir => {
                    let scene = session.elaborate(&input)?;
                    sdfc_ir::dump::dump(&scene)
                }
                Emit::IrOpt => {
                    let scene = session.scene(&input)?;
                    sdfc_ir::dump::dump(&scene)
                }
                flavour => {
                    let scene = session.scene(&input)?;
                    let flavour = match flavour {
                        Emit::Library => sdfc_wgsl::Flavour::Library,
                        Emit::Standalone => sdfc_wgsl::Flavour::Standalone { group, binding },
                        Emit::NagaOil => sdfc_wgsl::Flavour::NagaOil,
                        Emit::Wesl => sdfc_wgsl::Flavour::Wesl,
                        Emit::Shadertoy => sdfc_wgsl::Flavour::Shadertoy,
                        _ => sdfc_wgsl::Flavour::Compute,
                    };
                    let target_lang = match target {
                        TargetArg::Wgsl => sdfc_wgsl::Target::Wgsl,
                        TargetArg::Spirv => sdfc_wgsl::Target::Spirv,
                        TargetArg::Glsl => sdfc_wgsl::Target::Glsl,
                        TargetArg::Msl => sdfc_wgsl::Target::Msl,
                        TargetArg::Hlsl => sdfc_wgsl::Target::Hlsl,
                    };
                    if flavour == sdfc_wgsl::Flavour::Shadertoy && target_lang != sdfc_wgsl::Target::Wgsl {
                        return Err(Failure { code: exit::USAGE, message: Some("--emit shadertoy is GLSL already; leave out --target".into()) });
                    }
                    if matches!(flavour, sdfc_wgsl::Flavour::Library | sdfc_wgsl::Flavour::NagaOil | sdfc_wgsl::Flavour::Wesl)
                        && target_lang == sdfc_wgsl::Target::Glsl
                    {
                        return Err(Failure { code: exit::USAGE, message: Some("GLSL output needs an entry point: use --emit standalone or compute".into()) });
                    }
                    if matches!(flavour, sdfc_wgsl::Flavour::NagaOil | sdfc_wgsl::Flavour::Wesl) && target_lang != sdfc_wgsl::Target::Wgsl {
                        return Err(Failure { code: exit::USAGE, message: Some("naga-oil and wesl modules are WGSL; leave out --target".into()) });
                    }
                    let hash = sdfc_wgsl::flavour::source_hash(session.files.files.iter().map(|f| f.text.as_str()));
                    let opts = sdfc_wgsl::Options { flavour, target: target_lang, prefix, source_hash: hash };
                    match sdfc_wgsl::compile(&scene, &opts) {
                        Ok(out) => {
                            if let Target::File(p) = &target_out {
                                output::check_writable(p, &session.input_paths()).map_err(Failure::user)?;
                            }
                            return output::write(&target_out, out.bytes()).map_err(Failure::user);
                        }
                        Err(e) => return Err(compile_failure(e)),
                    }
                }
            };
            if let Target::File(p) = &target_out {
                output::check_writable(p, &session.input_paths()).map_err(Failure::user)?;
            }
            output::write(&target_out, text.as_bytes()).map_err(Failure::user)
        }
        Command::Eval { input, at, points, gpu, adapter, inputs } => {
            let scene = session.scene(&input)?;
            let (time, params) = run_inputs(&scene, &inputs)?;
            let mut pts = at;
            if let Some(file) = points {
                let text = if file.as_os_str() == "-" {
                    let mut s = String::new();
                    std::io::stdin().read_to_string(&mut s).map_err(|e| Failure::user(format!("cannot read stdin: {e}")))?;
                    s
                } else {
                    loader::read_source(&file).map_err(|e| Failure::user(format!("cannot read {}: {e}", file.display())))?
                };
                for (n, line) in text.lines().enumerate() {
                    let line = line.trim();
                    if line.is_empty() || line.starts_with('#') {
                        continue;
                    }
                    let nums: Vec<f64> = line.split_whitespace().filter_map(|s| s.parse().ok()).collect();
                    if nums.len() != 3 || line.split_whitespace().count() != 3 || nums.iter().any(|v| !v.is_finite()) {
                        return Err(Failure::user(format!("{}:{}: expected three numbers `x y z`, found `{line}`", file.display(), n + 1)));
                    }
                    pts.push([nums[0], nums[1], nums[2]]);
                }
            }
            if pts.is_empty() {
                return Err(Failure { code: exit::USAGE, message: Some("eval needs points: `--at x,y,z` or `--points FILE`".into()) });
            }
            let mut out = String::new();
            if gpu {
                let wgsl = sdfc_wgsl::compile_points(&scene).map_err(compile_failure)?;
                let fail = |e: sdfc_render::RenderError| match e {
                    sdfc_render::RenderError::Pipeline(m) => internal_error("the GPU driver rejected the generated shader", &m, &wgsl),
                    other => Failure { code: exit::GPU, message: Some(format!("error: {other}")) },
                };
                let gpu = sdfc_render::Gpu::new(&sdfc_render::AdapterChoice { name: adapter }).map_err(fail)?;
                let p32: Vec<f32> = params.iter().map(|&x| x as f32).collect();
                let pts32: Vec<[f32; 3]> = pts.iter().map(|p| p.map(|c| c as f32)).collect();
                for d in gpu.eval_points(&wgsl, &p32, time as f32, &pts32).map_err(fail)? {
                    out.push_str(&format!("{d}\n"));
                }
            } else {
                let ev = Evaluator { scene: &scene, time, params };
                for p in pts {
                    out.push_str(&format!("{}\n", ev.distance(p)));
                }
            }
            output::write(&Target::Stdout, out.as_bytes()).map_err(Failure::user)
        }
        Command::Render(args) => render(&mut session, args),
        Command::Watch(args) => watch(session, args),
    }
}

fn render(session: &mut Session, args: RenderArgs) -> Result<(), Failure> {
    let t0 = Instant::now();
    if args.output.as_os_str() == "-" {
        return Err(Failure { code: exit::USAGE, message: Some("render writes a PNG file; give it a path with -o".into()) });
    }
    if args.frames == 0 || args.frames > MAX_FRAMES {
        return Err(Failure { code: exit::USAGE, message: Some(format!("--frames must be from 1 to {MAX_FRAMES}")) });
    }
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(Failure { code: exit::USAGE, message: Some("--fps must be a positive number".into()) });
    }
    let outputs: Vec<PathBuf> = if args.frames > 1 {
        if frame_path(&args.output, 0).is_none() {
            return Err(Failure {
                code: exit::USAGE,
                message: Some(format!("with --frames, -o needs a frame-number pattern such as out_%04d.png, found {}", args.output.display())),
            });
        }
        (0..args.frames).map(|i| frame_path(&args.output, i).unwrap()).collect()
    } else {
        vec![args.output.clone()]
    };
    output::check_writable(&outputs[0], &[]).map_err(Failure::user)?;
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
        return Err(Failure { code: exit::USAGE, message: Some(format!("--relaxation must be from 1 to 1.9, found {}", args.relaxation)) });
    }
    r.relaxation = args.relaxation;
    r.refine = !args.no_refine;
    let (w, h) = (r.width, r.height);
    let max = sdfc_render::MAX_IMAGE_SIDE;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(Failure { code: exit::USAGE, message: Some(format!("image size {w}x{h} is outside 1..={max} pixels per side")) });
    }
    if r.samples == 0 || r.samples > 1024 {
        return Err(Failure { code: exit::USAGE, message: Some(format!("samples must be from 1 to 1024, found {}", r.samples)) });
    }
    let (wgsl, cull, t_emit, t_naga) = compile_wgsl(&scene)?;
    let gpu_fail = |e: sdfc_render::RenderError| match e {
        sdfc_render::RenderError::Pipeline(m) => internal_error("the GPU driver rejected the generated shader", &m, &wgsl),
        sdfc_render::RenderError::Limits(m) => Failure { code: exit::USAGE, message: Some(m) },
        other => Failure { code: exit::GPU, message: Some(format!("error: {other}")) },
    };
    let mut frame = sdfc_render::Frame {
        width: w,
        height: h,
        time: time as f32,
        aov: args.aov.code(),
        samples: scene.render.samples,
        params: params.iter().map(|&p| p as f32).collect(),
    };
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
    for (i, out) in outputs.iter().enumerate() {
        frame.time = (time + i as f64 / args.fps) as f32;
        let (pixels, tm) = match (&gpu, &tracer) {
            (Some(g), Some(tr)) => g.render(tr, &frame).map_err(gpu_fail)?,
            _ => {
                let t = Instant::now();
                let px = sdfc_render::cpu::render(&scene, &frame);
                (px, sdfc_render::Timings { render: t.elapsed(), ..Default::default() })
            }
        };
        timings.render += tm.render;
        timings.readback += tm.readback;
        let t = Instant::now();
        let png = encode_png(&pixels, w, h, args.aov).map_err(Failure::user)?;
        t_png += t.elapsed();
        output::write_atomic(out, &png).map_err(Failure::user)?;
        if args.frames > 1 {
            if progress.is_hidden() {
                eprintln!("frame {}/{}: {}", i + 1, args.frames, out.display());
            }
            progress.inc(1);
        }
    }
    progress.finish_and_clear();
    // Steps per pixel of the last frame, from one more pass that returns raw step counts.
    let steps = if args.stats.is_some() {
        frame.aov = 6;
        let counts = match (&gpu, &tracer) {
            (Some(g), Some(tr)) => g.render(tr, &frame).map_err(gpu_fail)?.0,
            _ => sdfc_render::cpu::render(&scene, &frame),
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

/// Watch mode: every change to a file the scene read triggers a new render in a fresh session.
fn watch(first: Session, args: RenderArgs) -> Result<(), Failure> {
    use notify::{RecursiveMode, Watcher};
    let (tx, rx) = std::sync::mpsc::channel();
    let mut watcher = notify::recommended_watcher(move |e: notify::Result<notify::Event>| {
        if let Ok(e) = e
            && (e.kind.is_modify() || e.kind.is_create())
        {
            let _ = tx.send(e.paths);
        }
    })
    .map_err(|e| Failure::user(format!("cannot watch files: {e}")))?;
    let (reporter, opt_level) = (first.reporter, first.opt_level);
    let mut watched: Vec<PathBuf> = vec![];
    let output = args.output.canonicalize().unwrap_or_else(|_| args.output.clone());
    // The scene's own directory is watched before the first render; directories of imports
    // are added once a render has read them.
    let main_input = args.input.canonicalize().unwrap_or_else(|_| args.input.clone());
    if let Some(dir) = main_input.parent()
        && watcher.watch(dir, RecursiveMode::NonRecursive).is_ok()
    {
        watched.push(dir.to_path_buf());
    }
    loop {
        let started = std::time::SystemTime::now();
        let mut session = Session { files: Files::default(), reporter: Reporter { ..reporter }, opt_level };
        match render(&mut session, args.clone()) {
            Ok(()) => eprintln!("watch: rendered {}", args.output.display()),
            Err(f) => {
                if let Some(m) = f.message {
                    eprintln!("{m}");
                }
                eprintln!("watch: kept the last good image; waiting for changes");
            }
        }
        // Watch the directories of every file read (editors often replace files on save).
        let mut inputs = session.input_paths();
        if inputs.is_empty() {
            inputs.push(args.input.canonicalize().unwrap_or_else(|_| args.input.clone()));
        }
        for p in &inputs {
            let dir = p.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
            if !watched.contains(&dir) && watcher.watch(&dir, RecursiveMode::NonRecursive).is_ok() {
                watched.push(dir);
            }
        }
        // A file saved after the render began but before its directory was watched sent no
        // event: render again at once.
        let missed = inputs.iter().any(|p| std::fs::metadata(p).and_then(|m| m.modified()).is_ok_and(|m| m > started));
        // Otherwise wait for a change to one of the inputs (not our own output), then let a
        // burst of events from one save settle.
        while !missed {
            let paths = rx.recv().map_err(|_| Failure::user("the file watcher stopped"))?;
            let relevant = paths.iter().any(|p| {
                let c = p.canonicalize().unwrap_or_else(|_| p.clone());
                c != output && inputs.iter().any(|i| *i == c)
            });
            if relevant {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(50));
        while rx.try_recv().is_ok() {}
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1000.0
}

fn encode_png(pixels: &[u32], w: u32, h: u32, aov: Aov) -> Result<Vec<u8>, String> {
    use image::{ExtendedColorType, ImageEncoder, codecs::png::PngEncoder};
    let mut out = Vec::new();
    let enc = PngEncoder::new(&mut out);
    let r = match aov {
        Aov::Mask => {
            let data: Vec<u8> = pixels.iter().map(|&p| if p != 0 { 255 } else { 0 }).collect();
            enc.write_image(&data, w, h, ExtendedColorType::L8)
        }
        Aov::Depth => {
            // PNG stores 16-bit samples big-endian.
            let data: Vec<u8> = pixels.iter().flat_map(|&p| (p.min(65535) as u16).to_be_bytes()).collect();
            enc.write_image(&data, w, h, ExtendedColorType::L16)
        }
        _ => {
            let data: Vec<u8> = pixels.iter().flat_map(|&p| [p as u8, (p >> 8) as u8, (p >> 16) as u8]).collect();
            enc.write_image(&data, w, h, ExtendedColorType::Rgb8)
        }
    };
    r.map_err(|e| format!("cannot encode the PNG: {e}"))?;
    Ok(out)
}

/// Stack of the thread that compiles: the front end, the optimizer and the CPU evaluator recurse
/// over the program's structure, and a long operator or method chain is a deep structure. The
/// nesting limits keep the depth bounded; this keeps that bound well inside the stack.
const COMPILER_STACK: usize = 1 << 30;

/// Mesa's Vulkan drivers print "error: XDG_RUNTIME_DIR is invalid or not set" on every run
/// where the variable is missing (containers, CI, ssh without a session), although sdfc renders
/// headless and needs no display. Without one, point it at a private directory of our own.
/// This runs first in `main`, while the process has one thread, so setting the variable is sound.
fn give_mesa_a_runtime_dir() {
    #[cfg(unix)]
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt};
        // SAFETY: geteuid has no preconditions and cannot fail.
        let uid = unsafe { libc::geteuid() };
        let dir = std::env::temp_dir().join(format!("sdfc-runtime-{uid}"));
        let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        if std::fs::metadata(&dir).is_ok_and(|m| m.is_dir() && m.uid() == uid) {
            // SAFETY: no other thread exists yet (see above).
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}

fn main() -> ExitCode {
    give_mesa_a_runtime_dir();
    // The thread's stack is reserved address space, committed only as it is used.
    match std::thread::Builder::new().name("sdfc".into()).stack_size(COMPILER_STACK).spawn(real_main) {
        Ok(handle) => handle.join().unwrap_or(ExitCode::from(exit::INTERNAL)),
        Err(_) => real_main(),
    }
}

fn real_main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { exit::USAGE } else { exit::OK });
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::from(exit::OK),
        Err(f) => {
            if let Some(m) = f.message {
                if m.starts_with("error") || m.starts_with("internal") {
                    eprintln!("{m}");
                } else {
                    eprintln!("error: {m}");
                }
            }
            ExitCode::from(f.code)
        }
    }
}
