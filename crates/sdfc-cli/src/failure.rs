//! How a command fails: the exit codes (the README's table) and the message to print.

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

impl Failure {
    /// A wrong command line (exit code 2).
    pub fn usage(message: impl Into<String>) -> Failure {
        Failure { code: exit::USAGE, message: Some(message.into()) }
    }
}

/// A failure that ends the command: what to print and the exit code.
pub struct Failure {
    pub code: u8,
    pub message: Option<String>,
}

impl Failure {
    pub fn errors() -> Failure {
        Failure { code: exit::ERRORS, message: None }
    }
    pub fn user(message: impl Into<String>) -> Failure {
        Failure { code: exit::ERRORS, message: Some(message.into()) }
    }
}

/// A shader over the size limit is the scene's problem; one naga rejects is ours.
pub fn compile_failure(e: sdfc_wgsl::CompileError) -> Failure {
    match e {
        sdfc_wgsl::CompileError::TooLarge { bytes } => {
            Failure::user(format!("error: {}", sdfc_wgsl::CompileError::too_large_message(bytes)))
        }
        sdfc_wgsl::CompileError::NeedsDataBuffer(m) => Failure::user(format!("error: {m}")),
        sdfc_wgsl::CompileError::Internal(e) => internal_error("naga rejected the shader that sdfc generated", &e.message, &e.wgsl),
    }
}

/// Saves the WGSL for a bug report and says so.
pub fn internal_error(what: &str, detail: &str, wgsl: &str) -> Failure {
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

/// A request over the GPU's limits is the command line's problem; anything else is the GPU's.
pub fn device_failure(e: sdfc_render::RenderError) -> Failure {
    match e {
        sdfc_render::RenderError::Limits(m) => Failure::usage(m),
        other => Failure { code: exit::GPU, message: Some(format!("error: {other}")) },
    }
}

/// Why a backend could not render or evaluate, as the command's failure.
pub fn backend_failure(e: sdfc_render::BackendError) -> Failure {
    match e {
        sdfc_render::BackendError::Compile(e) => compile_failure(e),
        sdfc_render::BackendError::Driver { message, wgsl } => {
            internal_error("the GPU driver rejected the generated shader", &message, &wgsl)
        }
        sdfc_render::BackendError::Gpu(e) => device_failure(e),
    }
}
