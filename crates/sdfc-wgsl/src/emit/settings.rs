//! The scene's render settings and camera as library constants, the camera as a function of
//! the inputs (`sdfc_camera`), and the lights (`sdfc_light`, `sdfc_lights`). Camera and light
//! fields that depend on `time` or a param are printed as expressions of `inp`; constant ones
//! fold to literals.

use super::Mode;
use super::expr::{Body, Helpers, lit, vec3_lit};
use sdfc_ir::*;
use std::fmt::Write as _;

pub(crate) fn emit_scene_settings(scene: &Scene, info: &SceneInfo, used: &mut Helpers, out: &mut String) {
    let r = &scene.render;
    // The constants hold the camera at time 0 with the params' defaults.
    let c = scene.default_view();
    let (fwd, right, up) = c.basis();
    out.push_str("// ---- the scene's render settings and camera ------------------------------------------------\n");
    let _ = writeln!(out, "const SDFC_MAX_STEPS: u32 = {}u;", r.max_steps);
    let _ = writeln!(out, "const SDFC_MAX_DISTANCE: f32 = {};", lit(r.max_distance));
    let _ = writeln!(out, "const SDFC_EPSILON: f32 = {};", lit(r.epsilon));
    let _ = writeln!(out, "const SDFC_NORMAL_STEP: f32 = {};", lit((r.epsilon * 0.5).max(1e-5)));
    let _ = writeln!(out, "const SDFC_BACKGROUND: vec3<f32> = {};", vec3_lit(r.background));
    let _ = writeln!(out, "const SDFC_AO: bool = {};", r.ao);
    let _ = writeln!(out, "const SDFC_FOG: f32 = {};", lit(r.fog));
    let _ = writeln!(
        out,
        "// Motion blur: sample s of n is taken at time + SDFC_SHUTTER * s / n.\nconst SDFC_SHUTTER: f32 = {};",
        lit(r.shutter)
    );
    let _ = writeln!(out, "const SDFC_RELAXATION: f32 = {};", lit(r.relaxation));
    let _ = writeln!(out, "const SDFC_RELAX_MIN_DISTANCE: f32 = {};", lit(r.epsilon * sdfc_ir::scene::RELAX_MIN_DISTANCE_EPSILONS));
    let _ = writeln!(out, "const SDFC_REFINE: bool = {};", info.refines_near_misses(scene));
    let _ = writeln!(out, "const SDFC_REFINE_DISTANCE: f32 = {};", lit(r.epsilon * sdfc_ir::scene::REFINE_DISTANCE_EPSILONS));
    let _ = writeln!(out, "const SDFC_REFINE_STEPS: u32 = {}u;", sdfc_ir::scene::REFINE_STEPS);
    let _ = writeln!(out, "const SDFC_SAMPLES: u32 = {}u;", r.samples);
    let _ = writeln!(out, "const SDFC_REFLECT_STEPS: u32 = {}u;", sdfc_ir::scene::REFLECT_STEPS);
    let _ = writeln!(out, "const SDFC_REFLECT_ROUGHNESS: f32 = {};", lit(sdfc_ir::scene::REFLECT_ROUGHNESS));
    let _ = writeln!(out, "const SDFC_IMAGE_SIZE: vec2<u32> = vec2<u32>({}u, {}u);", r.width, r.height);
    let _ = writeln!(out, "const SDFC_CAMERA_POSITION: vec3<f32> = {};", vec3_lit(c.position));
    let _ = writeln!(out, "const SDFC_CAMERA_TARGET: vec3<f32> = {};", vec3_lit(c.target));
    let _ = writeln!(out, "const SDFC_CAMERA_FORWARD: vec3<f32> = {};", vec3_lit(fwd));
    let _ = writeln!(out, "const SDFC_CAMERA_RIGHT: vec3<f32> = {};", vec3_lit(right));
    let _ = writeln!(out, "const SDFC_CAMERA_UP: vec3<f32> = {};", vec3_lit(up));
    let _ = writeln!(out, "const SDFC_TAN_HALF_FOV: f32 = {};", lit(c.tan_half_fov()));
    let _ = writeln!(
        out,
        "// Whether the camera depends on `time` or a param (then use `sdfc_camera(inp)`).\nconst SDFC_CAMERA_MOVES: bool = {};\n",
        scene.camera.moves(&scene.exprs)
    );
    emit_camera(scene, used, out);
    emit_sky(scene, used, out);
    emit_lights(scene, used, out);
    emit_volumes(scene, used, out);
}

