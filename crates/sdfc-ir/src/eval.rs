//! The CPU evaluator: the scene's distance (and material) at a point, in f64.
//!
//! It is the reference the GPU is tested against, so it follows the contract's formulas literally
//! (§5–§7), unscaled by any Lipschitz factor. The WGSL emitter writes the same formulas; keep the
//! two in step (the conformance tests compare both with the float64 reference).

use crate::expr::{EvalEnv, ExprId};
use crate::scene::*;

pub type P3 = [f64; 3];

/// Evaluates one scene with fixed run-time inputs (`time`, params).
pub struct Evaluator<'s> {
    pub scene: &'s Scene,
    pub time: f64,
    pub params: Vec<f64>,
}

impl<'s> Evaluator<'s> {
    /// An evaluator at `time = 0` with every param at its default.
    pub fn new(scene: &'s Scene) -> Self {
        Evaluator { scene, time: 0.0, params: scene.default_params() }
    }

    fn x(&self, e: ExprId, p: P3) -> f64 {
        self.scene.exprs.eval(e, &EvalEnv { point: p, time: self.time, params: &self.params })
    }

    fn v3(&self, v: &V3, p: P3) -> P3 {
        [self.x(v[0], p), self.x(v[1], p), self.x(v[2], p)]
    }

    /// The scene's distance at `p`.
    pub fn distance(&self, p: P3) -> f64 {
        self.node(self.scene.root, p)
    }

    /// The distance at `p` and the material of the surface nearest to it.
    pub fn hit(&self, p: P3) -> (f64, MaterialId) {
        self.node_hit(self.scene.root, p)
    }

    pub fn node(&self, id: NodeId, p: P3) -> f64 {
        match &self.scene.node(id).kind {
            NodeKind::Empty => f64::INFINITY,
            NodeKind::Prim(prim) => self.prim(prim, p),
            NodeKind::Combine { op, blend, children } => {
                let mut d = self.node(children[0], p);
                for &c in &children[1..] {
                    d = self.combine(*op, blend, d, self.node(c, p), p);
                }
                d
            }
            NodeKind::Culled { children, grid } => match grid.locate(p) {
                Err(d) => d,
                Ok((cell, stand_in)) => {
                    grid.listed(cell).iter().fold(stand_in, |d, &i| d.min(self.node(children[i as usize], p)))
                }
            },
            NodeKind::Transform { transform, child } => {
                let (q, scale) = self.transform_point(transform, p);
                scale * self.node(*child, q) + self.elongate_correction(transform, p)
            }
            NodeKind::Round { radius, child } => self.node(*child, p) - self.x(*radius, p),
            NodeKind::Onion { thickness, child } => self.node(*child, p).abs() - self.x(*thickness, p),
            NodeKind::Displace { expr, child, .. } => self.node(*child, p) + self.x(*expr, p),
            NodeKind::Field { expr, .. } => self.x(*expr, p),
            NodeKind::Material { child, .. } => self.node(*child, p),
        }
    }

    fn node_hit(&self, id: NodeId, p: P3) -> (f64, MaterialId) {
        match &self.scene.node(id).kind {
            NodeKind::Material { material, child } => (self.node(*child, p), *material),
            NodeKind::Combine { op, blend, children } => {
                let (mut d, mut m) = self.node_hit(children[0], p);
                for &c in &children[1..] {
                    let (dc, mc) = self.node_hit(c, p);
                    let pick_child = match op {
                        CombineOp::Union => dc < d,
                        CombineOp::Intersection => dc > d,
                        CombineOp::Difference => -dc > d,
                    };
                    d = self.combine(*op, blend, d, dc, p);
                    if pick_child && *op != CombineOp::Difference {
                        m = mc;
                    }
                }
                (d, m)
            }
            // The nearest listed child closer than the stand-in gives the material (as on the
            // GPU); with none, the point is far from every surface and any material will do.
            NodeKind::Culled { children, grid } => match grid.locate(p) {
                Err(d) => (d, MaterialId(0)),
                Ok((cell, stand_in)) => grid.listed(cell).iter().fold(
                    (stand_in, MaterialId(0)),
                    |(d, m), &i| {
                        let (dc, mc) = self.node_hit(children[i as usize], p);
                        if dc < d { (dc, mc) } else { (d, m) }
                    },
                ),
            },
            NodeKind::Transform { transform, child } => {
                let (q, scale) = self.transform_point(transform, p);
                let (d, m) = self.node_hit(*child, q);
                (scale * d + self.elongate_correction(transform, p), m)
            }
            NodeKind::Round { child, .. } | NodeKind::Onion { child, .. } | NodeKind::Displace { child, .. } => {
                let (_, m) = self.node_hit(*child, p);
                (self.node(id, p), m)
            }
            _ => (self.node(id, p), MaterialId(0)),
        }
    }

