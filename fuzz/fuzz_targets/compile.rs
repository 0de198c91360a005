//! Fuzz target: every stage a program reaches. Any program either gets diagnostics or compiles,
//! at -O0 and -O2, to WGSL that naga accepts, and evaluates and renders a tiny image on the CPU
//! backend in every output; never a panic.
#![no_main]

use sdfc_ir::Prepared;
use sdfc_ir::opt::OptLevel;
use sdfc_render::{Backend, CpuBackend, Frame};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else { return };
    let el = sdfc_elaborate::elaborate(sdfc_syntax::FileId(0), src, &mut sdfc_elaborate::NoImports);
    if let Some(d) = el.diagnostics.iter().find(|d| d.code == "internal") {
        panic!("{}", d.message);
    }
    let Some(scene) = el.scene else {
        assert!(el.diagnostics.iter().any(|d| d.is_error()), "no scene and no error");
        return;
    };
    for level in [OptLevel::O0, OptLevel::O2] {
        let prepared = Prepared::optimized(scene.clone(), level);
        let wgsl = sdfc_wgsl::emit_compute(prepared.scene(), prepared.info());
        if let Err(e) = sdfc_wgsl::validate(&wgsl) {
            panic!("accepted program gives invalid WGSL: {e}");
        }
        let cpu = CpuBackend::new(&prepared);
        let _ = cpu.distances(&[[0.3, -0.2, 0.7]], 0.5, &prepared.default_params());
        for aov in sdfc_render::Aov::ALL {
            let frame = Frame::of(&prepared, 0.5, &prepared.default_params()).with_size(4, 3).with_samples(2).with_aov(aov);
            let _ = cpu.render(&frame);
        }
    }
});
