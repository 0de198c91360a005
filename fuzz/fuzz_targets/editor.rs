//! Fuzz target: what an editor reaches. `sdfc fmt` never panics, and what it accepts it formats
//! idempotently; the language server's analysis and every answer (hover, completion, signature
//! help, definition, references, rename) never panic at any offset of any text.
#![no_main]

use sdfc_lsp::{analysis, documents::Documents, features};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else { return };
    if let Ok(out) = sdfc_syntax::format::format(sdfc_syntax::FileId(0), src) {
        assert_eq!(sdfc_syntax::format::format(sdfc_syntax::FileId(0), &out).ok().as_deref(), Some(out.as_str()), "not idempotent");
    }
    let mut docs = Documents::default();
    let path = std::path::PathBuf::from("/nonexistent-sdfc-fuzz/main.sdf");
    docs.open.insert(path.clone(), src.to_string());
    let a = analysis::analyze(&mut docs, &path);
    let step = (src.len() / 24).max(1);
    for offset in (0..=src.len()).step_by(step) {
        let _ = features::hover(&a, a.main, offset);
        let _ = features::completion(&a, a.main, offset);
        let _ = features::signature(&a, a.main, offset);
        let _ = features::definition(&a, a.main, offset);
        let _ = features::references(&a, a.main, offset, true);
        let _ = features::rename(&a, a.main, offset, "renamed");
    }
    let _ = features::symbols(&a);
});
