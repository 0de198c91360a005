// ---- sphere tracer (compute flavour) ----------------------------------------------------------
// Frame uniforms: everything that changes between dispatches of one compiled scene.
struct SdfcFrame {
    width: u32,
    height: u32,
    tile_x: u32,
    tile_y: u32,
    time: f32,
    aov: u32,
    samples: u32,
    tile_width: u32,
    params: array<vec4<f32>, SDFC_PARAM_VEC4S>,
}

@group(0) @binding(0) var<uniform> sdfc_frame: SdfcFrame;
@group(0) @binding(1) var<storage, read_write> sdfc_pixels: array<u32>;

const SDFC_AOV_COLOR: u32 = 0u;
const SDFC_AOV_MASK: u32 = 1u;
const SDFC_AOV_DEPTH: u32 = 2u;
const SDFC_AOV_NORMAL: u32 = 3u;
const SDFC_AOV_STEPS: u32 = 4u;
const SDFC_AOV_MATERIAL: u32 = 5u;

struct SdfcMarch {
    t: f32,
    steps: u32,
    hit: bool,
}

// The ray is clipped to the scene's bounds, then marched with steps divided by the scene's
// Lipschitz bound; a hit is an absolute distance below the render block's epsilon.
fn sdfc_march(ro: vec3<f32>, rd: vec3<f32>, inp: SdfcInputs) -> SdfcMarch {
    var t0 = 0.0;
    var t1 = SDFC_MAX_DISTANCE;
    if (SDFC_HAS_BOUNDS) {
        let inv = 1.0 / rd;
        let a = (SDFC_BOUNDS_MIN - vec3<f32>(SDFC_EPSILON) - ro) * inv;
        let b = (SDFC_BOUNDS_MAX + vec3<f32>(SDFC_EPSILON) - ro) * inv;
        let lo = min(a, b);
        let hi = max(a, b);
        t0 = max(max(max(lo.x, lo.y), lo.z), 0.0);
        t1 = min(min(min(hi.x, hi.y), hi.z), SDFC_MAX_DISTANCE);
        if (t0 > t1) {
            return SdfcMarch(SDFC_MAX_DISTANCE, 0u, false);
        }
    }
    var t = t0;
    for (var i = 0u; i < SDFC_MAX_STEPS; i = i + 1u) {
        let d = sdfc_distance(ro + rd * t, inp);
        if (d < SDFC_EPSILON) {
            return SdfcMarch(t, i + 1u, true);
        }
        t = t + d / SDFC_LIPSCHITZ;
        if (t > t1) {
            return SdfcMarch(SDFC_MAX_DISTANCE, i + 1u, false);
        }
    }
    return SdfcMarch(SDFC_MAX_DISTANCE, SDFC_MAX_STEPS, false);
}

// Normal from four evaluations on a tetrahedron.
fn sdfc_normal(p: vec3<f32>, inp: SdfcInputs) -> vec3<f32> {
    let h = SDFC_NORMAL_STEP;
    let k0 = vec3<f32>(1.0, -1.0, -1.0);
    let k1 = vec3<f32>(-1.0, -1.0, 1.0);
    let k2 = vec3<f32>(-1.0, 1.0, -1.0);
    let k3 = vec3<f32>(1.0, 1.0, 1.0);
    let n = k0 * sdfc_distance(p + k0 * h, inp) + k1 * sdfc_distance(p + k1 * h, inp)
        + k2 * sdfc_distance(p + k2 * h, inp) + k3 * sdfc_distance(p + k3 * h, inp);
    let l = length(n);
    if (l < 1e-20) {
        return vec3<f32>(0.0, 1.0, 0.0);
    }
    return n / l;
}

// Soft shadow with sharpness k (IQ's improved penumbra estimate).
fn sdfc_shadow(ro: vec3<f32>, rd: vec3<f32>, tmax: f32, k: f32, inp: SdfcInputs) -> f32 {
    var res = 1.0;
    var t = 0.01;
    var ph = 1e10;
    for (var i = 0; i < 128; i = i + 1) {
        let h = sdfc_distance(ro + rd * t, inp) / SDFC_LIPSCHITZ;
        if (h < SDFC_EPSILON * 0.5) {
            return 0.0;
        }
        let y = h * h / (2.0 * ph);
        let d = sqrt(max(h * h - y * y, 0.0));
        res = min(res, k * d / max(t - y, 1e-6));
        ph = h;
        t = t + clamp(h, 0.005, 0.5);
        if (res < 0.001 || t > tmax) {
            break;
        }
    }
    let r = clamp(res, 0.0, 1.0);
    return r * r * (3.0 - 2.0 * r);
}

