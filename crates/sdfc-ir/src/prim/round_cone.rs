//! `round_cone(radius, height, top = 0)`: the convex hull of two balls on the Y axis (Inigo
//! Quilez's round cone, centred on the origin).

use super::*;
use crate::params::{Domain, ParamSpec};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    let (r1, h, r2) = (a[0], a[1], a[2]);
    let q = [math::len2(p[0], p[2]), p[1] + h / 2.0];
    let bottom = math::len2(q[0], q[1]) - r1;
    let top = math::len2(q[0], q[1] - h) - r2;
    (r1 - r2).abs().if_lt(
        h,
        || {
            let b = (r1 - r2) / h;
            let c = (b * b).from_f(1.0).sqrt();
            let k = -b * q[0] + c * q[1];
            k.if_neg(|| bottom, || (c * h).if_lt(k, || top, || c * q[0] + b * q[1] - r1))
        },
        // One ball holds the other: the hull is the larger ball.
        || bottom.min(top),
    )
}

pub const DEF: PrimDef = PrimDef {
    name: "round_cone",
    summary: "The convex hull of a ball of `radius` centred at y = −height/2 and a ball of radius `top` centred at y = +height/2.",
    params: &[
        ParamSpec::num("radius").domain(Domain::NonNegative),
        ParamSpec::num("height").domain(Domain::NonNegative),
        ParamSpec::num("top").default(0.0).domain(Domain::NonNegative),
    ],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [true, false, true],
    bounds: |a| {
        let (r1, h, r2) = (mag(&a[0]), mag(&a[1]), mag(&a[2]));
        let r = r1.max(r2);
        Aabb { min: [-r, -h / 2.0 - r1, -r], max: [r, h / 2.0 + r2, r] }
    },
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_round_cone(p: vec3<f32>, radius: f32, height: f32, top: f32) -> f32 {
    let q = vec2<f32>(length(p.xz), p.y + height * 0.5);
    let lower = length(q) - radius;
    let upper = length(q - vec2<f32>(0.0, height)) - top;
    if (height <= abs(radius - top)) {
        return min(lower, upper);
    }
    let b = (radius - top) / height;
    let c = sqrt(1.0 - b * b);
    let k = dot(q, vec2<f32>(-b, c));
    if (k < 0.0) {
        return lower;
    }
    if (k > c * height) {
        return upper;
    }
    return dot(q, vec2<f32>(c, b)) - radius;
}
",
    cullable: true,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};
