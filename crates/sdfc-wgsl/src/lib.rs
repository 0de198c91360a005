//! `sdfc-wgsl`: the back end of sdfc. Scene IR in, validated WGSL out; pure.
//!
//! [`compile_compute`] emits the tracer that `sdfc render` runs and validates it with naga. A
//! module that naga rejects is a bug of this compiler, never of the user's program: it comes back
//! as an [`InternalError`] holding the WGSL for the bug report.

pub mod emit;
pub mod flavour;
pub mod targets;

pub use emit::{ABI_VERSION, emit_compute, emit_library, emit_points, scene_facts};
pub use flavour::{Flavour, Options, Output, Target, compile};

/// naga rejected WGSL that the emitter wrote.
#[derive(Debug, Clone)]
pub struct InternalError {
    pub message: String,
    pub wgsl: String,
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
pub fn compile_compute(scene: &sdfc_ir::Scene) -> Result<String, InternalError> {
    let wgsl = emit_compute(scene);
    match validate(&wgsl) {
        Ok(_) => Ok(wgsl),
        Err(message) => Err(InternalError { message, wgsl }),
    }
}

/// The point-evaluation shader of a scene, validated.
pub fn compile_points(scene: &sdfc_ir::Scene) -> Result<String, InternalError> {
    let wgsl = emit_points(scene);
    match validate(&wgsl) {
        Ok(_) => Ok(wgsl),
        Err(message) => Err(InternalError { message, wgsl }),
    }
}
