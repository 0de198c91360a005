//! `pyramid(base, height)`: a square pyramid standing on the plane y = 0.

use super::*;
use crate::params::{Domain, ParamSpec};

/// Pyramid with a unit square base centred in y = 0 and its apex at (0, h, 0): IQ's formula for
/// the slanted faces, plus the base face that IQ's version ignores.
#[inline(always)]
fn unit<R: Real>(p: [R; 3], h: R) -> R {
    p[1].if_neg(
        || {
            // Below the base plane the nearest point of the solid is on the base square.
            let dx = (p[0].abs() - 0.5).max_f(0.0);
            let dz = (p[2].abs() - 0.5).max_f(0.0);
            (dx * dx + p[1] * p[1] + dz * dz).sqrt()
        },
        || {
            let m2 = h * h + 0.25;
            let py = p[1];
            // The nearer of the x and z faces: the larger coordinate is x.
            let (px, pz) = (p[0].abs().max(p[2].abs()) - 0.5, p[0].abs().min(p[2].abs()) - 0.5);
            let q = [pz, h * py - px * 0.5, h * px + py * 0.5];
            let s = (-q[0]).max_f(0.0);
            let t = ((q[1] - pz * 0.5) / (m2 + 0.25)).max_f(0.0).min_f(1.0);
            let a = m2 * (q[0] + s) * (q[0] + s) + q[1] * q[1];
            let b = m2 * (q[0] + t * 0.5) * (q[0] + t * 0.5) + (q[1] - m2 * t) * (q[1] - m2 * t);
            let d2 = py.lit(0.0).if_lt(q[1].min(-q[0] * m2 - q[1] * 0.5), || py.lit(0.0), || a.min(b));
            let d = ((d2 + q[2] * q[2]) / m2).sqrt() * math::sign(q[2].max(-py));
            // Inside, the base face may be nearer than the slanted ones.
            d.if_neg(|| d.max(-py), || d)
        },
    )
}

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    a[0] * unit(p.map(|c| c / a[0]), a[1] / a[0])
}

pub const DEF: PrimDef = PrimDef {
    name: "pyramid",
    summary: "A square base of side `base` centred in the plane y = 0, with its apex at (0, height, 0).",
    // The formula works on the pyramid scaled to a unit base.
    params: &[ParamSpec::num("base").domain(Domain::Positive), ParamSpec::num("height").domain(Domain::Positive)],
    exactness: Exactness::ExactOutside,
    lipschitz: 1.0,
    symmetric: [true, false, true],
    bounds: |a| {
        let h = mag(&a[0]) / 2.0;
        Aabb { min: [-h, 0.0, -h], max: [h, mag(&a[1]), h] }
    },
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_pyramid(p: vec3<f32>, base: f32, height: f32) -> f32 {
    // On the pyramid scaled to a unit base, then scaled back.
    let u = p / base;
    let h = height / base;
    if (u.y < 0.0) {
        let dx = max(abs(u.x) - 0.5, 0.0);
        let dz = max(abs(u.z) - 0.5, 0.0);
        return base * sqrt(dx * dx + u.y * u.y + dz * dz);
    }
    let m2 = h * h + 0.25;
    var xz = abs(u.xz);
    if (xz.y > xz.x) {
        xz = xz.yx;
    }
    xz = xz - vec2<f32>(0.5);
    let q = vec3<f32>(xz.y, h * u.y - 0.5 * xz.x, h * xz.x + 0.5 * u.y);
    let s = max(-q.x, 0.0);
    let t = clamp((q.y - 0.5 * xz.y) / (m2 + 0.25), 0.0, 1.0);
    let a = m2 * (q.x + s) * (q.x + s) + q.y * q.y;
    let b = m2 * (q.x + 0.5 * t) * (q.x + 0.5 * t) + (q.y - m2 * t) * (q.y - m2 * t);
    let d2 = select(min(a, b), 0.0, min(q.y, -q.x * m2 - q.y * 0.5) > 0.0);
    let d = sqrt((d2 + q.z * q.z) / m2) * sign(max(q.z, -u.y));
    return base * select(d, max(d, -u.y), d < 0.0);
}
",
    cullable: true,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};
