//! Fuzz target: the whole compile path. Any program either gets diagnostics or compiles, at
//! -O0 and -O2, to WGSL that naga accepts; never a panic.
#![no_main]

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
        let wgsl = sdfc_wgsl::emit_compute(&s);
        if let Err(e) = sdfc_wgsl::validate(&wgsl) {
            panic!("accepted program gives invalid WGSL: {e}");
        }
    }
});
