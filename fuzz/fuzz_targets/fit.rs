//! Fuzz target: derivatives and fitting (`sdfc eval --gradient`, `sdfc fit`). Any scene text,
//! with points, a small mask and a small depth image made from the same bytes: its partials come
//! out one per point, and a few iterations of a fit to each either give values inside the
//! params' ranges or a clear error; never a panic or a hang.
#![no_main]

use sdfc_eval::depth::{Depth, fit_depth};
use sdfc_eval::fit::{FitOptions, Free, fit_points};
use sdfc_eval::gradient::GradientTape;
use sdfc_eval::silhouette::{Mask, fit_silhouette};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    // Big scenes are the compile target's; a fit's cost grows with the scene.
    if text.len() > 2048 {
        return;
    }
    let Some(scene) = sdfc_elaborate::elaborate(sdfc_syntax::FileId(0), text, &mut sdfc_elaborate::NoImports).scene else { return };
    if scene.nodes.len() > 64 {
        return;
    }
    let params = scene.default_params();
    let free: Vec<Free> = scene
        .params
        .iter()
        .enumerate()
        .filter(|(_, p)| p.min < p.max)
        .map(|(i, p)| Free { index: i as u32, min: p.min, max: p.max })
        .collect();
    let indices: Vec<u32> = free.iter().map(|f| f.index).collect();
    let points: Vec<[f64; 3]> = data.chunks_exact(3).take(48).map(|c| [0, 1, 2].map(|k| c[k] as f64 / 64.0 - 2.0)).collect();
    if let Ok(tape) = GradientTape::new(&scene, 0.0, &params, &indices) {
        let g = tape.eval(&points);
        assert_eq!(g.distance.len(), points.len());
        assert_eq!(g.params.len(), indices.len());
    }
    let options = FitOptions { max_iterations: 3, ..FitOptions::default() };
    let inside = |values: &[f64]| free.iter().all(|f| (f.min..=f.max).contains(&values[f.index as usize]));
    if let Ok(report) = fit_points(&scene, 0.0, &params, &free, &points, &options) {
        assert!(inside(&report.params), "a fit left a param's range");
    }
    let mask = Mask { width: 8, height: 6, coverage: (0..48).map(|k| (data.get(k).copied().unwrap_or(0) & 1) as f64).collect() };
    let options = FitOptions { max_iterations: 2, ..FitOptions::default() };
    if let Ok(report) = fit_silhouette(&scene, 0.0, &params, &free, &mask, &options) {
        assert!(inside(&report.params), "a silhouette fit left a param's range");
    }
    let depth = Depth { width: 8, height: 6, distance: (0..48).map(|k| data.get(k).map(|&b| b as f64 / 32.0).filter(|_| k % 3 != 0)).collect() };
    if let Ok(report) = fit_depth(&scene, 0.0, &params, &free, &depth, &options) {
        assert!(inside(&report.params), "a depth fit left a param's range");
    }
});
