//! Volumes (book: Volumes) on both back ends: the analytic slab (transmittance within 1% of
//! `exp(-σt · d)`), a purely absorbing volume darkening an emissive wall by that factor, the
//! jitter deterministic from run to run, the medium's transmittance AOV, and the light that a
//! shaft gathers staying inside the hall (no light through solid walls). The CPU-vs-GPU images
//! of the examples (`fog_valley`, `cloud`, `light_shafts`) are in `tests/it/examples.rs`, with the
//! other examples, and two of them have golden images there.

use crate::support::*;

/// Renders `src` (the scene's text) with `args` on `backend`; the PNG's bytes.
fn render(name: &str, src: &str, backend: &str, args: &[&str]) -> Vec<u8> {
    let dir = scratch(&format!("volumes-{name}-{backend}"));
    let scene = dir.join("scene.sdf");
    std::fs::write(&scene, src).unwrap();
    let out = dir.join("out.png");
    let mut all = vec!["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--backend", backend];
    all.extend_from_slice(args);
    let run = sdfc(&all);
    assert_eq!(run.code, 0, "{name} on {backend}: {}", run.stderr);
    std::fs::read(&out).unwrap()
}

/// A slab `thickness` thick along z with extinction `sigma` (half absorption, half scattering),
/// seen head-on through an orthographic camera, so every ray crosses exactly `thickness`.
fn slab(sigma: f64, thickness: f64) -> String {
    format!(
        "camera {{ position: [0, 0, 5], target: [0, 0, 0], orthographic: 2 }}\n\
         render {{ width: 32, height: 18 }}\n\
         volume {{ density: 1, absorption: {a}, scattering: {a}, center: [0, 0, 1], size: [6, 6, {thickness}] }}\n\
         scene {{\n    box([4, 4, 0.2]).translate([0, 0, -2])\n}}\n",
        a = sigma / 2.0
    )
}

#[test]
fn a_slab_lets_through_exp_of_minus_sigma_t_d_on_both_backends() {
    for (sigma, d) in [(0.5, 1.0), (2.0, 0.75), (1.3, 2.5)] {
        let want = (-sigma * d as f64).exp();
        for backend in ["cpu", "gpu"] {
            let png = render(&format!("slab-{sigma}"), &slab(sigma, d), backend, &["--aov", "transmittance"]);
            let (w, h, bits, samples) = read_grey_png(&png);
            assert_eq!((w, h, bits), (32, 18, 16));
            for (i, &s) in samples.iter().enumerate() {
                let got = s as f64 / 65535.0;
                assert!((got - want).abs() <= 0.01 * want, "{backend}, σt = {sigma}, d = {d}: pixel {i} lets through {got}, not {want}");
            }
        }
    }
}

/// A sphere filled with a homogeneous medium (`shape:`, its box from the shape's bounds): each
/// orthographic ray lets through `exp(-σt · chord)`, the chord through the sphere at its offset.
#[test]
fn a_filled_sphere_lets_through_exp_of_minus_sigma_t_chord() {
    let (w, h, ortho, r, sigma) = (48u32, 27u32, 3.0, 1.0, 1.0);
    let src = format!(
        "camera {{ position: [0, 0, 5], target: [0, 0, 0], orthographic: {ortho} }}\nrender {{ width: {w}, height: {h} }}\n\
         volume {{ shape: sphere({r}).translate([0.2, 0, 0]), density: 1, absorption: {a}, scattering: {a}, step: 0.01 }}\n\
         scene {{\n    box([4, 4, 0.2]).translate([0, 0, -2])\n}}\n",
        a = sigma / 2.0
    );
    for backend in ["cpu", "gpu"] {
        let (_, _, _, samples) = read_grey_png(&render("sphere", &src, backend, &["--aov", "transmittance"]));
        for j in 0..h {
            for i in 0..w {
                let x = (2.0 * (i as f64 + 0.5) / w as f64 - 1.0) * (w as f64 / h as f64) * 0.5 * ortho - 0.2;
                let y = (1.0 - 2.0 * (j as f64 + 0.5) / h as f64) * 0.5 * ortho;
                let chord = 2.0 * (r * r - x * x - y * y).max(0.0).sqrt();
                let want = (-sigma * chord).exp();
                let got = samples[(j * w + i) as usize] as f64 / 65535.0;
                // A boundary falls inside one step of 0.01 at each end.
                assert!((got - want).abs() < 0.02 + 1e-3, "{backend}: pixel ({i}, {j}) lets through {got}, not {want}");
            }
        }
    }
}

