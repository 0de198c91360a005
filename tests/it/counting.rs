//! The counting tracer the benchmark reads primitive evaluations from
//! (`sdfc_wgsl::emit_compute_counting`, `Frame::aov` 7): at -O0 every step evaluates every
//! primitive, so the count is exactly N × steps for each pixel; at -O2 a culled union evaluates
//! only a cell's few children.

use sdfc_elaborate::{NoImports, elaborate};
use sdfc_ir::Prepared;
use sdfc_ir::opt::OptLevel;
use sdfc_render::{Aov, Backend, GpuBackend};
use sdfc_syntax::FileId;

#[test]
fn counts_are_n_times_steps_at_o0_and_far_fewer_when_culled() {
    let n = 100;
    let src = format!(
        "camera {{ position: [9, 7, 11], target: [0, 0, 0], fov: 45 }}\nscene {{ for i in 0..{n} {{ \
         sphere(0.3).translate([fract(i * 0.1234) * 8 - 4, fract(i * 0.3571) * 8 - 4, fract(i * 0.7719) * 8 - 4]) }} }}"
    );
    let scene = elaborate(FileId(0), &src, &mut NoImports).scene.unwrap();
    let gpu = sdfc_render::Gpu::new(&Default::default()).expect("a GPU adapter (lavapipe in CI)");
    let mut totals = vec![];
    for level in [OptLevel::O0, OptLevel::O2] {
        let prepared = Prepared::optimized(scene.clone(), level);
        let counting = sdfc_wgsl::counting_tracer_source(&prepared).unwrap();
        let backend = GpuBackend::for_frames(&gpu, &prepared, Some(counting)).unwrap();
        let frame = sdfc_render::Frame::still(&prepared, 48, 32).with_samples(1);
        let (steps, _) = backend.render(&frame.clone().with_aov(Aov::StepCount)).unwrap();
        let (evals, _) = backend.render(&frame.with_aov(Aov::PrimEvals)).unwrap();
        if level == OptLevel::O0 {
            for (s, e) in steps.iter().zip(&evals) {
                assert_eq!(*e, s * n, "-O0 evaluations are not N × steps");
            }
        }
        totals.push(evals.iter().map(|&e| e as u64).sum::<u64>());
    }
    assert!(totals[1] > 0, "the culled tracer counted nothing");
    assert!(totals[1] * 10 < totals[0], "culling should evaluate far fewer primitives: {totals:?}");
}
