//! `sdfc compile`: a flavour of WGSL (or an earlier stage, or another shading language).

use crate::args::{CompileArgs, Emit, TargetArg};
use crate::failure::{Failure, compile_failure};
use crate::output::{self, Target};
use crate::session::Session;

pub fn run(session: &mut Session, args: CompileArgs) -> Result<(), Failure> {
    let CompileArgs { input, output, emit, target, prefix, group, binding, cull_binding } = args;
    if !sdfc_wgsl::flavour::is_valid_prefix(&prefix) {
        return Err(Failure::usage(format!("--prefix must be lower-case letters and digits, starting with a letter; found `{prefix}`")));
    }
    let target_out = Target::from_arg(output.as_deref());
    if let Target::File(p) = &target_out {
        output::check_writable(p, &[]).map_err(Failure::user)?;
    }
    let asked = flavour_of(emit, group, binding);
    if cull_binding.is_some() && !asked.is_some_and(sdfc_wgsl::flavour::takes_cull_binding) {
        return Err(Failure::usage(
            "--cull-binding is for the library flavours (--emit library, standalone, naga-oil or wesl) and the compute tracer",
        ));
    }
    let compute_cull = sdfc_wgsl::flavour::COMPUTE_CULL_BINDING;
    if let Some(at) = cull_binding
        && asked == Some(sdfc_wgsl::Flavour::Compute)
        && at != compute_cull
    {
        return Err(Failure::usage(format!(
            "the compute tracer reads the grids where `sdfc render` binds them: --cull-binding {}:{}",
            compute_cull.0, compute_cull.1
        )));
    }
    // The culled unions' data goes beside the module.
    let cull_path = match (cull_binding, &target_out) {
        (None, _) => None,
        (Some(_), Target::Stdout) => return Err(Failure::usage("--cull-binding writes the grids' data beside the output: give -o FILE")),
        (Some(_), Target::File(p)) => {
            let data = output::sidecar(p, "cull", "the grids' data").map_err(Failure::usage)?;
            if data == *p {
                return Err(Failure::usage("with --cull-binding the output cannot be a .cull file: the grids' data goes there"));
            }
            output::check_writable(&data, &[]).map_err(Failure::user)?;
            Some(data)
        }
    };
    let mut cull_data = None;
    let bytes: Vec<u8> = match emit {
        Emit::Ast => {
            let main = session.read_main(&input)?;
            let (ast, diags) = sdfc_syntax::parse(main, &session.files.get(main).text);
            session.report(&diags);
            if sdfc_syntax::diagnostic::has_errors(&diags) {
                return Err(Failure::errors());
            }
            format!("{ast:#?}\n").into_bytes()
        }
        Emit::Ir => sdfc_ir::dump::dump(&session.elaborate(&input)?).into_bytes(),
        Emit::IrOpt => sdfc_ir::dump::dump(&session.scene(&input)?).into_bytes(),
        Emit::Manifest => {
            if target != TargetArg::Wgsl {
                return Err(Failure::usage("--emit manifest is JSON; leave out --target"));
            }
            if !sdfc_wgsl::flavour::is_valid_prefix(&prefix) {
                unreachable!("checked above");
            }
            let prepared = session.prepare(&input)?;
            let m = sdfc_wgsl::manifest::manifest(prepared.scene(), prepared.info(), &prefix, group, binding).map_err(compile_failure)?;
            let mut text = serde_json::to_string_pretty(&m).expect("a JSON value prints");
            text.push('\n');
            text.into_bytes()
        }
        shader => {
            let prepared = session.prepare(&input)?;
            let flavour = flavour_of(shader, group, binding).expect("the stages are matched above");
            let target_lang = match target {
                TargetArg::Wgsl => sdfc_wgsl::Target::Wgsl,
                TargetArg::Spirv => sdfc_wgsl::Target::Spirv,
                TargetArg::Glsl => sdfc_wgsl::Target::Glsl,
                TargetArg::Msl => sdfc_wgsl::Target::Msl,
                TargetArg::Hlsl => sdfc_wgsl::Target::Hlsl,
            };
            if flavour == sdfc_wgsl::Flavour::Shadertoy && target_lang != sdfc_wgsl::Target::Wgsl {
                return Err(Failure::usage("--emit shadertoy is GLSL already; leave out --target"));
            }
            if matches!(flavour, sdfc_wgsl::Flavour::Library | sdfc_wgsl::Flavour::NagaOil | sdfc_wgsl::Flavour::Wesl)
                && target_lang == sdfc_wgsl::Target::Glsl
            {
                return Err(Failure::usage("GLSL output needs an entry point: use --emit standalone or compute"));
            }
            if matches!(flavour, sdfc_wgsl::Flavour::NagaOil | sdfc_wgsl::Flavour::Wesl) && target_lang != sdfc_wgsl::Target::Wgsl {
                return Err(Failure::usage("naga-oil and wesl modules are WGSL; leave out --target"));
            }
            if let Some((g, b)) = cull_binding
                && matches!(flavour, sdfc_wgsl::Flavour::Standalone { .. })
                && (g, b) == (group, binding)
            {
                return Err(Failure::usage(format!(
                    "--cull-binding {g}:{b} is where the standalone flavour's uniforms are (--group, --binding)"
                )));
            }
            let hash = sdfc_wgsl::flavour::source_hash(session.files.files.iter().map(|f| f.text.as_str()));
            let opts = sdfc_wgsl::Options { flavour, target: target_lang, prefix, source_hash: hash, cull_binding };
            let compiled = sdfc_wgsl::compile(prepared.scene(), prepared.info(), &opts).map_err(compile_failure)?;
            if let (Some(words), Some((g, b))) = (&compiled.cull_words, cull_binding) {
                cull_data = Some(sdfc_wgsl::abi::cull::cull_file(words, hash, g, b));
            }
            compiled.output.bytes().to_vec()
        }
    };
    if let Target::File(p) = &target_out {
        output::check_writable(p, &session.input_paths()).map_err(Failure::user)?;
    }
    if let (Some(path), Some(data)) = (&cull_path, &cull_data) {
        output::check_writable(path, &session.input_paths()).map_err(Failure::user)?;
        output::write_file(path, data).map_err(Failure::user)?;
    }
    output::write(&target_out, &bytes).map_err(Failure::user)
}

/// The shader flavour `--emit` asks for; `None` for the earlier stages and the manifest.
fn flavour_of(emit: Emit, group: u32, binding: u32) -> Option<sdfc_wgsl::Flavour> {
    Some(match emit {
        Emit::Library => sdfc_wgsl::Flavour::Library,
        Emit::Standalone => sdfc_wgsl::Flavour::Standalone { group, binding },
        Emit::NagaOil => sdfc_wgsl::Flavour::NagaOil,
        Emit::Wesl => sdfc_wgsl::Flavour::Wesl,
        Emit::Shadertoy => sdfc_wgsl::Flavour::Shadertoy,
        Emit::Wgsl | Emit::Compute => sdfc_wgsl::Flavour::Compute,
        Emit::Manifest | Emit::Ast | Emit::Ir | Emit::IrOpt => return None,
    })
}
