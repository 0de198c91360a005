//! The CPU backend: the same tracer and shading as the WGSL (`shade.wgsl`, `compute.wgsl`), in
//! f64, over all cores. It renders where no GPU adapter exists, and it is the oracle GPU images
//! are compared against. Keep it in step with the WGSL.
//!
//! The scene is specialised per frame into tapes ([`sdfc_eval::Tape`]: one for distances, one for
//! hits with materials), and the image is traced in tiles of 8×8 pixels: a tile's rays march
//! together, each step evaluating the distance of every ray still marching in one batch, with
//! finished rays left out. Normals, soft shadows and ambient occlusion are batched the same way.
//! Each ray's steps are the scalar tracer's, one state machine per ray, so the batching changes
//! nothing but speed. f64 keeps the CPU the reference the GPU's f32 is compared with.
//!
//! This module holds the tracer (marching, normals, shadows, occlusion, reflections, surface
//! shading); `frame` the frame around it (instants, rays, tiles, outputs); `volumes` the
//! participating media, marched the same way.

mod frame;
mod volumes;

pub use frame::render;

use glam::DVec3;
use sdfc_eval::expr_tape::{ExprScratch, ExprTape};
use sdfc_eval::tape;
use sdfc_eval::{Evaluator, Tape};
use sdfc_ir::analysis::PlaneSplit;
use sdfc_ir::scene::{REFINE_DISTANCE_EPSILONS, REFINE_STEPS, REFLECT_ROUGHNESS, REFLECT_STEPS, RELAX_MIN_DISTANCE_EPSILONS};
use sdfc_ir::{LightAt, MaterialAt, MaterialId, Scene};

/// Vectors and colours: glam's, whose operations are the plain IEEE ones in the WGSL's order.
type V = DVec3;
/// A point handed to the evaluators, in their lane type.
type P = [f64; 3];

/// WGSL's `normalize`, with the shader's fallback for a zero vector.
fn norm(a: V) -> V {
    let l = a.dot(a).sqrt();
    if l < 1e-300 { V::Y } else { a * (1.0 / l) }
}

/// The unit vector along a gradient, up where it has no direction (`sdfc_normal`'s rule).
fn unit_normal(n: V) -> V {
    let l = n.length();
    if l >= 1e-20 { n / l } else { V::Y }
}

/// WGSL's `mix` (`a · (1 − t) + b · t`; glam's `lerp` rounds differently).
fn mix(a: V, b: V, t: f64) -> V {
    a * (1.0 - t) + b * t
}

/// Side of the square tiles rays are traced in (two batches of the tape's lanes).
const TILE_SIDE: usize = 8;

/// Where distances come from: the per-frame tapes, or the tree evaluator where a scene has no
/// tape (one over `tape::MAX_OPS`). Both read culled unions' grids; `camera`, which camera rays
/// march, reads the camera rays' shorter lists ([`sdfc_ir::CullGrid`]).
enum Evaluators<'s> {
    Tapes { distance: Tape, hit: Tape, camera: Tape },
    Tree { ev: Evaluator<'s>, camera: Evaluator<'s> },
}

/// One thread's registers for the tapes.
struct ThreadRegisters {
    distance: Option<tape::Scratch>,
    hit: Option<tape::Scratch>,
    camera: Option<tape::Scratch>,
    /// The registers of the rest's tape, where the scene has planes split off.
    rest: Option<tape::Scratch>,
    /// The registers of the gradient's tape, where normals are analytic.
    gradient: ExprScratch,
}

/// What the camera rays march: the scene, or, where its planes are split off
/// ([`PlaneSplit`]), the rest of it, clipped to the nearest plane.
enum MarchField {
    Scene,
    Rest { tape: Option<Tape>, split: PlaneSplit },
}

