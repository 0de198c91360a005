//! `sdfc mesh`: the scene's surface as a closed, manifold triangle mesh in the format the output's
//! extension names, written atomically (an OBJ with its `.mtl`).

use crate::args::{MeshArgs, StatsFormat};
use crate::failure::Failure;
use crate::output;
use crate::session::{Session, run_inputs};
use sdfc_ir::bounds::Aabb;
use sdfc_ir::{NodeKind, Prepared, SceneInfo};
use sdfc_mesh::certify::{Surface, certify};
use sdfc_mesh::write::Format;
use sdfc_mesh::{DEFAULT_RESOLUTION, MAX_RESOLUTION, Options, Placement};
use sdfc_syntax::Diagnostic;
use std::io::IsTerminal;
use std::time::Instant;

/// Cells of margin around the compiler's bounds, so that the surface never touches the grid's
/// faces.
const MARGIN_CELLS: f64 = 2.0;

pub fn run(session: &mut Session, args: MeshArgs) -> Result<(), Failure> {
    let t0 = Instant::now();
    let ext = args.output.extension().and_then(|e| e.to_str()).unwrap_or("");
    let Some(format) = Format::from_extension(ext) else {
        return Err(Failure::user(format!(
            "cannot tell the mesh format of {}: use an output ending in .stl, .obj, .ply, .glb or .3mf",
            args.output.display()
        )));
    };
    output::check_writable(&args.output, &[]).map_err(Failure::user)?;
    let mtl = if format == Format::Obj {
        output::sidecar(&args.output, "mtl", "an OBJ's materials").map_err(Failure::user)?
    } else {
        args.output.with_extension("mtl")
    };
    let resolution = match (args.resolution, args.cell) {
        (Some(r), _) if r < 1 => return Err(Failure::user(format!("--resolution must be at least 1, found {r}"))),
        (Some(r), _) if r > MAX_RESOLUTION as i64 => {
            return Err(Failure::user(format!("--resolution {r} is over the limit of {MAX_RESOLUTION} cells along a side")));
        }
        (_, Some(c)) if !(c.is_finite() && c > 0.0) => return Err(Failure::user(format!("--cell must be a positive size, found {c}"))),
        (r, _) => r.unwrap_or(DEFAULT_RESOLUTION as i64) as f64,
    };
    let scene = session.scene(&args.input)?;
    for p in session.input_paths().iter() {
        if format == Format::Obj {
            output::check_writable(&mtl, std::slice::from_ref(p)).map_err(Failure::user)?;
        }
    }
    output::check_writable(&args.output, &session.input_paths()).map_err(Failure::user)?;
    let (time, params) = run_inputs(&scene, &args.inputs)?;
    let prepared = Prepared::new(scene);
    let scene = prepared.scene();
    let bounds = region(session, &prepared, args.bounds, &args.input, ("the region to mesh", "surface to mesh"))?;
    let longest = (0..3).map(|i| bounds.max[i] - bounds.min[i]).fold(0.0, f64::max);
    let cell = args.cell.unwrap_or(longest / resolution);
    // The compiler's bounds get a margin; bounds the user gave are meshed as given.
    let bounds = if args.bounds.is_some() { bounds } else { bounds.grow(MARGIN_CELLS * cell) };
    let cells_per_side = sdfc_mesh::grid_dims(&bounds, cell).into_iter().max().unwrap_or(1);
    if cells_per_side > MAX_RESOLUTION as u64 {
        return Err(Failure::user(format!("--cell {cell} gives {cells_per_side} cells along a side, over the limit of {MAX_RESOLUTION}")));
    }
    if let Some(t) = args.tolerance
        && !(t >= 0.0)
    {
        return Err(Failure::user(format!("--tolerance must be a size of 0 or more, found {t}")));
    }
    let tolerance = args.tolerance.unwrap_or(sdfc_mesh::DEFAULT_TOLERANCE_CELLS * cell);
    // What `--verify` holds the mesh to: the tolerance asked for, else one cell (the extraction
    // itself is exact to about a cell where sharp features curve).
    let promised = match args.tolerance {
        Some(t) if t > 0.0 => t,
        _ => cell,
    };
    let placement = if args.smooth { Placement::Smooth } else { Placement::Sharp };
    let opts =
        Options { bounds, cell, placement, simplify: !args.no_simplify, tolerance: (tolerance > 0.0).then_some(tolerance), time, params };
    let progress = if std::io::stderr().is_terminal() && args.stats.is_none() {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        Some(bar)
    } else {
        None
    };
    let mut stage = |name: &str| match &progress {
        Some(bar) => bar.set_message(format!("meshing: {name}")),
        None if args.stats.is_none() => eprintln!("mesh: {name}"),
        None => {}
    };
    // One distance for the mesher and the certificate.
    let field = sdfc_mesh::ClippedDistance::of(&prepared, &opts);
    let (mesh, stats) = sdfc_mesh::mesh_distance(&field, &opts, &mut stage).map_err(|e| Failure::user(e.to_string()))?;
    if let Some(bar) = &progress {
        bar.finish_and_clear();
    }
    let t = Instant::now();
    let materials = &sdfc_mesh::write::file_materials(scene, opts.time, &opts.params);
    match format {
        Format::Stl => output::write_file(&args.output, &sdfc_mesh::write::stl(&mesh)).map_err(Failure::user)?,
        Format::Ply => output::write_file(&args.output, &sdfc_mesh::write::ply(&mesh, materials)).map_err(Failure::user)?,
        Format::Glb => output::write_file(&args.output, &sdfc_mesh::write::glb(&mesh, materials)).map_err(Failure::user)?,
        Format::ThreeMf => {
            let name = args.input.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
            output::write_file(&args.output, &sdfc_mesh::write::three_mf(&mesh, materials, &name, args.unit)).map_err(Failure::user)?
        }
        Format::Obj => {
            let mtl_name = mtl.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let (obj, mtl_text) = sdfc_mesh::write::obj(&mesh, materials, &mtl_name);
            output::write_file(&mtl, mtl_text.as_bytes()).map_err(Failure::user)?;
            output::write_file(&args.output, obj.as_bytes()).map_err(Failure::user)?;
        }
    }
    let t_write = t.elapsed();
    // The certificate measures the mesh against the distance it was made from.
    let t = Instant::now();
    let certificate = args.verify.then(|| {
        let distances = |pts: &[[f64; 3]]| field.eval(pts);
        let surface = Surface { distances: &distances, lipschitz: field.lipschitz };
        certify(&mesh, Some((&surface, cell)))
    });
    let t_verify = t.elapsed();
    if let Some(c) = &certificate {
        super::verify::print(&args.output.display().to_string(), c, Some(promised), matches!(args.stats, Some(StatsFormat::Json)));
    }
    if let Some(fmt) = args.stats {
        let report = sdfc_mesh::check::check(&mesh, 0.0);
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1000.0;
        let fields: Vec<(&str, String)> = vec![
            ("grid", format!("{}x{}x{}", stats.grid[0], stats.grid[1], stats.grid[2])),
            ("cell", format!("{cell}")),
            ("cells_visited", stats.cells_visited.to_string()),
            ("cells_pruned", stats.cells_pruned.to_string()),
            ("cells_active", stats.cells_active.to_string()),
            ("vertices", mesh.positions.len().to_string()),
            ("triangles", mesh.triangles.len().to_string()),
            ("triangles_before_simplify", stats.triangles_before_simplify.to_string()),
            ("triangles_before_decimate", stats.triangles_before_decimate.to_string()),
            ("tolerance", format!("{tolerance}")),
            ("watertight_manifold", report.is_watertight_manifold().to_string()),
            ("euler", report.euler.to_string()),
            ("octree_ms", format!("{:.2}", ms(stats.octree))),
            ("extract_ms", format!("{:.2}", ms(stats.extract))),
            ("simplify_ms", format!("{:.2}", ms(stats.simplify))),
            ("decimate_ms", format!("{:.2}", ms(stats.decimate))),
            ("attributes_ms", format!("{:.2}", ms(stats.attributes))),
            ("write_ms", format!("{:.2}", ms(t_write))),
            ("verify_ms", format!("{:.2}", ms(t_verify))),
            ("total_ms", format!("{:.2}", ms(t0.elapsed()))),
        ];
        match fmt {
            StatsFormat::Text => {
                for (k, v) in &fields {
                    eprintln!("{:<26} {v}", format!("{k}:"));
                }
            }
            StatsFormat::Json => {
                let body: Vec<String> = fields
                    .iter()
                    .map(|(k, v)| {
                        if v.parse::<f64>().is_ok() || v == "true" || v == "false" {
                            format!("\"{k}\":{v}")
                        } else {
                            format!("\"{k}\":\"{v}\"")
                        }
                    })
                    .collect();
                eprintln!("{{{}}}", body.join(","));
            }
        }
    }
    match certificate {
        Some(c) if !c.holds(Some(promised)) => Err(Failure::errors()),
        _ => Ok(()),
    }
}

