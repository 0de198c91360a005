// ---- preview: what `sdfc preview` draws in the browser -----------------------------------
// A full-screen triangle; the fragment shader traces the pixel's ray from a camera in a
// uniform (so orbiting needs no recompile) and writes the chosen output, sRGB-encoded for an
// `rgba8unorm` target, the same numbers the compute tracer packs.
struct SdfcView {
    camera_position: vec3<f32>,
    tan_half_fov: f32,
    camera_target: vec3<f32>,
    time: f32,
    camera_up: vec3<f32>,
    aov: u32,
    resolution: vec2<f32>,
    _pad0: vec2<f32>,
    params: array<vec4<f32>, SDFC_PARAM_VEC4S>,
}

@group(0) @binding(0) var<uniform> sdfc_view: SdfcView;

@vertex
fn sdfc_preview_vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - vec2<f32>(1.0), 0.0, 1.0);
}

// The ray through a point of the image plane (pixel units, y down) of the view's camera, as
// `sdfc_camera_ray` does with the scene's.
fn sdfc_view_ray(px: vec2<f32>) -> vec3<f32> {
    let v = sdfc_view;
    let fwd = normalize(v.camera_target - v.camera_position);
    let right = normalize(cross(fwd, v.camera_up));
    let up = cross(right, fwd);
    let x = (2.0 * px.x / v.resolution.x - 1.0) * (v.resolution.x / v.resolution.y) * v.tan_half_fov;
    let y = (1.0 - 2.0 * px.y / v.resolution.y) * v.tan_half_fov;
    let dc = normalize(vec3<f32>(x, y, -1.0));
    return normalize(dc.x * right + dc.y * up - dc.z * fwd);
}

fn sdfc_preview_heat(x: f32) -> vec3<f32> {
    let t = clamp(x, 0.0, 1.0);
    return clamp(vec3<f32>(1.5 * t, 2.0 * t - 0.5, 4.0 * t * (1.0 - t) + max(3.0 * t - 2.0, 0.0)), vec3<f32>(0.0), vec3<f32>(1.0));
}

// One march and one normal for every output, so that the browser compiles each once.
@fragment
fn sdfc_preview_fs(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let inp = sdfc_preview_inputs();
    let ro = sdfc_view.camera_position;
    let rd = sdfc_view_ray(frag.xy);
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
    if (!m.hit) {
        let background = select(vec3<f32>(0.0), sdfc_linear_to_srgb(sdfc_tonemap(SDFC_BACKGROUND)), aov == 0u);
        return vec4<f32>(background, 1.0);
    }
    let p = ro + rd * m.t;
    let n = sdfc_normal(p, inp);
    if (aov == 3u) {
        return vec4<f32>(n * 0.5 + vec3<f32>(0.5), 1.0);
    }
    let colour = sdfc_shade_surface(p, n, rd, m.t, sdfc_material(sdfc_hit(p, inp).material), inp);
    return vec4<f32>(sdfc_linear_to_srgb(sdfc_tonemap(colour)), 1.0);
}
