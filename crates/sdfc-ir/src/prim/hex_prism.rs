//! `hex_prism(radius, height)`: a hexagonal prism on the Y axis (IQ's formula).

use super::*;
use crate::params::{Domain, ParamSpec};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    let (r, h) = (a[0], a[1] / 2.0);
    // The hexagon in IQ's xy plane is our xz plane; IQ's z axis is our y.
    let k = [-0.866_025_403_784_438_6, 0.5, 0.577_350_269_189_625_8];
    let mut q = [p[0].abs(), p[2].abs(), p[1].abs()];
    let d = (q[0] * k[0] + q[1] * k[1]).min_f(0.0) * 2.0;
    q[0] = q[0] - d * k[0];
    q[1] = q[1] - d * k[1];
    let cx = math::clamp(q[0], r * -k[2], r * k[2]);
    let dx = math::len2(q[0] - cx, q[1] - r) * math::sign(q[1] - r);
    let dy = q[2] - h;
    dx.max(dy).min_f(0.0) + math::len2(dx.max_f(0.0), dy.max_f(0.0))
}

pub const DEF: PrimDef = PrimDef {
    name: "hex_prism",
    summary: "A hexagonal prism on the Y axis; `radius` is from the centre to a flat side, two flat sides face ±Z.",
    params: &[ParamSpec::num("radius").domain(Domain::NonNegative), ParamSpec::num("height").domain(Domain::NonNegative)],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| {
        let r = mag(&a[0]);
        Aabb::symmetric([r * 2.0 / 3f64.sqrt(), mag(&a[1]) / 2.0, r])
    },
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_hex_prism(p: vec3<f32>, radius: f32, height: f32) -> f32 {
    let k = vec3<f32>(-0.8660254, 0.5, 0.57735027);
    var q = abs(vec3<f32>(p.x, p.z, p.y));
    q = vec3<f32>(q.xy - 2.0 * min(dot(k.xy, q.xy), 0.0) * k.xy, q.z);
    let dx = length(q.xy - vec2<f32>(clamp(q.x, -k.z * radius, k.z * radius), radius)) * sign(q.y - radius);
    let d = vec2<f32>(dx, q.z - height * 0.5);
    return min(max(d.x, d.y), 0.0) + length(max(d, vec2<f32>(0.0)));
}
",
    cullable: true,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};
