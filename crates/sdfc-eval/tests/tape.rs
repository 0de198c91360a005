//! The tape against the tree evaluator on generated programs (the robustness test's generator:
//! every kind of shape, transforms, blends, loops, `time` and a param), at every `-O`, with and
//! without grids, at run-time inputs other than the defaults: within 1e-12.

#[path = "../../../tests/it/support/programs.rs"]
mod programs;

use proptest::strategy::{Strategy, ValueTree};
use sdfc_elaborate::{NoImports, elaborate};
use sdfc_eval::{Evaluator, Tape};
use sdfc_ir::Grids;
use sdfc_ir::opt::{OptLevel, optimize};
use sdfc_syntax::FileId;

#[test]
fn tape_matches_the_tree_evaluator_on_generated_programs() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut compiled = 0;
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut rand = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 8.0 - 4.0
    };
    for _ in 0..600 {
        let body = programs::shape().new_tree(&mut runner).unwrap().current();
        let src = format!("param w = 0.5 in 0..1\nscene {{ {body} }}");
        let Some(scene) = elaborate(FileId(0), &src, &mut NoImports).scene else { continue };
        compiled += 1;
        let pts: Vec<[f64; 3]> = (0..96).map(|_| [rand(), rand(), rand()]).collect();
        for level in [OptLevel::O0, OptLevel::O1, OptLevel::O2] {
            let s = optimize(&scene, level);
            for grids in [Grids::Off, Grids::Camera, Grids::Shadow] {
                let (time, params) = (1.3, vec![0.8]);
                let tape = Tape::new(&s, &sdfc_ir::SceneInfo::of(&s), time, &params, grids).unwrap();
                let mut scratch = tape.scratch();
                let mut got = vec![0.0; pts.len()];
                tape.eval(&mut scratch, &pts, &mut got);
                let ev = Evaluator { grids, ..Evaluator::with_inputs(&s, time, params.clone()) };
                let hit_tape = Tape::new_hit(&s, &sdfc_ir::SceneInfo::of(&s), time, &params, grids).unwrap();
                let mut hits = vec![(0.0, sdfc_ir::MaterialId(0)); pts.len()];
                hit_tape.eval_hit(&mut hit_tape.scratch(), &pts, &mut hits);
                let same = |g: f64, want: f64| {
                    (g - want).abs() <= 1e-12 * want.abs().max(1.0)
                        || (g.is_infinite() && want.is_infinite())
                        || (g.is_nan() && want.is_nan())
                };
                for ((p, g), (hd, hm)) in pts.iter().zip(&got).zip(&hits) {
                    let want = ev.distance(*p);
                    assert!(same(*g, want), "{level:?} grids {grids:?} at {p:?}: tape {g}, tree {want}\n{src}");
                    let (wd, wm) = ev.hit(*p);
                    assert!(
                        same(*hd, wd) && *hm == wm,
                        "{level:?} grids {grids:?} at {p:?}: hit tape ({hd}, {hm:?}), tree ({wd}, {wm:?})\n{src}"
                    );
                }
            }
        }
    }
    assert!(compiled >= 200, "only {compiled} programs compiled");
}

