//! The one boundary every command renders and evaluates through: a [`Backend`] draws frames of a
//! [`Prepared`] scene and gives its distance at points. [`GpuBackend`] runs the emitted WGSL
//! with wgpu; [`CpuBackend`] runs the CPU tracer and the f64 evaluators. Which one a command
//! gets, `--backend auto`'s policy included, is decided here and nowhere else ([`Picking`]).
//!
//! The mesher needs intervals over boxes as well as distances, which only the CPU evaluators
//! give, so it reads the prepared scene on the CPU directly (`sdfc_mesh::mesh`).

use crate::{AdapterChoice, Frame, Gpu, GpuTracer, PickedAdapter, PointShader, RenderError, Timings};
use rayon::prelude::*;
use sdfc_ir::Prepared;
use sdfc_wgsl::{CompileError, TracerSource};
use std::cell::OnceCell;
use std::time::{Duration, Instant};

/// Draws frames of a prepared scene and evaluates its distance at points.
pub trait Backend {
    /// What it runs on, for `--stats` and a farm's manifest.
    fn describe(&self) -> String;

    /// One frame: one `u32` per pixel, row-major from the top-left (RGBA8 packed for colour
    /// AOVs, 0/0xffffffff for the mask, 0..65535 for depth).
    fn render(&self, frame: &Frame) -> Result<(Vec<u32>, Timings), BackendError>;

    /// The distance at each point at `time` with `params` (f64 on the CPU, f32 on a GPU).
    fn distances(&self, points: &[[f64; 3]], time: f64, params: &[f64]) -> Result<Vec<f64>, BackendError>;

    /// One frame of a section (`crate::section`) at `time` with `params`: the distances at its
    /// pixels' centres, coloured as the frame's AOV says.
    fn section(
        &self,
        section: &crate::section::Section,
        frame: &Frame,
        time: f64,
        params: &[f64],
    ) -> Result<(Vec<u32>, Timings), BackendError> {
        let t = Instant::now();
        let d = self.distances(&section.points(frame), time, params)?;
        Ok((section.pixels(frame, &d), Timings { render: t.elapsed(), ..Timings::default() }))
    }
}

/// A section of a scene that is one field (`field { … }`, a 2D model), or one profile written
/// as a field and extruded: the expression's tape over the pixels' grid, pruned tile by tile
/// (`sdfc_eval::expr_tape`), then the extrusion's formula at each pixel. The mask needs only
/// the signs, so tiles of one sign are filled (the extrusion keeps a sign-correct value's sign).
/// `None` for other scenes.
fn field_section(prepared: &Prepared, section: &crate::section::Section, frame: &Frame, time: f64, params: &[f64]) -> Option<Vec<u32>> {
    let scene = prepared.scene();
    let (expr, height) = match &scene.node(scene.root).kind {
        sdfc_ir::NodeKind::Field { expr, .. } => (*expr, None),
        sdfc_ir::NodeKind::Extrude { height, child } => match scene.node(*child).kind {
            sdfc_ir::NodeKind::Field { expr, .. } => (expr, Some(*height)),
            _ => return None,
        },
        _ => return None,
    };
    let tape = sdfc_eval::expr_tape::ExprTape::new(&scene.exprs, expr, time, params);
    let (corner, right, down, w, h) = section.grid(frame);
    let mut d = tape.grid(corner, right, down, w, h, frame.aov == crate::Aov::Mask);
    if let Some(height) = height {
        let env = sdfc_ir::EvalEnv { point: [0.0; 3], time, params };
        let hv = scene.exprs.eval(height, &env);
        for (k, v) in d.iter_mut().enumerate() {
            let (i, j) = ((k % w) as f64 + 0.5, (k / w) as f64 + 0.5);
            let z = corner[2] + i * right[2] + j * down[2];
            *v = sdfc_eval::extrude(*v, z, hv);
        }
    }
    Some(section.pixels(frame, &d))
}

