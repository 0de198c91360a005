//! The CPU backend: the same tracer and shading as the WGSL (`shade.wgsl`, `compute.wgsl`), on
//! the scene IR's f64 evaluator, over all cores. It renders where no GPU adapter exists, and it is
//! the oracle GPU images are compared against. Keep it in step with the WGSL.

use crate::{Aov, Frame};
use rayon::prelude::*;
use sdfc_ir::{Evaluator, LightKind, MaterialId, Scene, SceneInfo};

type V = [f64; 3];

fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn mul(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn hadamard(a: V, b: V) -> V {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V, b: V) -> V {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn norm(a: V) -> V {
    let l = dot(a, a).sqrt();
    if l < 1e-300 { [0.0, 1.0, 0.0] } else { mul(a, 1.0 / l) }
}
fn mix(a: V, b: V, t: f64) -> V {
    add(mul(a, 1.0 - t), mul(b, t))
}

struct Tracer<'s> {
    ev: Evaluator<'s>,
    lipschitz: f64,
    bounds: Option<(V, V)>,
    max_steps: u32,
    max_distance: f64,
    eps: f64,
    relaxation: f64,
    refine: bool,
    background: V,
}

struct March {
    t: f64,
    steps: u32,
    hit: bool,
}

impl Tracer<'_> {
    fn d(&self, p: V) -> f64 {
        self.ev.distance(p)
    }

    fn march(&self, ro: V, rd: V) -> March {
        let (mut t0, mut t1) = (0.0f64, self.max_distance);
        if let Some((lo, hi)) = self.bounds {
            for i in 0..3 {
                let inv = 1.0 / rd[i];
                let a = (lo[i] - self.eps - ro[i]) * inv;
                let b = (hi[i] + self.eps - ro[i]) * inv;
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
            if t0 > t1 {
                return March { t: self.max_distance, steps: 0, hit: false };
            }
        }
        // Over-relaxed steps with the safe fallback, then the near-miss refinement: as in
        // `sdfc_march` (shade.wgsl).
        let (mut t, mut omega, mut prev_r, mut step) = (t0, self.relaxation, 0.0f64, 0.0f64);
        let (mut best_r, mut best_t) = (f64::INFINITY, t0);
        let mut i = 0;
        let mut escaped = false;
        while i < self.max_steps {
            let d = self.d(add(ro, mul(rd, t)));
            let r = d.abs() / self.lipschitz;
            if omega > 1.0 && step > 0.0 && (d < 0.0 || r + prev_r < step) {
                t = t - step + prev_r;
                omega = 1.0;
                step = 0.0;
                i += 1;
                continue;
            }
            if d < self.eps {
                return March { t, steps: i + 1, hit: true };
            }
            if r < best_r {
                (best_r, best_t) = (r, t - step);
            }
            step = r * if r > self.eps * sdfc_ir::scene::RELAX_MIN_DISTANCE_EPSILONS { omega } else { 1.0 };
            prev_r = r;
            t += step;
            i += 1;
            if t > t1 {
                escaped = true;
                break;
            }
        }
        if self.refine && escaped && best_r < self.eps * sdfc_ir::scene::REFINE_DISTANCE_EPSILONS {
            let mut tr = best_t;
            for j in 0..sdfc_ir::scene::REFINE_STEPS {
                let d = self.d(add(ro, mul(rd, tr)));
                if d < self.eps {
                    return March { t: tr, steps: i + j + 1, hit: true };
                }
                tr += (0.5 * d / self.lipschitz).max(0.5 * self.eps);
                if tr > t1 || d / self.lipschitz > 4.0 * self.eps * sdfc_ir::scene::REFINE_DISTANCE_EPSILONS {
                    return March { t: self.max_distance, steps: i + j + 1, hit: false };
                }
            }
            return March { t: self.max_distance, steps: i + sdfc_ir::scene::REFINE_STEPS, hit: false };
        }
        March { t: self.max_distance, steps: i, hit: false }
    }

    fn normal(&self, p: V) -> V {
        let h = (self.eps * 0.5).max(1e-5);
        let ks = [[1.0, -1.0, -1.0], [-1.0, -1.0, 1.0], [-1.0, 1.0, -1.0], [1.0, 1.0, 1.0]];
        let mut n = [0.0; 3];
        for k in ks {
            n = add(n, mul(k, self.d(add(p, mul(k, h)))));
        }
        norm(n)
    }

    fn shadow(&self, ro: V, rd: V, tmax: f64, k: f64) -> f64 {
        let (mut res, mut t, mut ph) = (1.0f64, 0.01f64, 1e10f64);
        for _ in 0..128 {
            let h = self.d(add(ro, mul(rd, t))) / self.lipschitz;
            if h < self.eps * 0.5 {
                return 0.0;
            }
            let y = h * h / (2.0 * ph);
            let d = (h * h - y * y).max(0.0).sqrt();
            res = res.min(k * d / (t - y).max(1e-6));
            ph = h;
            t += h.clamp(0.005, 0.5);
            if res < 0.001 || t > tmax {
                break;
            }
        }
        let r = res.clamp(0.0, 1.0);
        r * r * (3.0 - 2.0 * r)
    }

    fn ao(&self, p: V, n: V) -> f64 {
        let (mut occ, mut sca) = (0.0, 1.0);
        for i in 0..5 {
            let h = 0.01 + 0.12 * i as f64 / 4.0;
            let d = self.d(add(p, mul(n, h))) / self.lipschitz;
            occ += (h - d) * sca;
            sca *= 0.95;
        }
        (1.0 - 3.0 * occ).clamp(0.0, 1.0)
    }
}

fn brdf(n: V, v: V, l: V, m: &sdfc_ir::Material) -> V {
    let ndl = dot(n, l).max(0.0);
    let hv = norm(add(l, v));
    let ndh = dot(n, hv).max(0.0);
    let r = m.roughness.clamp(0.03, 1.0);
    let shininess = 2.0 / r.powi(4) - 2.0;
    let f0 = mix([0.04; 3], m.color, m.metallic);
    let fres = add(f0, mul(sub([1.0; 3], f0), (1.0 - dot(hv, v).max(0.0)).powi(5)));
    let spec = mul(fres, (shininess + 8.0) / 25.132741 * ndh.powf(shininess));
    let diffuse = hadamard(mul(m.color, 1.0 - m.metallic), sub([1.0; 3], fres));
    mul(add(diffuse, mul(spec, std::f64::consts::PI)), ndl)
}

fn tonemap(c: V) -> V {
    c.map(|x| {
        let x = x.max(0.0);
        ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
    })
}

fn to_srgb(c: V) -> V {
    c.map(|x| if x <= 0.0031308 { x * 12.92 } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 })
}

