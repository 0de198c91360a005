//! The CPU backend's frame: a tracer per instant of the exposure, the lens's rays, tiles of
//! pixels over all cores (rayon), the samples of each pixel and the outputs (`compute.wgsl`'s
//! `sdfc_main`), and the colour's tonemap and packing.

use super::{Evaluators, InstantTracer, MarchField, P, TILE_SIDE, ThreadRegisters, V, norm};
use crate::{Aov, Frame};
use rayon::prelude::*;
use sdfc_eval::expr_tape::{ExprScratch, ExprTape};
use sdfc_eval::{Evaluator, Tape};
use sdfc_ir::volume;
use sdfc_ir::{Grids, MaterialId, Scene, SceneInfo};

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
    V::new((1.5 * t).clamp(0.0, 1.0), (2.0 * t - 0.5).clamp(0.0, 1.0), (4.0 * t * (1.0 - t) + (3.0 * t - 2.0).max(0.0)).clamp(0.0, 1.0))
}

/// The tracer for one instant: tapes, lights and materials at `time`.
fn tracer_at<'s>(scene: &'s Scene, info: &SceneInfo, time: f64, params: &[f64]) -> InstantTracer<'s> {
    let r = &scene.render;
    let params = params.to_vec();
    // The tracer reads culled unions' grids, as the GPU's does: camera rays their shorter lists.
    let tree = |grids: Grids| Evaluator { grids, ..Evaluator::with_inputs(scene, time, params.clone()) };
    let tapes = (
        Tape::new(scene, info, time, &params, Grids::Shadow),
        Tape::new_hit(scene, info, time, &params, Grids::Shadow),
        Tape::new(scene, info, time, &params, Grids::Camera),
    );
    let field = match tapes {
        (Ok(distance), Ok(hit), Ok(camera)) => Evaluators::Tapes { distance, hit, camera },
        _ => Evaluators::Tree { ev: tree(Grids::Shadow), camera: tree(Grids::Camera) },
    };
    let textures = scene.has_textures().then(|| (tree(Grids::Shadow), time, params.clone()));
    let march_field = match &info.planes {
        None => MarchField::Scene,
        Some(split) => {
            let tape = match &field {
                Evaluators::Tapes { .. } => Tape::new_union(scene, info, time, &params, Grids::Camera, &split.rest).ok(),
                Evaluators::Tree { .. } => None,
            };
            match (tape, &field) {
                (None, Evaluators::Tapes { .. }) => MarchField::Scene,
                (tape, _) => MarchField::Rest { tape, split: split.clone() },
            }
        }
    };
    let march_bounds = match &march_field {
        MarchField::Scene => info.root_bounds(scene).map(|b| (V::from(b.min), V::from(b.max))),
        MarchField::Rest { split, .. } => split.rest_bounds.map(|b| (V::from(b.min), V::from(b.max))),
    };
    let gradient = match info.normals(scene) {
        sdfc_ir::normals::Normals::Analytic(g) => Some(ExprTape::new_many(&g.exprs, &g.gradient, time, &params)),
        sdfc_ir::normals::Normals::Differences(_) => None,
    };
    InstantTracer {
        field,
        gradient,
        march_field,
        march_bounds,
        lights: scene.lights_at(time, &params),
        materials: (0..scene.materials.len()).map(|i| scene.material_at(MaterialId(i as u32), [0.0; 3], time, &params)).collect(),
        textures,
        volume_shapes: scene.volumes.iter().any(|v| v.shape.is_some()).then(|| tree(Grids::Shadow)),
        lipschitz: info.step_divisor(scene),
        max_steps: r.max_steps,
        max_distance: r.max_distance,
        eps: r.epsilon,
        relaxation: r.relaxation,
        refine: info.refines_near_misses(scene),
        background: V::from(r.background),
        time,
        params: params.clone(),
    }
}