/// A big culled union, with groups (blended unions, intersections and differences of
/// primitives, with materials) among its children: the tape reads the grid from records, and
/// agrees with the tree's grid walk.
#[test]
fn tape_reads_culled_unions_like_the_tree() {
    let src = "material a { color: #f00 }\nmaterial b { color: #0f0 }\nscene { plane() for i in 0..2000 { sphere(0.05 + 0.1 * fract(i * 0.618)).rotate([i, 2 * i, 0]).translate([fract(i * 0.1234) * 8 - 4, fract(i * 0.3571) * 8 - 4, fract(i * 0.7719) * 8 - 4]) box(0.1).translate([fract(i * 0.5)* 8 - 4, 1, fract(i * 0.25) * 8 - 4]).material(a) } for j in 0..300 { union(smooth: 0.3) { sphere(0.2).translate([fract(j * 0.913) * 8 - 4, fract(j * 0.411) * 8 - 4, 0]) torus(0.2, 0.05).rotate([j, 0, 0]).translate([0, fract(j * 0.277) * 8 - 4, fract(j * 0.613) * 8 - 4]).material(a) } union(chamfer: 0.1) { box(0.1) sphere(0.15).translate([0.2, 0, 0]) }.material(b).translate([fract(j * 0.7) * 8 - 4, fract(j * 0.3) * 8 - 4, 2]) difference { box(0.4).material(b) sphere(0.25).material(a) cylinder(0.1, 0.9) }.rotate([j, 0, 0]).translate([fract(j * 0.31) * 8 - 4, fract(j * 0.57) * 8 - 4, -2]) intersection(smooth: 0.05) { box(0.3).material(a) sphere(0.2).material(b) }.translate([fract(j * 0.83) * 8 - 4, -2, fract(j * 0.19) * 8 - 4]) } }";
    let scene = optimize(&elaborate(FileId(0), src, &mut NoImports).scene.unwrap(), OptLevel::O2);
    let culled = scene.nodes.iter().find_map(|n| match &n.kind {
        sdfc_ir::NodeKind::Culled { children, .. } => Some(children),
        _ => None,
    });
    let groups = culled
        .expect("culled")
        .iter()
        .filter(|c| sdfc_ir::opt::cull::cull_record(&scene, **c).is_some_and(|r| r.prims().len() > 1))
        .count();
    assert!(groups >= 900, "only {groups} groups culled");
    let pts: Vec<[f64; 3]> =
        (0..5000).map(|k| [(k as f64 * 0.37) % 9.0 - 4.5, (k as f64 * 0.73) % 9.0 - 4.5, (k as f64 * 0.11) % 9.0 - 4.5]).collect();
    for grids in [Grids::Off, Grids::Camera, Grids::Shadow] {
        let tape = Tape::new(&scene, &sdfc_ir::SceneInfo::of(&scene), 0.0, &[], grids).unwrap();
        let mut got = vec![0.0; pts.len()];
        tape.eval(&mut tape.scratch(), &pts, &mut got);
        let ev = Evaluator { grids, ..Evaluator::new(&scene) };
        let hit_tape = Tape::new_hit(&scene, &sdfc_ir::SceneInfo::of(&scene), 0.0, &[], grids).unwrap();
        let mut hits = vec![(0.0, sdfc_ir::MaterialId(0)); pts.len()];
        hit_tape.eval_hit(&mut hit_tape.scratch(), &pts, &mut hits);
        for ((p, g), h) in pts.iter().zip(&got).zip(&hits) {
            let want = ev.distance(*p);
            assert!((g - want).abs() <= 1e-12 * want.abs().max(1.0), "grids {grids:?} at {p:?}: tape {g}, tree {want}");
            let (wd, wm) = ev.hit(*p);
            assert!(
                (h.0 - wd).abs() <= 1e-12 * wd.abs().max(1.0) && h.1 == wm,
                "grids {grids:?} at {p:?}: hit tape {h:?}, tree ({wd}, {wm:?})"
            );
        }
    }
}

