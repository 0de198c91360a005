//! `.bend(k)`: bends the shape in the XY plane; the child is evaluated at `R_z(k · x) · p`
//! (contract §7). A bound.

use super::*;

pub const DEF: WarpDef = WarpDef {
    name: "bend",
    summary: "Bends the shape in the XY plane by `k · x` degrees about +Z (a bound).",
    params: &[ParamSpec::num("k")],
    lifts_profile: false,
    exact: false,
    check: no_check,
    identity: |a| all_const(a, 0.0),
    // The Jacobian is `R (I + k w e_xᵀ)` with `w = [-y, x, 0]`, of length the point's radius
    // `r` about Z but not orthogonal to `e_x`: at most `1 + k · r` (reached at `x = 0`).
    lipschitz: |a, c| rate_lipschitz(&a[0], 1f64.to_radians(), c.radius_xy(), |s| 1.0 + s),
    bounds,
    // A turn about Z keeps the distance to the cylinder around Z that the box is.
    value_box: |a, c| Some(bounds(a, c)),
    keeps_symmetry: false,
    scale_free: false,
    map: map::<f64>,
    rest: None,
    map_expr: |a, p| map(a, p),
    rest_expr: None,
    wgsl: "fn sdfc_warp_bend(p: vec3<f32>, k: f32) -> vec3<f32> {
    let th = radians(k * p.x);
    let c = cos(th);
    let s = sin(th);
    return vec3<f32>(c * p.x - s * p.y, s * p.x + c * p.y, p.z);
}
",
    example: "box([1.6, 0.3, 0.5]).bend(30)",
};

fn bounds(_: &[Interval], c: &Aabb) -> Aabb {
    let r = c.radius_xy();
    Aabb { min: [-r, -r, c.min[2]], max: [r, r, c.max[2]] }
}

#[inline(always)]
fn map<R: Real>(a: &[R], p: [R; 3]) -> [R; 3] {
    let t = (a[0] * p[0]).to_radians();
    let (s, c) = (t.sin(), t.cos());
    [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]
}
