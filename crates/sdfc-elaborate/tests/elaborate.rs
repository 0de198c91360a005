//! Elaboration cases: a source and what must come of it, through one `check` helper.

use sdfc_elaborate::{NoImports, elaborate};
use sdfc_eval::Evaluator;
use sdfc_syntax::FileId;

/// Elaborates `src`; returns the error codes, and the distance at `at` when it compiled.
fn check(src: &str, at: [f64; 3]) -> (Vec<&'static str>, Option<f64>) {
    let el = elaborate(FileId(0), src, &mut NoImports);
    let codes = el.diagnostics.iter().filter(|d| d.is_error()).map(|d| d.code).collect();
    (codes, el.scene.as_ref().map(|s| Evaluator::new(s).distance(at)))
}

fn value(src: &str, at: [f64; 3]) -> f64 {
    let (codes, d) = check(src, at);
    assert!(codes.is_empty(), "{src}: {codes:?}");
    d.unwrap()
}

fn errors(src: &str) -> Vec<&'static str> {
    let (codes, d) = check(src, [0.0; 3]);
    assert!(d.is_none(), "{src} compiled");
    codes
}

#[test]
fn unroll_limit_is_exact() {
    assert!(check("scene { for i in 0..100 { for j in 0..1000 { sphere(0.1) } } }", [0.0; 3]).0.is_empty());
    assert_eq!(errors("scene { for i in 0..100 { for j in 0..1001 { sphere(0.1) } } }"), vec!["limit"]);
    assert_eq!(errors("scene { for i in 0..1e9 { sphere(0.1) } }"), vec!["limit"]);
}

#[test]
fn folding_is_f64_and_modulo_is_floored() {
    assert_eq!(value("scene { sphere(floor(3 / 0.3) / 10) }", [0.0; 3]), -1.0);
    assert_eq!(value("scene { sphere(-7 % 3) }", [0.0; 3]), -2.0);
    assert_eq!(errors("let r = 1 / 0\nscene { sphere(r) }"), vec!["const-eval"]);
    assert_eq!(errors("scene { sphere(sqrt(-1)) }"), vec!["const-eval"]);
}

#[test]
fn later_lets_shadow_and_top_level_order_is_free() {
    assert_eq!(value("scene { let r = 1\n let r = 2\n sphere(r) }", [0.0; 3]), -2.0);
    assert_eq!(value("scene { sphere(r) }\nlet r = 0.5", [0.0; 3]), -0.5);
    assert_eq!(errors("let r = 1\nlet r = 2\nscene { sphere(r) }"), vec!["duplicate"]);
}

#[test]
fn runtime_values_where_constants_are_needed() {
    assert_eq!(errors("param n = 3 in 1..5\nscene { for i in 0..n { sphere(1) } }"), vec!["not-constant"]);
    assert_eq!(errors("scene { sphere(1).repeat_polar(2 + time) }"), vec!["not-constant"]);
    // Shape sizes may vary at run time; eval uses time = 0 and param defaults.
    assert_eq!(value("param r = 0.5 in 0..1\nscene { sphere(r + time) }", [0.0; 3]), -0.5);
}

#[test]
fn argument_binding() {
    assert_eq!(value("scene { cylinder(height: 2, radius: 1) }", [0.0, 0.0, 0.0]), -1.0);
    // `radius` given twice; the missing `height` is the same mistake, not a second one.
    assert_eq!(errors("scene { cylinder(1, radius: 2) }"), vec!["arguments"]);
    assert_eq!(errors("scene { sphere(radius: 1, radius: 2) }"), vec!["arguments"]);
    assert_eq!(value("fn f(a, b = a * 2) = sphere(b)\nscene { f(0.25) }", [0.0; 3]), -0.5);
}

