//! `sdfc-render`: runs a compiled compute tracer on a GPU with wgpu, headless, and reads the image
//! back. A hardware adapter is preferred; lavapipe (software Vulkan) serves when there is none.
//!
//! The image is rendered in tiles: each tile is its own dispatch and submission, so no single
//! dispatch runs long enough to trip a GPU watchdog, and GPU memory stays bounded by one tile.

pub mod backend;
pub mod cpu;
pub mod pipeline_cache;
mod points;
pub mod section;

pub use backend::{Backend, BackendError, CpuBackend, GpuBackend};
pub use points::PointShader;

use sdfc_wgsl::abi::tracer::TracerFrame;
use std::time::{Duration, Instant};

/// Side of a square tile, in pixels.
pub const TILE: u32 = 256;
pub use sdfc_ir::limits::MAX_IMAGE_SIDE;

/// What a frame computes per pixel. The codes are the shader's `SDFC_AOV_*` constants
/// (`compute.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aov {
    /// The shaded image, RGBA8 packed.
    Color,
    /// 0xffffffff where the centre ray hits, 0 elsewhere.
    Mask,
    /// Distance along the centre ray / max_distance, 0..=65535.
    Depth,
    /// The surface normal as RGBA8.
    Normal,
    /// Tracer steps as a heat map, RGBA8.
    Steps,
    /// A flat colour per material id, RGBA8.
    Material,
    /// The raw number of tracer steps of the centre ray (statistics).
    StepCount,
    /// Primitive evaluations while marching the centre ray (the counting tracer only).
    PrimEvals,
    /// The volumes' transmittance along the centre ray, 0..=65535 (1 without volumes).
    Transmittance,
}

impl Aov {
    pub const ALL: [Aov; 9] =
        [Aov::Color, Aov::Mask, Aov::Depth, Aov::Normal, Aov::Steps, Aov::Material, Aov::StepCount, Aov::PrimEvals, Aov::Transmittance];

    /// Whether it is written as 16-bit grey (depth, transmittance).
    pub fn sixteen_bit(self) -> bool {
        matches!(self, Aov::Depth | Aov::Transmittance)
    }

    /// The shader's code for it.
    pub fn code(self) -> u32 {
        self as u32
    }

    /// The name of its `SDFC_AOV_*` constant.
    pub fn wgsl_name(self) -> &'static str {
        match self {
            Aov::Color => "SDFC_AOV_COLOR",
            Aov::Mask => "SDFC_AOV_MASK",
            Aov::Depth => "SDFC_AOV_DEPTH",
            Aov::Normal => "SDFC_AOV_NORMAL",
            Aov::Steps => "SDFC_AOV_STEPS",
            Aov::Material => "SDFC_AOV_MATERIAL",
            Aov::StepCount => "SDFC_AOV_STEP_COUNT",
            Aov::PrimEvals => "SDFC_AOV_PRIM_EVALS",
            Aov::Transmittance => "SDFC_AOV_TRANSMITTANCE",
        }
    }
}

#[derive(Debug, Clone)]
pub enum RenderError {
    /// No adapter at all (or none matching `--adapter`).
    NoAdapter(String),
    /// The adapter refused a device, the device was lost, or memory ran out.
    Device(String),
    /// The shader did not become a pipeline (a compiler bug: the WGSL passed naga).
    Pipeline(String),
    /// The request cannot be met (image too large for the adapter, …).
    Limits(String),
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::NoAdapter(m) | RenderError::Device(m) | RenderError::Pipeline(m) | RenderError::Limits(m) => f.write_str(m),
        }
    }
}

/// Which adapter to use.
#[derive(Debug, Clone, Default)]
pub struct AdapterChoice {
    /// Substring of the adapter's name (case-insensitive).
    pub name: Option<String>,
}

/// An open device.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pub adapter: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    /// The first error wgpu reported outside an error scope, or the device's loss: wgpu's
    /// default handler would panic, so the handler keeps the message and every read-back returns it.
    fault: FaultLog,
    /// Set by [`Gpu::simulate_fault`] with `pipeline`: the next tracer gets a broken shader.
    break_next_shader: std::cell::Cell<bool>,
    /// The pipeline cache's file, where the device has `PIPELINE_CACHE` ([`pipeline_cache`]).
    pipeline_cache: Option<std::path::PathBuf>,
}