struct InstantTracer<'s> {
    field: Evaluators<'s>,
    /// The scene's gradient at the frame's inputs, where its normals are analytic
    /// (`sdfc_ir::normals`); they are taken on a tetrahedron otherwise.
    gradient: Option<ExprTape>,
    march_field: MarchField,
    /// The box camera rays are clipped to: the scene's, or the rest's.
    march_bounds: Option<(V, V)>,
    /// The lights at the frame's instant.
    lights: Vec<LightAt>,
    /// Each material at the frame's instant (at p = 0 for a textured one).
    materials: Vec<MaterialAt>,
    /// For scenes with textured materials: the tree evaluator, whose hits report the point in
    /// the material's own coordinates, and the frame's inputs.
    textures: Option<(Evaluator<'s>, f64, Vec<f64>)>,
    /// For volumes that fill shapes: the tree evaluator of the frame's inputs.
    volume_shapes: Option<Evaluator<'s>>,
    lipschitz: f64,
    max_steps: u32,
    max_distance: f64,
    eps: f64,
    relaxation: f64,
    refine: bool,
    background: V,
    /// The frame's `time` and params (the sky is evaluated per direction).
    time: f64,
    params: Vec<f64>,
}

#[derive(Clone, Copy)]
struct March {
    t: f64,
    steps: u32,
    hit: bool,
}

/// One ray of `sdfc_march` (shade.wgsl), advanced one distance at a time: over-relaxed steps
/// with the safe fallback, then the near-miss refinement.
#[derive(Clone, Copy)]
struct MarchState {
    t: f64,
    t1: f64,
    omega: f64,
    prev_r: f64,
    step: f64,
    best_r: f64,
    best_t: f64,
    i: u32,
    phase: Phase,
}

#[derive(Clone, Copy)]
enum Phase {
    Marching,
    Refining { j: u32, t: f64 },
    Done(March),
}

