//! sdfc_mod
fn sdfc_mod(a: f32, b: f32) -> f32 {
    return a - b * floor(a / b);
}
//! sdfc_sphere
fn sdfc_sphere(p: vec3<f32>, r: f32) -> f32 {
    return length(p) - r;
}
//! sdfc_box
fn sdfc_box(p: vec3<f32>, b: vec3<f32>, r: f32) -> f32 {
    let q = abs(p) - b + vec3<f32>(r);
    return length(max(q, vec3<f32>(0.0))) + min(max(q.x, max(q.y, q.z)), 0.0) - r;
}
//! sdfc_box_frame
fn sdfc_box_frame(p0: vec3<f32>, b: vec3<f32>, e: f32) -> f32 {
    let p = abs(p0) - b;
    let q = abs(p + vec3<f32>(e)) - vec3<f32>(e);
    let a = length(max(vec3<f32>(p.x, q.y, q.z), vec3<f32>(0.0))) + min(max(p.x, max(q.y, q.z)), 0.0);
    let c = length(max(vec3<f32>(q.x, p.y, q.z), vec3<f32>(0.0))) + min(max(q.x, max(p.y, q.z)), 0.0);
    let d = length(max(vec3<f32>(q.x, q.y, p.z), vec3<f32>(0.0))) + min(max(q.x, max(q.y, p.z)), 0.0);
    return min(min(a, c), d);
}
//! sdfc_torus
fn sdfc_torus(p: vec3<f32>, major: f32, minor: f32) -> f32 {
    let q = vec2<f32>(length(p.xz) - major, p.y);
    return length(q) - minor;
}
//! sdfc_link
fn sdfc_link(p: vec3<f32>, le: f32, major: f32, minor: f32) -> f32 {
    let q = vec2<f32>(p.x, max(abs(p.y) - le, 0.0));
    return length(vec2<f32>(length(q) - major, p.z)) - minor;
}
//! sdfc_cylinder
fn sdfc_cylinder(p: vec3<f32>, r: f32, h: f32) -> f32 {
    let d = vec2<f32>(length(p.xz) - r, abs(p.y) - h);
    return min(max(d.x, d.y), 0.0) + length(max(d, vec2<f32>(0.0)));
}
//! sdfc_cone
fn sdfc_cone(p: vec3<f32>, h: f32, r1: f32, r2: f32) -> f32 {
    let q = vec2<f32>(length(p.xz), p.y);
    let k1 = vec2<f32>(r2, h);
    let k2 = vec2<f32>(r2 - r1, 2.0 * h);
    let ca = vec2<f32>(q.x - min(q.x, select(r2, r1, q.y < 0.0)), abs(q.y) - h);
    let cb = q - k1 + k2 * clamp(dot(k1 - q, k2) / dot(k2, k2), 0.0, 1.0);
    let s = select(1.0, -1.0, cb.x < 0.0 && ca.y < 0.0);
    return s * sqrt(min(dot(ca, ca), dot(cb, cb)));
}
//! sdfc_capsule
fn sdfc_capsule(p: vec3<f32>, r: f32, h: f32) -> f32 {
    let q = vec3<f32>(p.x, p.y - clamp(p.y, -h, h), p.z);
    return length(q) - r;
}
//! sdfc_plane
fn sdfc_plane(p: vec3<f32>, n: vec3<f32>, offset: f32) -> f32 {
    return dot(p, normalize(n)) - offset;
}
//! sdfc_ellipsoid
fn sdfc_ellipsoid(p: vec3<f32>, r: vec3<f32>) -> f32 {
    // 1-Lipschitz: the gradient of |p / r| is at most 1 / min(r).
    return (length(p / r) - 1.0) * min(r.x, min(r.y, r.z));
}
//! sdfc_octahedron
fn sdfc_octahedron(p0: vec3<f32>, s: f32) -> f32 {
    let p = abs(p0);
    let m = p.x + p.y + p.z - s;
    var q: vec3<f32>;
    if (3.0 * p.x < m) {
        q = p;
    } else if (3.0 * p.y < m) {
        q = p.yzx;
    } else if (3.0 * p.z < m) {
        q = p.zxy;
    } else {
        return m * 0.57735027;
    }
    let k = clamp(0.5 * (q.z - q.y + s), 0.0, s);
    return length(vec3<f32>(q.x, q.y - s + k, q.z - k));
}
//! sdfc_hex_prism
fn sdfc_hex_prism(p0: vec3<f32>, r: f32, h: f32) -> f32 {
    // Hexagon in the xz plane (flat sides facing +-z), axis y.
    let k = vec3<f32>(-0.8660254, 0.5, 0.57735027);
    var p = abs(vec3<f32>(p0.x, p0.z, p0.y));
    p = vec3<f32>(p.xy - 2.0 * min(dot(k.xy, p.xy), 0.0) * k.xy, p.z);
    let dx = length(p.xy - vec2<f32>(clamp(p.x, -k.z * r, k.z * r), r)) * sign(p.y - r);
    let d = vec2<f32>(dx, p.z - h);
    return min(max(d.x, d.y), 0.0) + length(max(d, vec2<f32>(0.0)));
}
//! sdfc_tri_prism
fn sdfc_tri_prism(p: vec3<f32>, r: f32, h: f32) -> f32 {
    return max(abs(p.y) - h, max(abs(p.x) * 0.8660254 + p.z * 0.5, -p.z) - r);
}
//! sdfc_pyramid
fn sdfc_pyramid(p0: vec3<f32>, h: f32) -> f32 {
    // Unit square base centred in y = 0, apex at (0, h, 0).
    if (p0.y < 0.0) {
        let dx = max(abs(p0.x) - 0.5, 0.0);
        let dz = max(abs(p0.z) - 0.5, 0.0);
        return sqrt(dx * dx + p0.y * p0.y + dz * dz);
    }
    let m2 = h * h + 0.25;
    var xz = abs(p0.xz);
    if (xz.y > xz.x) {
        xz = xz.yx;
    }
    xz = xz - vec2<f32>(0.5);
    let q = vec3<f32>(xz.y, h * p0.y - 0.5 * xz.x, h * xz.x + 0.5 * p0.y);
    let s = max(-q.x, 0.0);
    let t = clamp((q.y - 0.5 * xz.y) / (m2 + 0.25), 0.0, 1.0);
    let a = m2 * (q.x + s) * (q.x + s) + q.y * q.y;
    let b = m2 * (q.x + 0.5 * t) * (q.x + 0.5 * t) + (q.y - m2 * t) * (q.y - m2 * t);
    let d2 = select(min(a, b), 0.0, min(q.y, -q.x * m2 - q.y * 0.5) > 0.0);
    let d = sqrt((d2 + q.z * q.z) / m2) * sign(max(q.z, -p0.y));
    return select(d, max(d, -p0.y), d < 0.0);
}
//! sdfc_gyroid
fn sdfc_gyroid(p: vec3<f32>, scale: f32, thickness: f32) -> f32 {
    let q = p * scale;
    let g = sin(q.x) * cos(q.y) + sin(q.y) * cos(q.z) + sin(q.z) * cos(q.x);
    return (abs(g) - thickness) / (scale * 1.7320508);
}
//! sdfc_mandelbulb
fn sdfc_mandelbulb(p: vec3<f32>, power: f32, iterations: i32) -> f32 {
    var z = p;
    var dr = 1.0;
    for (var i = 0; i < iterations; i = i + 1) {
        let r = length(z);
        if (r > 2.0) {
            break;
        }
        if (r < 1e-20) {
            z = p;
            dr = 1.0;
            continue;
        }
        let theta = acos(clamp(z.y / r, -1.0, 1.0));
        let phi = atan2(z.x, z.z);
        dr = power * pow(r, power - 1.0) * dr + 1.0;
        let zr = pow(r, power);
        let st = sin(power * theta);
        z = zr * vec3<f32>(st * sin(power * phi), cos(power * theta), st * cos(power * phi)) + p;
    }
    let r = length(z);
    if (r < 1e-20) {
        return -1.0;
    }
    return 0.5 * log(r) * r / dr;
}
//! sdfc_menger
fn sdfc_menger(p: vec3<f32>, iterations: i32) -> f32 {
    let b = abs(p) - vec3<f32>(1.0);
    var d = length(max(b, vec3<f32>(0.0))) + min(max(b.x, max(b.y, b.z)), 0.0);
    var s = 1.0;
    for (var i = 0; i < iterations; i = i + 1) {
        let x = p * s;
        let a = x - 2.0 * floor(x / 2.0) - vec3<f32>(1.0);
        s = s * 3.0;
        let r = abs(vec3<f32>(1.0) - 3.0 * abs(a));
        let da = max(r.x, r.y);
        let db = max(r.y, r.z);
        let dc = max(r.z, r.x);
        let c = (min(da, min(db, dc)) - 1.0) / s;
        d = max(d, c);
    }
    return d;
}
//! sdfc_sierpinski
fn sdfc_sierpinski(p: vec3<f32>, iterations: i32) -> f32 {
    var z = p;
    for (var i = 0; i < iterations; i = i + 1) {
        if (z.x + z.y < 0.0) {
            z = vec3<f32>(-z.y, -z.x, z.z);
        }
        if (z.x + z.z < 0.0) {
            z = vec3<f32>(-z.z, z.y, -z.x);
        }
        if (z.y + z.z < 0.0) {
            z = vec3<f32>(z.x, -z.z, -z.y);
        }
        z = 2.0 * z - vec3<f32>(1.0);
    }
    let m = max(max(-z.x - z.y - z.z, z.x + z.y - z.z), max(z.x - z.y + z.z, -z.x + z.y + z.z));
    return (m - 1.0) * 0.57735027 * exp2(-f32(iterations));
}
//! sdfc_smooth_union
fn sdfc_smooth_union(a: f32, b: f32, k: f32) -> f32 {
    if (k <= 0.0) {
        return min(a, b);
    }
    let h = clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
    return mix(b, a, h) - k * h * (1.0 - h);
}
//! sdfc_chamfer_union
fn sdfc_chamfer_union(a: f32, b: f32, k: f32) -> f32 {
    return min(min(a, b), (a + b - k) * 0.70710678);
}
//! sdfc_round_union
fn sdfc_round_union(a: f32, b: f32, k: f32) -> f32 {
    return max(k, min(a, b)) - length(max(vec2<f32>(k - a, k - b), vec2<f32>(0.0)));
}
//! sdfc_stairs_union
fn sdfc_stairs_union(a: f32, b: f32, r: f32, n: f32) -> f32 {
    if (r <= 0.0 || n < 1.0) {
        return min(a, b);
    }
    let s = r / n;
    let u = b - r;
    let x = u - a + s;
    let m = x - 2.0 * s * floor(x / (2.0 * s));
    return min(min(a, b), 0.5 * (u + a + abs(m - s)));
}
//! sdfc_cull_prim
// A culled union's child from its record at word r of `sdfc_cull` (compute tracer only): the
// kind (bit 8 set when the record has a rotation), the translation t, four arguments, the 3x3
// map m (row-major) and the material. The primitive is evaluated at m * (p - t). Only the words
// a record needs are read: on lavapipe every read is a gather.
fn sdfc_cull_prim(r: u32, p: vec3<f32>) -> f32 {
    let head = sdfc_cull[r];
    var q = p - vec3<f32>(bitcast<f32>(sdfc_cull[r + 1u]), bitcast<f32>(sdfc_cull[r + 2u]), bitcast<f32>(sdfc_cull[r + 3u]));
    if ((head & 256u) != 0u) {
        let m0 = vec3<f32>(bitcast<f32>(sdfc_cull[r + 8u]), bitcast<f32>(sdfc_cull[r + 9u]), bitcast<f32>(sdfc_cull[r + 10u]));
        let m1 = vec3<f32>(bitcast<f32>(sdfc_cull[r + 11u]), bitcast<f32>(sdfc_cull[r + 12u]), bitcast<f32>(sdfc_cull[r + 13u]));
        let m2 = vec3<f32>(bitcast<f32>(sdfc_cull[r + 14u]), bitcast<f32>(sdfc_cull[r + 15u]), bitcast<f32>(sdfc_cull[r + 16u]));
        q = vec3<f32>(dot(m0, q), dot(m1, q), dot(m2, q));
    }
    let a0 = bitcast<f32>(sdfc_cull[r + 4u]);
    switch head & 255u {
        case 0u: {
            return length(q) - a0;
        }
        case 1u: {
            let b = vec3<f32>(a0, bitcast<f32>(sdfc_cull[r + 5u]), bitcast<f32>(sdfc_cull[r + 6u]));
            return sdfc_box(q, b, bitcast<f32>(sdfc_cull[r + 7u]));
        }
        case 2u: {
            return sdfc_torus(q, a0, bitcast<f32>(sdfc_cull[r + 5u]));
        }
        case 3u: {
            return sdfc_cylinder(q, a0, bitcast<f32>(sdfc_cull[r + 5u]));
        }
        default: {
            return sdfc_capsule(q, a0, bitcast<f32>(sdfc_cull[r + 5u]));
        }
    }
}
