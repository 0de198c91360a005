// ---- preview: what `sdfc preview` draws in the browser -----------------------------------
// A full-screen triangle; the fragment shader traces the pixel's ray from a camera in a
// uniform (so orbiting needs no recompile), or from the scene's own camera at the uniform's
// time and params while `follow_scene` is set, and writes the chosen output, sRGB-encoded for
// an `rgba8unorm` target, the same numbers the compute tracer packs.
struct SdfcView {
    camera_position: vec3<f32>,
    tan_half_fov: f32,
    camera_target: vec3<f32>,
    time: f32,
    camera_up: vec3<f32>,
    aov: u32,
    resolution: vec2<f32>,
    follow_scene: u32,
    _pad0: f32,
    params: array<vec4<f32>, SDFC_PARAM_VEC4S>,
}

@group(0) @binding(0) var<uniform> sdfc_view: SdfcView;

// The scene's camera at the uniform's time and params, for the page to start orbiting from:
// position, target (one unit ahead), up and the vertical fov in degrees.
@group(0) @binding(1) var<storage, read_write> sdfc_view_camera: array<f32, 12>;

@compute @workgroup_size(1)
fn sdfc_preview_camera() {
    let c = sdfc_camera(sdfc_preview_inputs());
    let ahead = c.position + c.forward;
    let values = array<f32, 12>(c.position.x, c.position.y, c.position.z, ahead.x, ahead.y, ahead.z, c.up.x, c.up.y, c.up.z,
        degrees(2.0 * atan(c.tan_half_fov)), 0.0, 0.0);
    for (var i = 0u; i < 12u; i = i + 1u) {
        sdfc_view_camera[i] = values[i];
    }
}

@vertex
fn sdfc_preview_vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - vec2<f32>(1.0), 0.0, 1.0);
}

// The camera the page draws from: its own (orbited) one, or the scene's.
fn sdfc_view_camera_now() -> SdfcCamera {
    let v = sdfc_view;
    if (v.follow_scene != 0u) {
        return sdfc_camera(sdfc_preview_inputs());
    }
    let fwd = normalize(v.camera_target - v.camera_position);
    let right = normalize(cross(fwd, v.camera_up));
    return SdfcCamera(v.camera_position, fwd, right, cross(right, fwd), v.tan_half_fov);
}

fn sdfc_preview_heat(x: f32) -> vec3<f32> {
    let t = clamp(x, 0.0, 1.0);
    return clamp(vec3<f32>(1.5 * t, 2.0 * t - 0.5, 4.0 * t * (1.0 - t) + max(3.0 * t - 2.0, 0.0)), vec3<f32>(0.0), vec3<f32>(1.0));
}

// One march and one normal for every output, so that the browser compiles each once.
@fragment
fn sdfc_preview_fs(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let inp = sdfc_preview_inputs();
    let cam = sdfc_view_camera_now();
    let ro = cam.position;
    let rd = sdfc_ray(cam, frag.xy, sdfc_view.resolution);
    let aov = sdfc_view.aov;
    let m = sdfc_march(ro, rd, inp);
    if (aov == 4u) {
        return vec4<f32>(sdfc_preview_heat(f32(m.steps) / f32(SDFC_MAX_STEPS)), 1.0);
    }
    if (aov == 1u) {
        return vec4<f32>(vec3<f32>(select(0.0, 1.0, m.hit)), 1.0);
    }
    if (aov == 2u) {
        return vec4<f32>(vec3<f32>(clamp(m.t / SDFC_MAX_DISTANCE, 0.0, 1.0)), 1.0);
    }
    // The volumes in front of the surface (or of the far plane), jittered per pixel.
    let px = vec2<u32>(frag.xy);
    let vol = sdfc_volume_march(ro, rd, select(SDFC_MAX_DISTANCE, m.t, m.hit), sdfc_volume_jitter(px.x, px.y, 0u), inp);
    if (!m.hit) {
        let seen = sdfc_background(rd, inp) * vol.transmittance + vol.light;
        let background = select(vec3<f32>(0.0), sdfc_linear_to_srgb(sdfc_tonemap(seen)), aov == 0u);
        return vec4<f32>(background, 1.0);
    }
    let p = ro + rd * m.t;
    let n = sdfc_normal(p, inp);
    if (aov == 3u) {
        return vec4<f32>(n * 0.5 + vec3<f32>(0.5), 1.0);
    }
    let colour = sdfc_shade_surface(p, n, rd, m.t, sdfc_surface_material(p, inp), inp) * vol.transmittance + vol.light;
    return vec4<f32>(sdfc_linear_to_srgb(sdfc_tonemap(colour)), 1.0);
}

// The draft the page shows first after an edit, while the browser builds the full pipeline in
// the background: the same march, normal and materials, lit by the sky and a headlight, with no
// shadows, occlusion or reflections (which are most of what the driver has to compile), so an
// edit shows within a fraction of the full pipeline's build time.
@fragment
fn sdfc_preview_draft_fs(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let inp = sdfc_preview_inputs();
    let cam = sdfc_view_camera_now();
    let ro = cam.position;
    let rd = sdfc_ray(cam, frag.xy, sdfc_view.resolution);
    let m = sdfc_march(ro, rd, inp);
    if (!m.hit) {
        return vec4<f32>(sdfc_linear_to_srgb(sdfc_tonemap(sdfc_background(rd, inp))), 1.0);
    }
    let p = ro + rd * m.t;
    let n = sdfc_normal(p, inp);
    let mat = sdfc_surface_material(p, inp);
    let key = max(dot(n, normalize(cam.up - rd)), 0.0);
    let colour = mat.emission + mat.color * (sdfc_sky_ambient(n, inp) * 0.35 + vec3<f32>(0.8 * key));
    return vec4<f32>(sdfc_linear_to_srgb(sdfc_tonemap(colour)), 1.0);
}