impl MarchState {
    fn new(tr: &InstantTracer, ro: V, rd: V, tmax: f64) -> MarchState {
        let (mut t0, mut t1) = (0.0f64, tmax);
        let mut phase = Phase::Marching;
        if let Some((lo, hi)) = tr.march_bounds {
            for i in 0..3 {
                let inv = 1.0 / rd[i];
                let a = (lo[i] - tr.eps - ro[i]) * inv;
                let b = (hi[i] + tr.eps - ro[i]) * inv;
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
            if t0 > t1 {
                phase = Phase::Done(March { t: tr.max_distance, steps: 0, hit: false });
            }
        }
        let mut s = MarchState { t: t0, t1, omega: tr.relaxation, prev_r: 0.0, step: 0.0, best_r: f64::INFINITY, best_t: t0, i: 0, phase };
        if tr.max_steps == 0 && matches!(s.phase, Phase::Marching) {
            s.end_marching(tr, false);
        }
        s
    }

    /// Where along the ray the next distance is needed, if anywhere.
    fn query(&self) -> Option<f64> {
        match self.phase {
            Phase::Marching => Some(self.t),
            Phase::Refining { t, .. } => Some(t),
            Phase::Done(_) => None,
        }
    }

    fn end_marching(&mut self, tr: &InstantTracer, escaped: bool) {
        self.phase = if tr.refine && escaped && self.best_r < tr.eps * REFINE_DISTANCE_EPSILONS {
            Phase::Refining { j: 0, t: self.best_t }
        } else {
            Phase::Done(March { t: tr.max_distance, steps: self.i, hit: false })
        };
    }

    /// The distance `d` at [`MarchState::query`].
    fn feed(&mut self, tr: &InstantTracer, d: f64) {
        match self.phase {
            Phase::Marching => {
                let r = d.abs() / tr.lipschitz;
                if self.omega > 1.0 && self.step > 0.0 && (d < 0.0 || r + self.prev_r < self.step) {
                    self.t = self.t - self.step + self.prev_r;
                    self.omega = 1.0;
                    self.step = 0.0;
                    self.i += 1;
                } else {
                    if d < tr.eps {
                        self.phase = Phase::Done(March { t: self.t, steps: self.i + 1, hit: true });
                        return;
                    }
                    if r < self.best_r {
                        (self.best_r, self.best_t) = (r, self.t - self.step);
                    }
                    self.step = r * if r > tr.eps * RELAX_MIN_DISTANCE_EPSILONS { self.omega } else { 1.0 };
                    self.prev_r = r;
                    self.t += self.step;
                    self.i += 1;
                    if self.t > self.t1 {
                        return self.end_marching(tr, true);
                    }
                }
                if self.i >= tr.max_steps {
                    self.end_marching(tr, false);
                }
            }
            Phase::Refining { j, t } => {
                let steps = self.i + j + 1;
                if d < tr.eps {
                    self.phase = Phase::Done(March { t, steps, hit: true });
                    return;
                }
                let next = t + (0.5 * d / tr.lipschitz).max(0.5 * tr.eps);
                self.phase = if next > self.t1 || d / tr.lipschitz > 4.0 * tr.eps * REFINE_DISTANCE_EPSILONS {
                    Phase::Done(March { t: tr.max_distance, steps, hit: false })
                } else if j + 1 >= REFINE_STEPS {
                    Phase::Done(March { t: tr.max_distance, steps: self.i + REFINE_STEPS, hit: false })
                } else {
                    Phase::Refining { j: j + 1, t: next }
                };
            }
            Phase::Done(_) => {}
        }
    }
}

/// One ray of `sdfc_shadow` (shade.wgsl), advanced one distance at a time.
#[derive(Clone, Copy)]
struct ShadowState {
    res: f64,
    t: f64,
    ph: f64,
    i: u32,
    tmax: f64,
    k: f64,
    /// The ray's step factor, from [`shadow_jitter`].
    stride: f64,
    done: Option<f64>,
}

/// How far `q` lies beyond the box `lo..hi` grown by `grow`, per axis (0 inside it).
fn beyond_box(q: V, lo: V, hi: V, grow: f64) -> V {
    V::from(std::array::from_fn::<f64, 3, _>(|i| q[i] - q[i].clamp(lo[i] - grow, hi[i] + grow)))
}

/// `sdfc_shadow_jitter`: a hash of the shadow ray's origin, in 1/1024 cells, to [0, 1). It
/// scales the ray's steps by `1 - 0.3 j`, so that neighbouring rays sample a thin near-miss at
/// different places: its penumbra shows as fine grain (averaged by samples), not as contours.
fn shadow_jitter(o: V) -> f64 {
    let cell = |c: f64| (c * 1024.0).floor() as i64 as i32;
    (sdfc_ir::noise::hash3(cell(o[0]), cell(o[1]), cell(o[2])) >> 8) as f64 / 16_777_216.0
}

impl ShadowState {
    /// A ray from `origin` along `dir`; one that meets a plane before `tmax` is dark at once,
    /// and one that starts past the march's box may end before its first step.
    fn new(tr: &InstantTracer, tmax: f64, k: f64, origin: V, dir: V) -> ShadowState {
        let done = tr.planes().is_some_and(|split| split.hit(origin.to_array(), dir.to_array()) < tmax).then_some(0.0);
        let mut st = ShadowState { res: 1.0, t: 0.01, ph: 1e10, i: 0, tmax, k, stride: 1.0 - 0.3 * shadow_jitter(origin), done };
        if st.done.is_none() && st.ends_past_box(tr, origin, dir) {
            st.finish();
        }
        st
    }

    /// Whether the ray from `o` along `dir`, at its current point, is past the march's box where
    /// nothing but the planes can lower its estimate (shade.wgsl says why that holds); if so the
    /// estimate takes the planes' least term, at `tmax`.
    fn ends_past_box(&mut self, tr: &InstantTracer, o: V, dir: V) -> bool {
        let Some((lo, hi)) = tr.march_bounds else { return false };
        let out = beyond_box(o + dir * self.t, lo, hi, 0.0);
        let f2 = out.dot(out);
        if !(f2 > 0.0 && self.t * dir.dot(out) >= f2 && 0.866_025_4 * self.k * f2.sqrt() >= self.res * tr.lipschitz * self.t) {
            return false;
        }
        if let Some(split) = tr.planes() {
            self.res = self.res.min(self.k * split.distance((o + dir * self.tmax).to_array()) / (tr.lipschitz * self.tmax));
        }
        true
    }