    fn combine(&self, op: CombineOp, blend: &Blend, a: f64, b: f64, p: P3) -> f64 {
        // Intersection and difference are unions of negated operands (contract §6).
        let (sa, sb, flip) = match op {
            CombineOp::Union => (a, b, false),
            CombineOp::Intersection => (-a, -b, true),
            CombineOp::Difference => (-a, b, true),
        };
        let u = match blend {
            Blend::Hard => sa.min(sb),
            Blend::Smooth(k) => smooth_union(sa, sb, self.x(*k, p)),
            Blend::Chamfer(k) => chamfer_union(sa, sb, self.x(*k, p)),
            Blend::Round(k) => round_union(sa, sb, self.x(*k, p)),
            Blend::Stairs { radius, steps } => stairs_union(sa, sb, self.x(*radius, p), self.x(*steps, p)),
        };
        if flip { -u } else { u }
    }

    /// The point the child is evaluated at, and the factor its distance is multiplied by.
    pub fn transform_point(&self, t: &Transform, p: P3) -> (P3, f64) {
        match t {
            Transform::Translate(v) => {
                let v = self.v3(v, p);
                ([p[0] - v[0], p[1] - v[1], p[2] - v[2]], 1.0)
            }
            Transform::Rotate(m) => {
                let m: [f64; 9] = std::array::from_fn(|i| self.x(m[i], p));
                // transpose(R) · p
                (
                    [
                        m[0] * p[0] + m[3] * p[1] + m[6] * p[2],
                        m[1] * p[0] + m[4] * p[1] + m[7] * p[2],
                        m[2] * p[0] + m[5] * p[1] + m[8] * p[2],
                    ],
                    1.0,
                )
            }
            Transform::Scale(s) => {
                let s = self.x(*s, p);
                (p.map(|c| c / s), s)
            }
            Transform::ScaleVec(v) => {
                let s = self.v3(v, p);
                ([p[0] / s[0], p[1] / s[1], p[2] / s[2]], s[0].min(s[1]).min(s[2]))
            }
            Transform::Mirror(axes) => {
                let mut q = p;
                for i in 0..3 {
                    if axes[i] {
                        q[i] = q[i].abs();
                    }
                }
                (q, 1.0)
            }
            Transform::Repeat(spacing) => {
                let mut q = p;
                for i in 0..3 {
                    if let Some(s) = spacing[i] {
                        let s = self.x(s, p);
                        q[i] = p[i] - s * (p[i] / s).round_ties_even();
                    }
                }
                (q, 1.0)
            }
            Transform::RepeatCount { spacing, count } => {
                let mut q = p;
                for i in 0..3 {
                    if let Some(s) = spacing[i] {
                        let s = self.x(s, p);
                        let n = self.x(count[i], p);
                        let h = (n - 1.0) / 2.0;
                        let cell = ((p[i] / s + h).round_ties_even()).clamp(0.0, n - 1.0) - h;
                        q[i] = p[i] - s * cell;
                    }
                }
                (q, 1.0)
            }
            Transform::RepeatPolar(n) => {
                let n = self.x(*n, p);
                let s = std::f64::consts::TAU / n;
                let mut a = p[2].atan2(p[0]);
                a -= s * (a / s).round_ties_even();
                let r = (p[0] * p[0] + p[2] * p[2]).sqrt();
                ([r * a.cos(), p[1], r * a.sin()], 1.0)
            }
            Transform::Twist(k) => {
                let th = (self.x(*k, p) * p[1]).to_radians();
                let (s, c) = th.sin_cos();
                ([c * p[0] - s * p[2], p[1], s * p[0] + c * p[2]], 1.0)
            }
            Transform::Bend(k) => {
                let th = (self.x(*k, p) * p[0]).to_radians();
                let (s, c) = th.sin_cos();
                ([c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]], 1.0)
            }
            Transform::Rigid { rotation, translation } => {
                let t = self.v3(translation, p);
                let m: [f64; 9] = std::array::from_fn(|i| self.x(rotation[i], p));
                let d = [p[0] - t[0], p[1] - t[1], p[2] - t[2]];
                (
                    [
                        m[0] * d[0] + m[3] * d[1] + m[6] * d[2],
                        m[1] * d[0] + m[4] * d[1] + m[7] * d[2],
                        m[2] * d[0] + m[5] * d[1] + m[8] * d[2],
                    ],
                    1.0,
                )
            }
            Transform::Elongate(v) => {
                let v = self.v3(v, p);
                let mut q = [0.0; 3];
                for i in 0..3 {
                    let w = p[i].abs() - v[i] / 2.0;
                    q[i] = sign(p[i]) * w.max(0.0);
                }
                (q, 1.0)
            }
        }
    }

    /// The term elongate adds after evaluating its child: `min(max(w.x, w.y, w.z), 0)`.
    fn elongate_correction(&self, t: &Transform, p: P3) -> f64 {
        match t {
            Transform::Elongate(v) => {
                let v = self.v3(v, p);
                let w: [f64; 3] = std::array::from_fn(|i| p[i].abs() - v[i] / 2.0);
                w[0].max(w[1]).max(w[2]).min(0.0)
            }
            _ => 0.0,
        }
    }

    fn prim(&self, prim: &Prim, p: P3) -> f64 {
        let x = |e: &ExprId| self.x(*e, p);
        match prim {
            Prim::Sphere { radius } => len(p) - x(radius),
            Prim::Box { size, radius } => {
                let s = self.v3(size, p);
                sd_box(p, s.map(|c| c / 2.0), x(radius))
            }
            Prim::BoxFrame { size, thickness } => sd_box_frame(p, self.v3(size, p).map(|c| c / 2.0), x(thickness) / 2.0),
            Prim::Torus { major, minor } => {
                let q = [(p[0] * p[0] + p[2] * p[2]).sqrt() - x(major), p[1]];
                (q[0] * q[0] + q[1] * q[1]).sqrt() - x(minor)
            }
            Prim::Link { length, major, minor } => {
                let le = x(length) / 2.0;
                let qy = (p[1].abs() - le).max(0.0);
                let a = (p[0] * p[0] + qy * qy).sqrt() - x(major);
                (a * a + p[2] * p[2]).sqrt() - x(minor)
            }
            Prim::Cylinder { radius, height } => {
                let d = [(p[0] * p[0] + p[2] * p[2]).sqrt() - x(radius), p[1].abs() - x(height) / 2.0];
                d[0].max(d[1]).min(0.0) + (d[0].max(0.0).powi(2) + d[1].max(0.0).powi(2)).sqrt()
            }
            Prim::Cone { radius, height, top } => sd_capped_cone(p, x(height) / 2.0, x(radius), x(top)),
            Prim::Capsule { radius, height } => {
                let h = x(height) / 2.0;
                let q = [p[0], p[1] - p[1].clamp(-h, h), p[2]];
                len(q) - x(radius)
            }
            Prim::Plane { normal, offset } => {
                let n = self.v3(normal, p);
                let l = len(n);
                (p[0] * n[0] + p[1] * n[1] + p[2] * n[2]) / l - x(offset)
            }
            Prim::Ellipsoid { radii } => {
                let r = self.v3(radii, p);
                let k0 = len([p[0] / r[0], p[1] / r[1], p[2] / r[2]]);
                // A 1-Lipschitz bound (IQ's k0 (k0 - 1) / k1 is not): |∇ |p / r|| ≤ 1 / min(r).
                (k0 - 1.0) * r[0].min(r[1]).min(r[2])
            }
            Prim::Octahedron { radius } => sd_octahedron(p, x(radius)),
            Prim::HexPrism { radius, height } => sd_hex_prism([p[0], p[2], p[1]], x(radius), x(height) / 2.0),
            Prim::TriPrism { radius, height } => {
                let r = x(radius);
                let k = 3f64.sqrt() / 2.0;
                (p[1].abs() - x(height) / 2.0).max((p[0].abs() * k + p[2] * 0.5).max(-p[2]) - r)
            }
            Prim::Pyramid { base, height } => {
                let b = x(base);
                b * sd_pyramid(p.map(|c| c / b), x(height) / b)
            }
            Prim::Gyroid { scale, thickness } => {
                let s = x(scale);
                let q = p.map(|c| c * s);
                let g = q[0].sin() * q[1].cos() + q[1].sin() * q[2].cos() + q[2].sin() * q[0].cos();
                (g.abs() - x(thickness)) / (s * 3f64.sqrt())
            }
            Prim::Mandelbulb { power, iterations } => sd_mandelbulb(p, x(power), *iterations),
            Prim::Menger { size, iterations } => {
                let h = x(size) / 2.0;
                h * sd_menger(p.map(|c| c / h), *iterations)
            }
            Prim::Sierpinski { size, iterations } => {
                let s = x(size);
                s * sd_sierpinski(p.map(|c| c / s), *iterations)
            }
        }
    }
}

fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

fn len(p: P3) -> f64 {
    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
}

pub fn smooth_union(a: f64, b: f64, k: f64) -> f64 {
    if k <= 0.0 {
        return a.min(b);
    }
    let h = (0.5 + 0.5 * (b - a) / k).clamp(0.0, 1.0);
    b + (a - b) * h - k * h * (1.0 - h)
}

pub fn chamfer_union(a: f64, b: f64, k: f64) -> f64 {
    a.min(b).min((a + b - k) * 0.5f64.sqrt())
}

pub fn round_union(a: f64, b: f64, k: f64) -> f64 {
    let u = [(k - a).max(0.0), (k - b).max(0.0)];
    k.max(a.min(b)) - (u[0] * u[0] + u[1] * u[1]).sqrt()
}

/// hg_sdf's `fOpUnionStairs`.
pub fn stairs_union(a: f64, b: f64, r: f64, n: f64) -> f64 {
    if r <= 0.0 || n < 1.0 {
        return a.min(b);
    }
    let s = r / n;
    let u = b - r;
    let m = (u - a + s) - 2.0 * s * ((u - a + s) / (2.0 * s)).floor();
    a.min(b).min(0.5 * (u + a + (m - s).abs()))
}

/// Box of half extents `b` with edges rounded by `r` (outer size kept).
pub fn sd_box(p: P3, b: P3, r: f64) -> f64 {
    let q = [p[0].abs() - b[0] + r, p[1].abs() - b[1] + r, p[2].abs() - b[2] + r];
    len(q.map(|c| c.max(0.0))) + q[0].max(q[1]).max(q[2]).min(0.0) - r
}