/// `sdfc_sky`, `sdfc_sky_ambient` and `sdfc_background` (`Scene::sky_at`, `sky_ambient_at`).
fn emit_sky(scene: &Scene, used: &mut Helpers, out: &mut String) {
    let _ = writeln!(
        out,
        "// Whether the scene has a `sky` (then rays that miss show it).\nconst SDFC_HAS_SKY: bool = {};",
        scene.sky.is_some()
    );
    let mode = Mode::default();
    match &scene.sky {
        Some(c) => {
            let mut b = Body::new(scene, &mode, "d");
            let col = b.v3(c, used);
            let _ = write!(
                out,
                "// The sky's linear colour in the unit direction d.\nfn sdfc_sky(d: vec3<f32>, inp: SdfcInputs) -> vec3<f32> {{\n{}    return max({col}, vec3<f32>(0.0));\n}}\n\n\
                 // The sky light on a surface of normal n: the sky in the normal's direction.\nfn sdfc_sky_ambient(n: vec3<f32>, inp: SdfcInputs) -> vec3<f32> {{\n    return sdfc_sky(n, inp);\n}}\n\n",
                b.lets
            );
        }
        None => out.push_str(
            "// Without a `sky`: a studio environment made from the background.\n\
             fn sdfc_sky(d: vec3<f32>, inp: SdfcInputs) -> vec3<f32> {\n    \
             return (SDFC_BACKGROUND * 0.5 + vec3<f32>(0.5)) * (0.4 + 0.8 * clamp(d.y, 0.0, 1.0));\n}\n\n\
             fn sdfc_sky_ambient(n: vec3<f32>, inp: SdfcInputs) -> vec3<f32> {\n    \
             return SDFC_BACKGROUND * (0.55 + 0.45 * n.y) + vec3<f32>(0.04) * (0.5 - 0.5 * n.y);\n}\n\n",
        ),
    }
    out.push_str(
        "// What a ray that hits nothing in direction d shows: the sky, or the background colour.\n\
         fn sdfc_background(d: vec3<f32>, inp: SdfcInputs) -> vec3<f32> {\n    \
         if (SDFC_HAS_SKY) {\n        return sdfc_sky(d, inp);\n    }\n    return SDFC_BACKGROUND;\n}\n\n",
    );
}

/// `SdfcCamera` and `sdfc_camera(inp)`: the camera at the inputs' time and params, with its
/// basis as contract §8 defines it; `sdfc_ray`: the ray through a pixel of that camera.
fn emit_camera(scene: &Scene, used: &mut Helpers, out: &mut String) {
    out.push_str(
        "// The camera at one instant: position, the unit basis of contract §8 and tan(fov / 2).\n\
         struct SdfcCamera {\n    position: vec3<f32>,\n    forward: vec3<f32>,\n    right: vec3<f32>,\n    up: vec3<f32>,\n    tan_half_fov: f32,\n}\n\n",
    );
    out.push_str("// The scene's camera at the inputs' time and params.\nfn sdfc_camera(inp: SdfcInputs) -> SdfcCamera {\n");
    if scene.camera.moves(&scene.exprs) {
        let mode = Mode::default();
        let mut b = Body::new(scene, &mode, "p");
        let cam = &scene.camera;
        let (position, target, up, fov) = (b.v3(&cam.position, used), b.v3(&cam.target, used), b.v3(&cam.up, used), b.expr(cam.fov, used));
        out.push_str(&b.lets);
        let _ = writeln!(
            out,
            "    let position = {position};\n    let forward = normalize({target} - position);\n    let right = normalize(cross(forward, {up}));\n    \
             return SdfcCamera(position, forward, right, cross(right, forward), tan(radians({fov}) * 0.5));\n}}\n"
        );
    } else {
        out.push_str(
            "    return SdfcCamera(SDFC_CAMERA_POSITION, SDFC_CAMERA_FORWARD, SDFC_CAMERA_RIGHT, SDFC_CAMERA_UP, SDFC_TAN_HALF_FOV);\n}\n\n",
        );
    }
    out.push_str(
        "// The ray direction through a point of the image plane (pixel units, y down; pixel (i, j)'s\n\
         // centre is (i + 0.5, j + 0.5)) of `cam`, for an image of `size` pixels (contract §8).\n\
         fn sdfc_ray(cam: SdfcCamera, px: vec2<f32>, size: vec2<f32>) -> vec3<f32> {\n    \
         let x = (2.0 * px.x / size.x - 1.0) * (size.x / size.y) * cam.tan_half_fov;\n    \
         let y = (1.0 - 2.0 * px.y / size.y) * cam.tan_half_fov;\n    \
         let dc = normalize(vec3<f32>(x, y, -1.0));\n    \
         return normalize(dc.x * cam.right + dc.y * cam.up - dc.z * cam.forward);\n}\n\n",
    );
}