    fn finish(&mut self) {
        let r = self.res.clamp(0.0, 1.0);
        self.done = Some(r * r * (3.0 - 2.0 * r));
    }

    /// One step of the ray from `o` along `dir`, whose distance at the current point is `d`;
    /// it ends where `sdfc_shadow` ends.
    fn feed(&mut self, tr: &InstantTracer, d: f64, o: V, dir: V) {
        let h = d / tr.lipschitz;
        if h < tr.eps * 0.5 {
            self.done = Some(0.0);
            return;
        }
        let y = if h < self.ph { h * h / (2.0 * self.ph) } else { 0.0 };
        let dd = (h * h - y * y).max(0.0).sqrt();
        self.res = self.res.min(self.k * dd / (self.t - y).max(1e-6));
        self.ph = h;
        self.t += h.clamp(0.005, 0.5) * self.stride;
        self.i += 1;
        // In sdfc_shadow's order: the estimate and tmax, the step budget, then the box at the
        // next step's point.
        if self.res < 0.001 || self.t > self.tmax || self.i >= 128 || self.ends_past_box(tr, o, dir) {
            self.finish();
        }
    }
}

impl InstantTracer<'_> {
    /// The planes split off the scene, whose hits the march and the shadows find exactly.
    fn planes(&self) -> Option<&PlaneSplit> {
        match &self.march_field {
            MarchField::Rest { split, .. } => Some(split),
            MarchField::Scene => None,
        }
    }

    /// The distance at each point, into `out`.
    fn distances(&self, s: &mut ThreadRegisters, pts: &[P], out: &mut [f64]) {
        match &self.field {
            Evaluators::Tapes { distance, .. } => distance.eval(s.distance.as_mut().expect("tape registers"), pts, out),
            Evaluators::Tree { ev, .. } => {
                for (o, p) in out.iter_mut().zip(pts) {
                    *o = ev.distance(*p);
                }
            }
        }
    }

    /// The material of the nearest surface at each point, with its values there.
    fn surface_materials(&self, s: &mut ThreadRegisters, scene: &Scene, pts: &[P]) -> Vec<MaterialAt> {
        match &self.textures {
            Some((ev, time, params)) => pts
                .iter()
                .map(|p| {
                    let (_, id, at) = ev.hit_at(*p);
                    scene.material_at(id, at, *time, params)
                })
                .collect(),
            None => self.materials(s, pts).into_iter().map(|m| self.materials[m.0 as usize]).collect(),
        }
    }

    /// The material of the nearest surface at each point.
    fn materials(&self, s: &mut ThreadRegisters, pts: &[P]) -> Vec<MaterialId> {
        match &self.field {
            Evaluators::Tapes { hit, .. } => {
                let mut out = vec![(0.0, MaterialId(0)); pts.len()];
                hit.eval_hit(s.hit.as_mut().expect("tape registers"), pts, &mut out);
                out.into_iter().map(|(_, m)| m).collect()
            }
            Evaluators::Tree { ev, .. } => pts.iter().map(|p| ev.hit(*p).1).collect(),
        }
    }

