//! Draws a binary STL, or a 3MF in its colours, flat-shaded with its triangle edges, to a PNG:
//! how the book shows an exported mesh (read back from the file, not from sdfc's memory).
//!
//! `cargo run --release -p sdfc-cli --example mesh_preview -- part.stl part.png [WIDTH HEIGHT]`

use image::{Rgb, RgbImage};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: mesh_preview MESH.stl OUT.png [WIDTH HEIGHT]");
        std::process::exit(2);
    }
    let (w, h): (u32, u32) =
        (args.get(3).and_then(|s| s.parse().ok()).unwrap_or(640), args.get(4).and_then(|s| s.parse().ok()).unwrap_or(400));
    let bytes = std::fs::read(&args[1]).expect("the mesh file");
    // The triangles and their colours (sRGB; a light grey without one).
    let (tris, colors): (Vec<[[f64; 3]; 3]>, Vec<[f64; 3]>) = if args[1].ends_with(".3mf") {
        let (_, mesh) = sdfc_3mf::read::build_mesh(&bytes).expect("a 3MF mesh");
        let tris = mesh.triangles.iter().map(|t| t.map(|i| mesh.positions[i as usize])).collect();
        let colors = mesh.colors.iter().map(|c| c.map_or([200.0, 204.0, 210.0], |c| [c[0] as f64, c[1] as f64, c[2] as f64])).collect();
        (tris, colors)
    } else {
        let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
        let tris = (0..n)
            .map(|i| {
                let f = |k: usize| f32::from_le_bytes(bytes[84 + 50 * i + 4 * k..88 + 50 * i + 4 * k].try_into().unwrap()) as f64;
                [[f(3), f(4), f(5)], [f(6), f(7), f(8)], [f(9), f(10), f(11)]]
            })
            .collect();
        (tris, vec![[200.0, 204.0, 210.0]; n])
    };
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for p in tris.iter().flatten() {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let centre: [f64; 3] = std::array::from_fn(|k| (lo[k] + hi[k]) / 2.0);
    let radius = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt() / 2.0;
    // A camera up and to the right, looking at the centre.
    let dir = norm([0.55, 0.5, 0.67]);
    let eye: [f64; 3] = std::array::from_fn(|k| centre[k] + dir[k] * radius * 3.2);
    let fwd = norm(sub(centre, eye));
    let right = norm(cross(fwd, [0.0, 1.0, 0.0]));
    let up = cross(right, fwd);
    let f = 1.0 / (20f64.to_radians()).tan();
    let project = |p: [f64; 3]| {
        let d = sub(p, eye);
        let (x, y, z) = (dot(d, right), dot(d, up), dot(d, fwd));
        [(w as f64 / 2.0) * (1.0 + f * x / z * h as f64 / w as f64), (h as f64 / 2.0) * (1.0 - f * y / z), z]
    };
    let light = norm([-0.4, 0.8, 0.45]);
    let mut img = RgbImage::from_pixel(w, h, Rgb([38, 42, 50]));
    let mut depth = vec![f64::INFINITY; (w * h) as usize];
    for (t, color) in tris.iter().zip(&colors) {
        let n = norm(cross(sub(t[1], t[0]), sub(t[2], t[0])));
        if dot(n, fwd) > 0.0 {
            continue;
        }
        let shade = 0.25 + 0.75 * dot(n, light).max(0.0);
        let s = t.map(project);
        let area = (s[1][0] - s[0][0]) * (s[2][1] - s[0][1]) - (s[2][0] - s[0][0]) * (s[1][1] - s[0][1]);
        if area.abs() < 1e-12 {
            continue;
        }
        let (x0, x1) = (
            s.iter().map(|p| p[0]).fold(f64::MAX, f64::min).max(0.0) as u32,
            s.iter().map(|p| p[0]).fold(f64::MIN, f64::max).min(w as f64 - 1.0) as u32,
        );
        let (y0, y1) = (
            s.iter().map(|p| p[1]).fold(f64::MAX, f64::min).max(0.0) as u32,
            s.iter().map(|p| p[1]).fold(f64::MIN, f64::max).min(h as f64 - 1.0) as u32,
        );
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let b: [f64; 3] = std::array::from_fn(|i| {
                    let (a, c) = (s[(i + 1) % 3], s[(i + 2) % 3]);
                    ((c[0] - a[0]) * (py - a[1]) - (px - a[0]) * (c[1] - a[1])) / area
                });
                if b.iter().any(|&v| v < 0.0) {
                    continue;
                }
                let z = b[0] * s[0][2] + b[1] * s[1][2] + b[2] * s[2][2];
                let i = (y * w + x) as usize;
                if z < depth[i] {
                    depth[i] = z;
                    // Near an edge of the triangle (in pixels), draw the edge.
                    let edge = (0..3)
                        .map(|k| b[k] * area.abs() / ((s[(k + 1) % 3][0] - s[(k + 2) % 3][0]).hypot(s[(k + 1) % 3][1] - s[(k + 2) % 3][1])))
                        .fold(f64::MAX, f64::min);
                    let base = color.map(|c| c * shade);
                    let c = if edge < 0.6 { base.map(|c| c * 0.45) } else { base };
                    img.put_pixel(x, y, Rgb(c.map(|c| c.clamp(0.0, 255.0) as u8)));
                }
            }
        }
    }
    img.save(&args[2]).expect("writing the PNG");
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn norm(a: [f64; 3]) -> [f64; 3] {
    let l = dot(a, a).sqrt();
    a.map(|c| c / l)
}
