//! The noise functions, defined once: `noise(p)` (gradient noise), `worley(p)` (cellular), and
//! the integer hash they share, in f64 for the CPU evaluators and as WGSL for the shaders, with
//! the same integer arithmetic, so that the two agree to float precision. `fbm` is a sum of
//! `noise` octaves, built by the elaborator. The book's reference gives these formulas.

/// The hash of an integer cell: wrapping 32-bit products and xor-shifts.
pub fn hash3(x: i32, y: i32, z: i32) -> u32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343) ^ (y as u32).wrapping_mul(0xd816_3841) ^ (z as u32).wrapping_mul(0xcb1a_b31f);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    h
}

/// The twelve gradients (the edges' midpoints of a cube), picked by `hash % 12`.
pub const GRADIENTS: [[f64; 3]; 12] = [
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [1.0, -1.0, 0.0],
    [-1.0, -1.0, 0.0],
    [1.0, 0.0, 1.0],
    [-1.0, 0.0, 1.0],
    [1.0, 0.0, -1.0],
    [-1.0, 0.0, -1.0],
    [0.0, 1.0, 1.0],
    [0.0, -1.0, 1.0],
    [0.0, 1.0, -1.0],
    [0.0, -1.0, -1.0],
];

/// A bound of `|noise(p)|`: each corner's term is at most `|g| · |f − c| ≤ √2 · √3`, and the
/// weights sum to 1.
pub const NOISE_BOUND: f64 = 2.449_489_742_783_178;
/// A bound of `worley(p)`: the cell's own point is at most the cell's diagonal away.
pub const WORLEY_BOUND: f64 = 1.732_050_807_568_877_2;

fn cell(x: f64) -> i32 {
    x.floor() as i32
}

/// Gradient noise: with `i = floor(p)`, `f = p − i` and the quintic fade
/// `u = f³ (f (6f − 15) + 10)`, the trilinear blend by `u` of `dot(g(i + c), f − c)` over the
/// cube's corners `c ∈ {0, 1}³`, `g` the gradient `GRADIENTS[hash3(i + c) % 12]`.
pub fn noise(p: [f64; 3]) -> f64 {
    let i = p.map(cell);
    let f: [f64; 3] = std::array::from_fn(|k| p[k] - i[k] as f64);
    let u = f.map(|t| t * t * t * (t * (t * 6.0 - 15.0) + 10.0));
    let corner = |cx: i32, cy: i32, cz: i32| {
        let g = GRADIENTS[(hash3(i[0].wrapping_add(cx), i[1].wrapping_add(cy), i[2].wrapping_add(cz)) % 12) as usize];
        g[0] * (f[0] - cx as f64) + g[1] * (f[1] - cy as f64) + g[2] * (f[2] - cz as f64)
    };
    let mix = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let x00 = mix(corner(0, 0, 0), corner(1, 0, 0), u[0]);
    let x10 = mix(corner(0, 1, 0), corner(1, 1, 0), u[0]);
    let x01 = mix(corner(0, 0, 1), corner(1, 0, 1), u[0]);
    let x11 = mix(corner(0, 1, 1), corner(1, 1, 1), u[0]);
    mix(mix(x00, x10, u[1]), mix(x01, x11, u[1]), u[2])
}