    /// Marches every ray from its origin in `ros` along `rds`, all of them a step at a time.
    fn march(&self, s: &mut ThreadRegisters, ros: &[V], rds: &[V]) -> Vec<March> {
        // As `sdfc_march`: the rest marched up to the nearest plane, the plane's exact hit where
        // the rest misses.
        let planes: Vec<f64> = match &self.march_field {
            MarchField::Scene => vec![f64::INFINITY; rds.len()],
            MarchField::Rest { split, .. } => ros.iter().zip(rds).map(|(&ro, &rd)| split.hit(ro.to_array(), rd.to_array())).collect(),
        };
        let mut states: Vec<MarchState> =
            ros.iter().zip(rds).zip(&planes).map(|((&ro, &rd), &tp)| MarchState::new(self, ro, rd, self.max_distance.min(tp))).collect();
        let mut active: Vec<usize> = (0..rds.len()).collect();
        let (mut pts, mut ds) = (vec![], vec![]);
        while !active.is_empty() {
            active.retain(|&i| states[i].query().is_some());
            pts.clear();
            pts.extend(active.iter().map(|&i| (ros[i] + rds[i] * states[i].query().unwrap()).to_array()));
            ds.resize(pts.len(), 0.0);
            self.march_distances(s, &pts, &mut ds);
            for (&i, &d) in active.iter().zip(&ds) {
                states[i].feed(self, d);
            }
        }
        states
            .iter()
            .zip(&planes)
            .map(|(st, &tp)| match st.phase {
                Phase::Done(m) if !m.hit && tp <= self.max_distance => March { t: tp, steps: m.steps, hit: true },
                Phase::Done(m) => m,
                _ => unreachable!("every ray finishes"),
            })
            .collect()
    }

    /// The distances camera rays march by: the scene's, or the rest's.
    fn march_distances(&self, s: &mut ThreadRegisters, pts: &[P], out: &mut [f64]) {
        match (&self.march_field, &self.field) {
            (MarchField::Scene, Evaluators::Tapes { camera, .. }) => camera.eval(s.camera.as_mut().expect("tape registers"), pts, out),
            (MarchField::Scene, Evaluators::Tree { camera, .. }) => {
                for (o, p) in out.iter_mut().zip(pts) {
                    *o = camera.distance(*p);
                }
            }
            (MarchField::Rest { tape: Some(t), .. }, _) => t.eval(s.rest.as_mut().expect("rest registers"), pts, out),
            (MarchField::Rest { split, .. }, Evaluators::Tree { camera: ev, .. }) => {
                for (o, p) in out.iter_mut().zip(pts) {
                    *o = split.rest.iter().fold(f64::INFINITY, |d, &c| d.min(ev.node(c, *p)));
                }
            }
            (MarchField::Rest { tape: None, .. }, Evaluators::Tapes { .. }) => unreachable!("a scene with tapes has a rest tape"),
        }
    }

    /// The unit normal at each point: the direction of the scene's gradient, as
    /// `sdfc_normal` takes it.
    fn normals(&self, s: &mut ThreadRegisters, ps: &[V]) -> Vec<V> {
        let Some(tape) = &self.gradient else { return self.tetrahedron_normals(s, ps) };
        let pts: Vec<P> = ps.iter().map(|p| p.to_array()).collect();
        let mut g = vec![Vec::new(); 3];
        tape.eval_many(&mut s.gradient, &pts, &mut g);
        (0..ps.len()).map(|i| unit_normal(V::new(g[0][i], g[1][i], g[2][i]))).collect()
    }

    /// Normals from four evaluations on a tetrahedron around each point.
    fn tetrahedron_normals(&self, s: &mut ThreadRegisters, ps: &[V]) -> Vec<V> {
        let h = (self.eps * 0.5).max(1e-5);
        let ks = [V::new(1.0, -1.0, -1.0), V::new(-1.0, -1.0, 1.0), V::new(-1.0, 1.0, -1.0), V::new(1.0, 1.0, 1.0)];
        let pts: Vec<P> = ps.iter().flat_map(|&p| ks.map(|k| (p + k * h).to_array())).collect();
        let mut ds = vec![0.0; pts.len()];
        self.distances(s, &pts, &mut ds);
        ds.chunks(4)
            .map(|d| {
                let mut n = V::ZERO;
                for (k, dk) in ks.iter().zip(d) {
                    n += *k * *dk;
                }
                unit_normal(n)
            })
            .collect()
    }