/// The first GPU fault wgpu reported, as one line, shared with wgpu's callbacks.
type FaultLog = std::sync::Arc<std::sync::Mutex<Option<String>>>;

/// A GPU fault that [`Gpu::simulate_fault`] can cause, so that tests see the real error paths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SimulatedFault {
    /// The device is destroyed, as when a driver resets or a GPU is unplugged.
    DeviceLost,
    /// The next tracer's shader is broken after naga validated it, as when a driver rejects it.
    Pipeline,
}

impl SimulatedFault {
    /// From `SDFC_SIMULATE_GPU_FAULT`'s value: `device-lost` or `pipeline`.
    pub fn parse(s: &str) -> Option<SimulatedFault> {
        match s {
            "device-lost" => Some(SimulatedFault::DeviceLost),
            "pipeline" => Some(SimulatedFault::Pipeline),
            _ => None,
        }
    }
}

/// A compiled tracer, ready to dispatch.
pub struct GpuTracer {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    /// The grids of culled unions (binding 2).
    cull: wgpu::Buffer,
    /// Length of the params array in the frame uniforms, in vec4s.
    param_vec4s: usize,
    /// The children of the culled union camera rays march, whose per-frame tile lists the
    /// tracer reads from binding 3 ([`GpuTracer::with_screen`]).
    screen: Option<sdfc_ir::screen::Bodies>,
}

impl GpuTracer {
    /// The tracer with screen-space work lists for `bodies` (`sdfc_ir::screen::Bodies::of` the
    /// scene it was emitted from): each frame then lists, per tile of pixels, the children its
    /// camera rays can meet. Without, every camera ray walks the grid.
    pub fn with_screen(self, bodies: Option<sdfc_ir::screen::Bodies>) -> GpuTracer {
        GpuTracer { screen: bodies, ..self }
    }
}

/// What one frame asks for.
#[derive(Debug, Clone)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub time: f32,
    pub aov: Aov,
    pub samples: u32,
    pub params: Vec<f32>,
    /// The camera of this frame (`Scene::view_at` the frame's time and params, or an override).
    pub view: sdfc_ir::View,
    /// Only this crop of the full frame, `[x, y, w, h]`: the same pixels as the full render's
    /// (each pixel's samples depend only on its place in the full frame), returned as a `w × h`
    /// image. `None`: the whole frame.
    pub region: Option<[u32; 4]>,
}

impl Frame {
    /// A `width × height` colour frame through `view` at time 0, one sample per pixel, for a
    /// shader with no params (a host's own module).
    pub fn new(width: u32, height: u32, view: sdfc_ir::View) -> Frame {
        Frame { width, height, time: 0.0, aov: Aov::Color, samples: 1, params: vec![], view, region: None }
    }

    /// A frame of the prepared scene at `time` with `params`, as its render settings say: their
    /// size and samples, colour, and the scene's camera at that time.
    pub fn of(prepared: &sdfc_ir::Prepared, time: f64, params: &[f64]) -> Frame {
        let scene = prepared.scene();
        Frame {
            time: time as f32,
            samples: scene.render.samples,
            params: params.iter().map(|&p| p as f32).collect(),
            ..Frame::new(scene.render.width, scene.render.height, scene.view_at(time, params))
        }
    }

    /// A `width × height` still at time 0 with every param at its default.
    pub fn still(prepared: &sdfc_ir::Prepared, width: u32, height: u32) -> Frame {
        Frame::of(prepared, 0.0, &prepared.default_params()).with_size(width, height)
    }

    pub fn with_size(self, width: u32, height: u32) -> Frame {
        Frame { width, height, ..self }
    }

    pub fn with_aov(self, aov: Aov) -> Frame {
        Frame { aov, ..self }
    }

    pub fn with_samples(self, samples: u32) -> Frame {
        Frame { samples, ..self }
    }

    /// `[x, y, w, h]` of what is rendered.
    pub fn crop(&self) -> [u32; 4] {
        self.region.unwrap_or([0, 0, self.width, self.height])
    }
}

/// Time spent per stage, for `--stats`.
#[derive(Debug, Clone, Default)]
pub struct Timings {
    pub pipeline: Duration,
    pub render: Duration,
    pub readback: Duration,
}

const NO_ADAPTER_HELP: &str = "no GPU adapter found: sdfc renders with wgpu on a GPU or on lavapipe (software Vulkan).\n\
     help: on Debian or Ubuntu, `apt-get install mesa-vulkan-drivers libvulkan1` installs lavapipe";

