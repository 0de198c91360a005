//! `sdfc export`: the scene itself as a 3MF: its distance as an implicit function (the 3MF
//! Implicit extension's math nodes) and a level set of it over the scene's bounds (the
//! Volumetric extension), written atomically.

use super::mesh::region;
use crate::args::ExportArgs;
use crate::failure::Failure;
use crate::output;
use crate::session::{Session, run_inputs};
use sdfc_ir::Prepared;
use sdfc_syntax::Diagnostic;

/// The evaluation box's margin around the compiler's bounds, as a share of their longest side,
/// so that the surface never lies on the box's faces.
const MARGIN: f64 = 0.01;

pub fn run(session: &mut Session, args: ExportArgs) -> Result<(), Failure> {
    let ext = args.output.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext != "3mf" {
        return Err(Failure::user(format!("`sdfc export` writes 3MF: use an output ending in .3mf, not {}", args.output.display())));
    }
    output::check_writable(&args.output, &[]).map_err(Failure::user)?;
    let scene = session.scene(&args.input)?;
    output::check_writable(&args.output, &session.input_paths()).map_err(Failure::user)?;
    let (time, params) = run_inputs(&scene, &args.inputs)?;
    let prepared = Prepared::new(scene);
    let bounds = region(session, &prepared, args.bounds, &args.input, ("the level set's evaluation box", "level set to export"))?;
    // The compiler's bounds get a margin; a box the user gave is written as given.
    let bounds = match args.bounds {
        Some(_) => bounds,
        None => bounds.grow(MARGIN * (0..3).map(|i| bounds.max[i] - bounds.min[i]).fold(0.0, f64::max).max(1e-6)),
    };
    let scene = prepared.scene();
    if (0..3).any(|i| !(bounds.min[i] < bounds.max[i]) || !bounds.min[i].is_finite() || !bounds.max[i].is_finite()) {
        return Err(Failure::user("--bounds must give a box with each minimum below its maximum"));
    }
    let expr = match sdfc_ir::as_expr::scene_expr(scene, time, &params) {
        Ok(e) => e,
        Err(e) => {
            let d = Diagnostic::error("export", format!("{} has no formula that a 3MF implicit function can hold", e.what))
                .at(scene.node(e.node).span, "this shape")
                .note("help: `sdfc mesh -o part.3mf` writes the surface as a mesh instead");
            session.report(&[d]);
            return Err(Failure::errors());
        }
    };
    let name = args.input.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
    let bytes = sdfc_3mf::write::implicit_package(&expr, &bounds, args.unit, &name)
        .map_err(|e| Failure::user(format!("{} cannot be exported as a 3MF implicit function: {e}", args.input.display())))?;
    output::write_file(&args.output, &bytes).map_err(Failure::user)?;
    Ok(())
}