    /// Soft shadows from each origin towards each light direction, all marched together.
    fn shadows(&self, s: &mut ThreadRegisters, origins: &[V], dirs: &[V], tmax: &[f64], k: f64) -> Vec<f64> {
        let mut states: Vec<ShadowState> = (0..origins.len()).map(|i| ShadowState::new(self, tmax[i], k, origins[i], dirs[i])).collect();
        let mut active: Vec<usize> = (0..origins.len()).collect();
        let (mut pts, mut ds) = (vec![], vec![]);
        while !active.is_empty() {
            active.retain(|&i| states[i].done.is_none());
            pts.clear();
            pts.extend(active.iter().map(|&i| (origins[i] + dirs[i] * states[i].t).to_array()));
            ds.resize(pts.len(), 0.0);
            self.distances(s, &pts, &mut ds);
            for (&i, &d) in active.iter().zip(&ds) {
                states[i].feed(self, d, origins[i], dirs[i]);
            }
        }
        states.iter().map(|st| st.done.unwrap_or(1.0)).collect()
    }

    fn ambient_occlusion(&self, s: &mut ThreadRegisters, ps: &[V], ns: &[V]) -> Vec<f64> {
        let pts: Vec<P> =
            ps.iter().zip(ns).flat_map(|(&p, &n)| (0..5).map(move |i| (p + n * (0.01 + 0.12 * i as f64 / 4.0)).to_array())).collect();
        let mut ds = vec![0.0; pts.len()];
        self.distances(s, &pts, &mut ds);
        ds.chunks(5)
            .map(|d| {
                let (mut occ, mut sca) = (0.0, 1.0);
                for (i, di) in d.iter().enumerate() {
                    let h = 0.01 + 0.12 * i as f64 / 4.0;
                    occ += (h - di / self.lipschitz) * sca;
                    sca *= 0.95;
                }
                (1.0 - 3.0 * occ).clamp(0.0, 1.0)
            })
            .collect()
    }

    /// What a ray that misses shows in direction `d`, as `sdfc_background`.
    fn background(&self, scene: &Scene, d: V) -> V {
        if scene.sky.is_some() { V::from(scene.sky_at(d.to_array(), self.time, &self.params)) } else { self.background }
    }

