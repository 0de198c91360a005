//! `.twist(k)`: the cross-section at height y is turned by `k · y` degrees about +Y; the child
//! is evaluated at `transpose(R_y(k · y)) · p` (contract §7). A bound.

use super::*;

pub const DEF: WarpDef = WarpDef {
    name: "twist",
    summary: "Turns the cross-section at height y by `k · y` degrees about +Y (a bound).",
    params: &[ParamSpec::num("k")],
    lifts_profile: false,
    exact: false,
    check: no_check,
    identity: |a| all_const(a, 0.0),
    // The Jacobian is `R (I + k w e_yᵀ)` with `w` the point's turn direction, of length its
    // radius `r` and orthogonal to `e_y`: a shear by `k · r`, largest at the child's radius.
    lipschitz: |a, c| rate_lipschitz(&a[0], 1f64.to_radians(), c.radius_xz(), shear_norm),
    bounds,
    // A turn about Y keeps the distance to the cylinder around Y that the box is.
    value_box: |a, c| Some(bounds(a, c)),
    keeps_symmetry: false,
    scale_free: false,
    map: map::<f64>,
    rest: None,
    map_expr: |a, p| map(a, p),
    rest_expr: None,
    wgsl: "fn sdfc_warp_twist(p: vec3<f32>, k: f32) -> vec3<f32> {
    let th = radians(k * p.y);
    let c = cos(th);
    let s = sin(th);
    return vec3<f32>(c * p.x - s * p.z, p.y, s * p.x + c * p.z);
}
",
    example: "box([0.6, 1.6, 0.5]).twist(40)",
};

fn bounds(_: &[Interval], c: &Aabb) -> Aabb {
    let r = c.radius_xz();
    Aabb { min: [-r, c.min[1], -r], max: [r, c.max[1], r] }
}

#[inline(always)]
fn map<R: Real>(a: &[R], p: [R; 3]) -> [R; 3] {
    let t = (a[0] * p[1]).to_radians();
    let (s, c) = (t.sin(), t.cos());
    [c * p[0] - s * p[2], p[1], s * p[0] + c * p[2]]
}