fn pack(c: V) -> u32 {
    let q = |x: f64| ((x.clamp(0.0, 1.0) * 255.0).round() as u32) & 0xff;
    q(c[0]) | (q(c[1]) << 8) | (q(c[2]) << 16) | (255 << 24)
}

fn heat(x: f64) -> V {
    let t = x.clamp(0.0, 1.0);
    [(1.5 * t).clamp(0.0, 1.0), (2.0 * t - 0.5).clamp(0.0, 1.0), (4.0 * t * (1.0 - t) + (3.0 * t - 2.0).max(0.0)).clamp(0.0, 1.0)]
}

impl Tracer<'_> {
    fn shade(&self, scene: &Scene, ro: V, rd: V) -> V {
        let m = self.march(ro, rd);
        if !m.hit {
            return self.background;
        }
        let p = add(ro, mul(rd, m.t));
        let n = self.normal(p);
        let mat = &scene.materials[self.ev.hit(p).1 .0 as usize];
        let v = mul(rd, -1.0);
        let origin = add(p, mul(n, self.eps * 4.0));
        let mut col = mat.emission;
        for light in &scene.lights {
            let (l, dist, falloff) = match light.kind {
                LightKind::Directional(d) => (norm(d), self.max_distance, 1.0),
                LightKind::Point(pos) => {
                    let to = sub(pos, origin);
                    let dist = dot(to, to).sqrt();
                    (mul(to, 1.0 / dist), dist, 1.0 / (dist * dist).max(1e-4))
                }
            };
            if dot(n, l) > 0.0 {
                let sh = if light.shadow > 0.0 { self.shadow(origin, l, dist, light.shadow) } else { 1.0 };
                let radiance = mul(light.color, light.intensity * falloff * sh);
                col = add(col, hadamard(radiance, brdf(n, v, l, mat)));
            }
        }
        let ao = if scene.render.ao { self.ao(p, n) } else { 1.0 };
        let bg = self.background;
        let sky = add(mul(bg, 0.55 + 0.45 * n[1]), [0.04 * (0.5 - 0.5 * n[1]); 3]);
        col = add(col, mul(hadamard(mul(mat.color, 1.0 - mat.metallic), sky), 0.35 * ao));
        let refl = sub(rd, mul(n, 2.0 * dot(n, rd)));
        let env = mul(add(mul(bg, 0.5), [0.5; 3]), 0.4 + 0.8 * refl[1].clamp(0.0, 1.0));
        let f0 = mix([0.04; 3], mat.color, mat.metallic);
        let ndv = dot(n, v).max(0.0);
        let gloss = 1.0 - mat.roughness.clamp(0.0, 1.0);
        let fenv: V = std::array::from_fn(|i| f0[i] + (gloss.max(f0[i]) - f0[i]) * (1.0 - ndv).powi(5));
        col = add(col, mul(hadamard(env, fenv), ao * (0.25 + 0.75 * gloss)));
        if scene.render.fog > 0.0 {
            col = mix(bg, col, (-scene.render.fog * m.t).exp());
        }
        col
    }
}

