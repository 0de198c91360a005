//! The gradient tape against central differences of the tree evaluator, on a sphere whose
//! partials are known in closed form and on generated programs (the robustness test's
//! generator: every kind of shape, transforms, blends, loops, `time` and a param), at points
//! and param values where the distance is smooth.

#[path = "../../../tests/it/support/programs.rs"]
mod programs;

use proptest::strategy::{Strategy, ValueTree};
use sdfc_elaborate::{NoImports, elaborate};
use sdfc_eval::Evaluator;
use sdfc_eval::gradient::GradientTape;
use sdfc_syntax::FileId;

fn scene(src: &str) -> Option<sdfc_ir::Scene> {
    elaborate(FileId(0), src, &mut NoImports).scene
}

/// A sphere of radius `r` at `(cx, 0, 0)`: the partials are the unit direction from the centre,
/// −1 in the radius, and minus the direction's x in the centre.
#[test]
fn a_spheres_partials() {
    let s = scene("param r = 0.5 in 0.1..2\nparam cx = 0.25 in -1..1\nscene { sphere(r).translate([cx, 0, 0]) }\n").unwrap();
    let tape = GradientTape::new(&s, 0.0, &[0.5, 0.25], &[0, 1]).unwrap();
    let g = tape.eval(&[[1.25, 0.0, 0.0], [0.25, 2.0, 0.0]]);
    assert_eq!(g.distance, vec![0.5, 1.5]);
    assert_eq!(g.point[0], vec![1.0, 0.0]);
    assert_eq!(g.point[1], vec![0.0, 1.0]);
    assert_eq!(g.params, vec![vec![-1.0, -1.0], vec![-1.0, 0.0]]);
}

/// The central difference of `f` at 0, where its one-sided differences agree (the function is
/// smooth there at this scale).
pub fn smooth_derivative(f: impl Fn(f64) -> f64) -> Option<f64> {
    let h = 1e-6;
    let (lo, mid, hi) = (f(-h), f(0.0), f(h));
    let (back, fwd) = ((mid - lo) / h, (hi - mid) / h);
    let tol = 1e-5 * (1.0 + back.abs().max(fwd.abs()));
    (mid.is_finite() && (back - fwd).abs() < tol).then_some((hi - lo) / (2.0 * h))
}

#[test]
fn partials_are_central_differences_on_generated_programs() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut rand = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
    };
    let (mut programs, mut checked) = (0, 0);
    for _ in 0..400 {
        let body = programs::shape().new_tree(&mut runner).unwrap().current();
        let src = format!("param w = 0.5 in 0..1\nscene {{ {body} }}");
        let Some(s) = scene(&src) else { continue };
        let (time, w) = (1.3, 0.6 + rand() * 0.1);
        // A free param that sets a loop's count has no derivative: such programs are skipped.
        let Ok(tape) = GradientTape::new(&s, time, &[w], &[0]) else { continue };
        programs += 1;
        let pts: Vec<[f64; 3]> = (0..24).map(|_| [rand(), rand(), rand()]).collect();
        let g = tape.eval(&pts);
        for (k, &p) in pts.iter().enumerate() {
            let tree = |q: [f64; 3], w: f64| Evaluator::with_inputs(&s, time, vec![w]).distance(q);
            let close = |got: f64, want: f64| (got - want).abs() <= 1e-4 * (1.0 + want.abs());
            for a in 0..3 {
                let Some(want) = smooth_derivative(|h| {
                    let mut q = p;
                    q[a] += h;
                    tree(q, w)
                }) else {
                    continue;
                };
                assert!(close(g.point[a][k], want), "∂d/∂p{a} at {p:?}: {} against {want}\n{src}", g.point[a][k]);
                checked += 1;
            }
            if let Some(want) = smooth_derivative(|h| tree(p, w + h)) {
                assert!(close(g.params[0][k], want), "∂d/∂w at {p:?}: {} against {want}\n{src}", g.params[0][k]);
            }
        }
    }
    assert!(programs > 200 && checked > 10_000, "{programs} programs, {checked} partials checked");
}
