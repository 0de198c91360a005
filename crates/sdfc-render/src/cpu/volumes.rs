//! The CPU backend's volumes: `sdfc_volume_march` (`sdfc_ir::volume`'s samples, weights and
//! constants) over the tapes, a tile's rays advanced one sample at a time so that the shadow rays
//! of a sample go to the tape in one batch.

use super::{InstantTracer, ThreadRegisters, V};
use sdfc_ir::Scene;
use sdfc_ir::volume;

impl InstantTracer<'_> {
    /// The medium at `p`: volumes' shapes by the tree evaluator.
    fn medium(&self, scene: &Scene, p: V) -> volume::MediumAt {
        match &self.volume_shapes {
            Some(e) => volume::medium_at(&scene.volumes, &scene.exprs, p.to_array(), self.time, &self.params, &|n, q| e.node(n, q)),
            None => volume::medium_at(&scene.volumes, &scene.exprs, p.to_array(), self.time, &self.params, &|_, _| f64::INFINITY),
        }
    }

    /// `sdfc_volume_transmittance`: through the volumes from `p` along `l`, up to `dist`.
    pub(super) fn volume_transmittance(&self, scene: &Scene, p: V, l: V, dist: f64) -> f64 {
        let Some((lo, hi, _)) = volume::union_box(&scene.volumes) else { return 1.0 };
        let Some((t0, t1)) = volume::ray_box(p.to_array(), l.to_array(), lo, hi) else { return 1.0 };
        let t1 = t1.min(dist);
        if t0 >= t1 {
            return 1.0;
        }
        let dt = (t1 - t0) / volume::LIGHT_STEPS as f64;
        let tau: f64 = (0..volume::LIGHT_STEPS)
            .map(|k| {
                let q = p + l * (t0 + (k as f64 + 0.5) * dt);
                self.medium(scene, q).extinction() * dt
            })
            .sum();
        (-tau).exp()
    }

    /// `sdfc_volume_march` for each ray, the rays of the tile advanced together so that the
    /// shadow rays of one sample go to the tape in one batch: the light gathered, the
    /// transmittance and the number of samples.
    pub(super) fn volumes(
        &self,
        s: &mut ThreadRegisters,
        scene: &Scene,
        ros: &[V],
        rds: &[V],
        tmax: &[f64],
        jitters: &[f64],
    ) -> Vec<(V, f64, u32)> {
        let mut out = vec![(V::ZERO, 1.0, 0u32); ros.len()];
        let Some((lo, hi, step)) = volume::union_box(&scene.volumes) else { return out };
        // (ray, t0, t1, dt)
        let mut active: Vec<(usize, f64, f64, f64)> = (0..ros.len())
            .filter_map(|i| {
                let (t0, t1) = volume::ray_box(ros[i].to_array(), rds[i].to_array(), lo, hi)?;
                let t1 = t1.min(tmax[i]);
                (t0 < t1).then(|| (i, t0, t1, volume::ray_step(t0, t1, step)))
            })
            .collect();
        let ambient = V::from(scene.sky_ambient_at([0.0, 1.0, 0.0], self.time, &self.params)) * volume::AMBIENT;
        let mut k = 0u32;
        while !active.is_empty() && k <= volume::MAX_STEPS {
            // This sample of every ray still inside.
            let mut samples = vec![];
            for &(i, t0, t1, dt) in &active {
                if let Some((t, len)) = volume::segment(t0, t1, dt, jitters[i], k) {
                    let p = ros[i] + rds[i] * t;
                    samples.push((i, p, len, self.medium(scene, p)));
                }
            }
            // The lights' share at the samples that scatter.
            let scattering: Vec<usize> = (0..samples.len()).filter(|&j| samples[j].3.sigma_s > 0.0).collect();
            let mut lit = vec![V::ZERO; samples.len()];
            for light in &self.lights {
                let geometry: Vec<(V, f64, f64)> = scattering
                    .iter()
                    .map(|&j| {
                        let p = samples[j].1;
                        if light.directional {
                            (V::from(light.vector), self.max_distance, 1.0)
                        } else {
                            let to = V::from(light.vector) - p;
                            let dist = to.dot(to).sqrt();
                            (to * (1.0 / dist), dist, 1.0 / (dist * dist).max(1e-4))
                        }
                    })
                    .collect();
                let shadows = if light.shadow > 0.0 {
                    let os: Vec<V> = scattering.iter().map(|&j| samples[j].1).collect();
                    let ls: Vec<V> = geometry.iter().map(|g| g.0).collect();
                    let ds: Vec<f64> = geometry.iter().map(|g| g.1).collect();
                    self.shadows(s, &os, &ls, &ds, light.shadow)
                } else {
                    vec![1.0; scattering.len()]
                };
                for (n, &j) in scattering.iter().enumerate() {
                    let (i, p, _, m) = samples[j];
                    let (l, dist, falloff) = geometry[n];
                    let through = self.volume_transmittance(scene, p, l, dist);
                    let w = falloff * shadows[n] * volume::scatter_weight(through, m.g, rds[i].dot(l));
                    lit[j] += V::from(light.radiance) * w;
                }
            }
            // The sky above each scattering sample, under the surfaces' soft shadow.
            let open = {
                let os: Vec<V> = scattering.iter().map(|&j| samples[j].1).collect();
                let ups = vec![V::Y; os.len()];
                let ds: Vec<f64> = os.iter().map(|p| hi[1] - p[1] + volume::SKY_MARGIN).collect();
                self.shadows(s, &os, &ups, &ds, volume::SKY_SOFTNESS)
            };
            let mut sky_open = vec![1.0; samples.len()];
            for (n, &j) in scattering.iter().enumerate() {
                sky_open[j] = open[n];
            }
            for (j, &(i, p, len, m)) in samples.iter().enumerate() {
                let o = &mut out[i];
                o.2 += 1;
                let st = m.extinction();
                let mut source = V::from(m.emission);
                if m.sigma_s > 0.0 {
                    let up = self.volume_transmittance(scene, p, V::Y, f64::INFINITY);
                    let sky = ambient * (volume::ambient_weight(up) * sky_open[j]);
                    source += V::from(m.albedo) * (lit[j] + sky) * m.sigma_s;
                }
                let tr = (-st * len).exp();
                let gain = if st > 1e-6 { (1.0 - tr) / st } else { len };
                o.0 += source * (o.1 * gain);
                o.1 *= tr;
            }
            let done: std::collections::HashSet<usize> = samples.iter().map(|x| x.0).collect();
            active.retain(|&(i, ..)| done.contains(&i) && out[i].1 >= volume::MIN_TRANSMITTANCE);
            k += 1;
        }
        out
    }
}
