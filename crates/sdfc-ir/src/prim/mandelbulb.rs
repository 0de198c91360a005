//! `mandelbulb(power = 8, iterations = 8)`: the Mandelbulb distance estimate (pole axis Y,
//! bailout radius 2), as the conformance README writes it.

use super::*;
use crate::params::ParamSpec;

#[inline(always)]
fn formula<R: Real>(a: &[R], p: [R; 3]) -> R {
    let (power, iterations) = (a[0], a[1].count("mandelbulb's iterations"));
    let mut z = p;
    let mut dr = p[0].lit(1.0);
    for _ in 0..iterations {
        let r = math::len(z);
        // Past the bailout the point stays where it is, as a loop that stops would leave it.
        let [x, y, w, d] = r.lit(2.0).if_lt_all(
            r,
            || [z[0], z[1], z[2], dr],
            || {
                r.if_lt_all(
                    r.lit(1e-300),
                    || [p[0], p[1], p[2], r.lit(1.0)],
                    || {
                        let theta = (z[1] / r).max_f(-1.0).min_f(1.0).acos();
                        let phi = z[0].atan2(z[2]);
                        let dr = power * r.powf(power - 1.0) * dr + 1.0;
                        let zr = r.powf(power);
                        let (st, ct) = ((power * theta).sin(), (power * theta).cos());
                        let (sp, cp) = ((power * phi).sin(), (power * phi).cos());
                        [zr * st * sp + p[0], zr * ct + p[1], zr * st * cp + p[2], dr]
                    },
                )
            },
        );
        (z, dr) = ([x, y, w], d);
    }
    let r = math::len(z);
    r.if_lt(r.lit(1e-300), || r.lit(-1.0), || r.ln() * 0.5 * r / dr)
}

/// The radius outside which the estimate is positive. A point at distance `R > 1` from the
/// origin with `R^(power - 1) ≥ 2` has an orbit whose radius never falls below `R` (`|z^n + p| ≥
/// R^n - R ≥ R`), so the final `r > 1` and the estimate is positive; and any point beyond the
/// bailout radius 2 stops at once with `r > 2`. So the bulb lies within
/// `min(2, max(1, 2^(1/(power - 1))))`, about 1.10 for power 8 and 2 for power 2 or less.
pub fn radius(power: Interval) -> f64 {
    let n = power.lo;
    if n > 2.0 && n.is_finite() { (2f64.powf(1.0 / (n - 1.0))).max(1.0).min(2.0) } else { 2.0 }
}

pub const DEF: PrimDef = PrimDef {
    name: "mandelbulb",
    summary: "The Mandelbulb distance estimate with bailout radius 2 and pole axis Y.",
    params: &[ParamSpec::num("power").default(8.0), ParamSpec::int("iterations").default(8.0)],
    exactness: Exactness::Bound,
    lipschitz: 1.0,
    symmetric: [false; 3],
    bounds: |a| Aabb::symmetric([radius(a[0]); 3]),
    eval: formula::<f64>,
    expr: Some(|a, p| formula(a, p)),
    check: no_check,
    wgsl: "fn sdfc_mandelbulb(p: vec3<f32>, power: f32, iterations: i32) -> f32 {
    var z = p;
    var dr = 1.0;
    for (var i = 0; i < iterations; i = i + 1) {
        let r = length(z);
        if (r > 2.0) {
            break;
        }
        if (r < 1e-20) {
            z = p;
            dr = 1.0;
            continue;
        }
        let theta = acos(clamp(z.y / r, -1.0, 1.0));
        let phi = atan2(z.x, z.z);
        dr = power * pow(r, power - 1.0) * dr + 1.0;
        let zr = pow(r, power);
        let st = sin(power * theta);
        z = zr * vec3<f32>(st * sin(power * phi), cos(power * theta), st * cos(power * phi)) + p;
    }
    let r = length(z);
    if (r < 1e-20) {
        return -1.0;
    }
    return 0.5 * log(r) * r / dr;
}
",
    cullable: false,
    homogeneous: false,
    above_box_distance: false,
    bounding_radius: None,
    half_space: false,
    profile: false,
};

#[cfg(test)]
mod tests {
    use super::*;

    /// The derived radius holds: points just outside it are outside the bulb, for several powers.
    #[test]
    fn the_bulb_lies_within_its_radius() {
        for power in [2.0, 3.0, 4.5, 8.0, 12.0] {
            let r = radius(Interval::point(power));
            for k in 0..2000 {
                let (u, v) = (k as f64 * 0.618_033_988_7 % 1.0, (k as f64 * 0.754_877_666 + 0.1) % 1.0);
                let (th, ph) = ((2.0 * u - 1.0).acos(), std::f64::consts::TAU * v);
                let dir = [th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()];
                let p = dir.map(|c| c * r * 1.0001);
                assert!(formula::<f64>(&[power, 12.0], p) > 0.0, "power {power}: inside at {p:?}, radius {r}");
            }
        }
    }
}