/// The adapter [`Gpu::new`] takes, picked before its device exists: picking (a Vulkan instance
/// and the list of adapters) takes tens of milliseconds, which `sdfc render` spends on a thread
/// while it compiles the scene, and it learns whether the adapter is a software one.
pub struct PickedAdapter {
    adapter: wgpu::Adapter,
}

impl PickedAdapter {
    /// The best adapter of `choice`: hardware first, then software (lavapipe); Vulkan before
    /// other back ends.
    pub fn pick(choice: &AdapterChoice) -> Result<PickedAdapter, RenderError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
        let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        if let Some(name) = &choice.name {
            let want = name.to_lowercase();
            let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
            adapters.retain(|a| a.get_info().name.to_lowercase().contains(&want));
            if adapters.is_empty() {
                return Err(RenderError::NoAdapter(format!(
                    "no adapter matches `{name}`; the adapters here are: {}",
                    if names.is_empty() { "none".to_string() } else { names.join(", ") }
                )));
            }
        }
        adapters.sort_by_key(|a| {
            let info = a.get_info();
            let kind = match info.device_type {
                wgpu::DeviceType::DiscreteGpu => 0,
                wgpu::DeviceType::IntegratedGpu => 1,
                wgpu::DeviceType::VirtualGpu => 2,
                wgpu::DeviceType::Cpu => 3,
                wgpu::DeviceType::Other => 4,
            };
            (kind, info.backend != wgpu::Backend::Vulkan)
        });
        let adapter = adapters.into_iter().next().ok_or_else(|| RenderError::NoAdapter(NO_ADAPTER_HELP.to_string()))?;
        Ok(PickedAdapter { adapter })
    }

    /// Whether it runs on the CPU (lavapipe, llvmpipe, SwiftShader).
    pub fn is_software(&self) -> bool {
        self.adapter.get_info().device_type == wgpu::DeviceType::Cpu
    }

    /// Its device: the [`Gpu`].
    pub fn open(self) -> Result<Gpu, RenderError> {
        let adapter = self.adapter;
        let limits = adapter.limits();
        let info = adapter.get_info();
        let pipeline_cache = adapter.features().contains(wgpu::Features::PIPELINE_CACHE).then(|| pipeline_cache::path(&info)).flatten();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sdfc"),
            required_features: if pipeline_cache.is_some() { wgpu::Features::PIPELINE_CACHE } else { wgpu::Features::empty() },
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(limits.clone()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(format!("the adapter refused a device: {e}")))?;
        let fault = FaultLog::default();
        // One line: wgpu's messages span several ("Caused by: ...").
        let keep = |fault: &FaultLog, m: String| {
            let line = m.split_whitespace().collect::<Vec<_>>().join(" ");
            let mut f = fault.lock().unwrap_or_else(|p| p.into_inner());
            f.get_or_insert(line);
        };
        let f = fault.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| keep(&f, format!("the GPU reported an error: {e}"))));
        let f = fault.clone();
        device.set_device_lost_callback(move |reason, message| {
            let why = if message.trim().is_empty() { String::new() } else { format!(": {message}") };
            keep(&f, format!("the GPU device was lost ({reason:?}){why}"))
        });
        Ok(Gpu { device, queue, adapter: info, limits, fault, break_next_shader: std::cell::Cell::new(false), pipeline_cache })
    }
}

impl Gpu {
    pub fn new(choice: &AdapterChoice) -> Result<Gpu, RenderError> {
        PickedAdapter::pick(choice)?.open()
    }

    /// Causes a GPU fault on purpose (`SDFC_SIMULATE_GPU_FAULT`), for the tests of what users
    /// see when a GPU fails.
    pub fn simulate_fault(&self, fault: SimulatedFault) {
        match fault {
            SimulatedFault::DeviceLost => {
                self.device.destroy();
                // Lets the device-lost callback run.
                let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
            }
            SimulatedFault::Pipeline => self.break_next_shader.set(true),
        }
    }

    /// The recorded fault, if any, as an error.
    fn check_fault(&self) -> Result<(), RenderError> {
        match self.fault.lock().unwrap_or_else(|p| p.into_inner()).clone() {
            Some(m) => Err(RenderError::Device(m)),
            None => Ok(()),
        }
    }