fn sd_box_frame(p: P3, b: P3, e: f64) -> f64 {
    let p = [p[0].abs() - b[0], p[1].abs() - b[1], p[2].abs() - b[2]];
    let q = [(p[0] + e).abs() - e, (p[1] + e).abs() - e, (p[2] + e).abs() - e];
    let part = |a: f64, b: f64, c: f64| len([a.max(0.0), b.max(0.0), c.max(0.0)]) + a.max(b.max(c)).min(0.0);
    part(p[0], q[1], q[2]).min(part(q[0], p[1], q[2])).min(part(q[0], q[1], p[2]))
}

/// IQ's exact capped cone: half height `h`, radius `r1` at y = -h, `r2` at y = +h.
fn sd_capped_cone(p: P3, h: f64, r1: f64, r2: f64) -> f64 {
    let q = [(p[0] * p[0] + p[2] * p[2]).sqrt(), p[1]];
    let k1 = [r2, h];
    let k2 = [r2 - r1, 2.0 * h];
    let ca = [q[0] - q[0].min(if q[1] < 0.0 { r1 } else { r2 }), q[1].abs() - h];
    let dot2 = |v: [f64; 2]| v[0] * v[0] + v[1] * v[1];
    let t = (((k1[0] - q[0]) * k2[0] + (k1[1] - q[1]) * k2[1]) / dot2(k2)).clamp(0.0, 1.0);
    let cb = [q[0] - k1[0] + k2[0] * t, q[1] - k1[1] + k2[1] * t];
    let s = if cb[0] < 0.0 && ca[1] < 0.0 { -1.0 } else { 1.0 };
    s * dot2(ca).min(dot2(cb)).sqrt()
}

fn sd_octahedron(p: P3, s: f64) -> f64 {
    let p = p.map(f64::abs);
    let m = p[0] + p[1] + p[2] - s;
    let q = if 3.0 * p[0] < m {
        p
    } else if 3.0 * p[1] < m {
        [p[1], p[2], p[0]]
    } else if 3.0 * p[2] < m {
        [p[2], p[0], p[1]]
    } else {
        return m * 0.577_350_269_189_625_8;
    };
    let k = (0.5 * (q[2] - q[1] + s)).clamp(0.0, s);
    len([q[0], q[1] - s + k, q[2] - k])
}

/// IQ's hexagonal prism: hexagon in the xy plane with apothem `r`, flat sides facing ±y, half
/// height `h` along z.
fn sd_hex_prism(p: P3, r: f64, h: f64) -> f64 {
    let k = [-0.866_025_403_784_438_6, 0.5, 0.577_350_269_189_625_8];
    let mut p = p.map(f64::abs);
    let d = 2.0 * (k[0] * p[0] + k[1] * p[1]).min(0.0);
    p[0] -= d * k[0];
    p[1] -= d * k[1];
    let cx = p[0].clamp(-k[2] * r, k[2] * r);
    let dx = ((p[0] - cx).powi(2) + (p[1] - r).powi(2)).sqrt() * sign(p[1] - r);
    let dy = p[2] - h;
    dx.max(dy).min(0.0) + (dx.max(0.0).powi(2) + dy.max(0.0).powi(2)).sqrt()
}