fn sdfc_ambient_occlusion(p: vec3<f32>, n: vec3<f32>, inp: SdfcInputs) -> f32 {
    var occ = 0.0;
    var sca = 1.0;
    for (var i = 0; i < 5; i = i + 1) {
        let h = 0.01 + 0.12 * f32(i) / 4.0;
        let d = sdfc_distance(p + n * h, inp) / SDFC_LIPSCHITZ;
        occ = occ + (h - d) * sca;
        sca = sca * 0.95;
    }
    return clamp(1.0 - 3.0 * occ, 0.0, 1.0);
}

// Diffuse plus a specular lobe (normalized Blinn-Phong with Schlick's Fresnel) that follows
// roughness and metallic.
fn sdfc_brdf(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, m: SdfcMaterial) -> vec3<f32> {
    let ndl = max(dot(n, l), 0.0);
    let hv = normalize(l + v);
    let ndh = max(dot(n, hv), 0.0);
    let r = clamp(m.roughness, 0.03, 1.0);
    let shininess = 2.0 / (r * r * r * r) - 2.0;
    let f0 = mix(vec3<f32>(0.04), m.color, m.metallic);
    let fresnel = f0 + (vec3<f32>(1.0) - f0) * pow(1.0 - max(dot(hv, v), 0.0), 5.0);
    let spec = fresnel * ((shininess + 8.0) / 25.132741) * pow(ndh, shininess);
    let diffuse = m.color * (1.0 - m.metallic) * (vec3<f32>(1.0) - fresnel);
    return (diffuse + spec * 3.14159265) * ndl;
}

