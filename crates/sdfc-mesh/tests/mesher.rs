//! The mesher's guarantees, through one `check` helper: closed and manifold (the checker),
//! the expected topology (Euler characteristic), accuracy (vertices near the surface, enclosed
//! volumes near the exact ones, sharp corners where the shape has them).

use sdfc_elaborate::{NoImports, elaborate};
use sdfc_eval::Evaluator;
use sdfc_ir::SceneInfo;
use sdfc_ir::bounds::Aabb;
use sdfc_mesh::{Mesh, Options, Placement, check::check as check_mesh};
use sdfc_syntax::FileId;

/// Meshes `src` at `resolution` cells along the longest side of its bounds (grown by two cells),
/// checks that the mesh is closed and manifold with Euler characteristic `euler` and every
/// vertex within half a cell of the surface; returns the mesh and the cell size.
fn check(src: &str, resolution: u32, placement: Placement, euler: i64) -> (Mesh, f64) {
    let scene = elaborate(FileId(0), src, &mut NoImports).scene.unwrap_or_else(|| panic!("{src} does not compile"));
    let prepared = sdfc_ir::Prepared::optimized(scene, sdfc_ir::opt::OptLevel::O2);
    let scene = prepared.scene();
    let b = prepared.bounds().expect("a bounded scene");
    let longest = (0..3).map(|i| b.max[i] - b.min[i]).fold(0.0, f64::max);
    let cell = longest / resolution as f64;
    let bounds = Aabb { min: b.min.map(|c| c - 2.0 * cell), max: b.max.map(|c| c + 2.0 * cell) };
    let opts = Options { bounds, cell, placement, simplify: true, tolerance: None, time: 0.0, params: scene.default_params() };
    let (mesh, _) = sdfc_mesh::mesh(&prepared, &opts, &mut |_| {}).unwrap();
    let report = check_mesh(&mesh, 1e-14 * cell * cell);
    assert!(report.is_watertight_manifold(), "{src}: {report:?}");
    assert_eq!(report.unused_vertices, 0, "{src}: {report:?}");
    assert_eq!(report.euler, euler, "{src}: {report:?}");
    let ev = Evaluator::new(scene);
    for p in &mesh.positions {
        let d = ev.distance(*p);
        assert!(d.abs() <= cell / 2.0, "{src}: vertex {p:?} is {d} from the surface (cell {cell})");
    }
    (mesh, cell)
}

fn volume(mesh: &Mesh) -> f64 {
    check_mesh(mesh, 0.0).volume
}

#[test]
fn a_sphere_is_a_closed_sphere_of_the_right_volume() {
    for placement in [Placement::Sharp, Placement::Smooth] {
        let (mesh, _) = check("scene { sphere(1) }", 256, placement, 2);
        let exact = 4.0 / 3.0 * std::f64::consts::PI;
        let v = volume(&mesh);
        assert!((v - exact).abs() < 0.01 * exact, "{placement:?}: volume {v}, exact {exact}");
    }
}

#[test]
fn a_torus_and_a_box_with_a_hole_have_genus_one() {
    check("scene { torus(0.8, 0.3) }", 96, Placement::Sharp, 0);
    check("scene { box([2, 1, 2]) - cylinder(0.4, 2) }", 96, Placement::Sharp, 0);
}

#[test]
fn boxes_keep_their_corners_and_volume() {
    // Corners off the grid: the sharp vertex lands on the true corner.
    let (mesh, cell) = check("scene { box([1.3, 0.9, 1.1]).translate([0.013, -0.021, 0.007]) }", 256, Placement::Sharp, 2);
    let v = volume(&mesh);
    let exact = 1.3 * 0.9 * 1.1;
    assert!((v - exact).abs() < 0.01 * exact, "volume {v}, exact {exact}");
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                let corner = [0.013 + sx * 0.65, -0.021 + sy * 0.45, 0.007 + sz * 0.55];
                let nearest = mesh
                    .positions
                    .iter()
                    .map(|p| (0..3).map(|i| (p[i] - corner[i]).powi(2)).sum::<f64>().sqrt())
                    .fold(f64::INFINITY, f64::min);
                assert!(nearest <= 1e-3 * cell, "corner {corner:?}: nearest vertex {nearest} away (cell {cell})");
            }
        }
    }
}

#[test]
fn a_box_minus_a_sphere_has_the_right_volume() {
    // The ball pokes out of all six faces: a shell with six holes, genus 5.
    let (mesh, _) = check("scene { box(1.6) - sphere(1) }", 256, Placement::Sharp, -8);
    // The cube of side 1.6 minus the ball of radius 1 clipped to it: six caps stick out.
    let cap = |h: f64| std::f64::consts::PI * h * h * (3.0 - h) / 3.0;
    let ball_in_cube = 4.0 / 3.0 * std::f64::consts::PI - 6.0 * cap(1.0 - 0.8);
    let exact = 1.6f64.powi(3) - ball_in_cube;
    let v = volume(&mesh);
    assert!((v - exact).abs() < 0.01 * exact, "volume {v}, exact {exact}");
}

