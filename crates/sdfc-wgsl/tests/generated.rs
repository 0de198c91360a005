//! Random programs, grammar-aware but often wrong: every one either compiles to WGSL that naga
//! accepts and whose CPU evaluation is never NaN, or gets diagnostics, none of them internal.
//! None panics. Bounded: a fixed number of cases (robustness; the fuzz targets go further).

use proptest::prelude::*;

// The generator is shared with the workspace's differential test.
#[path = "../../../tests/it/support/programs.rs"]
mod programs;
use programs::program;
use sdfc_elaborate::{NoImports, elaborate};
use sdfc_eval::Evaluator;
use sdfc_ir::opt::{OptLevel, optimize};
use sdfc_syntax::FileId;

static COMPILED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// The generator must produce valid programs too, or the test checks only the error paths.
#[test]
fn the_generator_makes_valid_programs() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let valid = (0..300)
        .filter(|_| {
            let src = program().new_tree(&mut runner).unwrap().current();
            elaborate(FileId(0), &src, &mut NoImports).scene.is_some()
        })
        .count();
    assert!(valid >= 30, "only {valid} of 300 generated programs compile");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn generated_programs_compile_or_get_diagnostics(src in program()) {
        let el = elaborate(FileId(0), &src, &mut NoImports);
        let internal: Vec<_> = el.diagnostics.iter().filter(|d| d.code == "internal").map(|d| &d.message).collect();
        prop_assert!(internal.is_empty(), "internal errors {internal:?}:\n{src}");
        match el.scene {
            None => prop_assert!(el.diagnostics.iter().any(|d| d.is_error()), "no scene and no error:\n{src}"),
            Some(scene) => {
                COMPILED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                for level in [OptLevel::O0, OptLevel::O2] {
                    let s = optimize(&scene, level);
                    let wgsl = sdfc_wgsl::emit_compute(&s, &sdfc_ir::SceneInfo::of(&s));
                    if let Err(e) = sdfc_wgsl::validate(&wgsl) {
                        panic!("accepted program gives invalid WGSL:\n{src}\n{e}");
                    }
                    let ev = Evaluator::new(&s);
                    for p in [[0.0, 0.0, 0.0], [0.3, -1.2, 2.5], [10.0, 4.0, -7.0]] {
                        prop_assert!(!ev.distance(p).is_nan(), "NaN distance at {p:?}:\n{src}");
                    }
                }
            }
        }
    }
}
