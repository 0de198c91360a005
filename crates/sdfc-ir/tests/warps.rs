//! The claims each warp's definition makes, checked on its example from the registry and on a
//! few harder cases: every point inside the shape lies in the bounds, within the bounds the
//! distance changes no faster than the Lipschitz bound says, and outside a value box the
//! distance is at least the distance to the box.

use sdfc_elaborate::{NoImports, elaborate};
use sdfc_eval::Evaluator;
use sdfc_ir::{SceneInfo, warp};
use sdfc_syntax::FileId;

/// Checks the analysis of `shape` against its distance at points of `[-6, 6]³` and at pairs of
/// nearby points; returns the failures.
fn check(shape: &str) -> Vec<String> {
    let src = format!("param w = 0.5 in 0..1\nscene {{ {shape} }}");
    let el = elaborate(FileId(0), &src, &mut NoImports);
    let Some(scene) = el.scene else { return vec![format!("{shape}: does not compile: {:?}", el.diagnostics)] };
    let info = SceneInfo::of(&scene);
    let root = scene.root.0 as usize;
    let (bounds, l, value_box) = (info.bounds[root], info.lipschitz[root], info.value_boxes[root]);
    let ev = Evaluator::new(&scene);
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut unit = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut failures = vec![];
    for _ in 0..100_000 {
        let p = [unit() * 12.0 - 6.0, unit() * 12.0 - 6.0, unit() * 12.0 - 6.0];
        let d = ev.distance(p);
        if d <= 0.0 && (0..3).any(|i| p[i] < bounds.min[i] - 1e-9 || p[i] > bounds.max[i] + 1e-9) {
            failures.push(format!("{shape}: {p:?} is inside ({d}) but outside the bounds {bounds:?}"));
        }
        if let Some(b) = value_box {
            let box_distance = b.distance_squared(p).sqrt();
            if box_distance > 0.0 && d < box_distance - 1e-9 {
                failures.push(format!("{shape}: {d} at {p:?}, below the distance {box_distance} to the value box {b:?}"));
            }
        }
        // The tracer marches only inside the bounds (it jumps to them first), where the
        // Lipschitz bound must hold: a point of them (of `[-6, 6]³` where they are infinite).
        let lo = bounds.min.map(|x| x.max(-6.0));
        let hi = bounds.max.map(|x| x.min(6.0));
        let p: [f64; 3] = std::array::from_fn(|i| lo[i] + unit() * (hi[i] - lo[i]));
        let d = ev.distance(p);
        let step = 0.02;
        let q = [p[0] + (unit() - 0.5) * step, p[1] + (unit() - 0.5) * step, p[2] + (unit() - 0.5) * step];
        let apart = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        let change = (d - ev.distance(q)).abs();
        if change > l * apart * (1.0 + 1e-9) + 1e-12 {
            failures.push(format!("{shape}: changes by {change} over {apart} at {p:?}, above the Lipschitz bound {l}"));
        }
        if failures.len() > 5 {
            break;
        }
    }
    failures
}

#[test]
fn every_warp_keeps_the_claims_of_its_definition() {
    let mut shapes: Vec<String> = warp::ALL.iter().map(|w| w.example.to_string()).collect();
    shapes.extend(
        [
            "sphere(0.5).translate([0.8, 0.3, 0]).shear(3)",
            "box([0.4, 1.2, 0.3]).shear(-2).twist(20)",
            "box([0.5, 0.5, 0.3]).shear(-1.5 * w).mirror([1, 0, 0])",
            "torus(0.6, 0.2).twist(90).bend(20)",
            // A face whose normal has equal parts along the axis and the turn: the worst case.
            "box([1.6, 0.4, 0.4]).rotate([45, 0, 0]).twist(90)",
            "box([0.3, 0.2, 0.1]).translate([0.9, 0, 0]).repeat_polar(7).elongate([0.5, 0, 0.2])",
            "sphere(0.3).repeat([1, 0, 1.5], count: [4, 0, 0]).translate([0.2, 0, 0])",
        ]
        .map(String::from),
    );
    let failures: Vec<String> = shapes.iter().flat_map(|s| check(s)).collect();
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// `.shear(k)`'s Lipschitz factor is the largest singular value of its matrix: the fastest a
/// sheared plane's distance changes, over every direction of its normal, and no slower.
#[test]
fn the_shear_factor_is_the_fastest_change_of_a_sheared_plane() {
    for k in [0.5f64, -1.0, 3.0] {
        let sigma = (k.abs() + (k * k + 4.0).sqrt()) / 2.0;
        let mut fastest = 0.0f64;
        for step in 0..3600 {
            let a = (step as f64 / 10.0).to_radians();
            let src = format!("scene {{ plane([{}, {}, 0], 0).shear({k}) }}", a.cos(), a.sin());
            let scene = elaborate(FileId(0), &src, &mut NoImports).scene.unwrap();
            let l = SceneInfo::of(&scene).lipschitz[scene.root.0 as usize];
            assert!((l - sigma).abs() < 1e-12, "k {k}: factor {l}, want {sigma}");
            // The distance is linear: its gradient from two differences.
            let ev = Evaluator::new(&scene);
            let d0 = ev.distance([0.0; 3]);
            let g = [ev.distance([1.0, 0.0, 0.0]) - d0, ev.distance([0.0, 1.0, 0.0]) - d0];
            fastest = fastest.max(g[0].hypot(g[1]));
        }
        assert!(fastest <= sigma + 1e-12 && fastest > sigma - 1e-4, "k {k}: fastest change {fastest}, factor {sigma}");
    }
}
