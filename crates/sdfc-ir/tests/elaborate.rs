//! Elaboration cases: a source and what must come of it, through one `check` helper.

use sdfc_ir::{Evaluator, NoImports, elaborate};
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
    assert_eq!(errors("scene { cylinder(1, radius: 2) }"), vec!["arguments", "arguments"]);
    assert_eq!(errors("scene { sphere(radius: 1, radius: 2) }"), vec!["arguments"]);
    assert_eq!(value("fn f(a, b = a * 2) = sphere(b)\nscene { f(0.25) }", [0.0; 3]), -0.5);
}

#[test]
fn one_child_blocks_and_empty_unions() {
    assert_eq!(value("scene { union(smooth: 0.5) { sphere(1) } }", [2.0, 0.0, 0.0]), 1.0);
    assert!(value("scene { union { } }", [0.0; 3]).is_infinite());
    assert_eq!(errors("scene { intersection { } }"), vec!["empty"]);
}

#[test]
fn recursion_is_bounded() {
    assert_eq!(errors("fn f(x) = f(x)\nscene { f(1) }"), vec!["limit"]);
    assert_eq!(errors("let a = b\nlet b = a\nscene { sphere(a) }"), vec!["cycle"]);
}