    /// One line naming the adapter, e.g. for `--stats`.
    pub fn describe(&self) -> String {
        format!("{} ({:?}, {:?})", self.adapter.name, self.adapter.backend, self.adapter.device_type)
    }

    /// Builds the pipeline of a compute tracer emitted by `sdfc-wgsl`, with the contents of its
    /// `sdfc_cull` buffer (`sdfc_wgsl::abi::cull::cull_data`).
    pub fn tracer(&self, wgsl: &str, param_count: usize, cull: &[u32]) -> Result<(GpuTracer, Duration), RenderError> {
        let start = Instant::now();
        self.check_fault()?;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let wgsl: std::borrow::Cow<str> = if self.break_next_shader.replace(false) {
            format!("{wgsl}\nfn sdfc_broken() -> f32 {{ return sdfc_missing; }}\n").into()
        } else {
            wgsl.into()
        };
        let module = self
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("sdfc tracer"), source: wgpu::ShaderSource::Wgsl(wgsl) });
        // The pixels, the grids (`sdfc_cull`) and the frame's screen lists (`sdfc_screen`).
        let storage = |binding: u32, read_only: bool| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = self.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sdfc frame"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage(1, false),
                storage(2, true),
                storage(3, true),
            ],
        });
        let words: &[u32] = if cull.is_empty() { &[0] } else { cull };
        let cull_buffer = wgpu::util::DeviceExt::create_buffer_init(
            &self.device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("sdfc cull"),
                contents: bytemuck::cast_slice(words),
                usage: wgpu::BufferUsages::STORAGE,
            },
        );
        let pipeline_layout = self.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sdfc"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        // SAFETY: the data is what `PipelineCache::get_data` returned on an adapter with the
        // same key, or nothing: `pipeline_cache::load` checks our header and hash, and wgpu and
        // the driver their own (with `fallback`, a foreign cache starts empty).
        let cache = self.pipeline_cache.as_ref().map(|path| {
            let data = pipeline_cache::load(path);
            let cache = unsafe {
                self.device.create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
                    label: Some("sdfc"),
                    data: data.as_deref(),
                    fallback: true,
                })
            };
            (path, cache)
        });
        let pipeline = self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("sdfc tracer"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("sdfc_main"),
            compilation_options: Default::default(),
            cache: cache.as_ref().map(|(_, c)| c),
        });
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Pipeline(format!("the tracer did not build into a pipeline: {err}")));
        }
        if let Some((path, cache)) = &cache
            && let Some(data) = cache.get_data()
        {
            pipeline_cache::save(path, &data);
        }
        Ok((GpuTracer { pipeline, layout, cull: cull_buffer, param_vec4s: param_count.div_ceil(4).max(1), screen: None }, start.elapsed()))
    }

    /// Renders a frame; returns one `u32` per pixel, row-major from the top-left (RGBA8 packed for
    /// colour AOVs, 0/0xffffffff for the mask, 0..65535 for depth).
    pub fn render(&self, tracer: &GpuTracer, frame: &Frame) -> Result<(Vec<u32>, Timings), RenderError> {
        if frame.width == 0 || frame.height == 0 || frame.width > MAX_IMAGE_SIDE || frame.height > MAX_IMAGE_SIDE {
            return Err(RenderError::Limits(format!(
                "image size {}x{} is outside 1..={MAX_IMAGE_SIDE} per side",
                frame.width, frame.height
            )));
        }
        self.check_fault()?;
        let mut timings = Timings::default();
        let tile_bytes = (TILE * TILE * 4) as u64;
        let uniform_size = (std::mem::size_of::<TracerFrame>() + tracer.param_vec4s * 16) as u64;
        let uniforms = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sdfc frame"),
            size: uniform_size,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let pixels = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sdfc tile"),
            size: tile_bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sdfc readback"),
            size: tile_bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        // Over-relaxation is the shader's constant there: the lists' flag for it is the CPU's.
        let lists =
            tracer.screen.as_ref().and_then(|b| b.lists(&frame.view, frame.width, frame.height, 1.0, sdfc_ir::screen::MAX_LISTED_GPU));
        let screen = wgpu::util::DeviceExt::create_buffer_init(
            &self.device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("sdfc screen"),
                contents: bytemuck::cast_slice(&sdfc_ir::screen::gpu_words(lists.as_ref())),
                usage: wgpu::BufferUsages::STORAGE,
            },
        );
        let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sdfc frame"),
            layout: &tracer.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: pixels.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: tracer.cull.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: screen.as_entire_binding() },
            ],
        });
        let mut params = frame.params.clone();
        params.resize(tracer.param_vec4s * 4, 0.0);
        let (forward, right, up) = frame.view.basis();
        let f32s = |v: [f64; 3]| v.map(|x| x as f32);
        let [rx, ry, rw, rh] = frame.crop();
        let mut image = vec![0u32; rw as usize * rh as usize];
        for ty in (ry..ry + rh).step_by(TILE as usize) {
            for tx in (rx..rx + rw).step_by(TILE as usize) {
                let tw = TILE.min(rx + rw - tx);
                let th = TILE.min(ry + rh - ty);
                let header = TracerFrame {
                    width: frame.width,
                    height: frame.height,
                    tile_x: tx,
                    tile_y: ty,
                    time: frame.time,
                    aov: frame.aov.code(),
                    samples: frame.samples,
                    tile_width: tw,
                    camera_position: f32s(frame.view.position),
                    tan_half_fov: frame.view.tan_half_fov() as f32,
                    camera_forward: f32s(forward),
                    focus: frame.view.focus_distance() as f32,
                    camera_right: f32s(right),
                    aperture: frame.view.lens.aperture as f32,
                    camera_up: f32s(up),
                    ortho: frame.view.lens.ortho as f32,
                };
                let mut bytes = bytemuck::bytes_of(&header).to_vec();
                bytes.extend_from_slice(bytemuck::cast_slice(&params));
                self.queue.write_buffer(&uniforms, 0, &bytes);
                let start = Instant::now();
                let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sdfc tile") });
                {
                    let mut pass =
                        enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("sdfc trace"), timestamp_writes: None });
                    pass.set_pipeline(&tracer.pipeline);
                    pass.set_bind_group(0, &bind, &[]);
                    pass.dispatch_workgroups(tw.div_ceil(8), th.div_ceil(8), 1);
                }
                let used = (tw * th * 4) as u64;
                enc.copy_buffer_to_buffer(&pixels, 0, &staging, 0, used);
                let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
                self.queue.submit([enc.finish()]);
                let data = self.read_back(&staging, used)?;
                if let Some(err) = pollster::block_on(scope.pop()) {
                    return Err(RenderError::Device(format!("the GPU ran out of memory: {err}")));
                }
                timings.render += start.elapsed();
                let start = Instant::now();
                for row in 0..th {
                    let src = &data[(row * tw) as usize..((row + 1) * tw) as usize];
                    let dst = ((ty - ry + row) * rw + (tx - rx)) as usize;
                    image[dst..dst + tw as usize].copy_from_slice(src);
                }
                timings.readback += start.elapsed();
            }
        }
        Ok((image, timings))
    }
}

