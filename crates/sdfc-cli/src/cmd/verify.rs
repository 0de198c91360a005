//! `sdfc verify`: the certificate of a mesh file from any tool (`sdfc_mesh::certify`), measured
//! against a scene when one is given; and the certificate's printing, which `sdfc mesh --verify`
//! shares. Exit code 1 when a promise is broken.

use crate::args::VerifyArgs;
use crate::failure::Failure;
use crate::session::{Session, run_inputs};
use sdfc_ir::Prepared;
use sdfc_mesh::Mesh;
use sdfc_mesh::certify::{Certificate, Surface, certify};
use sdfc_mesh::write::Format;
use sdfc_render::{Backend, CpuBackend};
use std::io::Read;

pub fn run(session: &mut Session, args: VerifyArgs) -> Result<(), Failure> {
    let ext = args.mesh.extension().and_then(|e| e.to_str()).unwrap_or("");
    let Some(format) = Format::from_extension(ext) else {
        return Err(Failure::user(format!(
            "cannot tell the mesh format of {}: sdfc reads files ending in .stl, .obj, .ply or .glb",
            args.mesh.display()
        )));
    };
    for (what, v) in [("--tolerance", args.tolerance), ("--spacing", args.spacing)] {
        if let Some(v) = v
            && !(v > 0.0)
        {
            return Err(Failure::user(format!("{what} must be a positive size, found {v}")));
        }
    }
    let bytes = read_limited(&args.mesh)?;
    let mesh = sdfc_mesh::read::read(&bytes, format).map_err(|e| Failure::user(format!("cannot read {}: {e}", args.mesh.display())))?;
    let certificate = match &args.scene {
        None => certify(&mesh, None),
        Some(scene_path) => {
            let scene = session.scene(scene_path)?;
            let (time, params) = run_inputs(&scene, &args.inputs)?;
            let prepared = Prepared::new(scene);
            let cpu = CpuBackend::new(&prepared);
            // The CPU backend cannot fail; an empty answer would fail every sample, not pass it.
            let distances = |pts: &[[f64; 3]]| cpu.distances(pts, time, &params).unwrap_or_else(|_| vec![f64::NAN; pts.len()]);
            let surface = Surface { distances: &distances, lipschitz: prepared.info().lipschitz[prepared.scene().root.0 as usize] };
            let spacing = args.spacing.unwrap_or_else(|| longest_side(&mesh) / 256.0);
            certify(&mesh, Some((&surface, spacing)))
        }
    };
    print(&args.mesh.display().to_string(), &certificate, args.tolerance, args.json);
    if certificate.holds(args.tolerance) { Ok(()) } else { Err(Failure::errors()) }
}

/// The file, refused past `MAX_MESH_FILE_BYTES` without reading further.
pub(crate) fn read_limited(path: &std::path::Path) -> Result<Vec<u8>, Failure> {
    let limit = sdfc_ir::limits::MAX_MESH_FILE_BYTES;
    let file = std::fs::File::open(path).map_err(|e| Failure::user(format!("cannot read {}: {e}", path.display())))?;
    let mut bytes = vec![];
    file.take(limit + 1).read_to_end(&mut bytes).map_err(|e| Failure::user(format!("cannot read {}: {e}", path.display())))?;
    if bytes.len() as u64 > limit {
        return Err(Failure::user(format!("{} is larger than the limit of {} MiB for a mesh file", path.display(), limit >> 20)));
    }
    Ok(bytes)
}

fn longest_side(mesh: &Mesh) -> f64 {
    (0..3)
        .map(|i| {
            let (lo, hi) = mesh.positions.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p[i]), hi.max(p[i])));
            hi - lo
        })
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE)
}

/// Prints the certificate on stdout: a table of promises and the measures, or one JSON object.
pub fn print(name: &str, c: &Certificate, tolerance: Option<f64>, json: bool) {
    let r = &c.report;
    let promises = c.promises(tolerance);
    if json {
        let mut v = serde_json::json!({
            "mesh": name,
            "holds": c.holds(tolerance),
            "vertices": r.vertices,
            "triangles": r.triangles,
            "promises": promises.iter().map(|p| serde_json::json!({ "name": p.name, "kept": p.kept, "detail": p.detail })).collect::<Vec<_>>(),
            "boundary_edges": r.boundary_edges,
            "non_manifold_edges": r.non_manifold_edges,
            "non_manifold_vertices": r.non_manifold_vertices,
            "misoriented_edges": r.misoriented_edges,
            "degenerate_triangles": r.degenerate,
            "duplicate_triangles": r.duplicates,
            "self_intersections": c.self_intersections,
            "components": r.components,
            "genus": r.genus(),
            "euler": r.euler,
            "volume": r.volume,
            "area": r.area,
        });
        if let Some(d) = &c.deviation {
            v["distance"] = serde_json::json!({
                "samples": d.samples, "max": d.max, "max_at": d.max_at, "p99": d.p99, "mean": d.mean,
                "max_lower_bound": d.max_lower, "unbounded_samples": d.unbounded,
            });
        }
        println!("{v}");
        return;
    }
    println!("{name}: {} vertices, {} triangles", r.vertices, r.triangles);
    for p in &promises {
        println!("  {:<3} {:<24} {}", if p.kept { "ok" } else { "NO" }, p.name, p.detail);
    }
    let genus = r.genus().map_or("not defined (the mesh is not closed and manifold)".to_string(), |g| g.to_string());
    let pieces = if r.components == 1 { "1 component".to_string() } else { format!("{} components", r.components) };
    println!("  genus {genus}, {pieces}, volume {:.6}, area {:.6}", r.volume, r.area);
    if let Some(d) = &c.deviation {
        println!(
            "  distance to the surface at {} samples: max {:.3e} (at [{:.6}, {:.6}, {:.6}]), p99 {:.3e}, mean {:.3e} (upper bounds; the max is at least {:.3e})",
            d.samples, d.max, d.max_at[0], d.max_at[1], d.max_at[2], d.p99, d.mean, d.max_lower
        );
        if d.unbounded > 0 {
            println!("  {} samples found no surface near them", d.unbounded);
        }
    }
    println!("{}", if c.holds(tolerance) { "every promise holds" } else { "a promise is broken" });
}
