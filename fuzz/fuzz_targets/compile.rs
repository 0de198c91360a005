//! Fuzz target: every stage a program reaches. Any program either gets diagnostics or compiles,
//! at -O0 and -O2, to WGSL that naga accepts, and evaluates and renders a tiny image on the CPU
//! backend in every output; never a panic.
#![no_main]

use sdfc_ir::SceneInfo;
use sdfc_ir::opt::{OptLevel, optimize};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else { return };
    let el = sdfc_ir::elaborate(sdfc_syntax::FileId(0), src, &mut sdfc_ir::NoImports);
    let Some(scene) = el.scene else {
        assert!(el.diagnostics.iter().any(|d| d.is_error()), "no scene and no error");
        return;
    };
    for level in [OptLevel::O0, OptLevel::O2] {
        let s = optimize(&scene, level);
        let info = SceneInfo::of(&s);
        let wgsl = sdfc_wgsl::emit_compute(&s, &info);
        if let Err(e) = sdfc_wgsl::validate(&wgsl) {
            panic!("accepted program gives invalid WGSL: {e}");
        }
        let ev = sdfc_ir::Evaluator::new(&s);
        let _ = ev.distance([0.3, -0.2, 0.7]);
        for aov in sdfc_render::Aov::ALL {
            let frame = sdfc_render::Frame {
                width: 4,
                height: 3,
                time: 0.5,
                aov,
                samples: 2,
                params: s.default_params().iter().map(|&p| p as f32).collect(),
                view: s.default_view(),
                region: None,
            };
            let _ = sdfc_render::cpu::render(&s, &info, &frame);
        }
    }
});
