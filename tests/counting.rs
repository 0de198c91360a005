//! The counting tracer the benchmark reads primitive evaluations from
//! (`sdfc_wgsl::emit_compute_counting`, `Frame::aov` 7): at -O0 every step evaluates every
//! primitive, so the count is exactly N × steps for each pixel; at -O2 a culled union evaluates
//! only a cell's few children.

use sdfc_ir::opt::{OptLevel, optimize};
use sdfc_ir::{NoImports, elaborate};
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
        let s = optimize(&scene, level);
        let cull = sdfc_wgsl::abi::cull::cull_data(&s);
        let info = sdfc_ir::SceneInfo::of(&s);
        let wgsl = sdfc_wgsl::emit_compute_counting(&s, &info);
        sdfc_wgsl::validate(&wgsl).unwrap();
        let (tracer, _) = gpu.tracer(&wgsl, 0, &cull).unwrap();
        let tracer = tracer.with_screen(sdfc_ir::screen::Bodies::of(&s, &info));
        let mut frame = sdfc_render::Frame {
            width: 48,
            height: 32,
            time: 0.0,
            aov: sdfc_render::Aov::StepCount,
            samples: 1,
            params: vec![],
            view: scene.default_view(),
            region: None,
        };
        let (steps, _) = gpu.render(&tracer, &frame).unwrap();
        frame.aov = sdfc_render::Aov::PrimEvals;
        let (evals, _) = gpu.render(&tracer, &frame).unwrap();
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