/// Which shape makes the scene unbounded: the first reachable node with infinite bounds whose
/// children are all bounded (the shape itself, not the union around it).
/// The region a command works in: the one given, else the compiler's bounds of the scene; an
/// empty scene and an unbounded one are errors (`what`: the region's name, and what there
/// would be none of).
pub(crate) fn region(
    session: &mut Session,
    prepared: &Prepared,
    given: Option<[f64; 6]>,
    input: &std::path::Path,
    what: (&str, &str),
) -> Result<Aabb, Failure> {
    let (scene, info) = (prepared.scene(), prepared.info());
    match given {
        Some(b) => Ok(Aabb { min: [b[0], b[1], b[2]], max: [b[3], b[4], b[5]] }),
        None => match prepared.bounds() {
            Some(b) => Ok(b),
            // The scene has no shape, or only shapes that hold no point.
            None if info.bounds[scene.root.0 as usize].is_empty() => {
                Err(Failure::user(format!("{} is empty: its scene holds no shape, so there is no {}", input.display(), what.1)))
            }
            None => {
                session.report(&[unbounded_diagnostic(scene, info, what.0)]);
                Err(Failure::errors())
            }
        },
    }
}

/// An unbounded scene's error, at the shape that makes it unbounded: sdfc cannot choose `what`.
pub(crate) fn unbounded_diagnostic(scene: &sdfc_ir::Scene, info: &SceneInfo, what: &str) -> Diagnostic {
    let region = what;
    let infinite = |i: usize| !info.bounds[i].is_finite();
    let culprit = (0..scene.nodes.len())
        .find(|&i| info.reachable[i] && infinite(i) && scene.nodes[i].kind.children().iter().all(|c| !infinite(c.0 as usize)));
    let what = |k: &NodeKind| match k {
        NodeKind::Prim(p) => format!("`{}` is infinite", p.name()),
        NodeKind::Field { .. } => "a `field` has no bounds".to_string(),
        NodeKind::Displace { .. } => "a displacement whose size is not known has no bounds".to_string(),
        NodeKind::Transform { .. } => "an infinite repetition (or a transform with run-time values) has no bounds".to_string(),
        _ => "this shape has no bounds".to_string(),
    };
    let mut d = Diagnostic::error("unbounded", format!("the scene is unbounded, so sdfc cannot choose {region}"));
    if let Some(i) = culprit {
        d = d.at(scene.nodes[i].span, what(&scene.nodes[i].kind));
    }
    d.note("help: give the region with `--bounds xmin,ymin,zmin,xmax,ymax,zmax` (the surface is closed at its faces)")
}