/// Why a backend could not render or evaluate.
#[derive(Debug, Clone)]
pub enum BackendError {
    /// The scene has no shader: too large, or naga rejected the emitted WGSL (a compiler bug).
    Compile(CompileError),
    /// The driver rejected WGSL that naga accepted (a compiler bug); with the WGSL.
    Driver { message: String, wgsl: String },
    /// The GPU failed, or the request is over its limits.
    Gpu(RenderError),
}

/// Which backend a command asks for (`--backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Request {
    /// The policy's choice ([`Picking::choose`]).
    Auto,
    Gpu,
    Cpu,
}

/// What a command will ask of its backend, which `auto` weighs.
#[derive(Debug, Clone, Copy, Default)]
pub struct Workload {
    /// Frames to draw (0: points only).
    pub frames: usize,
    /// Samples of one frame: pixels × samples per pixel.
    pub samples_per_frame: u64,
    /// One task of a farm job (a shard or a region), whose every task must run on the same
    /// backend so that the same bytes come out everywhere.
    pub farm_task: bool,
}

/// The most samples of a still that `auto` gives to the CPU backend on a software adapter.
/// Lavapipe compiles the tracer at its first dispatch and then shades a sample about twice as
/// fast as the CPU backend, so below about this many samples the compile costs more than the
/// CPU's whole frame (`bench/backends.sh` measures the crossover; the book's *Performance*
/// chapter has the table). Animations pay the compile once, and volumes march faster on
/// lavapipe: those keep the adapter.
pub const CPU_STILL_SAMPLES: u64 = 1 << 19;

/// The backend chosen, with a warning for the user where `auto` fell back.
pub enum Chosen {
    Cpu,
    Gpu(Gpu),
}

/// An adapter being picked on a thread (a Vulkan instance and the list of adapters take tens of
/// milliseconds, which a command spends compiling the scene), then the choice of backend.
pub struct Picking {
    request: Request,
    adapter: Option<String>,
    thread: Option<std::thread::JoinHandle<Result<PickedAdapter, RenderError>>>,
}

impl Picking {
    /// Starts picking an adapter, unless the CPU was asked for. `adapter`: `--adapter`'s
    /// substring of the adapter's name.
    pub fn start(request: Request, adapter: Option<String>) -> Picking {
        let thread = (request != Request::Cpu).then(|| {
            let choice = AdapterChoice { name: adapter.clone() };
            std::thread::spawn(move || PickedAdapter::pick(&choice))
        });
        Picking { request, adapter, thread }
    }

    /// Whether the choice may be the CPU's before the adapter is known: then the GPU's shader
    /// is made only once it is needed.
    pub fn may_choose_cpu(&self, prepared: &Prepared) -> bool {
        self.request == Request::Cpu || (self.request == Request::Auto && Picking::prefers_cpu_on_software(prepared, None))
    }

    /// The policy, in one place:
    /// - `cpu` is the CPU backend, and `gpu` the picked adapter (an error without one).
    /// - `auto` takes the adapter, except on a software one (lavapipe) with no `--adapter`
    ///   named, where the CPU backend takes a scene with a culled union (which it renders
    ///   several times faster) and a small still without volumes (below [`CPU_STILL_SAMPLES`],
    ///   where lavapipe's compile at its first dispatch costs more than the CPU's whole frame;
    ///   never a farm's task). With no adapter at all, `auto` warns and renders on the CPU.
    pub fn choose(self, prepared: &Prepared, work: &Workload) -> Result<(Chosen, Option<String>), RenderError> {
        let Picking { request, adapter, thread } = self;
        let picked = match thread {
            None => return Ok((Chosen::Cpu, None)),
            Some(t) => t.join().unwrap_or_else(|_| Err(RenderError::Device("picking an adapter failed".into()))),
        };
        match request {
            Request::Cpu => Ok((Chosen::Cpu, None)),
            Request::Gpu => Ok((Chosen::Gpu(picked.and_then(|a| a.open())?), None)),
            Request::Auto => match picked {
                Ok(a) if a.is_software() && adapter.is_none() && Picking::prefers_cpu_on_software(prepared, Some(work)) => {
                    Ok((Chosen::Cpu, None))
                }
                picked => match picked.and_then(|a| a.open()) {
                    Ok(g) => Ok((Chosen::Gpu(g), None)),
                    Err(RenderError::NoAdapter(_)) if adapter.is_none() => Ok((
                        Chosen::Cpu,
                        Some(
                            "no GPU adapter found; rendering on the CPU (install mesa-vulkan-drivers for lavapipe, or pass --backend cpu)"
                                .into(),
                        ),
                    )),
                    Err(e) => Err(e),
                },
            },
        }
    }