/// One binder for built-ins and user functions: the same mistakes get the same single error.
#[test]
fn user_functions_bind_like_built_ins() {
    // A positional argument after a named one (it silently bound `a = 2` before).
    assert_eq!(errors("fn f(a = 0, b = 0) = sphere(a + b + 1)\nscene { f(b: 1, 2) }"), vec!["arguments"]);
    assert_eq!(errors("scene { cylinder(radius: 1, 2) }"), vec!["arguments"]);
    // Unknown and misplaced arguments come without a spurious "missing argument".
    assert_eq!(errors("fn f(a) = sphere(a)\nscene { f(b: 1) }"), vec!["arguments"]);
    assert_eq!(errors("scene { sphere(size: 1) }"), vec!["arguments"]);
    // A parameter declared twice.
    assert_eq!(errors("fn f(a, a) = sphere(a)\nscene { f(1, 2) }"), vec!["duplicate"]);
    // A block with a choice of blends takes no positional argument.
    assert_eq!(errors("scene { union(0.3) { sphere(1) box(1) } }"), vec!["arguments"]);
    assert_eq!(value("scene { field(2) { length(p) - 1 } }", [0.0; 3]), -1.0);
}

/// Every formula is total: constants outside a parameter's domain are errors; run-time values
/// are taken into the domain, the same way on every backend.
#[test]
fn negative_sizes_are_errors_or_clamped() {
    for src in ["scene { capsule(0.3, -0.1) }", "scene { octahedron(-1) }", "scene { hex_prism(-0.3, 1) }", "scene { box([1, -1, 1]) }"] {
        assert_eq!(errors(src), vec!["range"], "{src}");
    }
    // A param set below the range's lower end at run time: the height is taken as 0, a ball.
    let src = "param h = 0.5 in -1..2\nscene { capsule(0.3, h) }";
    let scene = sdfc_elaborate::elaborate(FileId(0), src, &mut NoImports).scene.unwrap();
    let ev = Evaluator::with_inputs(&scene, 0.0, vec![-0.1]);
    assert!((ev.distance([1.0, 0.0, 0.0]) - 0.7).abs() < 1e-12);
    assert!((ev.distance([0.0, 1.0, 0.0]) - 0.7).abs() < 1e-12);
}

/// The contract: an axis whose spacing is ≤ 0 is not repeated, whether the spacing is a
/// constant or a run-time value (it gave NaN at `time` 0, and repeated a negative spacing).
#[test]
fn run_time_repeat_spacing_below_zero_does_not_repeat() {
    let src =
        "param s = 2 in -1..3\nscene { sphere(0.3).repeat([time, 0, 0]) sphere(0.3).translate([0, 5, 0]).repeat([s, 0, 0], count: 3) }";
    let scene = sdfc_elaborate::elaborate(FileId(0), src, &mut NoImports).scene.unwrap();
    let at = |time: f64, s: f64, p: [f64; 3]| Evaluator::with_inputs(&scene, time, vec![s]).distance(p);
    assert!((at(0.0, 2.0, [0.0, 0.0, 0.0]) + 0.3).abs() < 1e-12);
    // No copy at x = 2 without repetition.
    assert!((at(0.0, -0.5, [0.5, 5.0, 0.0]) - 0.2).abs() < 1e-12);
    assert!((at(0.0, -0.5, [2.0, 0.0, 0.0]) - 1.7).abs() < 1e-12);
    assert!(at(0.0, -0.5, [0.7, 5.0, 0.0]).is_finite());
}

/// Folding keeps IEEE signs: `-0` is not `+0`, so `atan2(-0, -1)` is -π, as at run time.
#[test]
fn folding_keeps_the_sign_of_negative_zero() {
    let v = value("scene { sphere(atan2(-0, -1) + 4) }", [0.0; 3]);
    assert!((v - (std::f64::consts::PI - 4.0)).abs() < 1e-12, "{v}");
}

#[test]
fn one_child_blocks_and_empty_unions() {
    assert_eq!(value("scene { union(smooth: 0.5) { sphere(1) } }", [2.0, 0.0, 0.0]), 1.0);
    assert!(value("scene { union { } }", [0.0; 3]).is_infinite());
    assert_eq!(errors("scene { intersection { } }"), vec!["empty"]);
}

#[test]
fn recursion_is_bounded() {
    assert_eq!(errors("fn f(x) = f(x)\nscene { f(1) }"), vec!["recursion"]);
    let chain: String = (0..300).map(|i| format!("fn f{i}() = f{}()\n", i + 1)).collect();
    assert_eq!(errors(&(chain + "fn f300() = sphere(1)\nscene { f0() }")), vec!["limit"]);
    assert_eq!(errors("let a = b\nlet b = a\nscene { sphere(a) }"), vec!["cycle"]);
}
