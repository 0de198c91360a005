// ---- compute tracer: what `sdfc render` runs ------------------------------------------------
// Frame uniforms: everything that changes between dispatches of one compiled scene.
// The camera is the one of the frame's instant, computed by the host (`Scene::view_at`, or the
// command line's override), so a moving camera needs no recompile.
struct SdfcFrame {
    width: u32,
    height: u32,
    tile_x: u32,
    tile_y: u32,
    time: f32,
    aov: u32,
    samples: u32,
    tile_width: u32,
    camera_position: vec3<f32>,
    tan_half_fov: f32,
    camera_forward: vec3<f32>,
    // The lens: the distance in focus, the aperture (a radius; 0 is a pinhole) and the height of
    // an orthographic view (0: perspective).
    focus: f32,
    camera_right: vec3<f32>,
    aperture: f32,
    camera_up: vec3<f32>,
    ortho: f32,
    params: array<vec4<f32>, SDFC_PARAM_VEC4S>,
}

@group(0) @binding(0) var<uniform> sdfc_frame: SdfcFrame;
@group(0) @binding(1) var<storage, read_write> sdfc_pixels: array<u32>;
// The grids of culled unions (`emit::cull_data`).
@group(0) @binding(2) var<storage, read> sdfc_cull: array<u32>;
// The frame's screen-space work lists (`emit::screen_data`): which children of the culled union
// camera rays march each 8x8 tile of pixels can meet.
@group(0) @binding(3) var<storage, read> sdfc_screen: array<u32>;

