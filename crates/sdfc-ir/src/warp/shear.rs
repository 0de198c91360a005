//! `.shear(k)`: slants the shape along X by `k` units per unit of height, the point `[x, y, z]`
//! of the shape moving to `[x + k · y, y, z]`; the child is evaluated at `[p.x - k · p.y, p.y, p.z]`.
//! A bound: the map's Jacobian `[[1, -k], [0, 1]]` stretches by at most its largest singular
//! value `(|k| + √(k² + 4)) / 2`, the factor on the Lipschitz bound.

use super::*;

pub const DEF: WarpDef = WarpDef {
    name: "shear",
    summary: "Slants the shape along X by `k` per unit of height: `[x, y, z]` moves to `[x + k · y, y, z]` (a bound).",
    params: &[ParamSpec::num("k")],
    lifts_profile: false,
    exact: false,
    check: no_check,
    identity: |a| all_const(a, 0.0),
    lipschitz: |a, _| rate_lipschitz(&a[0], 1.0, 1.0, shear_norm),
    bounds,
    // The slanted distance is not the distance to the slanted box.
    value_box: |_, _| None,
    keeps_symmetry: false,
    scale_free: true,
    map: map::<f64>,
    rest: None,
    map_expr: |a, p| map(a, p),
    rest_expr: None,
    wgsl: "fn sdfc_warp_shear(p: vec3<f32>, k: f32) -> vec3<f32> {
    return vec3<f32>(p.x - k * p.y, p.y, p.z);
}
",
    example: "box([0.5, 0.8, 0.4]).shear(0.6)",
};

/// `x = q.x + k · y` over the child's box and the interval of `k`.
fn bounds(a: &[Interval], c: &Aabb) -> Aabb {
    let k = a[0];
    if k.lo == 0.0 && k.hi == 0.0 {
        return *c;
    }
    let products = [k.lo * c.min[1], k.lo * c.max[1], k.hi * c.min[1], k.hi * c.max[1]];
    let mut o = *c;
    if products.iter().any(|x| !x.is_finite()) {
        o.min[0] = f64::NEG_INFINITY;
        o.max[0] = f64::INFINITY;
    } else {
        o.min[0] += products.iter().copied().fold(f64::INFINITY, f64::min);
        o.max[0] += products.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    }
    o
}

#[inline(always)]
fn map<R: Real>(a: &[R], p: [R; 3]) -> [R; 3] {
    [p[0] - a[0] * p[1], p[1], p[2]]
}