    /// What each surface reflects, as `sdfc_reflection`: the sky blurred by roughness, and
    /// for glossy surfaces what one ray along the mirror direction hits (a plane exactly, once
    /// the ray has left the march's box).
    fn reflections(&self, s: &mut ThreadRegisters, scene: &Scene, origins: &[V], ns: &[V], rs: &[V], roughness: &[f64]) -> Vec<V> {
        let sky = |d: V| V::from(scene.sky_at(d.to_array(), self.time, &self.params));
        let mut out: Vec<V> = (0..origins.len())
            .map(|k| {
                let (r, n) = (rs[k], ns[k]);
                let rough = roughness[k].clamp(0.0, 1.0);
                let spread = 0.5 * rough * rough;
                let helper = if r.x.abs() > 0.9 { V::Y } else { V::X };
                let t1 = norm(helper.cross(r));
                let t2 = r.cross(t1);
                let mut env = sky(r);
                let turn = std::f64::consts::TAU * shadow_jitter(origins[k]);
                for i in 0..4 {
                    let a = turn + std::f64::consts::FRAC_PI_2 * i as f64;
                    let mut dk = norm(r + (t1 * a.cos() + t2 * a.sin()) * spread);
                    if dk.dot(n) < 0.0 {
                        dk -= n * (2.0 * dk.dot(n));
                    }
                    env += sky(dk);
                }
                env * 0.2
            })
            .collect();
        // One ray each for the glossy ones, all marched a step at a time.
        let mut active: Vec<usize> = (0..origins.len()).filter(|&k| roughness[k].clamp(0.0, 1.0) < REFLECT_ROUGHNESS).collect();
        let mut ts = vec![self.eps * 4.0; origins.len()];
        let (mut pts, mut ds, mut hit_at) = (vec![], vec![], vec![]);
        for _ in 0..REFLECT_STEPS {
            if active.is_empty() {
                break;
            }
            pts.clear();
            pts.extend(active.iter().map(|&k| (origins[k] + rs[k] * ts[k]).to_array()));
            ds.resize(pts.len(), 0.0);
            self.distances(s, &pts, &mut ds);
            let mut next = vec![];
            for (j, &k) in active.iter().enumerate() {
                let h = ds[j] / self.lipschitz;
                if h < self.eps {
                    hit_at.push((k, pts[j]));
                    continue;
                }
                ts[k] += h;
                if ts[k] > self.max_distance {
                    continue;
                }
                // Leaving the march's box, the ray can meet only a plane (shade.wgsl).
                if let Some((lo, hi)) = self.march_bounds {
                    let q = origins[k] + rs[k] * ts[k];
                    let out = beyond_box(q, lo, hi, self.eps * self.lipschitz);
                    if out.dot(out) > 0.0 && rs[k].dot(out) >= 0.0 {
                        if let Some(split) = self.planes() {
                            let t = ts[k] + split.hit(q.to_array(), rs[k].to_array());
                            if t <= self.max_distance {
                                hit_at.push((k, (origins[k] + rs[k] * t).to_array()));
                            }
                        }
                        continue;
                    }
                }
                next.push(k);
            }
            active = next;
        }
        let qs: Vec<P> = hit_at.iter().map(|&(_, q)| q).collect();
        let mats = self.surface_materials(s, scene, &qs);
        for (&(k, _), m) in hit_at.iter().zip(&mats) {
            let ambient = V::from(scene.sky_ambient_at((rs[k] * -1.0).to_array(), self.time, &self.params));
            let seen = V::from(m.emission) + V::from(m.color) * ambient * 0.6;
            out[k] = mix(seen, out[k], roughness[k].clamp(0.0, 1.0) / REFLECT_ROUGHNESS);
        }
        out
    }

    /// The shaded colour of each ray, as `sdfc_shade`, the volumes in front of it composited
    /// (their first samples jittered by `jitters`).
    fn shade(&self, s: &mut ThreadRegisters, scene: &Scene, ros: &[V], rds: &[V], jitters: &[f64]) -> Vec<V> {
        let marches = self.march(s, ros, rds);
        let out = self.shade_surfaces(s, scene, ros, rds, &marches);
        if scene.volumes.is_empty() {
            return out;
        }
        let tmax: Vec<f64> = marches.iter().map(|m| if m.hit { m.t } else { self.max_distance }).collect();
        let vols = self.volumes(s, scene, ros, rds, &tmax, jitters);
        out.iter().zip(vols).map(|(&c, (light, tr, _))| c * tr + light).collect()
    }

