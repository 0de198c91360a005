//! `cone(radius, height, top = 0)`: a capped cone, axis Y (IQ's exact capped cone).

use super::*;
use crate::params::{Domain, ParamSpec};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    let (r1, h, r2) = (a[0], a[1] / 2.0, a[2]);
    let q = [math::len2(p[0], p[2]), p[1]];
    let k1 = [r2, h];
    let k2 = [r2 - r1, h * 2.0];
    let ca = [q[0] - q[0].min(q[1].if_neg(|| r1, || r2)), q[1].abs() - h];
    let dot2 = |v: [R; 2]| v[0] * v[0] + v[1] * v[1];
    let t = (((k1[0] - q[0]) * k2[0] + (k1[1] - q[1]) * k2[1]) / dot2(k2)).max_f(0.0).min_f(1.0);
    let cb = [q[0] - k1[0] + k2[0] * t, q[1] - k1[1] + k2[1] * t];
    let m = dot2(ca).min(dot2(cb)).sqrt();
    // Inside where both the side and the caps say so.
    cb[0].if_neg(|| ca[1].if_neg(|| -m, || m), || m)
}

pub const DEF: PrimDef = PrimDef {
    name: "cone",
    summary: "A capped cone on the Y axis: base radius `radius` at y = −height/2, radius `top` at y = +height/2.",
    params: &[
        ParamSpec::num("radius").domain(Domain::NonNegative),
        // The formula divides by the slant's length, zero for a flat cone without slope.
        ParamSpec::num("height").domain(Domain::Positive),
        ParamSpec::num("top").default(0.0).domain(Domain::NonNegative),
    ],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true, false, true],
    bounds: |a| {
        let r = mag(&a[0]).max(mag(&a[2]));
        Aabb::symmetric([r, mag(&a[1]) / 2.0, r])
    },
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_cone(p: vec3<f32>, radius: f32, height: f32, top: f32) -> f32 {
    let h = height * 0.5;
    let q = vec2<f32>(length(p.xz), p.y);
    let k1 = vec2<f32>(top, h);
    let k2 = vec2<f32>(top - radius, 2.0 * h);
    let ca = vec2<f32>(q.x - min(q.x, select(top, radius, q.y < 0.0)), abs(q.y) - h);
    let cb = q - k1 + k2 * clamp(dot(k1 - q, k2) / dot(k2, k2), 0.0, 1.0);
    let s = select(1.0, -1.0, cb.x < 0.0 && ca.y < 0.0);
    return s * sqrt(min(dot(ca, ca), dot(cb, cb)));
}
",
    cullable: true,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};
