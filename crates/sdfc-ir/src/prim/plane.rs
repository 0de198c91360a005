//! `plane(normal = [0, 1, 0], offset = 0)`: a half-space.

use super::*;
use crate::params::{ArgTy, Default, Domain, ParamSpec};

/// The normal's length is never taken below this, so that a run-time zero normal gives the
/// constant `-offset` instead of NaN.
const MIN_NORMAL: f64 = 1e-12;

pub const DEF: PrimDef = PrimDef {
    name: "plane",
    summary: "The half-space `dot(p, normalize(normal)) < offset`.",
    params: &[
        ParamSpec { name: "normal", ty: ArgTy::Vec3, default: Default::Vec3([0.0, 1.0, 0.0]), domain: Domain::Any, constant: false },
        ParamSpec::num("offset").default(0.0),
    ],
    exactness: Exactness::Exact,
    lipschitz: 1.0,
    symmetric: [false; 3],
    bounds: |_| Aabb::INFINITE,
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: |a| match (a[0], a[1], a[2]) {
        (Some(x), Some(y), Some(z)) if x == 0.0 && y == 0.0 && z == 0.0 => {
            Err(ArgProblem { param: 0, message: "a plane's normal must not be zero".into() })
        }
        _ => Ok(()),
    },
    wgsl: "fn sdfc_plane(p: vec3<f32>, normal: vec3<f32>, offset: f32) -> f32 {
    return dot(p, normal) / max(length(normal), 1e-12) - offset;
}
",
    cullable: false,
    homogeneous: true,
    above_box_distance: false,
    bounding_radius: None,
    half_space: true,
    profile: false,
};

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    (p[0] * a[0] + p[1] * a[1] + p[2] * a[2]) / math::len(math::v3(a, 0)).max_f(MIN_NORMAL) - a[3]
}