/// The code that gives, for `light` at `p`: `l` (unit, towards the light), `dist`, `falloff`;
/// and the light's radiance as an expression.
fn light_preamble(scene: &Scene, light: &Light, used: &mut Helpers) -> (String, String) {
    let mode = Mode::default();
    let mut b = Body::new(scene, &mode, "p");
    let color = b.v3(&light.color, used);
    let intensity = b.expr(light.intensity, used);
    let constant_radiance = light.color.iter().chain([&light.intensity]).all(|e| scene.exprs.as_const(*e).is_some());
    let radiance = if constant_radiance {
        let at = light.at(&scene.exprs, 0.0, &[]);
        vec3_lit(at.radiance)
    } else {
        format!("{color} * {intensity}")
    };
    let mut code = String::new();
    match &light.kind {
        LightKind::Directional(d) => {
            if d.iter().all(|e| scene.exprs.as_const(*e).is_some()) {
                let at = light.at(&scene.exprs, 0.0, &[]);
                let _ = writeln!(code, "        let l = {};\n        let on = 1.0;", vec3_lit(at.vector));
            } else {
                // A run-time direction of zero length turns the light off (as on the CPU).
                let d = b.v3(d, used);
                let _ = writeln!(
                    code,
                    "        let towards = {d};\n        let length_l = length(towards);\n        let l = towards / max(length_l, 1e-12);\n        let on = select(0.0, 1.0, length_l > 1e-12);"
                );
            }
            code.push_str("        let dist = SDFC_MAX_DISTANCE;\n        let falloff = on;\n");
        }
        LightKind::Point(pos) => {
            let pos = b.v3(pos, used);
            let _ = writeln!(
                code,
                "        let to = {pos} - p;\n        let dist = length(to);\n        let l = to / dist;\n        let falloff = 1.0 / max(dist * dist, 1e-4);"
            );
        }
    }
    let lets = b.lets.replace("\n    ", "\n        ").replacen("    ", "        ", if b.lets.is_empty() { 0 } else { 1 });
    (lets + &code, radiance)
}

/// `SdfcLight`, `SDFC_LIGHT_COUNT` and `sdfc_light`: each light as seen from a point, so that
/// `sdfc_lights` and `sdfc_volume_lights` loop over the lights and call the shadow from one
/// place (drivers that inline every call compile the scene once for all the lights' shadows, not
/// once per light).
fn emit_light_table(scene: &Scene, used: &mut Helpers, out: &mut String) {
    out.push_str(
        "// One of the scene's lights as seen from a point: the unit direction towards it, its distance\n\
         // (SDFC_MAX_DISTANCE for a directional light), its falloff there, its radiance and the\n\
         // sharpness of its soft shadow (0: it casts none).\n\
         struct SdfcLight {\n    l: vec3<f32>,\n    dist: f32,\n    falloff: f32,\n    radiance: vec3<f32>,\n    shadow: f32,\n}\n\n",
    );
    let _ = writeln!(out, "const SDFC_LIGHT_COUNT: u32 = {}u;\n", scene.lights.len());
    out.push_str(
        "// Light i (0 to SDFC_LIGHT_COUNT - 1) as seen from p.\nfn sdfc_light(i: u32, p: vec3<f32>, inp: SdfcInputs) -> SdfcLight {\n",
    );
    out.push_str("    var light = SdfcLight(vec3<f32>(0.0, 1.0, 0.0), 0.0, 0.0, vec3<f32>(0.0), 0.0);\n    switch i {\n");
    for (i, light) in scene.lights.iter().enumerate() {
        let (pre, radiance) = light_preamble(scene, light, used);
        let _ = writeln!(out, "        case {i}u: {{");
        for line in pre.lines() {
            let _ = writeln!(out, "    {line}");
        }
        let _ = writeln!(out, "            light = SdfcLight(l, dist, falloff, {radiance}, {});\n        }}", lit(light.shadow));
    }
    out.push_str("        default: {}\n    }\n    return light;\n}\n\n");
}

