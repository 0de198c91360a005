// ---- tracing and shading helpers (library ABI) ------------------------------------------------
struct SdfcMarch {
    t: f32,
    steps: u32,
    hit: bool,
}

// 0, in a way no shader compiler can see through (it is 1 only for a NaN time): added to a loop's
// bound, it keeps drivers from unrolling loops whose bodies hold the whole distance function
// (the `ZERO` of Shadertoy shaders), which would multiply their compile time.
fn sdfc_zero(inp: SdfcInputs) -> u32 {
    return select(0u, 1u, inp.time != inp.time);
}

// The ray is clipped to the scene's bounds, then marched with steps divided by the scene's
// Lipschitz bound; a hit is an absolute distance below the render block's epsilon.
// Steps are over-relaxed by SDFC_RELAXATION (Keinert et al. 2014): when a relaxed step leaves
// the previous point's empty sphere, the tracer goes back to the safe step and stops relaxing,
// so it never steps through a surface it would not have stepped through unrelaxed. Steps within
// SDFC_RELAX_MIN_DISTANCE of a surface are not relaxed, so that rays grazing a silhouette are
// sampled as densely as by the plain tracer.
// A ray that leaves the bounds without a hit but came within SDFC_REFINE_DISTANCE of a surface is marched
// again from its closest point with half steps: that finds thin parts a step that trusted an
// underestimated Lipschitz bound jumped over.
// The march: the scene without its planes (SDFC_PLANES), up to the nearest plane along the
// ray, and the plane's exact hit where the rest misses: a ray that misses the rest's box takes
// no steps, however it grazes the floor.
fn sdfc_march(ro: vec3<f32>, rd: vec3<f32>, inp: SdfcInputs) -> SdfcMarch {
    let tp = sdfc_planes_hit(ro, rd);
    let m = sdfc_march_within(ro, rd, min(SDFC_MAX_DISTANCE, tp), inp);
    if (!m.hit && tp <= SDFC_MAX_DISTANCE) {
        return SdfcMarch(tp, m.steps, true);
    }
    return m;
}

fn sdfc_march_within(ro: vec3<f32>, rd: vec3<f32>, tmax: f32, inp: SdfcInputs) -> SdfcMarch {
    var t0 = 0.0;
    var t1 = tmax;
    if (SDFC_MARCH_HAS_BOUNDS) {
        let inv = 1.0 / rd;
        let a = (SDFC_MARCH_BOUNDS_MIN - vec3<f32>(SDFC_EPSILON) - ro) * inv;
        let b = (SDFC_MARCH_BOUNDS_MAX + vec3<f32>(SDFC_EPSILON) - ro) * inv;
        let lo = min(a, b);
        let hi = max(a, b);
        t0 = max(max(max(lo.x, lo.y), lo.z), 0.0);
        t1 = min(min(min(hi.x, hi.y), hi.z), tmax);
        if (t0 > t1) {
            return SdfcMarch(SDFC_MAX_DISTANCE, 0u, false);
        }
    }
    var t = t0;
    var omega = SDFC_RELAXATION;
    var prev_r = 0.0;
    var step = 0.0;
    var best_r = 3.4e38;
    var best_t = t0;
    var i = 0u;
    let max_steps = SDFC_MAX_STEPS + sdfc_zero(inp);
    // The refinement runs in the same loop (after the main march has escaped, `j` counts its
    // steps), so that the distance function is called from one place: drivers that inline
    // every call (SwiftShader, lavapipe) compile it once here.
    var refining = false;
    var j = 0u;
    loop {
        let d = sdfc_march_distance(ro + rd * t, inp);
        if (refining) {
            if (d < SDFC_EPSILON) {
                return SdfcMarch(t, i + j + 1u, true);
            }
            t = t + max(0.5 * d / SDFC_LIPSCHITZ, 0.5 * SDFC_EPSILON);
            if (t > t1 || d / SDFC_LIPSCHITZ > 4.0 * SDFC_REFINE_DISTANCE) {
                return SdfcMarch(SDFC_MAX_DISTANCE, i + j + 1u, false);
            }
            j = j + 1u;
            if (j >= SDFC_REFINE_STEPS) {
                return SdfcMarch(SDFC_MAX_DISTANCE, i + SDFC_REFINE_STEPS, false);
            }
            continue;
        }
        let r = abs(d) / SDFC_LIPSCHITZ;
        if (omega > 1.0 && step > 0.0 && (d < 0.0 || r + prev_r < step)) {
            t = t - step + prev_r;
            omega = 1.0;
            step = 0.0;
            i = i + 1u;
            if (i >= max_steps) {
                break;
            }
            continue;
        }
        if (d < SDFC_EPSILON) {
            return SdfcMarch(t, i + 1u, true);
        }
        // The refinement starts one sample before the closest one: a skipped thin part lies
        // between the two.
        if (r < best_r) {
            best_r = r;
            best_t = t - step;
        }
        step = r * select(1.0, omega, r > SDFC_RELAX_MIN_DISTANCE);
        prev_r = r;
        t = t + step;
        i = i + 1u;
        if (t > t1) {
            if (SDFC_REFINE && best_r < SDFC_REFINE_DISTANCE && SDFC_REFINE_STEPS > 0u) {
                refining = true;
                t = best_t;
                continue;
            }
            break;
        }
        if (i >= max_steps) {
            break;
        }
    }
    return SdfcMarch(SDFC_MAX_DISTANCE, i, false);
}

