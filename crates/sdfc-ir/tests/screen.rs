//! Screen-space work lists (`src/screen.rs`) against the rays they are for: random scattered
//! spheres (with a floor split off, and rotated boxes and pyramids, differences and
//! smooth-blended groups among them), random pinhole and
//! orthographic cameras, random pixels and sub-pixel offsets. Every child a ray can meet is in
//! its tile's list; along the ray, the list's depth-pruned minimum never steps past the first
//! surface and equals the union's distance wherever that is below the camera margin.

use proptest::prelude::*;
use sdfc_elaborate::{NoImports, elaborate};
use sdfc_eval::Evaluator;
use sdfc_ir::NodeKind;
use sdfc_ir::opt::{OptLevel, optimize};
use sdfc_ir::screen::Bodies;
use sdfc_syntax::FileId;

fn norm(a: [f64; 3]) -> [f64; 3] {
    let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    a.map(|x| x / l)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    #[test]
    fn lists_hold_every_child_a_tile_can_meet(
        spheres in prop::collection::vec(((-4.0f64..4.0, -4.0f64..4.0, -4.0f64..4.0), 0.05f64..0.6), 64..200),
        eye in (-12.0f64..12.0, -12.0f64..12.0, 5.0f64..14.0),
        fov in 10.0f64..90.0,
        ortho in prop_oneof![Just(0.0), 4.0f64..12.0],
        size in (8u32..90, 8u32..90),
        rays in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 48),
    ) {
        let body: Vec<String> = spheres.iter().enumerate().map(|(i, ((x, y, z), r))| {
            if i % 5 == 0 {
                format!("box({r}).rotate([{x}, {y}, 30]).translate([{x}, {y}, {z}])")
            } else if i % 11 == 2 {
                // Its box is off its origin: the sphere's centre turns with it.
                format!("pyramid({}, {}).rotate([{}, {}, 70]).translate([{x}, {y}, {z}])", 2.0 * r, 3.0 * r, 40.0 * x, 40.0 * z)
            } else if i % 13 == 4 {
                // A difference is listed by its first member alone.
                format!("difference {{ box({r}).translate([{r}, 0, 0]) sphere({r}) }}.rotate([{}, 20, {}]).translate([{x}, {y}, {z}])", 30.0 * y, 30.0 * x)
            } else if i % 7 == 3 {
                // A group whose members lie apart: one body each.
                format!("union(smooth: 0.3) {{ sphere({r}).translate([{x}, {y}, {z}]) box({r}).translate([{z}, {x}, {y}]) }}")
            } else {
                format!("sphere({r}).translate([{x}, {y}, {z}])")
            }
        }).collect();
        let src = format!(
            "camera {{ position: [{}, {}, {}], target: [0, 0, 0], fov: {fov} }}\nscene {{ plane([0, 1, 0], -6) {} }}",
            eye.0, eye.1, eye.2, body.join("\n")
        );
        let scene = optimize(&elaborate(FileId(0), &src, &mut NoImports).scene.unwrap(), OptLevel::O2);
        let info = sdfc_ir::SceneInfo::of(&scene);
        let bodies = Bodies::of(&scene, &info).expect("the scattered set is the culled union camera rays march");
        let NodeKind::Culled { children, grid } = &scene.node(bodies.node).kind else { unreachable!() };
        let mut view = scene.default_view();
        view.lens.ortho = ortho;
        let (w, h) = size;
        let lists = bodies.lists(&view, w, h, 1.0, 1000).expect("a pinhole or orthographic camera lists");
        let ev = Evaluator::new(&scene);
        let child = |i: u32, p: [f64; 3]| ev.node(children[i as usize], p);
        let union = |p: [f64; 3]| (0..children.len() as u32).map(|i| child(i, p)).fold(f64::INFINITY, f64::min);
        // What the lists rest on: a child is at least as far as the nearest of its spheres
        // (less the margin they are widened by), here just outside each of them.
        for (&(c, r), &k) in bodies.spheres.iter().zip(&bodies.child) {
            for d in [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], norm([1.0, 1.0, 1.0]), norm([-1.0, 1.0, -1.0]), norm([1.0, -1.0, -1.0])] {
                let p: [f64; 3] = std::array::from_fn(|i| c[i] + d[i] * (r + 0.01));
                let gap = bodies.spheres.iter().zip(&bodies.child).filter(|(_, kk)| **kk == k).map(|(&(c, r), _)| {
                    (0..3).map(|i| (p[i] - c[i]).powi(2)).sum::<f64>().sqrt() - (r - grid.camera_margin)
                }).fold(f64::INFINITY, f64::min);
                prop_assert!(child(k, p) >= gap - 1e-9, "child {k} at {p:?}: {} nearer than its spheres ({gap})", child(k, p));
            }
        }
        let (fwd, right, up) = view.basis();
        let (aspect, tan_half) = (w as f64 / h as f64, view.tan_half_fov());
        for &(u, v, ox, oy) in &rays {
            let (px, py) = ((u * w as f64).floor().min(w as f64 - 1.0), (v * h as f64).floor().min(h as f64 - 1.0));
            // The tracers' ray through (px + ox, py + oy).
            let (nx, ny) = (2.0 * (px + ox) / w as f64 - 1.0, 1.0 - 2.0 * (py + oy) / h as f64);
            let (ro, rd) = if ortho > 0.0 {
                let (x, y) = (nx * aspect * 0.5 * ortho, ny * 0.5 * ortho);
                (std::array::from_fn(|i| view.position[i] + right[i] * x + up[i] * y), fwd)
            } else {
                let dc = norm([nx * aspect * tan_half, ny * tan_half, -1.0]);
                (view.position, norm(std::array::from_fn(|i| right[i] * dc[0] + up[i] * dc[1] - fwd[i] * dc[2])))
            };
            let list = lists.covering(px as u32, px as u32 + 1, py as u32, py as u32 + 1).expect("no tile overflows 1000");
            // Every child whose widened bounding sphere the ray meets is listed.
            for (&(c, r), &k) in bodies.spheres.iter().zip(&bodies.child) {
                let oc: [f64; 3] = std::array::from_fn(|i| c[i] - ro[i]);
                let t = (oc[0] * rd[0] + oc[1] * rd[1] + oc[2] * rd[2]).max(0.0);
                let gap: f64 = (0..3).map(|i| (ro[i] + rd[i] * t - c[i]).powi(2)).sum::<f64>().sqrt();
                if gap <= r {
                    prop_assert!(list.items.contains(&k), "pixel ({px}, {py}) + ({ox}, {oy}): child {k} met by the ray, not listed");
                }
            }
            // Along the ray: never past the first surface; equal below the camera margin.
            let first = (0..2000).map(|s| s as f64 * 0.02).find(|&t| union(std::array::from_fn(|i| ro[i] + rd[i] * t)) <= 0.0);
            for s in 0..200 {
                let t = s as f64 * 0.15;
                if first.is_some_and(|f| t > f) {
                    break;
                }
                let p: [f64; 3] = std::array::from_fn(|i| ro[i] + rd[i] * t);
                let (dl, du) = (list.min_distance(p, |i| child(i, p)), union(p));
                if let Some(f) = first {
                    prop_assert!(dl <= f - t + 0.02 + 1e-9, "at t = {t} the list's step {dl} passes the first hit at {f}");
                }
                if du < grid.camera_margin {
                    prop_assert!((dl - du).abs() <= 1e-12, "at t = {t}: list {dl}, union {du} (margin {})", grid.camera_margin);
                }
            }
        }
    }
}
