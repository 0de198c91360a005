//! Every conformance scene without imports compiles to WGSL that naga accepts.

use sdfc_ir::{NoImports, elaborate};
use sdfc_syntax::FileId;

#[test]
fn conformance_scenes_pass_naga() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/conformance");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "sdf") || path.to_string_lossy().contains("11_import") {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        let scene = elaborate(FileId(0), &src, &mut NoImports).scene.unwrap_or_else(|| panic!("{path:?} does not compile"));
        if let Err(e) = sdfc_wgsl::compile_compute(&scene) {
            panic!("{path:?}: {e:?}");
        }
        n += 1;
    }
    assert_eq!(n, 14);
}