// ACES filmic curve (Narkowicz's fit), so that bright lights roll off instead of clipping.
fn sdfc_tonemap(c: vec3<f32>) -> vec3<f32> {
    let x = max(c, vec3<f32>(0.0));
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn sdfc_linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - vec3<f32>(0.055);
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

// Camera ray through a point of the image plane (pixel units, y down), per contract §8.
fn sdfc_camera_ray(px: vec2<f32>, size: vec2<f32>) -> vec3<f32> {
    let tan_half = SDFC_TAN_HALF_FOV;
    let x = (2.0 * px.x / size.x - 1.0) * (size.x / size.y) * tan_half;
    let y = (1.0 - 2.0 * px.y / size.y) * tan_half;
    let dc = normalize(vec3<f32>(x, y, -1.0));
    return normalize(dc.x * SDFC_CAMERA_RIGHT + dc.y * SDFC_CAMERA_UP - dc.z * SDFC_CAMERA_FORWARD);
}

fn sdfc_shade(ro: vec3<f32>, rd: vec3<f32>, inp: SdfcInputs) -> vec3<f32> {
    let m = sdfc_march(ro, rd, inp);
    if (!m.hit) {
        return SDFC_BACKGROUND;
    }
    let p = ro + rd * m.t;
    let n = sdfc_normal(p, inp);
    let mat = sdfc_material(sdfc_hit(p, inp).material);
    let v = -rd;
    let origin = p + n * (SDFC_EPSILON * 4.0);
    var col = mat.emission;
    col = col + sdfc_lights(origin, n, v, mat, inp);
    var ao = 1.0;
    if (SDFC_AO) {
        ao = sdfc_ambient_occlusion(p, n, inp);
    }
    // Sky light: the background colour from above, a little bounce from below; metals and
    // glossy surfaces also reflect it.
    let sky = SDFC_BACKGROUND * (0.55 + 0.45 * n.y) + vec3<f32>(0.04) * (0.5 - 0.5 * n.y);
    col = col + mat.color * (1.0 - mat.metallic) * sky * 0.35 * ao;
    let refl = reflect(rd, n);
    // A studio-like environment: the background plus a neutral overhead light, so that metals
    // read as metal even in front of a dark background.
    let env = (SDFC_BACKGROUND * 0.5 + vec3<f32>(0.5)) * (0.4 + 0.8 * clamp(refl.y, 0.0, 1.0));
    let f0 = mix(vec3<f32>(0.04), mat.color, mat.metallic);
    let ndv = max(dot(n, v), 0.0);
    let gloss = 1.0 - clamp(mat.roughness, 0.0, 1.0);
    let fenv = f0 + (max(vec3<f32>(gloss), f0) - f0) * pow(1.0 - ndv, 5.0);
    col = col + env * fenv * ao * (0.25 + 0.75 * gloss);
    if (SDFC_FOG > 0.0) {
        col = mix(SDFC_BACKGROUND, col, exp(-SDFC_FOG * m.t));
    }
    return col;
}

fn sdfc_heat(x: f32) -> vec3<f32> {
    let t = clamp(x, 0.0, 1.0);
    return clamp(vec3<f32>(1.5 * t, 2.0 * t - 0.5, 4.0 * t * (1.0 - t) + max(3.0 * t - 2.0, 0.0)), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn sdfc_pack(c: vec3<f32>) -> u32 {
    return pack4x8unorm(vec4<f32>(clamp(c, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0));
}

@compute @workgroup_size(8, 8, 1)
fn sdfc_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let x = gid.x + sdfc_frame.tile_x;
    let y = gid.y + sdfc_frame.tile_y;
    if (x >= sdfc_frame.width || y >= sdfc_frame.height) {
        return;
    }
    let inp = sdfc_frame_inputs();
    let size = vec2<f32>(f32(sdfc_frame.width), f32(sdfc_frame.height));
    let ro = SDFC_CAMERA_POSITION;
    let index = gid.y * sdfc_frame.tile_width + gid.x;
    let centre = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5);
    let aov = sdfc_frame.aov;
    if (aov != SDFC_AOV_COLOR) {
        // Geometric outputs take one sample at the pixel centre.
        let rd = sdfc_camera_ray(centre, size);
        let m = sdfc_march(ro, rd, inp);
        var out = 0u;
        if (aov == SDFC_AOV_MASK) {
            out = select(0u, 0xffffffffu, m.hit);
        } else if (aov == SDFC_AOV_DEPTH) {
            out = u32(clamp(m.t / SDFC_MAX_DISTANCE, 0.0, 1.0) * 65535.0 + 0.5);
        } else if (aov == SDFC_AOV_STEPS) {
            out = sdfc_pack(sdfc_heat(f32(m.steps) / f32(SDFC_MAX_STEPS)));
        } else if (!m.hit) {
            out = sdfc_pack(vec3<f32>(0.0));
        } else if (aov == SDFC_AOV_NORMAL) {
            out = sdfc_pack(sdfc_normal(ro + rd * m.t, inp) * 0.5 + vec3<f32>(0.5));
        } else {
            let id = sdfc_hit(ro + rd * m.t, inp).material;
            let h = fract(sin(vec3<f32>(f32(id) * 12.9898 + 1.0, f32(id) * 78.233 + 2.0, f32(id) * 37.719 + 3.0)) * 43758.5453);
            out = sdfc_pack(select(h * 0.8 + vec3<f32>(0.2), vec3<f32>(0.5), id == 0u));
        }
        sdfc_pixels[index] = out;
        return;
    }
    // Colour: stratified sub-pixel samples from the R2 low-discrepancy sequence, deterministic.
    var acc = vec3<f32>(0.0);
    let n = max(sdfc_frame.samples, 1u);
    for (var s = 0u; s < n; s = s + 1u) {
        var off = vec2<f32>(0.5);
        if (n > 1u) {
            off = fract(vec2<f32>(0.5) + f32(s) * vec2<f32>(0.7548776662, 0.5698402910));
        }
        let rd = sdfc_camera_ray(vec2<f32>(f32(x), f32(y)) + off, size);
        acc = acc + sdfc_tonemap(sdfc_shade(ro, rd, inp));
    }
    sdfc_pixels[index] = sdfc_pack(sdfc_linear_to_srgb(acc / f32(n)));
}
