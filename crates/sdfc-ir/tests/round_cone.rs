//! `round_cone`, added after the conformance suite through the primitive registry, held to an
//! independent float64 reference in the suite's style: `exact` points outside (the distance), and
//! `sign` points inside, at least 0.01 from the surface.
//!
//! The reference is not IQ's formula but the definition: the round cone is the union of the
//! balls `B(t)` of centre `(0, -h/2 + t h, 0)` and radius `r1 + t (r2 - r1)`, `t ∈ [0, 1]`, so its
//! distance outside is `min_t |p - c(t)| - r(t)`, a convex function of `t` minimised here by
//! ternary search.

use sdfc_elaborate::{NoImports, elaborate};
use sdfc_eval::Evaluator;
use sdfc_syntax::FileId;

fn reference(p: [f64; 3], r1: f64, h: f64, r2: f64) -> f64 {
    let rho = (p[0] * p[0] + p[2] * p[2]).sqrt();
    let f = |t: f64| (rho * rho + (p[1] + h / 2.0 - t * h).powi(2)).sqrt() - (r1 + t * (r2 - r1));
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let (a, b) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if f(a) < f(b) { hi = b } else { lo = a }
    }
    f(0.0).min(f(1.0)).min(f((lo + hi) / 2.0))
}

#[test]
fn round_cone_matches_its_definition() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rand = |lo: f64, hi: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut exact = 0;
    let mut signs = 0;
    // Cones, a cylinder-like one, one ball holding the other, and a default (pointed) top.
    for (r1, h, r2) in [(0.5, 1.2, 0.2), (0.2, 1.0, 0.45), (0.3, 0.8, 0.3), (0.8, 0.4, 0.2), (0.4, 1.5, 0.0)] {
        let src = format!("scene {{ round_cone({r1}, {h}, top: {r2}).translate([0.1, -0.2, 0.3]) }}");
        let scene = elaborate(FileId(0), &src, &mut NoImports).scene.unwrap();
        let ev = Evaluator::new(&scene);
        for _ in 0..2000 {
            let p = [rand(-1.5, 1.5), rand(-1.5, 1.5), rand(-1.5, 1.5)];
            let want = reference([p[0] - 0.1, p[1] + 0.2, p[2] - 0.3], r1, h, r2);
            let got = ev.distance(p);
            if want > 0.0 {
                assert!((got - want).abs() <= 1e-9, "{src} at {p:?}: {got}, expected {want}");
                exact += 1;
            } else if want < -0.01 {
                // Inside, the deepest single ball underestimates the depth in the hull.
                assert!(got < 0.0 && got <= want + 1e-9, "{src} at {p:?}: {got} is not inside (reference {want})");
                signs += 1;
            }
        }
    }
    assert!(exact > 5000 && signs > 250, "{exact} exact and {signs} sign points");
}