/// `sdfc_lights`: the direct light of every light at p, shadows (of surfaces and of volumes)
/// included.
fn emit_lights(scene: &Scene, used: &mut Helpers, out: &mut String) {
    emit_light_table(scene, used, out);
    let through =
        if scene.volumes.is_empty() { "" } else { "\n            sh = sh * sdfc_volume_transmittance(p, light.l, light.dist, inp);" };
    let _ = write!(
        out,
        "// Direct light from the scene's lights at p (normal n, view direction v), shadows included.\n\
         fn sdfc_lights(p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: SdfcMaterial, inp: SdfcInputs) -> vec3<f32> {{\n    \
         var col = vec3<f32>(0.0);\n    \
         for (var i = sdfc_zero(inp); i < SDFC_LIGHT_COUNT; i = i + 1u) {{\n        \
         let light = sdfc_light(i, p, inp);\n        \
         if (dot(n, light.l) > 0.0) {{\n            \
         var sh = 1.0;\n            \
         if (light.shadow > 0.0) {{\n                sh = sdfc_shadow(p, light.l, light.dist, light.shadow, inp);\n            }}{through}\n            \
         col = col + light.radiance * light.falloff * sh * sdfc_brdf(n, v, light.l, m);\n        \
         }}\n    }}\n    return col;\n}}\n\n"
    );
}