/// Renders a frame of `scene` on the CPU; same output format as [`crate::Gpu::render`].
pub fn render(scene: &Scene, info: &SceneInfo, frame: &Frame) -> Vec<u32> {
    let r = &scene.render;
    // The tracer reads culled unions' grids, as the GPU's does.
    let ev = Evaluator { grids: true, ..Evaluator::with_inputs(scene, frame.time as f64, frame.params.iter().map(|&p| p as f64).collect()) };
    let tracer = Tracer {
        ev,
        lipschitz: info.step_divisor(scene),
        bounds: info.root_bounds(scene).map(|b| (b.min, b.max)),
        max_steps: r.max_steps,
        max_distance: r.max_distance,
        eps: r.epsilon,
        relaxation: r.relaxation,
        refine: info.refines_near_misses(scene),
        background: r.background,
    };
    let c = &scene.camera;
    let fwd = norm(sub(c.target, c.position));
    let right = norm(cross(fwd, c.up));
    let up = cross(right, fwd);
    let tan_half = (c.fov.to_radians() / 2.0).tan();
    let (w, h) = (frame.width as f64, frame.height as f64);
    let ray = |px: f64, py: f64| {
        let x = (2.0 * px / w - 1.0) * (w / h) * tan_half;
        let y = (1.0 - 2.0 * py / h) * tan_half;
        let dc = norm([x, y, -1.0]);
        norm(add(add(mul(right, dc[0]), mul(up, dc[1])), mul(fwd, -dc[2])))
    };
    let ro = c.position;
    (0..frame.width as usize * frame.height as usize)
        .into_par_iter()
        .map(|i| {
            let (x, y) = ((i % frame.width as usize) as f64, (i / frame.width as usize) as f64);
            if frame.aov != Aov::Color {
                let rd = ray(x + 0.5, y + 0.5);
                let m = tracer.march(ro, rd);
                let p = add(ro, mul(rd, m.t));
                return match frame.aov {
                    Aov::Mask => if m.hit { 0xffff_ffff } else { 0 },
                    Aov::Depth => ((m.t / tracer.max_distance).clamp(0.0, 1.0) * 65535.0 + 0.5) as u32,
                    Aov::Steps => pack(heat(m.steps as f64 / tracer.max_steps as f64)),
                    Aov::StepCount => m.steps,
                    // The CPU has no counting build.
                    Aov::PrimEvals => 0,
                    _ if !m.hit => pack([0.0; 3]),
                    Aov::Normal => pack(add(mul(tracer.normal(p), 0.5), [0.5; 3])),
                    _ => {
                        let MaterialId(id) = tracer.ev.hit(p).1;
                        let f = id as f64;
                        let hsh = [f * 12.9898 + 1.0, f * 78.233 + 2.0, f * 37.719 + 3.0].map(|a| {
                            let s = a.sin() * 43758.5453;
                            s - s.floor()
                        });
                        pack(if id == 0 { [0.5; 3] } else { add(mul(hsh, 0.8), [0.2; 3]) })
                    }
                };
            }
            let n = frame.samples.max(1);
            let mut acc = [0.0; 3];
            for s in 0..n {
                let off = if n > 1 {
                    let f = |a: f64| {
                        let v = 0.5 + s as f64 * a;
                        v - v.floor()
                    };
                    (f(0.7548776662), f(0.5698402910))
                } else {
                    (0.5, 0.5)
                };
                acc = add(acc, tonemap(tracer.shade(scene, ro, ray(x + off.0, y + off.1))));
            }
            pack(to_srgb(mul(acc, 1.0 / n as f64)))
        })
        .collect()
}
