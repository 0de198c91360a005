//! The optimizer keeps the distance: over random scenes, `-O0` and `-O2` agree on inside and
//! outside everywhere, the optimized distance is never larger (beyond 1e-5), and the two are equal
//! within 1e-5 wherever the unoptimized |d| is below 0.01. Bounded: a fixed number of cases.

use proptest::prelude::*;
use sdfc_elaborate::{NoImports, elaborate};
use sdfc_eval::Evaluator;
use sdfc_ir::Grids;
use sdfc_ir::opt::{OptLevel, optimize};
use sdfc_syntax::FileId;

fn num(lo: f64, hi: f64) -> impl Strategy<Value = String> {
    (lo..hi).prop_map(|v| format!("{v:.3}"))
}

fn vec3(lo: f64, hi: f64) -> impl Strategy<Value = String> {
    (num(lo, hi), num(lo, hi), num(lo, hi)).prop_map(|(a, b, c)| format!("[{a}, {b}, {c}]"))
}

fn primitive() -> impl Strategy<Value = String> {
    prop_oneof![
        num(0.1, 0.8).prop_map(|r| format!("sphere({r})")),
        vec3(0.2, 1.2).prop_map(|s| format!("box({s})")),
        (num(0.3, 0.8), num(0.05, 0.2)).prop_map(|(a, b)| format!("torus({a}, {b})")),
        (num(0.1, 0.5), num(0.2, 1.0)).prop_map(|(a, b)| format!("cylinder({a}, {b})")),
        (num(0.1, 0.4), num(0.2, 1.0)).prop_map(|(a, b)| format!("capsule({a}, {b})")),
        num(0.2, 0.7).prop_map(|r| format!("octahedron({r})")),
    ]
}

fn transform() -> impl Strategy<Value = String> {
    prop_oneof![
        vec3(-1.5, 1.5).prop_map(|v| format!(".translate({v})")),
        vec3(-90.0, 90.0).prop_map(|v| format!(".rotate({v})")),
        num(0.5, 1.5).prop_map(|s| format!(".scale({s})")),
        Just(String::new()),
    ]
}