/// sRGB byte to linear, then the tonemap inverted by bisection.
fn scene_linear(byte: u8) -> f64 {
    let c = byte as f64 / 255.0;
    let lin = if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) };
    let tonemap = |x: f64| (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
    let (mut lo, mut hi) = (0.0, 16.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if tonemap(mid) < lin { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

#[test]
fn an_absorbing_volume_darkens_a_wall_by_its_transmittance() {
    // A wall that only emits (black, no sky, no light reaching it) and a purely absorbing slab.
    let wall = |volume: &str| {
        format!(
            "camera {{ position: [0, 0, 5], target: [0, 0, 0], orthographic: 2 }}\n\
             sky {{ color: [0, 0, 0] }}\nlight {{ direction: [0, 1, 0], intensity: 0, shadow: 0 }}\n\
             render {{ width: 16, height: 9, background: #000000 }}\n\
             material glow {{ color: #000000, roughness: 1, emission: [0.6, 0.6, 0.6] }}\n{volume}\n\
             scene {{\n    box([4, 4, 0.2]).translate([0, 0, -2]).material(glow)\n}}\n"
        )
    };
    let sigma_d: f64 = 0.8 * 1.5;
    for backend in ["cpu", "gpu"] {
        let bare = image::load_from_memory(&render("wall", &wall(""), backend, &[])).unwrap().to_rgb8();
        let fogged = image::load_from_memory(&render(
            "wall-fog",
            &wall("volume { density: 0.8, absorption: 1, scattering: 0, center: [0, 0, 1], size: [6, 6, 1.5] }"),
            backend,
            &[],
        ))
        .unwrap()
        .to_rgb8();
        let (a, b) = (scene_linear(bare.get_pixel(8, 4).0[0]), scene_linear(fogged.get_pixel(8, 4).0[0]));
        assert!((a - 0.6).abs() < 0.02, "{backend}: the bare wall is {a}, not 0.6");
        // 8-bit output: a few percent.
        let ratio = b / a;
        assert!((ratio - (-sigma_d).exp()).abs() < 0.03, "{backend}: darkened by {ratio}, not {}", (-sigma_d).exp());
    }
}

#[test]
fn the_jitter_is_the_same_on_every_run() {
    let scene = std::fs::read_to_string(root().join("examples/cloud.sdf")).unwrap();
    for backend in ["cpu", "gpu"] {
        let a = render("jitter-a", &scene, backend, &["--width", "48", "--height", "27", "--samples", "1"]);
        let b = render("jitter-b", &scene, backend, &["--width", "48", "--height", "27", "--samples", "1"]);
        assert!(a == b, "{backend}: two renders of the cloud differ");
    }
}

/// The hall of `examples/light_shafts.sdf` with black walls, floor and sky, so that what the
/// picture shows is the light the medium scatters: with the windows bricked up (moved far away),
/// no sunlight reaches the medium through the walls and the picture stays black; with them open,
/// the shafts light it.
#[test]
fn no_light_leaks_through_solid_walls_into_the_medium() {
    let hall = std::fs::read_to_string(root().join("examples/light_shafts.sdf")).unwrap();
    let black = hall
        .replace("color: #d9d0c2", "color: #000000")
        .replace("color: #9a7d5c", "color: #000000")
        .replace("sky { zenith: #8a94a4, horizon: #c9ced6, ground: #4a453f }", "sky { color: [0, 0, 0] }");
    let closed = black.replace(".translate([0, 2.1, -4])", ".translate([0, 2.1, -40])");
    assert!(black != hall && closed != black, "the example changed: update this test");
    let args = ["--width", "64", "--height", "36", "--samples", "1"];
    for backend in ["cpu", "gpu"] {
        let img = |src: &str, name: &str| image::load_from_memory(&render(name, src, backend, &args)).unwrap().to_rgb8();
        let brightest = |i: &image::RgbImage| i.pixels().map(|p| *p.0.iter().max().unwrap()).max().unwrap();
        let closed_max = brightest(&img(&closed, "closed"));
        assert!(closed_max <= 2, "{backend}: light inside a closed hall (a pixel at {closed_max})");
        let open = img(&black, "open");
        let lit = open.pixels().filter(|p| p.0.iter().any(|&c| c > 24)).count();
        assert!(lit * 20 > 64 * 36, "{backend}: the shafts light only {lit} pixels");
    }
}
