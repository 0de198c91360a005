//! `.revolve(offset)` of a profile (contract §5b): the profile turned about the Y axis, its x
//! measured from a circle of radius `offset`; the child is evaluated at
//! `[length(p.xz) - offset, p.y, 0]`.

use super::*;

pub const DEF: WarpDef = WarpDef {
    name: "revolve",
    summary: "Lifts a profile into a solid: the profile turned about the Y axis, its x measured from a circle of radius `offset` (exact when the profile is).",
    params: &[ParamSpec::num("offset").default(0.0)],
    lifts_profile: true,
    exact: true,
    check: no_check,
    identity: |_| false,
    lipschitz: isometry,
    bounds,
    // Each point of the profile's box is a meridian's point at its radius, as long as no part
    // of the box is at a negative radius.
    value_box: |a, c| (a[0].lo >= 0.0 && c.min[0] >= -a[0].lo).then(|| bounds(a, c)),
    keeps_symmetry: false,
    scale_free: false,
    map: map::<f64>,
    rest: None,
    map_expr: |a, p| map(a, p),
    rest_expr: None,
    wgsl: "fn sdfc_warp_revolve(p: vec3<f32>, offset: f32) -> vec3<f32> {
    return vec3<f32>(length(p.xz) - offset, p.y, 0.0);
}
",
    example: "rectangle([0.4, 0.7]).onion(0.05).revolve(w)",
};

/// The profile's x is the distance from a circle of radius `offset` (at most its magnitude).
fn bounds(a: &[Interval], c: &Aabb) -> Aabb {
    let r = (c.max[0] + a[0].magnitude()).max(0.0);
    Aabb { min: [-r, c.min[1], -r], max: [r, c.max[1], r] }
}

#[inline(always)]
fn map<R: Real>(a: &[R], p: [R; 3]) -> [R; 3] {
    [(p[0] * p[0] + p[2] * p[2]).sqrt() - a[0], p[1], p[0].lit(0.0)]
}