/// Groups of every blend, 2 to 16 members with their own materials, `k` large, small or zero,
/// members close together or far apart: the tape folds only the members near enough
/// to change a group's value (`fold_near`), and still agrees with the tree's whole fold, at
/// points between and around the members.
#[test]
fn tape_folds_only_the_near_members_of_groups_exactly() {
    let blends: Vec<&str> = sdfc_ir::blend::BLENDS.iter().map(|b| b.name).collect();
    let ks = [0.4, 0.05, 0.0, 1.5];
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut unit = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..40 {
        let mut groups = String::new();
        for g in 0..8 {
            let (blend, k) = (blends[(case + g) % blends.len()], ks[(case * 3 + g) % ks.len()]);
            let spread = [0.3, 1.0, 6.0][(case + 2 * g) % 3];
            let centre = [unit() * 8.0 - 4.0, unit() * 8.0 - 4.0, unit() * 8.0 - 4.0];
            let members: Vec<String> = (0..2 + (case * 5 + g * 3) % 15)
                .map(|i| {
                    let at: Vec<f64> = centre.iter().map(|c| c + (unit() - 0.5) * spread).collect();
                    let shape = ["sphere(0.2)", "box([0.2, 0.1, 0.15]).rotate([30, 40, 0])", "torus(0.2, 0.06).rotate([90, 0, 0])"][i % 3];
                    format!("{shape}.material(m{}).translate([{}, {}, {}])", (i + g) % 3, at[0], at[1], at[2])
                })
                .collect();
            groups += &format!("union({blend}: {k}) {{ {} }}\n", members.join(" "));
        }
        // Enough primitives beside the groups for the union to be culled.
        let src = format!(
            "material m0 {{ color: #f00 }}\nmaterial m1 {{ color: #0f0 }}\nmaterial m2 {{ color: #00f }}\nscene {{ for i in 0..64 {{ sphere(0.1).translate([fract(i * 0.1234) * 8 - 4, fract(i * 0.3571) * 8 - 4, fract(i * 0.7719) * 8 - 4]) }}\n{groups} }}"
        );
        let elaborated = elaborate(FileId(0), &src, &mut NoImports);
        let scene = optimize(&elaborated.scene.unwrap_or_else(|| panic!("{:?}\n{src}", elaborated.diagnostics)), OptLevel::O2);
        let culled = scene.nodes.iter().find_map(|n| match &n.kind {
            sdfc_ir::NodeKind::Culled { children, .. } => Some(children),
            _ => None,
        });
        let grouped = culled
            .expect("culled")
            .iter()
            .filter(|c| sdfc_ir::opt::cull::cull_record(&scene, **c).is_some_and(|r| r.prims().len() > 1))
            .count();
        assert_eq!(grouped, 8, "every group culled\n{src}");
        let pts: Vec<[f64; 3]> = (0..3000).map(|_| [unit() * 10.0 - 5.0, unit() * 10.0 - 5.0, unit() * 10.0 - 5.0]).collect();
        let info = sdfc_ir::SceneInfo::of(&scene);
        for grids in [Grids::Camera, Grids::Shadow] {
            let ev = Evaluator { grids, ..Evaluator::new(&scene) };
            let tape = Tape::new_hit(&scene, &info, 0.0, &[], grids).unwrap();
            let mut hits = vec![(0.0, sdfc_ir::MaterialId(0)); pts.len()];
            tape.eval_hit(&mut tape.scratch(), &pts, &mut hits);
            for (p, h) in pts.iter().zip(&hits) {
                let (wd, wm) = ev.hit(*p);
                assert!(
                    (h.0 - wd).abs() <= 1e-12 * wd.abs().max(1.0) && h.1 == wm,
                    "grids {grids:?} at {p:?}: hit tape {h:?}, tree ({wd}, {wm:?})\n{src}"
                );
            }
        }
    }
}

/// The value boxes the tapes skip union children by hold: at points outside a node's box, its
/// distance is at least the distance to the box (generated programs, every node, every level).
#[test]
fn value_boxes_bound_the_distance_from_below() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut checked = 0;
    for _ in 0..300 {
        let body = programs::shape().new_tree(&mut runner).unwrap().current();
        let src = format!("param w = 0.5 in 0..1\nscene {{ {body} }}");
        let Some(scene) = elaborate(FileId(0), &src, &mut NoImports).scene else { continue };
        for level in [OptLevel::O0, OptLevel::O2] {
            let s = optimize(&scene, level);
            let info = sdfc_ir::SceneInfo::of(&s);
            let ev = Evaluator::with_inputs(&s, 1.3, vec![0.8]);
            for (i, vb) in info.value_boxes.iter().enumerate() {
                let Some(b) = vb else { continue };
                for k in 0..24 {
                    let f = |j: usize| ((k * 7 + j * 13) as f64 * 0.618_033_988_7).fract();
                    let p: [f64; 3] = std::array::from_fn(|j| b.min[j] - 1.0 + (b.max[j] - b.min[j] + 2.0) * f(j));
                    let d2: f64 = (0..3).map(|j| (b.min[j] - p[j]).max(p[j] - b.max[j]).max(0.0).powi(2)).sum();
                    if d2 == 0.0 {
                        continue;
                    }
                    let d = ev.node(sdfc_ir::NodeId(i as u32), p);
                    assert!(d >= d2.sqrt() - 1e-9, "node {i} at {p:?}: distance {d} below its box's {} ({b:?})\n{src}", d2.sqrt());
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 10_000, "only {checked} points");
}
