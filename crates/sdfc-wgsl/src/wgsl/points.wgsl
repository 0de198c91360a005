// ---- point evaluation --------------------------------------------------------------------
// The distance at a list of points: the GPU side of `sdfc eval --gpu` and of the tests that hold
// the emitted WGSL to the f64 evaluator. `sdfc_eval_inputs` builds `SdfcInputs` from the
// uniforms' params.
struct SdfcEvalFrame {
    count: u32,
    time: f32,
    _pad0: u32,
    _pad1: u32,
    params: array<vec4<f32>, SDFC_PARAM_VEC4S>,
}

@group(0) @binding(0) var<uniform> sdfc_eval: SdfcEvalFrame;
@group(0) @binding(1) var<storage, read> sdfc_points: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> sdfc_out: array<f32>;

@compute @workgroup_size(64, 1, 1)
fn sdfc_eval_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= sdfc_eval.count) {
        return;
    }
    sdfc_out[gid.x] = sdfc_distance(sdfc_points[gid.x].xyz, sdfc_eval_inputs());
}