    /// The colour of each ray without the volumes in front.
    fn shade_surfaces(&self, s: &mut ThreadRegisters, scene: &Scene, ros: &[V], rds: &[V], marches: &[March]) -> Vec<V> {
        let mut out: Vec<V> = rds.iter().map(|&d| self.background(scene, d)).collect();
        let hits: Vec<usize> = (0..rds.len()).filter(|&i| marches[i].hit).collect();
        if hits.is_empty() {
            return out;
        }
        let ps: Vec<V> = hits.iter().map(|&i| ros[i] + rds[i] * marches[i].t).collect();
        let ns = self.normals(s, &ps);
        let mats = self.surface_materials(s, scene, &ps.iter().map(|p| p.to_array()).collect::<Vec<P>>());
        let origins: Vec<V> = ps.iter().zip(&ns).map(|(&p, &n)| p + n * (self.eps * 4.0)).collect();
        let mut cols: Vec<V> = mats.iter().map(|m| V::from(m.emission)).collect();
        for light in &self.lights {
            let mut lit = vec![];
            let (mut ls, mut dists, mut falloffs) = (vec![], vec![], vec![]);
            for (k, (&o, &n)) in origins.iter().zip(&ns).enumerate() {
                let (l, dist, falloff) = if light.directional {
                    (V::from(light.vector), self.max_distance, 1.0)
                } else {
                    let to = V::from(light.vector) - o;
                    let dist = to.dot(to).sqrt();
                    (to * (1.0 / dist), dist, 1.0 / (dist * dist).max(1e-4))
                };
                if n.dot(l) > 0.0 {
                    lit.push(k);
                    ls.push(l);
                    dists.push(dist);
                    falloffs.push(falloff);
                }
            }
            let shadows = if light.shadow > 0.0 {
                let os: Vec<V> = lit.iter().map(|&k| origins[k]).collect();
                self.shadows(s, &os, &ls, &dists, light.shadow)
            } else {
                vec![1.0; lit.len()]
            };
            for (j, &k) in lit.iter().enumerate() {
                let v = rds[hits[k]] * -1.0;
                // Volumes between the surface and the light shade it too.
                let through = if scene.volumes.is_empty() { 1.0 } else { self.volume_transmittance(scene, origins[k], ls[j], dists[j]) };
                let radiance = V::from(light.radiance) * (falloffs[j] * shadows[j] * through);
                cols[k] += radiance * brdf(ns[k], v, ls[j], &mats[k]);
            }
        }
        let aos = if scene.render.ao { self.ambient_occlusion(s, &ps, &ns) } else { vec![1.0; ps.len()] };
        let rs: Vec<V> = hits.iter().zip(&ns).map(|(&i, &n)| rds[i] - n * (2.0 * n.dot(rds[i]))).collect();
        let roughness: Vec<f64> = mats.iter().map(|m| m.roughness).collect();
        let envs = self.reflections(s, scene, &origins, &ns, &rs, &roughness);
        for (k, &i) in hits.iter().enumerate() {
            let (n, mat, ao, rd) = (ns[k], &mats[k], aos[k], rds[i]);
            let v = rd * -1.0;
            let mut col = cols[k];
            let sky = V::from(scene.sky_ambient_at(n.to_array(), self.time, &self.params));
            col += V::from(mat.color) * (1.0 - mat.metallic) * sky * (0.35 * ao);
            let env = envs[k];
            let f0 = mix(V::splat(0.04), V::from(mat.color), mat.metallic);
            let ndv = n.dot(v).max(0.0);
            let gloss = 1.0 - mat.roughness.clamp(0.0, 1.0);
            let fenv = f0.map(|f| f + (gloss.max(f) - f) * (1.0 - ndv).powi(5));
            col += env * fenv * (ao * (0.25 + 0.75 * gloss));
            if scene.render.fog > 0.0 {
                col = mix(self.background(scene, rd), col, (-scene.render.fog * marches[i].t).exp());
            }
            let far = ((marches[i].t - 0.5 * self.max_distance) / (0.5 * self.max_distance)).clamp(0.0, 1.0);
            col = mix(col, self.background(scene, rd), far * far * (3.0 - 2.0 * far));
            out[i] = col;
        }
        out
    }
}

fn brdf(n: V, v: V, l: V, m: &MaterialAt) -> V {
    let ndl = n.dot(l).max(0.0);
    let hv = norm(l + v);
    let ndh = n.dot(hv).max(0.0);
    let r = m.roughness.clamp(0.03, 1.0);
    let shininess = 2.0 / r.powi(4) - 2.0;
    let f0 = mix(V::splat(0.04), V::from(m.color), m.metallic);
    let fres = f0 + (V::ONE - f0) * (1.0 - hv.dot(v).max(0.0)).powi(5);
    let spec = fres * ((shininess + 8.0) / 25.132741 * ndh.powf(shininess));
    let diffuse = V::from(m.color) * (1.0 - m.metallic) * (V::ONE - fres);
    (diffuse + spec * std::f64::consts::PI) * ndl
}