/// Cellular noise: the distance from `p` to the nearest feature point, one per integer cell
/// `c`, at `c + (h & 0xffff, h >> 16, (h · 0x9e3779b9) >> 16) / 65536` with `h = hash3(c)`,
/// searched over the 27 cells around `floor(p)`.
pub fn worley(p: [f64; 3]) -> f64 {
    let i = p.map(cell);
    let f: [f64; 3] = std::array::from_fn(|k| p[k] - i[k] as f64);
    let mut best = f64::INFINITY;
    for dz in -1..=1 {
        for dy in -1..=1 {
            for dx in -1..=1 {
                let h = hash3(i[0].wrapping_add(dx), i[1].wrapping_add(dy), i[2].wrapping_add(dz));
                let o = [(h & 0xffff) as f64 / 65536.0, (h >> 16) as f64 / 65536.0, (h.wrapping_mul(0x9e37_79b9) >> 16) as f64 / 65536.0];
                let d = [dx as f64 + o[0] - f[0], dy as f64 + o[1] - f[1], dz as f64 + o[2] - f[2]];
                best = best.min(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            }
        }
    }
    best.sqrt()
}

/// `hash3` in WGSL: a helper of the noise functions and of the library's shadow jitter.
pub const HASH_WGSL: &str = "// The integer hash of a cell (`sdfc_ir::noise::hash3`, bit for bit).
fn sdfc_hash3(c: vec3<i32>) -> u32 {
    let u = bitcast<vec3<u32>>(c);
    var h = (u.x * 0x8da6b343u) ^ (u.y * 0xd8163841u) ^ (u.z * 0xcb1ab31fu);
    h = h ^ (h >> 16u);
    h = h * 0x7feb352du;
    h = h ^ (h >> 15u);
    h = h * 0x846ca68bu;
    h = h ^ (h >> 16u);
    return h;
}
";

/// The noise functions in WGSL (helpers of the emitted shader; they call `sdfc_hash3`).
pub const NOISE_WGSL: &str = "fn sdfc_gradient(h: u32) -> vec3<f32> {
    switch (h % 12u) {
        case 0u: { return vec3<f32>(1.0, 1.0, 0.0); }
        case 1u: { return vec3<f32>(-1.0, 1.0, 0.0); }
        case 2u: { return vec3<f32>(1.0, -1.0, 0.0); }
        case 3u: { return vec3<f32>(-1.0, -1.0, 0.0); }
        case 4u: { return vec3<f32>(1.0, 0.0, 1.0); }
        case 5u: { return vec3<f32>(-1.0, 0.0, 1.0); }
        case 6u: { return vec3<f32>(1.0, 0.0, -1.0); }
        case 7u: { return vec3<f32>(-1.0, 0.0, -1.0); }
        case 8u: { return vec3<f32>(0.0, 1.0, 1.0); }
        case 9u: { return vec3<f32>(0.0, -1.0, 1.0); }
        case 10u: { return vec3<f32>(0.0, 1.0, -1.0); }
        default: { return vec3<f32>(0.0, -1.0, -1.0); }
    }
}

fn sdfc_noise_corner(i: vec3<i32>, f: vec3<f32>, c: vec3<i32>) -> f32 {
    return dot(sdfc_gradient(sdfc_hash3(i + c)), f - vec3<f32>(c));
}

fn sdfc_noise(p: vec3<f32>) -> f32 {
    let fl = floor(p);
    let i = vec3<i32>(fl);
    let f = p - fl;
    let u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let x00 = mix(sdfc_noise_corner(i, f, vec3<i32>(0, 0, 0)), sdfc_noise_corner(i, f, vec3<i32>(1, 0, 0)), u.x);
    let x10 = mix(sdfc_noise_corner(i, f, vec3<i32>(0, 1, 0)), sdfc_noise_corner(i, f, vec3<i32>(1, 1, 0)), u.x);
    let x01 = mix(sdfc_noise_corner(i, f, vec3<i32>(0, 0, 1)), sdfc_noise_corner(i, f, vec3<i32>(1, 0, 1)), u.x);
    let x11 = mix(sdfc_noise_corner(i, f, vec3<i32>(0, 1, 1)), sdfc_noise_corner(i, f, vec3<i32>(1, 1, 1)), u.x);
    return mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z);
}

fn sdfc_worley(p: vec3<f32>) -> f32 {
    let fl = floor(p);
    let i = vec3<i32>(fl);
    let f = p - fl;
    var best = 3.4e38;
    for (var k = 0; k < 27; k = k + 1) {
        let d = vec3<i32>(k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1);
        let h = sdfc_hash3(i + d);
        let o = vec3<f32>(f32(h & 0xffffu), f32(h >> 16u), f32((h * 0x9e3779b9u) >> 16u)) / 65536.0;
        let r = vec3<f32>(d) + o - f;
        best = min(best, dot(r, r));
    }
    return sqrt(best);
}
";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_continuous_bounded_and_zero_at_lattice_points() {
        for k in 0..2000 {
            let t = k as f64 * 0.0137;
            let p = [t.sin() * 7.3, t * 0.61 - 3.0, (t * 1.7).cos() * 5.1];
            let (n, w) = (noise(p), worley(p));
            assert!(n.abs() <= NOISE_BOUND && (0.0..=WORLEY_BOUND).contains(&w), "{p:?}: {n}, {w}");
            // Across a cell boundary the value does not jump.
            let e = 1e-9;
            let q = [p[0].round() - e, p[1], p[2]];
            let r = [p[0].round() + e, p[1], p[2]];
            assert!((noise(q) - noise(r)).abs() < 1e-6 && (worley(q) - worley(r)).abs() < 1e-6, "{q:?}");
        }
        assert_eq!(noise([3.0, -2.0, 5.0]), 0.0, "gradient noise is 0 on the lattice");
        let spread = (0..500)
            .map(|k| noise([k as f64 * 0.37, 0.5, 0.25]))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        assert!(spread.0 < -0.3 && spread.1 > 0.3, "noise varies: {spread:?}");
    }
}
