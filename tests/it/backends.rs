//! The one backend boundary (`sdfc_render::Backend`) held to itself: for every example, the CPU
//! backend and the GPU backend, each made from one `Prepared` scene, give the same distances at
//! points (to f32 rounding) and the same hit mask (but for pixels at silhouettes, where f32 and
//! f64 may fall on different sides).

use crate::support::*;
use sdfc_ir::Prepared;
use sdfc_ir::opt::OptLevel;
use sdfc_render::{Aov, Backend, CpuBackend, Frame, Gpu, GpuBackend};

fn check(gpu: &Gpu, name: &str, prepared: &Prepared) {
    let (cpu, on_gpu) = (CpuBackend::new(prepared), GpuBackend::new(gpu, prepared));
    let params = prepared.default_params();
    let points: Vec<[f64; 3]> = (0..343).map(|i| [(i % 7) as f64 - 3.0, ((i / 7) % 7) as f64 * 0.8 - 1.2, (i / 49) as f64 - 3.0]).collect();
    let want = cpu.distances(&points, 0.25, &params).unwrap();
    let got = on_gpu.distances(&points, 0.25, &params).unwrap();
    assert_eq!(want.len(), got.len());
    // An imported mesh's GPU field is its sampled grid (`sdfc_ir::imported::grid`): within half
    // a cell's diagonal of the distance near the surface, and a lower bound farther out.
    let grid_error = prepared
        .scene()
        .nodes
        .iter()
        .filter_map(|n| match &n.kind {
            sdfc_ir::NodeKind::ImportedMesh(m) => {
                let ext = (0..3).map(|k| m.bounds.max[k] - m.bounds.min[k]).fold(0.0, f64::max);
                Some(ext / prepared.scene().render.mesh_cells as f64)
            }
            _ => None,
        })
        .fold(None, |a: Option<f64>, h| Some(a.map_or(h, |a| a.max(h))));
    for ((p, w), g) in points.iter().zip(&want).zip(&got) {
        match grid_error {
            None => assert!((w - g).abs() <= 2e-3 * (1.0 + w.abs()), "{name}: at {p:?} the CPU gives {w}, the GPU {g}"),
            Some(h) => assert!(
                g.abs() <= w.abs() + 2.0 * h && (w.abs() > 4.0 * h || (w - g).abs() <= 2.0 * h),
                "{name}: at {p:?} the CPU gives {w}, the GPU's sampled field {g} (cells of about {h})"
            ),
        }
    }
    let frame = Frame::still(prepared, 64, 36).with_samples(1).with_aov(Aov::Mask);
    let (cpu_mask, _) = cpu.render(&frame).unwrap();
    let (gpu_mask, _) = on_gpu.render(&frame).unwrap();
    let hits = cpu_mask.iter().filter(|&&m| m != 0).count();
    assert!(hits > 0, "{name}: nothing hit");
    let differ = cpu_mask.iter().zip(&gpu_mask).filter(|(a, b)| a != b).count();
    assert!(differ * 50 <= cpu_mask.len(), "{name}: {differ} of {} mask pixels differ between the backends", cpu_mask.len());
}

#[test]
fn the_cpu_and_gpu_backends_agree_on_every_example() {
    let gpu = Gpu::new(&Default::default()).expect("a GPU adapter (lavapipe in CI)");
    let mut checked = 0;
    for file in example_scenes() {
        check(&gpu, &file.display().to_string(), &Prepared::optimized(example_scene(&file), OptLevel::O2));
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} examples");
}