impl Gpu {
    /// Waits for the submitted work, then copies the first `len` bytes of a `MAP_READ` buffer out
    /// as words and unmaps it.
    fn read_back(&self, buffer: &wgpu::Buffer, len: u64) -> Result<Vec<u32>, RenderError> {
        self.check_fault()?;
        let slice = buffer.slice(0..len);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Device(format!("the GPU stopped responding: {e}")))?;
        match rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(RenderError::Device(format!("reading results back from the GPU failed: {e}"))),
            Err(_) => {
                self.check_fault()?;
                return Err(RenderError::Device("the GPU device was lost".into()));
            }
        }
        self.check_fault()?;
        let words = {
            let view =
                slice.get_mapped_range().map_err(|e| RenderError::Device(format!("reading results back from the GPU failed: {e}")))?;
            bytemuck::cast_slice::<u8, u32>(&view).to_vec()
        };
        buffer.unmap();
        Ok(words)
    }
}

#[cfg(test)]
mod tests {
    use super::Aov;

    /// The codes are the shader's: each `SDFC_AOV_*` constant of `compute.wgsl` has its variant's.
    #[test]
    fn aov_codes_match_the_shader() {
        let wgsl = sdfc_wgsl_compute_source();
        for aov in Aov::ALL {
            let line = format!("const {}: u32 = {}u;", aov.wgsl_name(), aov.code());
            assert!(wgsl.contains(&line), "compute.wgsl lacks `{line}`");
        }
    }

    fn sdfc_wgsl_compute_source() -> String {
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../sdfc-wgsl/src/wgsl/compute.wgsl")).unwrap()
    }
}