    /// Whether `auto` takes the CPU on a software adapter: a culled union always, and a small
    /// still without volumes (not known before the workload is: `None` answers for the
    /// culled union alone).
    fn prefers_cpu_on_software(prepared: &Prepared, work: Option<&Workload>) -> bool {
        let (scene, info) = (prepared.scene(), prepared.info());
        let small_still =
            work.is_some_and(|w| w.frames == 1 && !w.farm_task && w.samples_per_frame <= CPU_STILL_SAMPLES && scene.volumes.is_empty());
        info.has_grid[scene.root.0 as usize] || small_still
    }
}

/// The CPU backend: the CPU tracer for frames, the f64 evaluators (tape or tree) for points,
/// over every core.
pub struct CpuBackend<'p> {
    prepared: &'p Prepared,
}

impl<'p> CpuBackend<'p> {
    pub fn new(prepared: &'p Prepared) -> CpuBackend<'p> {
        CpuBackend { prepared }
    }
}

/// Points per task of the CPU's parallel point evaluation.
const CPU_CHUNK: usize = 4096;

impl Backend for CpuBackend<'_> {
    fn describe(&self) -> String {
        format!("CPU ({} threads)", std::thread::available_parallelism().map_or(1, |n| n.get()))
    }

    fn render(&self, frame: &Frame) -> Result<(Vec<u32>, Timings), BackendError> {
        let t = Instant::now();
        let pixels = crate::cpu::render(self.prepared.scene(), self.prepared.info(), frame);
        Ok((pixels, Timings { render: t.elapsed(), ..Default::default() }))
    }

    fn section(
        &self,
        section: &crate::section::Section,
        frame: &Frame,
        time: f64,
        params: &[f64],
    ) -> Result<(Vec<u32>, Timings), BackendError> {
        let t = Instant::now();
        let pixels = match field_section(self.prepared, section, frame, time, params) {
            Some(p) => p,
            None => section.pixels(frame, &self.distances(&section.points(frame), time, params)?),
        };
        Ok((pixels, Timings { render: t.elapsed(), ..Default::default() }))
    }

    fn distances(&self, points: &[[f64; 3]], time: f64, params: &[f64]) -> Result<Vec<f64>, BackendError> {
        let evaluator = sdfc_eval::FrameEvaluator::points(self.prepared, time, params);
        let mut ds = vec![0.0; points.len()];
        ds.par_chunks_mut(CPU_CHUNK)
            .zip(points.par_chunks(CPU_CHUNK))
            .for_each_init(|| evaluator.registers(), |registers, (out, pts)| evaluator.distances(registers, pts, out));
        Ok(ds)
    }
}

/// A GPU backend: the scene's tracer and point shader, each built on the device the first time
/// it is needed (or at once with [`GpuBackend::for_frames`]) and kept for every later call.
pub struct GpuBackend<'p> {
    gpu: &'p Gpu,
    prepared: &'p Prepared,
    tracer: OnceCell<(GpuTracer, String)>,
    points: OnceCell<(PointShader, String)>,
    /// Time spent building pipelines, for `--stats`.
    pipeline_time: std::cell::Cell<Duration>,
}

