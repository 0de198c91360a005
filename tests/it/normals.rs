//! Normals from the exact gradient held to central differences, and the GPU's to the CPU's: for
//! every example, the normal image (`Aov::Normal`) and the shaded image of the CPU backend with
//! the analytic normals the scene gets are compared with the same renders under central
//! differences on a tetrahedron (`SceneInfo::with_normals`), pixel by pixel where both hit, and
//! the GPU backend's analytic normal image with the CPU's. The two methods agree but at creases
//! (where the gradient is one-sided and the differences straddle the crease) and at
//! silhouettes. The test prints a table of every example's disagreements (`--nocapture`).

use crate::support::*;
use sdfc_ir::normals::Normals;
use sdfc_ir::opt::OptLevel;
use sdfc_ir::{Prepared, SceneInfo};
use sdfc_render::{Aov, Backend, CpuBackend, Frame, Gpu, GpuBackend};

const WIDTH: u32 = 128;
const HEIGHT: u32 = 72;

/// The unit normal an `Aov::Normal` pixel encodes (`n · 0.5 + 0.5` in 8 bits a channel).
fn decode(px: u32) -> [f64; 3] {
    let c = |k: u32| ((px >> (8 * k)) & 0xff) as f64 / 255.0 * 2.0 - 1.0;
    let n = [c(0), c(1), c(2)];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-9);
    n.map(|x| x / l)
}

/// The angle in degrees between the normals of two `Aov::Normal` pixels.
fn angle(a: u32, b: u32) -> f64 {
    let (a, b) = (decode(a), decode(b));
    (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).clamp(-1.0, 1.0).acos().to_degrees()
}

/// Where two normal images of one scene disagree, over the pixels both masks hit.
#[derive(Debug)]
struct Disagreement {
    pixels: usize,
    mean_degrees: f64,
    /// The share of the pixels whose normals are more than 10° apart.
    over_ten: f64,
}

fn disagreement(mask: &[u32], a: &[u32], b: &[u32]) -> Disagreement {
    let angles: Vec<f64> = (0..mask.len()).filter(|&i| mask[i] != 0).map(|i| angle(a[i], b[i])).collect();
    let n = angles.len().max(1) as f64;
    Disagreement {
        pixels: angles.len(),
        mean_degrees: angles.iter().sum::<f64>() / n,
        over_ten: angles.iter().filter(|&&d| d > 10.0).count() as f64 / n,
    }
}

/// The mean absolute difference of two RGBA8 images' colour channels, in 8-bit steps.
fn colour_difference(a: &[u32], b: &[u32]) -> f64 {
    let sum: u32 =
        a.iter().zip(b).map(|(&x, &y)| (0..3).map(|k| ((x >> (8 * k)) & 0xff).abs_diff((y >> (8 * k)) & 0xff)).sum::<u32>()).sum();
    sum as f64 / (3 * a.len()) as f64
}

#[test]
fn analytic_normals_agree_with_central_differences_and_across_backends() {
    let gpu = Gpu::new(&Default::default()).expect("a GPU adapter (lavapipe in CI)");
    let (mut analytic, mut report) = (0, String::new());
    for file in example_scenes() {
        let name = file.file_stem().unwrap().to_string_lossy().into_owned();
        let prepared = Prepared::optimized(example_scene(&file), OptLevel::O2);
        let normals = prepared.info().normals(prepared.scene());
        let method = normals.method();
        let differences = Prepared::with_info(
            prepared.scene().clone(),
            SceneInfo::of(prepared.scene()).with_normals(Normals::Differences("compared with the gradient".into())),
        );
        let frame = |aov| Frame::still(&prepared, WIDTH, HEIGHT).with_samples(1).with_aov(aov);
        let (cpu, cpu_differences) = (CpuBackend::new(&prepared), CpuBackend::new(&differences));
        let mask = cpu.render(&frame(Aov::Mask)).unwrap().0;
        assert!(mask.iter().any(|&m| m != 0), "{name}: nothing hit");
        let n_analytic = cpu.render(&frame(Aov::Normal)).unwrap().0;
        let n_differences = cpu_differences.render(&frame(Aov::Normal)).unwrap().0;
        let methods = disagreement(&mask, &n_analytic, &n_differences);
        let colour = colour_difference(&cpu.render(&frame(Aov::Color)).unwrap().0, &cpu_differences.render(&frame(Aov::Color)).unwrap().0);
        let on_gpu = GpuBackend::new(&gpu, &prepared);
        let gpu_mask = on_gpu.render(&frame(Aov::Mask)).unwrap().0;
        let both: Vec<u32> = mask.iter().zip(&gpu_mask).map(|(&a, &b)| a & b).collect();
        let backends = disagreement(&both, &n_analytic, &on_gpu.render(&frame(Aov::Normal)).unwrap().0);
        report += &format!(
            "| {name} | {method} | {} | {:.2}° | {:.2}% | {colour:.2} | {:.2}° | {:.2}% |\n",
            methods.pixels,
            methods.mean_degrees,
            100.0 * methods.over_ten,
            backends.mean_degrees,
            100.0 * backends.over_ten
        );
        if normals.is_analytic() {
            analytic += 1;
            assert!(
                methods.mean_degrees <= 1.5 && methods.over_ten <= 0.03,
                "{name}: the analytic normals differ from central differences by {methods:?}"
            );
        } else {
            assert!(n_analytic == n_differences, "{name}: the scene takes differences, yet forcing them changed its normals: {methods:?}");
        }
        assert!(
            backends.mean_degrees <= 1.5 && backends.over_ten <= 0.03,
            "{name}: the GPU's {method} normals differ from the CPU's by {backends:?}"
        );
    }
    eprintln!(
        "| example | normals | pixels | vs differences: mean | > 10° | colour (8-bit steps) | GPU vs CPU: mean | > 10° |\n|---|---|---:|---:|---:|---:|---:|---:|\n{report}"
    );
    assert!(analytic >= 10, "only {analytic} examples have analytic normals");
}