fn shape() -> impl Strategy<Value = String> {
    let leaf = (primitive(), transform(), transform()).prop_map(|(p, a, b)| format!("{p}{a}{b}"));
    leaf.prop_recursive(3, 24, 4, |inner| {
        prop_oneof![
            (prop::collection::vec(inner.clone(), 1..4), transform()).prop_map(|(v, t)| format!("union {{ {} }}{t}", v.join(" "))),
            (prop::collection::vec(inner.clone(), 2..4), num(0.05, 0.3))
                .prop_map(|(v, k)| format!("union(smooth: {k}) {{ {} }}", v.join(" "))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} & {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} - {b})")),
            // A for-loop grid of translated copies, which -O2 turns into repetition.
            (primitive(), 2u32..4, 2u32..4, num(1.6, 2.5)).prop_map(|(p, n, m, s)| format!(
                "union {{ for i in 0..{n} {{ for j in 0..{m} {{ {p}.translate([i * {s}, 0, j * {s}]) }} }} }}"
            )),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn o2_keeps_the_distance(body in prop::collection::vec(shape(), 1..4), pts in prop::collection::vec((-4.0f64..4.0, -4.0f64..4.0, -4.0f64..4.0), 64)) {
        let src = format!("scene {{ {} }}", body.join("\n"));
        let el = elaborate(FileId(0), &src, &mut NoImports);
        let scene = el.scene.unwrap_or_else(|| panic!("generated scene does not compile:\n{src}\n{:?}", el.diagnostics));
        let o2 = optimize(&scene, OptLevel::O2);
        let (e0, e2) = (Evaluator::new(&scene), Evaluator::new(&o2));
        for (x, y, z) in pts {
            let p = [x, y, z];
            let (d0, d2) = (e0.distance(p), e2.distance(p));
            prop_assert!(d2 <= d0 + 1e-5, "optimized distance larger at {p:?}: {d2} > {d0}\n{src}");
            prop_assert!((d0 < 0.0) == (d2 < 0.0) || d0.abs() < 1e-9, "inside/outside differ at {p:?}: {d0} vs {d2}\n{src}");
            if d0.abs() < 0.01 {
                prop_assert!((d0 - d2).abs() <= 1e-5, "near the surface at {p:?}: {d0} vs {d2}\n{src}");
            }
        }
    }
}

/// The grid of a `for` loop becomes limited repetition at -O2, and the node count drops.
#[test]
fn for_grids_become_repetition() {
    let src = "scene { for i in 0..10 { for j in 0..10 { for k in 0..10 { sphere(0.3).translate([i, j, k]) } } } }";
    let scene = elaborate(FileId(0), src, &mut NoImports).scene.unwrap();
    let o2 = optimize(&scene, OptLevel::O2);
    assert!(scene.nodes.len() > 2000);
    assert!(o2.nodes.len() <= 4, "{}", sdfc_ir::dump::dump(&o2));
    let (e0, e2) = (Evaluator::new(&scene), Evaluator::new(&o2));
    for p in [[0.1, 0.2, 0.3], [4.5, 4.5, 4.5], [12.0, -3.0, 5.0], [9.2, 9.0, 9.4], [-0.6, 0.0, 0.0]] {
        assert!((e0.distance(p) - e2.distance(p)).abs() < 1e-12, "{p:?}");
    }
    // A shape that is not mirror-symmetric along the grid stays a union: repetition would change it.
    let src = "scene { for i in 0..10 { tri_prism(0.2, 0.5).rotate([90, 0, 0]).translate([0, 0, i]) } }";
    let scene = elaborate(FileId(0), src, &mut NoImports).scene.unwrap();
    let o2 = optimize(&scene, OptLevel::O2);
    assert!(!sdfc_ir::dump::dump(&o2).contains("repeat"));
}

/// The primitives a culled union's table holds.
fn tabled_primitive() -> impl Strategy<Value = String> {
    prop_oneof![
        num(0.1, 0.8).prop_map(|r| format!("sphere({r})")),
        (vec3(0.2, 1.2), num(0.0, 0.1)).prop_map(|(s, r)| format!("box({s}, radius: {r})")),
        (num(0.3, 0.8), num(0.05, 0.2)).prop_map(|(a, b)| format!("torus({a}, {b})")),
        (num(0.1, 0.5), num(0.2, 1.0)).prop_map(|(a, b)| format!("cylinder({a}, {b})")),
        (num(0.1, 0.4), num(0.2, 1.0)).prop_map(|(a, b)| format!("capsule({a}, {b})")),
        num(0.2, 0.7).prop_map(|r| format!("octahedron({r})")),
        (num(0.1, 0.5), num(0.2, 1.0)).prop_map(|(a, b)| format!("hex_prism({a}, {b})")),
        (num(0.1, 0.5), num(0.2, 0.4), num(0.03, 0.1)).prop_map(|(a, b, c)| format!("link({a}, {b}, {c})")),
        (num(0.1, 0.5), num(0.2, 1.0), num(0.0, 0.3)).prop_map(|(a, b, c)| format!("cone({a}, {b}, top: {c})")),
        (vec3(0.3, 1.2), num(0.02, 0.1)).prop_map(|(s, t)| format!("box_frame({s}, {t})")),
        (num(0.2, 1.0), num(0.2, 1.0)).prop_map(|(a, b)| format!("pyramid({a}, {b})")),
        // A uniform scale folds into a primitive's arguments (`opt/scale.rs`).
        (num(0.1, 0.5), num(0.5, 2.0)).prop_map(|(r, s)| format!("sphere({r}).scale({s})")),
        (vec3(0.2, 1.0), num(0.5, 2.0)).prop_map(|(b, s)| format!("box({b}).rotate([30, 0, 0]).translate([0.1, 0, 0]).scale({s})")),
    ]
}

/// A point at distance `r + delta` from `c` along the direction `(a, b)` (spherical angles).
fn near(c: [f64; 3], r: f64, a: f64, b: f64, delta: f64) -> [f64; 3] {
    let u = [a.cos() * b.sin(), b.cos(), a.sin() * b.sin()];
    std::array::from_fn(|i| c[i] + u[i] * (r + delta))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Big unions are culled at -O2 (`opt/cull.rs`), groups of blended primitives among their
    /// children, and culling keeps the optimizer's promise:
    /// never larger, same sign, and equal near surfaces, probed both at random points and
    /// within 0.01 of known spheres; read through the grids (both lists), also equal wherever
    /// the union is below the lists' margin.
    #[test]
    fn culled_unions_keep_the_distance(
        items in prop::collection::vec((tabled_primitive(), vec3(-4.0, 4.0), vec3(-90.0, 90.0)), 64..160),
        groups in prop::collection::vec((
            prop::collection::vec((tabled_primitive(), vec3(-0.7, 0.7)), 2..5),
            prop::sample::select(sdfc_ir::blend::BLENDS.iter().map(|b| b.name).chain(["hard"]).collect::<Vec<_>>()),
            prop_oneof![Just("union"), Just("intersection"), Just("difference")],
            num(0.05, 0.5),
            (-4.0f64..4.0, -4.0f64..4.0, -4.0f64..4.0),
            vec3(-90.0, 90.0),
        ), 4..12),
        group_probes in prop::collection::vec((0usize..12, (-1.5f64..1.5, -1.5f64..1.5, -1.5f64..1.5)), 96),
        spheres in prop::collection::vec(((-4.0f64..4.0, -4.0f64..4.0, -4.0f64..4.0), 0.1f64..0.6), 8),
        pts in prop::collection::vec((-6.0f64..6.0, -6.0f64..6.0, -6.0f64..6.0), 64),
        probes in prop::collection::vec((0usize..8, 0.0f64..6.283, 0.0f64..3.141, -0.009f64..0.009), 48),
    ) {
        let mut body: Vec<String> = items.iter().map(|(p, t, r)| format!("{p}.rotate({r}).translate({t})")).collect();
        body.extend(spheres.iter().map(|((x, y, z), r)| format!("sphere({r}).translate([{x}, {y}, {z}])")));
        // Blended unions of tabled primitives, and their intersections and differences, hard
        // or blended, moved as a whole, are culled as groups (a hard union is flattened).
        body.extend(groups.iter().map(|(members, blend, op, k, (x, y, z), r)| {
            let members: Vec<String> = members.iter().map(|(p, t)| format!("{p}.translate({t})")).collect();
            let how = match (*op, *blend) {
                ("union", "hard") => format!("union(smooth: {k})"),
                (op, "hard") => op.to_string(),
                (op, blend) => format!("{op}({blend}: {k})"),
            };
            format!("{how} {{ {} }}.rotate({r}).translate([{x}, {y}, {z}])", members.join(" "))
        }));
        // A plane, an ellipsoid (a bound) and a blend with it are not culled: they stay beside
        // the grid.
        let src = format!(
            "scene {{ plane([0, 1, 0], -5) ellipsoid([0.5, 0.3, 0.4]).translate([1, 2, 0]) union(smooth: 0.2) {{ sphere(0.3) ellipsoid([0.4, 0.2, 0.3]) }} {} }}",
            body.join("\n")
        );
        let scene = elaborate(FileId(0), &src, &mut NoImports).scene.unwrap();
        let o2 = optimize(&scene, OptLevel::O2);
        prop_assert!(sdfc_ir::dump::dump(&o2).contains("culled union"), "not culled:\n{src}");
        let culled_groups = o2.nodes.iter().filter_map(|n| match &n.kind {
            sdfc_ir::NodeKind::Culled { children, .. } => Some(children.iter().filter(|c| sdfc_ir::opt::cull::cull_record(&o2, **c).is_some_and(|r| r.prims().len() > 1)).count()),
            _ => None,
        }).sum::<usize>();
        prop_assert_eq!(culled_groups, groups.len(), "every group is culled:\n{}", src);
        // What the grid rests on: each culled child is at least as far as the nearest of its
        // boxes (a group's widened by its blend), here around the groups.
        let ev = Evaluator::new(&o2);
        let info = sdfc_ir::SceneInfo::of(&o2);
        for n in &o2.nodes {
            let sdfc_ir::NodeKind::Culled { children, grid } = &n.kind else { continue };
            for (k, &c) in children.iter().enumerate() {
                let record = sdfc_ir::opt::cull::cull_record(&o2, c).expect("a culled child has a record");
                // The record every back end reads is the child's.
                prop_assert_eq!(&grid.records[k], &record, "child {}'s record", k);
                let boxes = sdfc_ir::opt::cull::cull_boxes(&record, info.bounds[c.0 as usize]);
                for &(i, (dx, dy, dz)) in &group_probes {
                    let (x, y, z) = groups[i % groups.len()].4;
                    let p = [x + dx, y + dy, z + dz];
                    let to_box = boxes.iter().map(|b| (0..3).map(|a| (b.min[a] - p[a]).max(p[a] - b.max[a]).max(0.0).powi(2)).sum::<f64>().sqrt()).fold(f64::INFINITY, f64::min);
                    prop_assert!(to_box == 0.0 || ev.node(c, p) >= to_box - 1e-9, "child {c:?} at {p:?}: {} nearer than its boxes ({to_box})", ev.node(c, p));
                }
            }
        }
        let e0 = Evaluator::new(&scene);
        let margins: Vec<(f64, f64)> = o2
            .nodes
            .iter()
            .filter_map(|n| match &n.kind {
                sdfc_ir::NodeKind::Culled { grid, .. } => Some((grid.camera_margin, grid.margin)),
                _ => None,
            })
            .collect();
        let (camera_margin, margin) = margins.iter().fold((f64::INFINITY, f64::INFINITY), |a, m| (a.0.min(m.0), a.1.min(m.1)));
        prop_assert!(camera_margin <= margin && camera_margin >= 0.01, "margins {margins:?}");
        let mut points: Vec<[f64; 3]> = pts.iter().map(|&(x, y, z)| [x, y, z]).collect();
        points.extend(probes.iter().map(|&(i, a, b, delta)| {
            let ((x, y, z), r) = spheres[i];
            near([x, y, z], r, a, b, delta)
        }));
        // Around the groups, where their blends lower the union below their members'.
        points.extend(group_probes.iter().map(|&(i, (dx, dy, dz))| {
            let (x, y, z) = groups[i % groups.len()].4;
            [x + dx, y + dy, z + dz]
        }));
        // The union's value, and each of the grids' lists as the tracers read them: never
        // larger, the same sign, equal below their margin.
        for (grids, margin) in [(Grids::Off, f64::INFINITY), (Grids::Camera, camera_margin), (Grids::Shadow, margin)] {
            let e2 = Evaluator { grids, ..Evaluator::new(&o2) };
            let mut close = 0;
            for &p in &points {
                let (d0, d2) = (e0.distance(p), e2.distance(p));
                prop_assert!(d2 <= d0 + 1e-5, "{grids:?}: culled distance larger at {p:?}: {d2} > {d0}");
                prop_assert!((d0 < 0.0) == (d2 < 0.0) || d0.abs() < 1e-9, "{grids:?}: inside/outside differ at {p:?}: {d0} vs {d2}");
                if d0 < margin {
                    prop_assert!((d0 - d2).abs() <= 1e-5, "{grids:?}: below the margin {margin} at {p:?}: {d0} vs {d2}");
                }
                if d0.abs() < 0.01 {
                    close += 1;
                }
            }
            prop_assert!(close >= 10, "only {close} probes near a surface");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    /// A part (a hard union of tabled primitives with their own materials, and sometimes one for
    /// the whole part) placed many times, scaled, turned and moved, is opened at -O2
    /// (`opt/distribute.rs`, after `opt/scale.rs` folds the scales): every member of every copy
    /// is a culled child, and the distance and the material are those of `-O0` near every
    /// surface (where the hit's material is read), never larger elsewhere.
    #[test]
    fn parts_placed_many_times_are_opened_and_culled(
        members in prop::collection::vec((tabled_primitive(), vec3(-0.6, 0.6), 0usize..3), 2..6),
        whole in prop::bool::ANY,
        copies in prop::collection::vec(((-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0), vec3(-90.0, 90.0), num(0.4, 1.6)), 32..48),
        probes in prop::collection::vec((0usize..48, (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)), 160),
    ) {
        let part: Vec<String> = members.iter().map(|(p, t, m)| format!("{p}.translate({t}).material(m{m})")).collect();
        let whole = if whole { ".material(m3)" } else { "" };
        let placed: Vec<String> = copies.iter().map(|((x, y, z), r, s)| format!("part().scale({s}).rotate({r}).translate([{x}, {y}, {z}])")).collect();
        let src = format!(
            "material m0 {{ color: #ff0000 }}\nmaterial m1 {{ color: #00ff00 }}\nmaterial m2 {{ color: #0000ff }}\nmaterial m3 {{ color: #ffff00 }}\nfn part() = union {{ {} }}{whole}\nscene {{ plane([0, 1, 0], -6) {} }}",
            part.join(" "),
            placed.join("\n")
        );
        let el = elaborate(FileId(0), &src, &mut NoImports);
        let scene = el.scene.unwrap_or_else(|| panic!("generated scene does not compile:\n{src}\n{:?}", el.diagnostics));
        let o2 = optimize(&scene, OptLevel::O2);
        let culled: usize = o2.nodes.iter().map(|n| match &n.kind {
            sdfc_ir::NodeKind::Culled { children, .. } => children.len(),
            _ => 0,
        }).sum();
        prop_assert_eq!(culled, members.len() * copies.len(), "every member of every copy is culled:\n{}", src);
        let (e0, e2) = (Evaluator::new(&scene), Evaluator::new(&o2));
        let mut close = 0;
        for &(i, (dx, dy, dz)) in &probes {
            let ((x, y, z), _, s) = &copies[i % copies.len()];
            let s: f64 = s.parse().unwrap();
            // A point near the copy, projected onto the surface along `-O0`'s gradient (one
            // step for an exact distance, a few where shapes meet); then a little on either side
            // of it (every third probe stays there).
            let mut p = [x + dx * s, y + dy * s, z + dz * s];
            for _ in 0..8 {
                let d = e0.distance(p);
                let g: [f64; 3] = std::array::from_fn(|a| {
                    let (mut hi, mut lo) = (p, p);
                    hi[a] += 1e-6;
                    lo[a] -= 1e-6;
                    (e0.distance(hi) - e0.distance(lo)) / 2e-6
                });
                let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt().max(1e-9);
                let step = d + [0.0, 0.004, -0.004][i % 3];
                p = std::array::from_fn(|a| p[a] - g[a] / n * step);
            }
            let ((d0, m0), (d2, m2)) = (e0.hit(p), e2.hit(p));
            prop_assert!(d2 <= d0 + 1e-5, "larger at {p:?}: {d2} > {d0}\n{src}");
            prop_assert!((d0 < 0.0) == (d2 < 0.0) || d0.abs() < 1e-9, "inside/outside differ at {p:?}: {d0} vs {d2}\n{src}");
            if d0.abs() < 0.05 {
                close += 1;
                prop_assert!((d0 - d2).abs() <= 1e-5, "near the surface at {p:?}: {d0} vs {d2}\n{src}");
                prop_assert_eq!(m0, m2, "the material at {:?}\n{}", p, src);
            }
        }
        prop_assert!(close >= 40, "only {close} probes near a surface");
    }
}
