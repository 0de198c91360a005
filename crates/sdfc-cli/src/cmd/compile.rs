//! `sdfc compile`: a flavour of WGSL (or an earlier stage, or another shading language).

use crate::args::{CompileArgs, Emit, TargetArg};
use crate::failure::{Failure, compile_failure};
use crate::output::{self, Target};
use crate::session::Session;
use sdfc_ir::SceneInfo;

pub fn run(session: &mut Session, args: CompileArgs) -> Result<(), Failure> {
    let CompileArgs { input, output, emit, target, prefix, group, binding } = args;
    if !sdfc_wgsl::flavour::is_valid_prefix(&prefix) {
        return Err(Failure::usage(format!("--prefix must be lower-case letters and digits, starting with a letter; found `{prefix}`")));
    }
    let target_out = Target::from_arg(output.as_deref());
    if let Target::File(p) = &target_out {
        output::check_writable(p, &[]).map_err(Failure::user)?;
    }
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
            let scene = session.scene(&input)?;
            let info = SceneInfo::of(&scene);
            let m = sdfc_wgsl::manifest::manifest(&scene, &info, &prefix, group, binding).map_err(compile_failure)?;
            let mut text = serde_json::to_string_pretty(&m).expect("a JSON value prints");
            text.push('\n');
            text.into_bytes()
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
            let hash = sdfc_wgsl::flavour::source_hash(session.files.files.iter().map(|f| f.text.as_str()));
            let opts = sdfc_wgsl::Options { flavour, target: target_lang, prefix, source_hash: hash };
            let info = SceneInfo::of(&scene);
            sdfc_wgsl::compile(&scene, &info, &opts).map_err(compile_failure)?.bytes().to_vec()
        }
    };
    if let Target::File(p) = &target_out {
        output::check_writable(p, &session.input_paths()).map_err(Failure::user)?;
    }
    output::write(&target_out, &bytes).map_err(Failure::user)
}