impl<'p> GpuBackend<'p> {
    /// A backend that builds what it needs on first use.
    pub fn new(gpu: &'p Gpu, prepared: &'p Prepared) -> GpuBackend<'p> {
        GpuBackend { gpu, prepared, tracer: OnceCell::new(), points: OnceCell::new(), pipeline_time: Default::default() }
    }

    /// A backend whose tracer is built now, from `source` where the caller already made it
    /// (while the adapter was picked, or another tracer of the scene such as the benchmark's
    /// counting one) or else from the scene.
    pub fn for_frames(gpu: &'p Gpu, prepared: &'p Prepared, source: Option<TracerSource>) -> Result<GpuBackend<'p>, BackendError> {
        let backend = GpuBackend::new(gpu, prepared);
        backend.tracer_with(source)?;
        Ok(backend)
    }

    /// Time spent building pipelines so far.
    pub fn pipeline_time(&self) -> Duration {
        self.pipeline_time.get()
    }

    fn tracer_with(&self, source: Option<TracerSource>) -> Result<&(GpuTracer, String), BackendError> {
        if let Some(t) = self.tracer.get() {
            return Ok(t);
        }
        let source = match source {
            Some(s) => s,
            None => sdfc_wgsl::tracer_source(self.prepared).map_err(BackendError::Compile)?,
        };
        let (scene, info) = (self.prepared.scene(), self.prepared.info());
        let (tracer, took) = self.gpu.tracer(&source.wgsl, scene.params.len(), &source.cull).map_err(|e| driver_error(e, &source.wgsl))?;
        self.pipeline_time.set(self.pipeline_time.get() + took);
        let tracer = tracer.with_screen(sdfc_ir::screen::Bodies::of(scene, info));
        Ok(self.tracer.get_or_init(|| (tracer, source.wgsl)))
    }

    fn point_shader(&self) -> Result<&(PointShader, String), BackendError> {
        if let Some(p) = self.points.get() {
            return Ok(p);
        }
        let (wgsl, data) = sdfc_wgsl::compile_points(self.prepared.scene(), self.prepared.info()).map_err(BackendError::Compile)?;
        let t = Instant::now();
        let shader = self.gpu.point_shader(&wgsl, data.as_deref()).map_err(|e| driver_error(e, &wgsl))?;
        self.pipeline_time.set(self.pipeline_time.get() + t.elapsed());
        Ok(self.points.get_or_init(|| (shader, wgsl)))
    }
}

/// A pipeline the driver refused is the compiler's bug, reported with its WGSL.
fn driver_error(e: RenderError, wgsl: &str) -> BackendError {
    match e {
        RenderError::Pipeline(message) => BackendError::Driver { message, wgsl: wgsl.to_string() },
        other => BackendError::Gpu(other),
    }
}

impl Backend for GpuBackend<'_> {
    fn describe(&self) -> String {
        self.gpu.describe()
    }

    fn render(&self, frame: &Frame) -> Result<(Vec<u32>, Timings), BackendError> {
        let (tracer, wgsl) = self.tracer_with(None)?;
        self.gpu.render(tracer, frame).map_err(|e| driver_error(e, wgsl))
    }

    fn distances(&self, points: &[[f64; 3]], time: f64, params: &[f64]) -> Result<Vec<f64>, BackendError> {
        if points.is_empty() {
            return Ok(vec![]);
        }
        let (shader, wgsl) = self.point_shader()?;
        let p32: Vec<f32> = params.iter().map(|&p| p as f32).collect();
        let pts: Vec<[f32; 4]> = points.iter().map(|p| [p[0] as f32, p[1] as f32, p[2] as f32, 0.0]).collect();
        let ds = self.gpu.eval_with(shader, &p32, time as f32, &pts).map_err(|e| driver_error(e, wgsl))?;
        Ok(ds.into_iter().map(f64::from).collect())
    }
}
