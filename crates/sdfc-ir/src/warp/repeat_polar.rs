//! `.repeat_polar(n)`: `n` copies around the Y axis; the shape as given is the copy at angle 0
//! (contract §7).

use super::*;

pub const DEF: WarpDef = WarpDef {
    name: "repeat_polar",
    summary: "`n` copies around the Y axis.",
    params: &[ParamSpec::num("n").constant()],
    lifts_profile: false,
    exact: true,
    check: |a| match a[0] {
        Some(n) if n.fract() != 0.0 || n < 1.0 => {
            Err(ArgProblem { param: 0, message: format!("repeat_polar needs a whole number of at least 1, found {n}") })
        }
        _ => Ok(()),
    },
    identity: |_| false,
    lipschitz: isometry,
    bounds,
    value_box: |a, c| Some(bounds(a, c)),
    keeps_symmetry: false,
    scale_free: true,
    map: map::<f64>,
    rest: None,
    map_expr: |a, p| map(a, p),
    rest_expr: None,
    wgsl: "fn sdfc_warp_repeat_polar(p: vec3<f32>, n: f32) -> vec3<f32> {
    let sector = 6.2831853 / n;
    let a0 = atan2(p.z, p.x);
    let a = a0 - sector * round(a0 / sector);
    let r = length(p.xz);
    return vec3<f32>(r * cos(a), p.y, r * sin(a));
}
",
    example: "box([0.5, 0.8, 0.3]).translate([1.2, 0, 0]).repeat_polar(5)",
};

/// Every copy lies within the child's radius about the Y axis.
fn bounds(_: &[Interval], c: &Aabb) -> Aabb {
    let r = c.radius_xz();
    Aabb { min: [-r, c.min[1], -r], max: [r, c.max[1], r] }
}

#[inline(always)]
fn map<R: Real>(a: &[R], p: [R; 3]) -> [R; 3] {
    let s = a[0].lit(std::f64::consts::TAU) / a[0];
    let t = p[2].atan2(p[0]);
    let t = t - s * (t / s).round();
    let r = (p[0] * p[0] + p[2] * p[2]).sqrt();
    [r * t.cos(), p[1], r * t.sin()]
}
