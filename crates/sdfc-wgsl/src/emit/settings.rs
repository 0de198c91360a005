//! The scene's render settings, camera and lights as library constants and `sdfc_lights`.

use super::expr::{lit, vec3_lit};
use sdfc_ir::*;
use std::fmt::Write as _;

pub(crate) fn emit_scene_settings(scene: &Scene, info: &SceneInfo, out: &mut String) {
    let r = &scene.render;
    let c = &scene.camera;
    let fwd = normalize(sub(c.target, c.position));
    let right = normalize(cross(fwd, c.up));
    let up = cross(right, fwd);
    out.push_str("// ---- the scene's render settings and camera ------------------------------------------------\n");
    let _ = writeln!(out, "const SDFC_MAX_STEPS: u32 = {}u;", r.max_steps);
    let _ = writeln!(out, "const SDFC_MAX_DISTANCE: f32 = {};", lit(r.max_distance));
    let _ = writeln!(out, "const SDFC_EPSILON: f32 = {};", lit(r.epsilon));
    let _ = writeln!(out, "const SDFC_NORMAL_STEP: f32 = {};", lit((r.epsilon * 0.5).max(1e-5)));
    let _ = writeln!(out, "const SDFC_BACKGROUND: vec3<f32> = {};", vec3_lit(r.background));
    let _ = writeln!(out, "const SDFC_AO: bool = {};", r.ao);
    let _ = writeln!(out, "const SDFC_FOG: f32 = {};", lit(r.fog));
    let _ = writeln!(out, "const SDFC_RELAXATION: f32 = {};", lit(r.relaxation));
    let _ = writeln!(out, "const SDFC_RELAX_MIN_DISTANCE: f32 = {};", lit(r.epsilon * sdfc_ir::scene::RELAX_MIN_DISTANCE_EPSILONS));
    let _ = writeln!(out, "const SDFC_REFINE: bool = {};", info.refines_near_misses(scene));
    let _ = writeln!(out, "const SDFC_REFINE_DISTANCE: f32 = {};", lit(r.epsilon * sdfc_ir::scene::REFINE_DISTANCE_EPSILONS));
    let _ = writeln!(out, "const SDFC_REFINE_STEPS: u32 = {}u;", sdfc_ir::scene::REFINE_STEPS);
    let _ = writeln!(out, "const SDFC_SAMPLES: u32 = {}u;", r.samples);
    let _ = writeln!(out, "const SDFC_IMAGE_SIZE: vec2<u32> = vec2<u32>({}u, {}u);", r.width, r.height);
    let _ = writeln!(out, "const SDFC_CAMERA_POSITION: vec3<f32> = {};", vec3_lit(c.position));
    let _ = writeln!(out, "const SDFC_CAMERA_TARGET: vec3<f32> = {};", vec3_lit(c.target));
    let _ = writeln!(out, "const SDFC_CAMERA_FORWARD: vec3<f32> = {};", vec3_lit(fwd));
    let _ = writeln!(out, "const SDFC_CAMERA_RIGHT: vec3<f32> = {};", vec3_lit(right));
    let _ = writeln!(out, "const SDFC_CAMERA_UP: vec3<f32> = {};", vec3_lit(up));
    let _ = writeln!(out, "const SDFC_TAN_HALF_FOV: f32 = {};\n", lit((c.fov.to_radians() / 2.0).tan()));
    // Lights, baked.
    out.push_str("// Direct light from the scene's lights at p (normal n, view direction v), shadows included.\n");
    out.push_str("fn sdfc_lights(p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, m: SdfcMaterial, inp: SdfcInputs) -> vec3<f32> {\n    var col = vec3<f32>(0.0);\n");
    for light in &scene.lights {
        let radiance = vec3_lit(light.color.map(|x| x * light.intensity));
        out.push_str("    {\n");
        match light.kind {
            LightKind::Directional(d) => {
                let _ = writeln!(out, "        let l = {};\n        let dist = SDFC_MAX_DISTANCE;\n        let falloff = 1.0;", vec3_lit(normalize(d)));
            }
            LightKind::Point(pos) => {
                let _ = writeln!(
                    out,
                    "        let to = {} - p;\n        let dist = length(to);\n        let l = to / dist;\n        let falloff = 1.0 / max(dist * dist, 1e-4);",
                    vec3_lit(pos)
                );
            }
        }
        out.push_str("        let ndl = dot(n, l);\n        if (ndl > 0.0) {\n");
        if light.shadow > 0.0 {
            let _ = writeln!(out, "            let sh = sdfc_shadow(p, l, dist, {}, inp);", lit(light.shadow));
        } else {
            out.push_str("            let sh = 1.0;\n");
        }
        let _ = writeln!(out, "            col = col + {radiance} * falloff * sh * sdfc_brdf(n, v, l, m);\n        }}\n    }}");
    }
    out.push_str("    return col;\n}\n\n");
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn normalize(a: [f64; 3]) -> [f64; 3] {
    let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    a.map(|x| x / l)
}
