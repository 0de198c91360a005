//! `menger(size = 2, iterations = 4)`: the Menger sponge (IQ's box-folding construction).

use super::*;
use crate::params::{Domain, ParamSpec};

/// The sponge of half extent 1.
#[inline(always)]
fn unit<R: Real>(p: [R; 3], iterations: u32) -> R {
    let mut d = math::sd_box(p, [p[0].lit(1.0); 3], p[0].lit(0.0));
    let mut s = 1.0;
    for _ in 0..iterations {
        let a = p.map(|c| {
            let x = c * s;
            (x - (x / 2.0).floor() * 2.0) - 1.0
        });
        s *= 3.0;
        let r = a.map(|c| (c.abs() * 3.0).from_f(1.0).abs());
        let da = r[0].max(r[1]);
        let db = r[1].max(r[2]);
        let dc = r[2].max(r[0]);
        d = d.max((da.min(db).min(dc) - 1.0) / s);
    }
    d
}

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    let h = a[0] / 2.0;
    h * unit(p.map(|c| c / h), a[1].count("menger's iterations"))
}

pub const DEF: PrimDef = PrimDef {
    name: "menger",
    summary: "The Menger sponge: the cube of full extent `size` with `iterations` levels of holes.",
    // The formula works on the sponge scaled to a half extent of 1.
    params: &[ParamSpec::num("size").default(2.0).domain(Domain::Positive), ParamSpec::int("iterations").default(4.0)],
    exactness: Exactness::Bound,
    lipschitz: 1.0,
    symmetric: [true; 3],
    bounds: |a| Aabb::symmetric([mag(&a[0]) / 2.0; 3]),
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_menger(p: vec3<f32>, size: f32, iterations: i32) -> f32 {
    let h = size * 0.5;
    let u = p / h;
    let b = abs(u) - vec3<f32>(1.0);
    var d = length(max(b, vec3<f32>(0.0))) + min(max(b.x, max(b.y, b.z)), 0.0);
    var s = 1.0;
    for (var i = 0; i < iterations; i = i + 1) {
        let x = u * s;
        let a = x - 2.0 * floor(x / 2.0) - vec3<f32>(1.0);
        s = s * 3.0;
        let r = abs(vec3<f32>(1.0) - 3.0 * abs(a));
        let da = max(r.x, r.y);
        let db = max(r.y, r.z);
        let dc = max(r.z, r.x);
        d = max(d, (min(da, min(db, dc)) - 1.0) / s);
    }
    return h * d;
}
",
    cullable: false,
    homogeneous: false,
    // The sponge is the box minus holes: `max(box, holes) ≥ box`, an exact box distance.
    above_box_distance: true,
    bounding_radius: None,
    half_space: false,
    profile: false,
};