/// Renders a frame of `scene` on the CPU; same output format as [`crate::Gpu::render`].
pub fn render(scene: &Scene, info: &SceneInfo, frame: &Frame) -> Vec<u32> {
    let (time, params) = (frame.time as f64, frame.params.iter().map(|&p| p as f64).collect::<Vec<_>>());
    // One tracer per instant of the exposure (motion blur: sample s of n at time + shutter s / n).
    let n = if frame.aov == Aov::Color { frame.samples.max(1) } else { 1 };
    let instants = if scene.render.shutter > 0.0 { n } else { 1 };
    let tracers: Vec<InstantTracer> =
        (0..instants).map(|s| tracer_at(scene, info, time + scene.render.shutter * s as f64 / n as f64, &params)).collect();
    let c = &frame.view;
    let (fwd, right, up) = c.basis();
    let (fwd, right, up, position) = (V::from(fwd), V::from(right), V::from(up), V::from(c.position));
    let tan_half = c.tan_half_fov();
    let (w, h) = (frame.width as usize, frame.height as usize);
    let (lens, focus) = (c.lens, c.focus_distance());
    // `sdfc_lens_ray`: the pinhole (or orthographic) ray through pixel centre (px, py), bent
    // through lens point (u, v).
    let ray = |px: f64, py: f64, u: f64, v: f64| -> (V, V) {
        let (nx, ny) = (2.0 * px / w as f64 - 1.0, 1.0 - 2.0 * py / h as f64);
        let (mut origin, mut dir) = if lens.ortho > 0.0 {
            let (x, y) = (nx * (w as f64 / h as f64) * 0.5 * lens.ortho, ny * 0.5 * lens.ortho);
            (position + (right * x + up * y), fwd)
        } else {
            let dc = norm(V::new(nx * (w as f64 / h as f64) * tan_half, ny * tan_half, -1.0));
            (position, norm(right * dc.x + up * dc.y + fwd * -dc.z))
        };
        if lens.aperture > 0.0 {
            let through = origin + dir * (focus / dir.dot(fwd));
            let (r, a) = (lens.aperture * u.sqrt(), std::f64::consts::TAU * v);
            origin += (right * a.cos() + up * a.sin()) * r;
            dir = norm(through - origin);
        }
        (origin, dir)
    };
    let [rx, ry, rw, rh] = frame.crop().map(|c| c as usize);
    let screen = sdfc_ir::screen::Bodies::of(scene, info)
        .and_then(|b| b.lists(&frame.view, frame.width, frame.height, scene.render.relaxation, sdfc_ir::screen::MAX_LISTED_CPU));
    let tiles: Vec<(usize, usize)> = (0..rh.div_ceil(TILE_SIDE))
        .flat_map(|ty| (0..rw.div_ceil(TILE_SIDE)).map(move |tx| (rx + tx * TILE_SIDE, ry + ty * TILE_SIDE)))
        .collect();
    let scratch = || -> Vec<ThreadRegisters> {
        tracers
            .iter()
            .map(|tracer| match &tracer.field {
                Evaluators::Tapes { distance, hit, camera } => ThreadRegisters {
                    distance: Some(distance.scratch()),
                    hit: Some(hit.scratch()),
                    camera: Some(camera.scratch()),
                    rest: match &tracer.march_field {
                        MarchField::Rest { tape: Some(t), .. } => Some(t.scratch()),
                        _ => None,
                    },
                    gradient: ExprScratch::default(),
                },
                Evaluators::Tree { .. } => {
                    ThreadRegisters { distance: None, hit: None, camera: None, rest: None, gradient: ExprScratch::default() }
                }
            })
            .collect()
    };
    let rendered: Vec<Vec<(usize, u32)>> = tiles
        .par_iter()
        .map_init(scratch, |s, &(x0, y0)| {
            let pixels: Vec<(usize, usize)> =
                (y0..(y0 + TILE_SIDE).min(ry + rh)).flat_map(|y| (x0..(x0 + TILE_SIDE).min(rx + rw)).map(move |x| (x, y))).collect();
            // Camera rays evaluate only the children their tile of pixels can meet.
            let listed = screen
                .as_ref()
                .and_then(|l| l.covering(x0 as u32, (x0 + TILE_SIDE).min(rx + rw) as u32, y0 as u32, (y0 + TILE_SIDE).min(ry + rh) as u32));
            for scratch in s.iter_mut() {
                for camera in [&mut scratch.camera, &mut scratch.rest].into_iter().flatten() {
                    camera.set_listed(listed.clone());
                }
            }
            let values = render_tile(&tracers, s, scene, frame, &pixels, &ray);
            pixels.iter().map(|&(x, y)| (y - ry) * rw + (x - rx)).zip(values).collect()
        })
        .collect();
    let mut image = vec![0u32; rw * rh];
    for (i, v) in rendered.into_iter().flatten() {
        image[i] = v;
    }
    image
}

