//! `.elongate(v)`: stretches the shape by `v` (full extra length per axis), splitting it at the
//! origin: `w = abs(p) - v / 2; d = d(sign(p) · max(w, 0)) + min(max(w.x, max(w.y, w.z)), 0)`
//! (contract §7).

use super::*;

pub const DEF: WarpDef = WarpDef {
    name: "elongate",
    summary: "Stretches the shape by `v` (full extra length per axis), splitting it at the origin.",
    params: &[ParamSpec::vec3("v")],
    lifts_profile: false,
    exact: true,
    check: no_check,
    identity: |a| all_const(a, 0.0),
    lipschitz: isometry,
    bounds,
    value_box: |a, c| Some(bounds(a, c)),
    keeps_symmetry: true,
    scale_free: false,
    map: map::<f64>,
    rest: Some(rest::<f64>),
    map_expr: |a, p| map(a, p),
    rest_expr: Some(|a, p| rest(a, p)),
    wgsl: "fn sdfc_warp_elongate(p: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return sign(p) * max(abs(p) - v * 0.5, vec3<f32>(0.0));
}
fn sdfc_warp_elongate_rest(p: vec3<f32>, v: vec3<f32>) -> f32 {
    let w = abs(p) - v * 0.5;
    return min(max(w.x, max(w.y, w.z)), 0.0);
}
",
    example: "torus(0.5, 0.2).elongate([0.4, 0.2, 0.3])",
};

/// `abs(p) - v / 2`.
fn gap<R: Real>(a: &[R], p: [R; 3]) -> [R; 3] {
    std::array::from_fn(|i| p[i].abs() - a[i] / 2.0)
}

fn bounds(a: &[Interval], c: &Aabb) -> Aabb {
    let h: [f64; 3] = std::array::from_fn(|i| a[i].magnitude() / 2.0);
    Aabb { min: std::array::from_fn(|i| c.min[i] - h[i]), max: std::array::from_fn(|i| c.max[i] + h[i]) }
}

#[inline(always)]
fn map<R: Real>(a: &[R], p: [R; 3]) -> [R; 3] {
    let w = gap(a, p);
    std::array::from_fn(|i| p[i].sign() * w[i].max_f(0.0))
}

#[inline(always)]
fn rest<R: Real>(a: &[R], p: [R; 3]) -> R {
    let w = gap(a, p);
    w[0].max(w[1]).max(w[2]).min_f(0.0)
}