/// `sdfc_medium` (`sdfc_ir::volume::medium_at`), `sdfc_volume_lights` and the march's constants.
fn emit_volumes(scene: &Scene, used: &mut Helpers, out: &mut String) {
    use sdfc_ir::volume;
    let union = volume::union_box(&scene.volumes);
    let (lo, hi, step) = union.unwrap_or(([0.0; 3], [0.0; 3], 1.0));
    let _ = writeln!(out, "// ---- volumes (`volume` items) ----\nconst SDFC_HAS_VOLUME: bool = {};", union.is_some());
    let _ = writeln!(out, "const SDFC_VOLUME_MIN: vec3<f32> = {};\nconst SDFC_VOLUME_MAX: vec3<f32> = {};", vec3_lit(lo), vec3_lit(hi));
    let _ = writeln!(out, "const SDFC_VOLUME_STEP: f32 = {};", lit(step));
    let _ = writeln!(
        out,
        "const SDFC_VOLUME_MAX_STEPS: u32 = {}u;\nconst SDFC_VOLUME_LIGHT_STEPS: u32 = {}u;",
        volume::MAX_STEPS,
        volume::LIGHT_STEPS
    );
    let _ = writeln!(
        out,
        "const SDFC_VOLUME_MIN_TRANSMITTANCE: f32 = {};\nconst SDFC_VOLUME_AMBIENT: f32 = {};\nconst SDFC_VOLUME_SKY_MARGIN: f32 = {};\nconst SDFC_VOLUME_SKY_SOFTNESS: f32 = {};\n",
        lit(volume::MIN_TRANSMITTANCE),
        lit(volume::AMBIENT),
        lit(volume::SKY_MARGIN),
        lit(volume::SKY_SOFTNESS)
    );
    out.push_str(concat!(
        "// The medium at a point: absorption and scattering per unit length, the scattering colour and\n",
        "// the phase asymmetry (weighted by scattering), the emitted radiance per unit length.\n",
        "struct SdfcMedium {\n    sigma_a: f32,\n    sigma_s: f32,\n    albedo: vec3<f32>,\n    emission: vec3<f32>,\n    g: f32,\n}\n\n",
        "// The scene's volumes at p (the scene's coordinates).\n",
        "fn sdfc_medium(p: vec3<f32>, inp: SdfcInputs) -> SdfcMedium {\n",
        "    var m = SdfcMedium(0.0, 0.0, vec3<f32>(0.0), vec3<f32>(0.0), 0.0);\n",
        "    var albedo = vec3<f32>(0.0);\n",
        "    var g = 0.0;\n",
    ));
    let mode = Mode::default();
    for v in &scene.volumes {
        let mut b = Body::new(scene, &mode, "p");
        let density = b.expr(v.density, used);
        let absorption = b.expr(v.absorption, used);
        let scattering = b.expr(v.scattering, used);
        let color = b.v3(&v.albedo, used);
        let emission = b.v3(&v.emission, used);
        let g = b.expr(v.anisotropy, used);
        // `volume::box_fade` and `volume::shape_fade`: with a shape, the falloff is at its boundary.
        let fade = match v.shape {
            Some(s) if v.falloff > 0.0 => format!(
                "            let s = clamp(-sdfc_d{}(p, inp) / {}, 0.0, 1.0);\n            let fade = s * s * (3.0 - 2.0 * s);\n",
                s.0,
                lit(v.falloff)
            ),
            Some(s) => format!("            let fade = select(0.0, 1.0, sdfc_d{}(p, inp) <= 0.0);\n", s.0),
            None if v.falloff > 0.0 => {
                format!(
                    "            let s = clamp(edge / {}, 0.0, 1.0);\n            let fade = s * s * (3.0 - 2.0 * s);\n",
                    lit(v.falloff)
                )
            }
            None => "            let fade = 1.0;\n".to_string(),
        };
        let lets: String = b.lets.lines().map(|l| format!("        {l}\n")).collect();
        let _ = writeln!(
            out,
            "    {{\n        let q = {} - abs(p - {});\n        let edge = min(min(q.x, q.y), q.z);\n        if (edge >= 0.0) {{",
            vec3_lit(v.half),
            vec3_lit(v.center)
        );
        out.push_str(&fade);
        out.push_str(&lets);
        let _ = writeln!(out, "            let rho = max({density}, 0.0) * fade;");
        let _ = writeln!(out, "            if (rho > 0.0) {{");
        let _ = writeln!(out, "                let s = rho * {scattering};");
        let _ = writeln!(out, "                m.sigma_a = m.sigma_a + rho * {absorption};");
        let _ = writeln!(out, "                m.sigma_s = m.sigma_s + s;");
        let _ = writeln!(out, "                albedo = albedo + s * {color};");
        let _ = writeln!(out, "                m.emission = m.emission + rho * {emission};");
        let _ = writeln!(out, "                g = g + s * {g};");
        out.push_str("            }\n        }\n    }\n");
    }
    out.push_str(
        "    if (m.sigma_s > 0.0) {\n        m.albedo = albedo / m.sigma_s;\n        m.g = g / m.sigma_s;\n    }\n    return m;\n}\n\n",
    );
    // The lights as a medium at p scatters them towards the eye (`volume::scatter_weight`).
    out.push_str("// The light of the scene's lights that a medium at p scatters back along the ray rd (phase\n// asymmetry g), shadows from surfaces and the volumes' own transmittance included.\n");
    out.push_str(
        "fn sdfc_volume_lights(p: vec3<f32>, rd: vec3<f32>, g: f32, inp: SdfcInputs) -> vec3<f32> {\n    var col = vec3<f32>(0.0);\n",
    );
    if union.is_some() {
        out.push_str(
            "    for (var i = sdfc_zero(inp); i < SDFC_LIGHT_COUNT; i = i + 1u) {\n        \
             let light = sdfc_light(i, p, inp);\n        \
             var sh = 1.0;\n        \
             if (light.shadow > 0.0) {\n            sh = sdfc_volume_shadow(p, light.l, light.dist, light.shadow, inp);\n        }\n        \
             col = col + light.radiance * (light.falloff * sh * sdfc_scatter_weight(sdfc_volume_transmittance(p, light.l, light.dist, inp), g, dot(rd, light.l)));\n    }\n",
        );
    }
    out.push_str("    return col;\n}\n\n");
}