// A hash of the shadow ray's origin (`sdfc_hash3`), in 1/1024 cells, to [0, 1) (the CPU
// backend's `shadow_jitter`, bit for bit).
fn sdfc_shadow_jitter(o: vec3<f32>) -> f32 {
    return f32(sdfc_hash3(vec3<i32>(floor(o * 1024.0))) >> 8u) / 16777216.0;
}

// Soft shadow towards a light at distance tmax, with sharpness k (Inigo Quilez's estimator with
// the closest approach triangulated from the previous step, while the distance is falling).
// Each ray's steps are scaled by `1 - 0.3 j`, j a hash of its origin, so that neighbouring rays
// sample a thin near-miss (a difference's cutter just past an opening, say) at different
// places: what would band into contours shows as fine grain, which samples average away.
// A plane between p and the light shades it whole. Outside the box the tracer marches (the
// scene without its planes), the rest of the scene is at least the box's distance f away, so a
// later step's estimate is at least (√3/2) k f / (L t) (the triangulated approach is at least
// √3/2 of the distance); once f / t no longer falls (t (rd · (q - box)) ≥ f², and then never
// again, f being convex along the ray) and that bound is above the estimate, no later step can
// lower it but the planes', whose least value up to tmax (at tmax) is taken instead: a lit
// point's ray ends a few steps past the solids instead of walking to tmax, and a ray that starts
// outside them (from a medium, or a floor beyond the solids) may end before its first step.
fn sdfc_shadow(ro: vec3<f32>, rd: vec3<f32>, tmax: f32, k: f32, inp: SdfcInputs) -> f32 {
    if (SDFC_PLANES && sdfc_planes_hit(ro, rd) < tmax) {
        return 0.0;
    }
    var res = 1.0;
    var t = 0.01;
    var ph = 1e10;
    let stride = 1.0 - 0.3 * sdfc_shadow_jitter(ro);
    for (var i = sdfc_zero(inp); i < 128u; i = i + 1u) {
        let q = ro + rd * t;
        if (SDFC_MARCH_HAS_BOUNDS) {
            let out = q - clamp(q, SDFC_MARCH_BOUNDS_MIN, SDFC_MARCH_BOUNDS_MAX);
            let f2 = dot(out, out);
            if (f2 > 0.0 && t * dot(rd, out) >= f2 && 0.8660254 * k * sqrt(f2) >= res * SDFC_LIPSCHITZ * t) {
                if (SDFC_PLANES) {
                    res = min(res, k * sdfc_planes_distance(ro + rd * tmax) / (SDFC_LIPSCHITZ * tmax));
                }
                break;
            }
        }
        let h = sdfc_distance(q, inp) / SDFC_LIPSCHITZ;
        if (h < SDFC_EPSILON * 0.5) {
            return 0.0;
        }
        let y = select(0.0, h * h / (2.0 * ph), h < ph);
        let d = sqrt(max(h * h - y * y, 0.0));
        res = min(res, k * d / max(t - y, 1e-6));
        ph = h;
        t = t + clamp(h, 0.005, 0.5) * stride;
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
    for (var i = sdfc_zero(inp); i < 5u; i = i + 1u) {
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

// Camera ray through a point of the image plane (pixel units, y down), per contract §8, of the
// camera the SDFC_CAMERA_* constants hold (`sdfc_ray(sdfc_camera(inp), px, size)` for a moving one).
fn sdfc_camera_ray(px: vec2<f32>, size: vec2<f32>) -> vec3<f32> {
    let tan_half = SDFC_TAN_HALF_FOV;
    let x = (2.0 * px.x / size.x - 1.0) * (size.x / size.y) * tan_half;
    let y = (1.0 - 2.0 * px.y / size.y) * tan_half;
    let dc = normalize(vec3<f32>(x, y, -1.0));
    return normalize(dc.x * SDFC_CAMERA_RIGHT + dc.y * SDFC_CAMERA_UP - dc.z * SDFC_CAMERA_FORWARD);
}

// The linear HDR colour of a ray: the background, or its hit shaded.
fn sdfc_shade(ro: vec3<f32>, rd: vec3<f32>, inp: SdfcInputs) -> vec3<f32> {
    let m = sdfc_march(ro, rd, inp);
    // The volumes in front, their first sample jittered by the direction (a different value per
    // pixel); a host that knows its pixel calls sdfc_volume_march with sdfc_volume_jitter.
    let vol = sdfc_volume_march(ro, rd, select(SDFC_MAX_DISTANCE, m.t, m.hit), sdfc_shadow_jitter(rd * 1024.0), inp);
    if (!m.hit) {
        return sdfc_background(rd, inp) * vol.transmittance + vol.light;
    }
    let p = ro + rd * m.t;
    return sdfc_shade_surface(p, sdfc_normal(p, inp), rd, m.t, sdfc_surface_material(p, inp), inp) * vol.transmittance + vol.light;
}

// What a surface at p (just off it along its normal n) reflects in the mirror direction r: the
// sky averaged over five directions spread by the roughness (the mirror direction and four
// about it, at angles turned by the shadow jitter's hash), and, on surfaces with roughness
// below SDFC_REFLECT_ROUGHNESS, what one ray along r hits within SDFC_REFLECT_STEPS steps (its
// albedo in the sky light facing back along the ray, plus its emission), blended towards the
// sky as the roughness grows. Planes the ray meets after leaving the rest of the scene are met
// exactly, however many steps remain.
fn sdfc_reflection(p: vec3<f32>, n: vec3<f32>, r: vec3<f32>, roughness: f32, inp: SdfcInputs) -> vec3<f32> {
    let rough = clamp(roughness, 0.0, 1.0);
    let spread = 0.5 * rough * rough;
    let helper = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(r.x) > 0.9);
    let t1 = normalize(cross(helper, r));
    let t2 = cross(r, t1);
    var env = sdfc_sky(r, inp);
    let turn = 6.2831853 * sdfc_shadow_jitter(p);
    for (var k = 0u; k < 4u; k = k + 1u) {
        let a = turn + 1.5707963 * f32(k);
        var dk = normalize(r + spread * (cos(a) * t1 + sin(a) * t2));
        if (dot(dk, n) < 0.0) {
            dk = dk - 2.0 * dot(dk, n) * n;
        }
        env = env + sdfc_sky(dk, inp);
    }
    env = env * 0.2;
    if (rough >= SDFC_REFLECT_ROUGHNESS) {
        return env;
    }
    // Once the ray is outside the box the tracer marches (grown by what the hit test allows)
    // and leaving it, it never comes back, so only a plane can be met: exactly, at once.
    var t = SDFC_EPSILON * 4.0;
    var hit = false;
    let grow = vec3<f32>(SDFC_EPSILON * SDFC_LIPSCHITZ);
    for (var i = sdfc_zero(inp); i < SDFC_REFLECT_STEPS; i = i + 1u) {
        let h = sdfc_distance(p + r * t, inp) / SDFC_LIPSCHITZ;
        if (h < SDFC_EPSILON) {
            hit = true;
            break;
        }
        t = t + h;
        if (t > SDFC_MAX_DISTANCE) {
            break;
        }
        if (SDFC_MARCH_HAS_BOUNDS) {
            let q = p + r * t;
            let out = q - clamp(q, SDFC_MARCH_BOUNDS_MIN - grow, SDFC_MARCH_BOUNDS_MAX + grow);
            if (dot(out, out) > 0.0 && dot(r, out) >= 0.0) {
                if (SDFC_PLANES) {
                    t = t + sdfc_planes_hit(q, r);
                    hit = t <= SDFC_MAX_DISTANCE;
                }
                break;
            }
        }
    }
    if (!hit) {
        return env;
    }
    let m = sdfc_surface_material(p + r * t, inp);
    let seen = m.emission + m.color * sdfc_sky_ambient(-r, inp) * 0.6;
    return mix(seen, env, rough / SDFC_REFLECT_ROUGHNESS);
}

// The linear HDR colour of the surface point p, with normal n and material mat, seen along rd
// from distance t: for tracers that march and take the normal themselves (for other outputs
// of the same ray), so that each is compiled once.
fn sdfc_shade_surface(p: vec3<f32>, n: vec3<f32>, rd: vec3<f32>, t: f32, mat: SdfcMaterial, inp: SdfcInputs) -> vec3<f32> {
    let v = -rd;
    let origin = p + n * (SDFC_EPSILON * 4.0);
    var col = mat.emission;
    col = col + sdfc_lights(origin, n, v, mat, inp);
    var ao = 1.0;
    if (SDFC_AO) {
        ao = sdfc_ambient_occlusion(p, n, inp);
    }
    // Sky light from the sky in the normal's direction; metals and glossy surfaces also reflect
    // the environment.
    col = col + mat.color * (1.0 - mat.metallic) * sdfc_sky_ambient(n, inp) * 0.35 * ao;
    let refl = reflect(rd, n);
    let env = sdfc_reflection(origin, n, refl, mat.roughness, inp);
    let f0 = mix(vec3<f32>(0.04), mat.color, mat.metallic);
    let ndv = max(dot(n, v), 0.0);
    let gloss = 1.0 - clamp(mat.roughness, 0.0, 1.0);
    let fenv = f0 + (max(vec3<f32>(gloss), f0) - f0) * pow(1.0 - ndv, 5.0);
    col = col + env * fenv * ao * (0.25 + 0.75 * gloss);
    if (SDFC_FOG > 0.0) {
        col = mix(sdfc_background(rd, inp), col, exp(-SDFC_FOG * t));
    }
    // Distant surfaces fade into what a miss shows, so that a floor ends in the sky, not in a
    // jagged arc at max_distance.
    return mix(col, sdfc_background(rd, inp), smoothstep(0.5 * SDFC_MAX_DISTANCE, SDFC_MAX_DISTANCE, t));
}
