//! `sdfc preview`: the live preview in the browser. This module compiles the scene for it (the
//! preview shader, validated by naga, and what the page's panel needs), prints the URL with its
//! token, and hands the rest to `sdfc-preview`'s server.

use crate::args::PreviewArgs;
use crate::failure::Failure;
use crate::loader::Files;
use crate::report::{Format, Reporter};
use crate::session::Session;
use sdfc_preview::{Compilation, Compiler, Config, Preview};
use std::path::PathBuf;

struct SceneCompiler {
    input: PathBuf,
    opt_level: sdfc_ir::opt::OptLevel,
    reporter: Reporter,
}

impl Compiler for SceneCompiler {
    fn compile(&mut self) -> Compilation {
        let mut session =
            Session { files: Files::default(), reporter: Reporter { format: Format::Json, ..self.reporter }, opt_level: self.opt_level };
        let main = match session.read_main(&self.input) {
            Ok(m) => m,
            Err(f) => {
                let message = f.message.unwrap_or_else(|| "cannot read the scene".into());
                let d = serde_json::json!([{ "file": self.input.display().to_string(), "line": 0, "column": 0, "severity": "error", "message": message, "notes": [] }]);
                return Compilation { result: Err(d), inputs: vec![self.input.clone()] };
            }
        };
        let text = session.files.get(main).text.clone();
        let el = sdfc_elaborate::elaborate(main, &text, &mut session.files);
        let inputs = session.input_paths();
        // The terminal sees the diagnostics too, as `sdfc check` prints them.
        let human = Reporter { format: self.reporter.format, ..self.reporter };
        human.emit(&session.files, &el.diagnostics, &mut std::io::stderr().lock());
        let Some(scene) = el.scene else {
            let list: Vec<serde_json::Value> =
                el.diagnostics.iter().filter(|d| d.is_error()).map(|d| session.reporter.to_json_value(&session.files, d)).collect();
            return Compilation { result: Err(serde_json::Value::Array(list)), inputs };
        };
        let prepared = sdfc_ir::Prepared::optimized(scene, self.opt_level);
        let scene = prepared.scene();
        let (wgsl, data) = sdfc_wgsl::emit::emit_preview_with_data(scene, prepared.info());
        let wgsl = match sdfc_wgsl::check(wgsl) {
            Ok((wgsl, _)) => wgsl,
            Err(e) => {
                let message = match e {
                    sdfc_wgsl::CompileError::TooLarge { bytes } => sdfc_wgsl::CompileError::too_large_message(bytes),
                    sdfc_wgsl::CompileError::NeedsDataBuffer(m) => m,
                    sdfc_wgsl::CompileError::Internal(i) => {
                        format!("internal compiler error: naga rejected the preview shader: {}", i.message)
                    }
                };
                let d = serde_json::json!([{ "file": self.input.display().to_string(), "line": 0, "column": 0, "severity": "error", "message": message, "notes": [] }]);
                return Compilation { result: Err(d), inputs };
            }
        };
        // The page starts at the camera of time 0 with the params' defaults; a moving camera is
        // followed in the shader (`sdfc_camera`) until the user takes over.
        let c = scene.default_view();
        let name = self.input.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let params: Vec<serde_json::Value> =
            scene.params.iter().map(|p| serde_json::json!({ "name": p.name, "default": p.default, "min": p.min, "max": p.max })).collect();
        let scene_json = serde_json::json!({
            "name": name,
            "file": self.input.display().to_string(),
            "wgsl": wgsl,
            // An imported mesh's sampled grid: the words of `sdfc_cull` (binding 2).
            "data": data,
            "params": params,
            "paramVec4s": sdfc_wgsl::emit::param_vec4s(scene),
            "camera": { "position": c.position, "target": c.target, "up": c.up, "fov": c.fov },
            "cameraMoves": scene.camera.moves(&scene.exprs),
            "render": { "width": scene.render.width, "height": scene.render.height },
            "usesTime": scene.uses_time,
        });
        Compilation { result: Ok(scene_json), inputs }
    }
}

pub fn run(session: &mut Session, args: PreviewArgs) -> Result<(), Failure> {
    let compiler = Box::new(SceneCompiler { input: args.input.clone(), opt_level: session.opt_level, reporter: session.reporter });
    let config = Config { host: args.host.clone(), port: args.port };
    let started = match Preview::start(&config, compiler) {
        // The default port is taken (another preview?): any free one will do.
        Err(_) if args.port == 7701 && args.host.is_none() => {
            let compiler = Box::new(SceneCompiler { input: args.input.clone(), opt_level: session.opt_level, reporter: session.reporter });
            Preview::start(&Config { port: 0, ..config }, compiler)
        }
        other => other,
    };
    let (preview, compiler, inputs) = started.map_err(|e| Failure::user(format!("cannot start the preview server: {e}")))?;
    let url = preview.url();
    println!("sdfc preview of {}: {url}", args.input.display());
    use std::io::Write;
    let _ = std::io::stdout().flush();
    eprintln!("(Ctrl-C to stop)");
    if args.open {
        let opener = if cfg!(target_os = "macos") { "open" } else { "xdg-open" };
        if std::process::Command::new(opener).arg(&url).spawn().is_err() {
            eprintln!("warning: could not open a browser with {opener}; open the URL above");
        }
    }
    preview.run(compiler, inputs).map_err(|e| Failure::user(format!("the preview stopped: {e}")))
}