const SDFC_AOV_COLOR: u32 = 0u;
const SDFC_AOV_MASK: u32 = 1u;
const SDFC_AOV_DEPTH: u32 = 2u;
const SDFC_AOV_NORMAL: u32 = 3u;
const SDFC_AOV_STEPS: u32 = 4u;
const SDFC_AOV_MATERIAL: u32 = 5u;
// The raw number of tracer steps of the pixel's centre ray, for statistics.
const SDFC_AOV_STEP_COUNT: u32 = 6u;
// Primitive evaluations while marching the centre ray; non-zero only in the counting tracer
// (`emit_compute_counting`), which increments this counter.
const SDFC_AOV_PRIM_EVALS: u32 = 7u;
// The transmittance of the volumes along the centre ray, 0..=65535.
const SDFC_AOV_TRANSMITTANCE: u32 = 8u;
var<private> sdfc_prim_evals: u32;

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
    // Past the tile's right edge a thread's index would wrap into the next row (a region's tile
    // can end before the frame does).
    if (gid.x >= sdfc_frame.tile_width || x >= sdfc_frame.width || y >= sdfc_frame.height) {
        return;
    }
    sdfc_screen_select(x, y);
    let inp0 = sdfc_frame_inputs();
    let size = vec2<f32>(f32(sdfc_frame.width), f32(sdfc_frame.height));
    let f = sdfc_frame;
    let cam = SdfcCamera(f.camera_position, f.camera_forward, f.camera_right, f.camera_up, f.tan_half_fov);
    let index = gid.y * sdfc_frame.tile_width + gid.x;
    let aov = sdfc_frame.aov;
    // Colour takes stratified sub-pixel samples from the R2 low-discrepancy sequence
    // (deterministic); the other outputs one sample at the pixel centre. Every output comes
    // from the one march and the one normal below, so that each is compiled once.
    let n = select(1u, max(sdfc_frame.samples, 1u), aov == SDFC_AOV_COLOR);
    var acc = vec3<f32>(0.0);
    var out = 0u;
    for (var s = 0u; s < n; s = s + 1u) {
        var off = vec2<f32>(0.5);
        if (n > 1u) {
            off = fract(vec2<f32>(0.5) + f32(s) * vec2<f32>(0.7548776662, 0.5698402910));
        }
        // The sample's ray through the lens (sdfc_lens_ray), at its instant of the exposure.
        var lens = vec2<f32>(0.0);
        if (n > 1u) {
            lens = fract(vec2<f32>(0.75, 0.25) + f32(s) * vec2<f32>(0.5698402910, 0.7548776662));
        }
        let ray = sdfc_lens_ray(cam, vec2<f32>(f32(x), f32(y)) + off, size, f.ortho, f.aperture, f.focus, lens);
        let ro = ray.origin;
        let rd = ray.direction;
        var inp = inp0;
        inp.time = inp0.time + SDFC_SHUTTER * f32(s) / f32(n);
        sdfc_prim_evals = 0u;
        let m = sdfc_march(ro, rd, inp);
        var vol = SdfcVolume(vec3<f32>(0.0), 1.0, 0u);
        if (SDFC_HAS_VOLUME && (aov == SDFC_AOV_COLOR || aov == SDFC_AOV_TRANSMITTANCE || aov == SDFC_AOV_STEPS || aov == SDFC_AOV_STEP_COUNT)) {
            vol = sdfc_volume_march(ro, rd, select(SDFC_MAX_DISTANCE, m.t, m.hit), sdfc_volume_jitter(x, y, s), inp);
        }
        var colour = sdfc_background(rd, inp);
        if (m.hit && (aov == SDFC_AOV_COLOR || aov == SDFC_AOV_NORMAL || aov == SDFC_AOV_MATERIAL)) {
            let p = ro + rd * m.t;
            var normal = vec3<f32>(0.0);
            if (aov != SDFC_AOV_MATERIAL) {
                normal = sdfc_normal(p, inp);
            }
            var h = SdfcHitAt(0.0, 0u, p);
            if (aov != SDFC_AOV_NORMAL) {
                h = sdfc_hit_at(p, inp);
            }
            let id = h.material;
            if (aov == SDFC_AOV_COLOR) {
                colour = sdfc_shade_surface(p, normal, rd, m.t, sdfc_material_at(id, h.point, inp), inp);
            } else if (aov == SDFC_AOV_NORMAL) {
                out = sdfc_pack(normal * 0.5 + vec3<f32>(0.5));
            } else {
                let h = fract(sin(vec3<f32>(f32(id) * 12.9898 + 1.0, f32(id) * 78.233 + 2.0, f32(id) * 37.719 + 3.0)) * 43758.5453);
                out = sdfc_pack(select(h * 0.8 + vec3<f32>(0.2), vec3<f32>(0.5), id == 0u));
            }
        }
        colour = colour * vol.transmittance + vol.light;
        if (aov == SDFC_AOV_TRANSMITTANCE) {
            out = u32(clamp(vol.transmittance, 0.0, 1.0) * 65535.0 + 0.5);
        } else if (aov == SDFC_AOV_PRIM_EVALS) {
            out = sdfc_prim_evals;
        } else if (aov == SDFC_AOV_MASK) {
            out = select(0u, 0xffffffffu, m.hit);
        } else if (aov == SDFC_AOV_DEPTH) {
            out = u32(clamp(m.t / SDFC_MAX_DISTANCE, 0.0, 1.0) * 65535.0 + 0.5);
        } else if (aov == SDFC_AOV_STEP_COUNT) {
            out = m.steps + vol.steps;
        } else if (aov == SDFC_AOV_STEPS) {
            out = sdfc_pack(sdfc_heat(f32(m.steps + vol.steps) / f32(SDFC_MAX_STEPS)));
        } else if (!m.hit && (aov == SDFC_AOV_NORMAL || aov == SDFC_AOV_MATERIAL)) {
            out = sdfc_pack(vec3<f32>(0.0));
        }
        acc = acc + sdfc_tonemap(colour);
    }
    if (aov == SDFC_AOV_COLOR) {
        out = sdfc_pack(sdfc_linear_to_srgb(acc / f32(n)));
    }
    sdfc_pixels[index] = out;
}

struct SdfcRay {
    origin: vec3<f32>,
    direction: vec3<f32>,
}

// The ray of a thin-lens camera through pixel centre px: the pinhole ray (or, with ortho > 0,
// the orthographic one: from the pixel's point on a view ortho high, along forward) bent to
// pass through its point in the plane at distance focus along forward from lens point
// aperture * (sqrt(u) cos 2πv, sqrt(u) sin 2πv) in the right-up plane, for lens = (u, v).
fn sdfc_lens_ray(cam: SdfcCamera, px: vec2<f32>, size: vec2<f32>, ortho: f32, aperture: f32, focus: f32, lens: vec2<f32>) -> SdfcRay {
    var origin = cam.position;
    var dir = sdfc_ray(cam, px, size);
    if (ortho > 0.0) {
        let x = (2.0 * px.x / size.x - 1.0) * (size.x / size.y) * 0.5 * ortho;
        let y = (1.0 - 2.0 * px.y / size.y) * 0.5 * ortho;
        origin = cam.position + x * cam.right + y * cam.up;
        dir = cam.forward;
    }
    if (aperture > 0.0) {
        let through = origin + dir * (focus / dot(dir, cam.forward));
        let r = aperture * sqrt(lens.x);
        let a = 6.2831853 * lens.y;
        origin = origin + r * (cos(a) * cam.right + sin(a) * cam.up);
        dir = normalize(through - origin);
    }
    return SdfcRay(origin, dir);
}