/// Flat faces are not over-tessellated: a box at 128 cells a side meshes to a few thousand
/// triangles (the flat faces' interiors simplified), still closed, manifold and sharp.
#[test]
fn flat_faces_are_simplified() {
    let (mesh, _) = check("scene { box([1.3, 0.9, 1.1]).translate([0.013, -0.021, 0.007]) }", 128, Placement::Sharp, 2);
    assert!(mesh.triangles.len() < 20_000, "{} triangles for a box", mesh.triangles.len());
    let v = volume(&mesh);
    assert!((v - 1.3 * 0.9 * 1.1).abs() < 0.005, "{v}");
}

/// A scene too large for a tape is meshed through the tree evaluator
/// (`sdfc_eval::FrameEvaluator`): the same mesh, vertex for vertex, as through the tape, with
/// the same materials.
#[test]
fn the_tree_evaluator_meshes_what_the_tape_does() {
    let src = "material red { color: #f00 }\nscene { union(smooth: 0.1) { box([1, 0.6, 0.8]).twist(30) sphere(0.5).translate([0.5, 0.3, 0]).material(red) } }";
    let scene = elaborate(FileId(0), src, &mut NoImports).scene.unwrap();
    let info = SceneInfo::of(&scene);
    let b = info.root_bounds(&scene).unwrap();
    let cell = 0.04;
    let bounds = Aabb { min: b.min.map(|c| c - 2.0 * cell), max: b.max.map(|c| c + 2.0 * cell) };
    let opts = Options { bounds, cell, placement: Placement::Sharp, simplify: true, tolerance: None, time: 0.0, params: vec![] };
    let by =
        |points| sdfc_mesh::mesh_distance(&sdfc_mesh::ClippedDistance::new(points, &scene, &info, &opts), &opts, &mut |_| {}).unwrap().0;
    let tape = sdfc_eval::FrameEvaluator::new(&scene, &info, 0.0, &[], sdfc_ir::Grids::Off, true);
    assert!(tape.uses_tape());
    let (a, b) = (by(tape), by(sdfc_eval::FrameEvaluator::tree(&scene, 0.0, &[], sdfc_ir::Grids::Off)));
    assert!(a.triangles.len() > 1000);
    assert_eq!(a.triangles, b.triangles);
    assert_eq!(a.materials, b.materials);
    for (p, q) in a.positions.iter().zip(&b.positions) {
        assert!((0..3).all(|i| (p[i] - q[i]).abs() <= 1e-9), "{p:?} against {q:?}");
    }
}

/// Decimation keeps what the extraction promised (closed, manifold, the same topology, no
/// self-intersections, nothing degenerate after rounding to f32) and stays within its tolerance
/// of the surface beyond the extraction's own error, with a fraction of the triangles.
#[test]
fn decimated_meshes_keep_their_promises_with_few_triangles() {
    use sdfc_mesh::certify::{Surface, certify};
    let scenes = [
        "scene { sphere(1) }",
        "scene { torus(0.8, 0.3) }",
        "scene { box([2, 1, 2]) - cylinder(0.4, 2) }",
        "scene { union(smooth: 0.3) { sphere(0.6) sphere(0.5).translate([0.7, 0.2, 0]) } }",
    ];
    for src in scenes {
        let scene = elaborate(FileId(0), src, &mut NoImports).scene.unwrap();
        let prepared = sdfc_ir::Prepared::optimized(scene, sdfc_ir::opt::OptLevel::O2);
        let b = prepared.bounds().unwrap();
        let cell = (0..3).map(|i| b.max[i] - b.min[i]).fold(0.0, f64::max) / 96.0;
        let bounds = Aabb { min: b.min.map(|c| c - 2.0 * cell), max: b.max.map(|c| c + 2.0 * cell) };
        let tolerance = 0.1 * cell;
        let run = |tolerance: Option<f64>| {
            let opts = Options { bounds, cell, placement: Placement::Sharp, simplify: true, tolerance, time: 0.0, params: vec![] };
            let (mesh, _) = sdfc_mesh::mesh(&prepared, &opts, &mut |_| {}).unwrap();
            let field = sdfc_mesh::ClippedDistance::of(&prepared, &opts);
            let distances = |p: &[[f64; 3]]| field.eval(p);
            let surface = Surface { distances: &distances, lipschitz: field.lipschitz };
            let c = certify(&mesh, Some((&surface, cell / 2.0)));
            (mesh, c)
        };
        let (dense, base) = run(None);
        let (mesh, c) = run(Some(tolerance));
        let kept: Vec<_> = c.promises(None).into_iter().filter(|p| !p.kept).collect();
        assert!(kept.is_empty(), "{src}: {kept:?}");
        assert_eq!(c.report.euler, base.report.euler, "{src}: the topology changed");
        let (d, d0) = (c.deviation.unwrap(), base.deviation.unwrap());
        assert!(
            d.unbounded == 0 && d.max <= d0.max + tolerance,
            "{src}: {} from the surface, {} before, tolerance {tolerance}",
            d.max,
            d0.max
        );
        assert!(
            mesh.triangles.len() * 5 <= dense.triangles.len(),
            "{src}: {} triangles of {}",
            mesh.triangles.len(),
            dense.triangles.len()
        );
    }
}