/// The pixels of one tile.
fn render_tile(
    tracers: &[InstantTracer],
    scratch: &mut [ThreadRegisters],
    scene: &Scene,
    frame: &Frame,
    pixels: &[(usize, usize)],
    ray: &dyn Fn(f64, f64, f64, f64) -> (V, V),
) -> Vec<u32> {
    let (tracer, s) = (&tracers[0], &mut scratch[0]);
    if frame.aov != Aov::Color {
        let (ros, rds): (Vec<V>, Vec<V>) = pixels.iter().map(|&(x, y)| ray(x as f64 + 0.5, y as f64 + 0.5, 0.0, 0.0)).unzip();
        let marches = tracer.march(s, &ros, &rds);
        let vols = if matches!(frame.aov, Aov::Transmittance | Aov::Steps | Aov::StepCount) {
            let tmax: Vec<f64> = marches.iter().map(|m| if m.hit { m.t } else { tracer.max_distance }).collect();
            let jitters: Vec<f64> = pixels.iter().map(|&(x, y)| volume::jitter(x as u32, y as u32, 0)).collect();
            tracer.volumes(s, scene, &ros, &rds, &tmax, &jitters)
        } else {
            vec![(V::ZERO, 1.0, 0); pixels.len()]
        };
        let ps: Vec<V> = ros.iter().zip(&rds).zip(&marches).map(|((&ro, &rd), m)| ro + rd * m.t).collect();
        let hit_ps: Vec<V> = ps.iter().zip(&marches).filter(|(_, m)| m.hit).map(|(p, _)| *p).collect();
        let mut normals = match frame.aov {
            Aov::Normal => tracer.normals(s, &hit_ps).into_iter(),
            _ => vec![].into_iter(),
        };
        let mut materials = match frame.aov {
            Aov::Material => tracer.materials(s, &hit_ps.iter().map(|p| p.to_array()).collect::<Vec<P>>()).into_iter(),
            _ => vec![].into_iter(),
        };
        return marches
            .iter()
            .zip(&vols)
            .map(|(m, vol)| match frame.aov {
                Aov::Mask => {
                    if m.hit {
                        0xffff_ffff
                    } else {
                        0
                    }
                }
                Aov::Depth => ((m.t / tracer.max_distance).clamp(0.0, 1.0) * 65535.0 + 0.5) as u32,
                Aov::Transmittance => (vol.1.clamp(0.0, 1.0) * 65535.0 + 0.5) as u32,
                Aov::Steps => pack(heat((m.steps + vol.2) as f64 / tracer.max_steps as f64)),
                Aov::StepCount => m.steps + vol.2,
                // The CPU has no counting build.
                Aov::PrimEvals => 0,
                _ if !m.hit => pack(V::ZERO),
                Aov::Normal => pack(normals.next().expect("a normal per hit") * 0.5 + V::splat(0.5)),
                _ => {
                    let MaterialId(id) = materials.next().expect("a material per hit");
                    let f = id as f64;
                    let hsh = V::new(f * 12.9898 + 1.0, f * 78.233 + 2.0, f * 37.719 + 3.0).map(|a| {
                        let s = a.sin() * 43758.5453;
                        s - s.floor()
                    });
                    pack(if id == 0 { V::splat(0.5) } else { hsh * 0.8 + V::splat(0.2) })
                }
            })
            .collect();
    }
    let n = frame.samples.max(1);
    let mut acc = vec![V::ZERO; pixels.len()];
    for sample in 0..n {
        let off = if n > 1 {
            let f = |a: f64| {
                let v = 0.5 + sample as f64 * a;
                v - v.floor()
            };
            (f(0.7548776662), f(0.5698402910))
        } else {
            (0.5, 0.5)
        };
        // The lens point (the compute tracer's), the lens's centre for one sample.
        let lens = if n > 1 {
            let f = |a: f64, b: f64| {
                let v = a + sample as f64 * b;
                v - v.floor()
            };
            (f(0.75, 0.5698402910), f(0.25, 0.7548776662))
        } else {
            (0.0, 0.0)
        };
        let (ros, rds): (Vec<V>, Vec<V>) = pixels.iter().map(|&(x, y)| ray(x as f64 + off.0, y as f64 + off.1, lens.0, lens.1)).unzip();
        let k = (sample as usize).min(tracers.len() - 1);
        let jitters: Vec<f64> = pixels.iter().map(|&(x, y)| volume::jitter(x as u32, y as u32, sample)).collect();
        for (a, c) in acc.iter_mut().zip(tracers[k].shade(&mut scratch[k], scene, &ros, &rds, &jitters)) {
            *a += tonemap(c);
        }
    }
    acc.iter().map(|a| pack(to_srgb(*a * (1.0 / n as f64)))).collect()
}