/// Pyramid with a unit square base centred in y = 0 and its apex at (0, h, 0): IQ's formula for
/// the slanted faces, plus the base face that IQ's version ignores.
pub fn sd_pyramid(p: P3, h: f64) -> f64 {
    if p[1] < 0.0 {
        // Below the base plane the nearest point of the solid is on the base square.
        let dx = (p[0].abs() - 0.5).max(0.0);
        let dz = (p[2].abs() - 0.5).max(0.0);
        return (dx * dx + p[1] * p[1] + dz * dz).sqrt();
    }
    let m2 = h * h + 0.25;
    let (mut px, py, mut pz) = (p[0].abs(), p[1], p[2].abs());
    if pz > px {
        std::mem::swap(&mut px, &mut pz);
    }
    px -= 0.5;
    pz -= 0.5;
    let q = [pz, h * py - 0.5 * px, h * px + 0.5 * py];
    let s = (-q[0]).max(0.0);
    let t = ((q[1] - 0.5 * pz) / (m2 + 0.25)).clamp(0.0, 1.0);
    let a = m2 * (q[0] + s) * (q[0] + s) + q[1] * q[1];
    let b = m2 * (q[0] + 0.5 * t) * (q[0] + 0.5 * t) + (q[1] - m2 * t) * (q[1] - m2 * t);
    let d2 = if q[1].min(-q[0] * m2 - q[1] * 0.5) > 0.0 { 0.0 } else { a.min(b) };
    let d = ((d2 + q[2] * q[2]) / m2).sqrt() * sign(q[2].max(-py));
    // Inside, the base face may be nearer than the slanted ones.
    if d < 0.0 { d.max(-py) } else { d }
}

/// The Mandelbulb distance estimate of the conformance README (pole axis Y, bailout 2).
fn sd_mandelbulb(p: P3, power: f64, iterations: u32) -> f64 {
    let mut z = p;
    let mut dr = 1.0;
    for _ in 0..iterations {
        let r = len(z);
        if r > 2.0 {
            break;
        }
        if r < 1e-300 {
            // z^power vanishes at the origin: the next z is p and dr restarts at 1.
            z = p;
            dr = 1.0;
            continue;
        }
        let theta = (z[1] / r).clamp(-1.0, 1.0).acos();
        let phi = z[0].atan2(z[2]);
        dr = power * r.powf(power - 1.0) * dr + 1.0;
        let zr = r.powf(power);
        let (st, ct) = (power * theta).sin_cos();
        let (sp, cp) = (power * phi).sin_cos();
        z = [zr * st * sp + p[0], zr * ct + p[1], zr * st * cp + p[2]];
    }
    let r = len(z);
    if r < 1e-300 {
        return -1.0;
    }
    0.5 * r.ln() * r / dr
}

/// Menger sponge of half extent 1 (IQ's box-folding construction).
fn sd_menger(p: P3, iterations: u32) -> f64 {
    let mut d = sd_box(p, [1.0; 3], 0.0);
    let mut s = 1.0;
    for _ in 0..iterations {
        let a = p.map(|c| {
            let x = c * s;
            (x - 2.0 * (x / 2.0).floor()) - 1.0
        });
        s *= 3.0;
        let r = a.map(|c| (1.0 - 3.0 * c.abs()).abs());
        let da = r[0].max(r[1]);
        let db = r[1].max(r[2]);
        let dc = r[2].max(r[0]);
        let c = (da.min(db).min(dc) - 1.0) / s;
        d = d.max(c);
    }
    d
}

/// Folding Sierpinski tetrahedron of size 1 (formula from the conformance README).
fn sd_sierpinski(p: P3, iterations: u32) -> f64 {
    let [mut x, mut y, mut z] = p;
    for _ in 0..iterations {
        if x + y < 0.0 {
            (x, y) = (-y, -x);
        }
        if x + z < 0.0 {
            (x, z) = (-z, -x);
        }
        if y + z < 0.0 {
            (y, z) = (-z, -y);
        }
        x = 2.0 * x - 1.0;
        y = 2.0 * y - 1.0;
        z = 2.0 * z - 1.0;
    }
    let m = (-x - y - z).max(x + y - z).max(x - y + z).max(-x + y + z);
    (m - 1.0) / 3f64.sqrt() * 2f64.powi(-(iterations as i32))
}
