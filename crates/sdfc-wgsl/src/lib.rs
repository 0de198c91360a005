//! `sdfc-wgsl`: the back end of sdfc. Scene IR in, validated WGSL out; pure.
//!
//! [`compile_compute`] emits the tracer that `sdfc render` runs and validates it with naga. A
//! module that naga rejects is a bug of this compiler, never of the user's program: it comes back
//! as an [`InternalError`] holding the WGSL for the bug report.

pub mod abi;
pub mod emit;
pub mod flavour;
pub mod manifest;
pub mod targets;

pub use emit::{ABI_MINOR, ABI_VERSION, emit_compute, emit_compute_counting, emit_library, emit_points};
pub use flavour::{Compiled, Flavour, Options, Output, Target, compile};
pub use sdfc_ir::limits::MAX_SHADER_BYTES;

/// naga rejected WGSL that the emitter wrote.
#[derive(Debug, Clone)]
pub struct InternalError {
    pub message: String,
    pub wgsl: String,
}

/// Why a scene has no shader.
#[derive(Debug, Clone)]
pub enum CompileError {
    /// The emitted WGSL is over [`MAX_SHADER_BYTES`].
    TooLarge { bytes: usize },
    /// naga rejected the emitted WGSL: a bug of this compiler.
    Internal(InternalError),
    /// The scene imports a mesh, whose sampled grid only an output with the `sdfc_cull`
    /// buffer can read: the message says which outputs have one.
    NeedsDataBuffer(String),
}

impl CompileError {
    /// The message for the user, for [`CompileError::TooLarge`].
    pub fn too_large_message(bytes: usize) -> String {
        format!(
            "the generated shader is {:.1} MiB, over the limit of {} MiB; use -O2, fewer shapes, or `.repeat` instead of `for` loops",
            bytes as f64 / (1 << 20) as f64,
            MAX_SHADER_BYTES >> 20
        )
    }
}

/// Refuses a scene that imports a mesh for an output without the `sdfc_cull` buffer, which
/// holds the mesh's sampled field: the flavours compiled without `--cull-binding`.
pub fn check_data_buffer(scene: &sdfc_ir::Scene) -> Result<(), CompileError> {
    match scene.imported_meshes().next() {
        Some(m) => Err(CompileError::NeedsDataBuffer(format!(
            "the scene imports the mesh \"{}\", whose sampled field the GPU reads from the `sdfc_cull` buffer, and this output has none: `sdfc render` and `sdfc compile --cull-binding GROUP:BINDING` bind it; `sdfc eval` and `sdfc mesh` measure the mesh exactly on the CPU",
            m.path
        ))),
        None => Ok(()),
    }
}

/// Refuses WGSL over [`MAX_SHADER_BYTES`], then validates it with naga.
pub fn check(wgsl: String) -> Result<(String, naga::Module), CompileError> {
    if wgsl.len() > MAX_SHADER_BYTES {
        return Err(CompileError::TooLarge { bytes: wgsl.len() });
    }
    match validate(&wgsl) {
        Ok(module) => Ok((wgsl, module)),
        Err(message) => Err(CompileError::Internal(InternalError { message, wgsl })),
    }
}

/// Parses and validates WGSL with naga, as wgpu would.
pub fn validate(wgsl: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(wgsl).map_err(|e| e.emit_to_string(wgsl))?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
        .validate(&module)
        .map_err(|e| e.emit_to_string(wgsl))?;
    Ok(module)
}

/// The compute tracer of a scene, validated.
pub fn compile_compute(scene: &sdfc_ir::Scene, info: &sdfc_ir::SceneInfo) -> Result<String, CompileError> {
    check(emit_compute(scene, info)).map(|(wgsl, _)| wgsl)
}

/// The point-evaluation shader of a scene, validated, and the words of its `sdfc_cull` buffer
/// (binding 3) where the scene imports a mesh.
pub fn compile_points(scene: &sdfc_ir::Scene, info: &sdfc_ir::SceneInfo) -> Result<(String, Option<Vec<u32>>), CompileError> {
    let (wgsl, data) = emit::emit_points_with_data(scene, info);
    check(wgsl).map(|(wgsl, _)| (wgsl, data))
}

/// The tracer `sdfc render` runs on a GPU, validated, with its `sdfc_cull` buffer (the grids of
/// culled unions) and the time each step took, for `--stats`.
#[derive(Debug, Clone)]
pub struct TracerSource {
    pub wgsl: String,
    pub cull: Vec<u32>,
    pub emit: std::time::Duration,
    pub naga: std::time::Duration,
}

/// The render tracer of a prepared scene: emitted, then validated by naga.
pub fn tracer_source(prepared: &sdfc_ir::Prepared) -> Result<TracerSource, CompileError> {
    timed_source(|| emit::emit_render(prepared.scene(), prepared.info()))
}

/// The tracer that also counts primitive evaluations per pixel (`Aov::PrimEvals`), for the
/// benchmark and its tests: [`tracer_source`] with a counter at every primitive.
pub fn counting_tracer_source(prepared: &sdfc_ir::Prepared) -> Result<TracerSource, CompileError> {
    timed_source(|| (emit_compute_counting(prepared.scene(), prepared.info()), abi::cull::cull_data(prepared.scene())))
}

/// A tracer and its cull words from `emit`, validated, with the time of each step.
fn timed_source(emit: impl FnOnce() -> (String, Vec<u32>)) -> Result<TracerSource, CompileError> {
    let start = std::time::Instant::now();
    let (wgsl, cull) = emit();
    let emit = start.elapsed();
    let start = std::time::Instant::now();
    let (wgsl, _) = check(wgsl)?;
    Ok(TracerSource { wgsl, cull, emit, naga: start.elapsed() })
}
