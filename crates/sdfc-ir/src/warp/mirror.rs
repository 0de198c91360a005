//! `.mirror(v)`: on each axis whose component of `v` is not 0, the point's coordinate is
//! replaced by its absolute value (contract §7).

use super::*;

pub const DEF: WarpDef = WarpDef {
    name: "mirror",
    summary: "Reflects the positive half onto the negative half on each axis whose component is not 0.",
    params: &[ParamSpec::vec3("v").constant()],
    lifts_profile: false,
    exact: true,
    check: no_check,
    identity: |a| all_const(a, 0.0),
    lipschitz: isometry,
    bounds,
    value_box: |a, c| Some(bounds(a, c)),
    keeps_symmetry: true,
    scale_free: true,
    map: map::<f64>,
    rest: None,
    map_expr: |a, p| map(a, p),
    rest_expr: None,
    wgsl: "fn sdfc_warp_mirror(p: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return select(p, abs(p), v != vec3<f32>(0.0));
}
",
    example: "box([0.6, 0.8, 0.5]).translate([0.5, 0.2, 0.3]).mirror([1, 0, 1])",
};

/// A mirrored axis holds the child's positive half and its reflection.
fn bounds(a: &[Interval], c: &Aabb) -> Aabb {
    let mut o = *c;
    for i in 0..3 {
        let m = c.max[i].max(0.0);
        if a[i].lo == 0.0 && a[i].hi == 0.0 {
            continue;
        }
        if a[i].contains(0.0) {
            // Mirrored or not, as the run goes.
            o.min[i] = c.min[i].min(-m);
            o.max[i] = c.max[i].max(m);
        } else {
            o.min[i] = -m;
            o.max[i] = m;
        }
    }
    o
}

#[inline(always)]
fn map<R: Real>(a: &[R], p: [R; 3]) -> [R; 3] {
    // An axis is mirrored where its flag is not 0: where `-|flag| < 0`.
    std::array::from_fn(|i| (-a[i].abs()).if_neg(|| p[i].abs(), || p[i]))
}
