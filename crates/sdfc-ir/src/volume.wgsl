// ---- volumes: the march through participating media (sdfc_ir::volume, the same samples) ----
// What a camera ray gathers from the volumes before it ends: the light scattered and emitted
// towards the eye, the transmittance of the path, and the number of samples taken.
struct SdfcVolume {
    light: vec3<f32>,
    transmittance: f32,
    steps: u32,
}

// The Henyey–Greenstein phase function of asymmetry g at cosine c between the direction
// towards the light and the ray's direction.
fn sdfc_phase(g: f32, c: f32) -> f32 {
    let d = 1.0 + g * g - 2.0 * g * c;
    return (1.0 - g * g) / (12.566371 * pow(max(d, 1e-6), 1.5));
}

// The weight of a light seen through transmittance tr at phase cosine c: single scattering and
// two octaves of multiple scattering (sdfc_ir::volume::scatter_weight).
fn sdfc_scatter_weight(tr: f32, g: f32, c: f32) -> f32 {
    let t2 = sqrt(tr);
    return 12.566371 * (tr * sdfc_phase(g, c) + 0.5 * t2 * sdfc_phase(0.5 * g, c) + 0.25 * sqrt(t2) * sdfc_phase(0.25 * g, c)) / 1.75;
}

// The same octaves for the isotropic sky light (sdfc_ir::volume::ambient_weight).
fn sdfc_ambient_weight(tr: f32) -> f32 {
    let t2 = sqrt(tr);
    return (tr + 0.5 * t2 + 0.25 * sqrt(t2)) / 1.75;
}

// Where the ray is inside the box lo..hi: (t0, t1) with t0 >= 0; t0 > t1 for a miss.
fn sdfc_ray_box(ro: vec3<f32>, rd: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> vec2<f32> {
    let inv = 1.0 / rd;
    let a = (lo - ro) * inv;
    let b = (hi - ro) * inv;
    let near = min(a, b);
    let far = max(a, b);
    return vec2<f32>(max(max(max(near.x, near.y), near.z), 0.0), min(min(far.x, far.y), far.z));
}

// The pixel's jitter of the first sample, in [0, 1): the integer hash of (x, y, sample).
fn sdfc_volume_jitter(x: u32, y: u32, sample: u32) -> f32 {
    return f32(sdfc_hash3(vec3<i32>(i32(x), i32(y), i32(sample) ^ 0x5bd1)) >> 8u) / 16777216.0;
}

// The surfaces' soft shadow at a medium sample p towards l (up to dist): `sdfc_shadow`, which
// darkens it at once behind a plane and ends as soon as nothing but the planes can darken it, so
// a sample outside the box the tracer marches costs no step.
fn sdfc_volume_shadow(p: vec3<f32>, l: vec3<f32>, dist: f32, k: f32, inp: SdfcInputs) -> f32 {
    return sdfc_shadow(p, l, dist, k, inp);
}

// The transmittance through the volumes from p along the unit direction l, up to dist.
fn sdfc_volume_transmittance(p: vec3<f32>, l: vec3<f32>, dist: f32, inp: SdfcInputs) -> f32 {
    if (!SDFC_HAS_VOLUME) {
        return 1.0;
    }
    let span = sdfc_ray_box(p, l, SDFC_VOLUME_MIN, SDFC_VOLUME_MAX);
    let t1 = min(span.y, dist);
    if (span.x >= t1) {
        return 1.0;
    }
    let dt = (t1 - span.x) / f32(SDFC_VOLUME_LIGHT_STEPS);
    var tau = 0.0;
    for (var k = sdfc_zero(inp); k < SDFC_VOLUME_LIGHT_STEPS; k = k + 1u) {
        let m = sdfc_medium(p + l * (span.x + (f32(k) + 0.5) * dt), inp);
        tau = tau + (m.sigma_a + m.sigma_s) * dt;
    }
    return exp(-tau);
}

// The volumes along the ray ro + t rd for t in 0..tmax (the first surface, or the far plane),
// first sample jittered by jitter in [0, 1) (sdfc_volume_jitter). Composite as
// colour * transmittance + light.
fn sdfc_volume_march(ro: vec3<f32>, rd: vec3<f32>, tmax: f32, jitter: f32, inp: SdfcInputs) -> SdfcVolume {
    var out = SdfcVolume(vec3<f32>(0.0), 1.0, 0u);
    if (!SDFC_HAS_VOLUME) {
        return out;
    }
    let span = sdfc_ray_box(ro, rd, SDFC_VOLUME_MIN, SDFC_VOLUME_MAX);
    let t0 = span.x;
    let t1 = min(span.y, tmax);
    if (t0 >= t1) {
        return out;
    }
    let dt = max(SDFC_VOLUME_STEP, (t1 - t0) / f32(SDFC_VOLUME_MAX_STEPS));
    let ambient = sdfc_sky_ambient(vec3<f32>(0.0, 1.0, 0.0), inp) * SDFC_VOLUME_AMBIENT;
    for (var k = sdfc_zero(inp); k <= SDFC_VOLUME_MAX_STEPS; k = k + 1u) {
        let a = select(t0 + (jitter + f32(k) - 1.0) * dt, t0, k == 0u);
        if (a >= t1) {
            break;
        }
        let b = min(t0 + (jitter + f32(k)) * dt, t1);
        let len = max(b - a, 0.0);
        let p = ro + rd * (0.5 * (a + b));
        let m = sdfc_medium(p, inp);
        out.steps = out.steps + 1u;
        let st = m.sigma_a + m.sigma_s;
        var source = m.emission;
        if (m.sigma_s > 0.0) {
            // The sky above: through the volumes, and not through a roof.
            let up = vec3<f32>(0.0, 1.0, 0.0);
            let open = sdfc_volume_shadow(p, up, SDFC_VOLUME_MAX.y - p.y + SDFC_VOLUME_SKY_MARGIN, SDFC_VOLUME_SKY_SOFTNESS, inp);
            let sky = ambient * (sdfc_ambient_weight(sdfc_volume_transmittance(p, up, 3.4e38, inp)) * open);
            source = source + m.sigma_s * m.albedo * (sdfc_volume_lights(p, rd, m.g, inp) + sky);
        }
        let tr = exp(-st * len);
        if (st > 1e-6) {
            out.light = out.light + out.transmittance * source * ((1.0 - tr) / st);
        } else {
            out.light = out.light + out.transmittance * source * len;
        }
        out.transmittance = out.transmittance * tr;
        if (out.transmittance < SDFC_VOLUME_MIN_TRANSMITTANCE) {
            break;
        }
    }
    return out;
}
