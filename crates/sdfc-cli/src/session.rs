//! One run's files and diagnostics: reading the main file, elaborating, optimizing, and the
//! run-time inputs the command line sets.

use crate::args::InputArgs;
use crate::failure::Failure;
use crate::loader::{self, Files};
use crate::report::Reporter;
use sdfc_ir::Scene;
use sdfc_syntax::{Diagnostic, FileId};
use std::io::Read;
use std::path::{Path, PathBuf};

pub struct Session {
    pub files: Files,
    pub reporter: Reporter,
    pub opt_level: sdfc_ir::opt::OptLevel,
}

impl Session {
    pub fn report(&self, diags: &[Diagnostic]) {
        let mut err = std::io::stderr().lock();
        self.reporter.emit(&self.files, diags, &mut err);
    }

    /// Reads the main file (or stdin).
    pub fn read_main(&mut self, input: &Path) -> Result<FileId, Failure> {
        if input.as_os_str() == "-" {
            let mut bytes = vec![];
            std::io::stdin()
                .take(sdfc_ir::limits::MAX_SOURCE_BYTES + 1)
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
    pub fn elaborate(&mut self, input: &Path) -> Result<Scene, Failure> {
        let main = self.read_main(input)?;
        let text = self.files.get(main).text.clone();
        let el = sdfc_elaborate::elaborate(main, &text, &mut self.files);
        self.report(&el.diagnostics);
        el.scene.ok_or_else(Failure::errors)
    }

    /// The elaborated scene after the optimizer at the session's level.
    pub fn scene(&mut self, input: &Path) -> Result<Scene, Failure> {
        let scene = self.elaborate(input)?;
        Ok(sdfc_ir::opt::optimize_owned(scene, self.opt_level))
    }

    /// The optimized scene with its analysis, as every back end reads it.
    pub fn prepare(&mut self, input: &Path) -> Result<sdfc_ir::Prepared, Failure> {
        Ok(sdfc_ir::Prepared::new(self.scene(input)?))
    }

    pub fn input_paths(&self) -> Vec<PathBuf> {
        self.files.files.iter().filter_map(|f| f.path.clone()).collect()
    }
}

/// Run-time inputs from the command line, checked against the scene's params.
pub fn run_inputs(scene: &Scene, args: &InputArgs) -> Result<(f64, Vec<f64>), Failure> {
    let mut params = scene.default_params();
    for (name, value) in &args.set {
        let Some(i) = scene.params.iter().position(|p| p.name == *name) else {
            let names: Vec<&str> = scene.params.iter().map(|p| p.name.as_str()).collect();
            let hint = match sdfc_syntax::diagnostic::did_you_mean(name, names.iter().copied()) {
                Some(s) => format!("; did you mean `{s}`?"),
                None if names.is_empty() => "; the scene has no params".into(),
                None => format!("; the scene's params are {}", names.join(", ")),
            };
            return Err(Failure::usage(format!("--set: unknown param `{name}`{hint}")));
        };
        let p = &scene.params[i];
        if *value < p.min || *value > p.max {
            return Err(Failure::usage(format!("--set: {name} = {value} is outside its range {}..{}", p.min, p.max)));
        }
        params[i] = *value;
    }
    Ok((args.time, params))
}
