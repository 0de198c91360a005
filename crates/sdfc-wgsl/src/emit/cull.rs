//! Culled unions on the GPU, as WGSL: the walk of one grid of the `sdfc_cull` buffer (its
//! layout is the host's, in `abi/cull.rs`), and `sdfc_cull_prim`, the record evaluator, whose
//! cases are generated from the primitives' definitions; where the scene has groups (a blended
//! union, an intersection or a difference of primitives), `sdfc_cull_child` (and
//! `sdfc_cull_child_hit`) fold a group's members with its combination and blend.

use super::Mode;
use super::expr::{lit, vec3_lit};
use crate::abi::cull::{CullLayout, GROUP, RECORD_WORDS, ROTATED};
use sdfc_ir::builtins::ArgTy;
use sdfc_ir::prim::{MAX_RECORD_SCALARS, PrimKind};
use sdfc_ir::screen::UNLISTED;
use sdfc_ir::*;
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// The record evaluators: `sdfc_cull_prim` ([`prim_cases_wgsl`]), and where the scene has
/// groups, `sdfc_cull_child` and `sdfc_cull_child_hit` ([`group_wgsl`]).
pub(crate) fn cull_prim_wgsl(layout: &CullLayout, count: bool) -> String {
    let mut s = prim_cases_wgsl(&layout.kinds);
    if layout.groups {
        s.push_str(&group_wgsl(layout, count));
    }
    s
}

/// `sdfc_cull_child(r, p)`, the distance of the child whose record is at word `r` (its
/// primitive's, or a group's members' left fold with its blend), and `sdfc_cull_child_hit(r, p)`,
/// its distance and material (a group's as the fold picks it: for a union the last member nearer
/// than the fold so far, for an intersection the last farther one, for a difference the
/// first). With intersections or differences among the groups, the fold negates its operands
/// by the combination word (contract §6); without, it is the union's alone. A primitive's
/// record is read as a group of one, so that each function calls `sdfc_cull_prim` (a switch
/// over the kinds) once: lavapipe's LLVM inlines every call, and three calls per function made
/// its first frame of a scene with groups take seconds longer. With `count`, each member's
/// evaluation counts.
fn group_wgsl(layout: &CullLayout, count: bool) -> String {
    // Without intersections and differences the operands are `d` and `dm` and the result `d`;
    // with them, `a = ±d`, `b = ±dm` and `d = ±u`.
    let (a, b, u) = if layout.csg { ("a", "b", "u") } else { ("d", "dm", "d") };
    let mut fold = if layout.csg {
        String::from("        let a = select(d, -d, op != 0u);\n        let b = select(dm, -dm, op == 1u);\n        var u: f32;\n")
    } else {
        String::new()
    };
    fold.push_str("        switch blend {\n");
    for blend in &layout.blends {
        let def = blend.def();
        let args = if def.second.is_some() { format!("{a}, {b}, k, second") } else { format!("{a}, {b}, k") };
        let _ = writeln!(fold, "            case {}u: {{\n                {u} = {}({args});\n            }}", blend.0, def.helper());
    }
    fold.push_str(&format!("            default: {{\n                {u} = min({a}, {b});\n            }}\n        }}\n"));
    if layout.csg {
        fold.push_str("        d = select(u, -u, op != 0u);\n");
    }
    let eval = if count { "sdfc_counted(sdfc_cull_prim(ri, p))" } else { "sdfc_cull_prim(ri, p)" };
    let material = RECORD_WORDS - 1;
    let function = |hit: bool| {
        let (name, ret) = if hit { ("sdfc_cull_child_hit", "SdfcCullHit") } else { ("sdfc_cull_child", "f32") };
        let mut s = format!(
            "fn {name}(r: u32, p: vec3<f32>) -> {ret} {{\n    let group = sdfc_cull[r] == {GROUP}u;\n    let count = select(1u, sdfc_cull[r + 1u], group);\n    let at = select(r, sdfc_cull[r + 2u], group);\n    \
             let k = bitcast<f32>(sdfc_cull[r + 3u]);\n    let second = bitcast<f32>(sdfc_cull[r + 4u]);\n    let blend = sdfc_cull[r + 5u];\n{}    var d = SDFC_FAR;\n",
            if layout.csg { "    let op = sdfc_cull[r + 6u];\n" } else { "" }
        );
        if hit {
            s.push_str("    var m = 0u;\n");
        }
        let _ = writeln!(
            s,
            "    for (var i = 0u; i < count; i = i + 1u) {{\n        let ri = at + i * {RECORD_WORDS}u;\n        let dm = {eval};"
        );
        let first_material = if hit { format!("\n            m = sdfc_cull[ri + {material}u];") } else { String::new() };
        let _ = writeln!(s, "        if (i == 0u) {{\n            d = dm;{first_material}\n            continue;\n        }}");
        if hit {
            // `sdfc_ir::blend::picks_child`.
            let picks = if layout.csg { "op != 2u && select((dm < d), (dm > d), op == 1u)" } else { "dm < d" };
            let _ = writeln!(s, "        if ({picks}) {{\n            m = sdfc_cull[ri + {material}u];\n        }}");
        }
        s.push_str(&fold);
        s.push_str(if hit { "    }\n    return SdfcCullHit(d, m);\n}\n\n" } else { "    }\n    return d;\n}\n\n" });
        s
    };
    format!(
        "// A culled child's distance and material.\nstruct SdfcCullHit {{\n    distance: f32,\n    material: u32,\n}}\n\n{}{}",
        function(false),
        function(true)
    )
}

/// `sdfc_cull_prim`: the distance of the record at word `r` of `sdfc_cull` at `p`, with a case
/// per kind the scene's records hold. Only the words a record needs are read: on lavapipe every
/// read is a gather.
fn prim_cases_wgsl(kinds: &BTreeSet<PrimKind>) -> String {
    let word = |i: usize| format!("bitcast<f32>(sdfc_cull[r + {i}u])");
    let mut s = String::from("fn sdfc_cull_prim(r: u32, p: vec3<f32>) -> f32 {\n    let head = sdfc_cull[r];\n");
    let _ = writeln!(s, "    var q = p - vec3<f32>({}, {}, {});", word(1), word(2), word(3));
    let _ = writeln!(s, "    if ((head & {ROTATED}u) != 0u) {{");
    for row in 0..3 {
        let _ = writeln!(s, "        let m{row} = vec3<f32>({}, {}, {});", word(8 + 3 * row), word(9 + 3 * row), word(10 + 3 * row));
    }
    s.push_str("        q = vec3<f32>(dot(m0, q), dot(m1, q), dot(m2, q));\n    }\n");
    let _ = writeln!(s, "    switch head & {}u {{", ROTATED - 1);
    for kind in kinds {
        let def = kind.def();
        let mut args = vec!["q".to_string()];
        let mut at = 4;
        for p in def.params {
            args.push(if p.ty == ArgTy::Vec3 {
                at += 3;
                format!("vec3<f32>({}, {}, {})", word(at - 3), word(at - 2), word(at - 1))
            } else {
                at += 1;
                word(at - 1)
            });
        }
        debug_assert!(at - 4 <= MAX_RECORD_SCALARS);
        let _ = writeln!(s, "        case {}u: {{\n            return {}({});\n        }}", kind.0, def.helper(), args.join(", "));
    }
    s.push_str("        default: {\n            return SDFC_FAR;\n        }\n    }\n}\n");
    s
}

/// The body of culled union `n`'s distance function (or, with `hit`, of its hit function), its
/// tables read from `sdfc_cull`: outside the grid, the distance to it plus the margin stands
/// in; inside, the stand-in of the point's cell, lowered by each child the cell lists: the
/// camera rays' list while `sdfc_cull_camera` is set (by `sdfc_march_distance`), the whole list
/// otherwise. The hit keeps the material of the nearest listed child.
pub(crate) fn cull_walk(scene: &Scene, grid: &CullGrid, mode: &Mode, n: u32, hit: bool) -> String {
    let layout = mode.cull.as_ref().expect("culled unions are walked only with a grid buffer");
    let [starts, camera_ends, items, far, records] = layout.offsets[n as usize].expect("every culled union has tables");
    let [dx, dy, dz] = grid.dims;
    let margin = lit(grid.margin);
    let camera_margin = lit(grid.camera_margin);
    let mut s = String::new();
    if hit {
        let _ = writeln!(s, "    var h = {};", super::expr::hit_value(scene, "SDFC_FAR", "0u", "p"));
    }
    if !hit && mode.screen == Some(NodeId(n)) {
        // A camera ray evaluates its tile's list, by depth (`sdfc_ir::screen`).
        let _ = writeln!(s, "    if (sdfc_cull_camera && sdfc_screen_count != {UNLISTED}u) {{");
        s.push_str("        let z = dot(p - sdfc_frame.camera_position, sdfc_frame.camera_forward);\n        var d = SDFC_FAR;\n");
        s.push_str("        for (var k = 0u; k < sdfc_screen_count; k = k + 1u) {\n            let at = sdfc_screen_start + 3u * k;\n");
        s.push_str("            if (bitcast<f32>(sdfc_screen[at + 1u]) - z >= d) {\n                break;\n            }\n");
        s.push_str("            if (SDFC_RELAXATION <= 1.0 && bitcast<f32>(sdfc_screen[at + 2u]) < z) {\n                continue;\n            }\n");
        let r = format!("{records}u + sdfc_screen[at] * {RECORD_WORDS}u");
        let _ = writeln!(s, "            d = min(d, {});", child_eval(layout, mode, &r));
        s.push_str("        }\n        return d;\n    }\n");
    }
    let _ = writeln!(
        s,
        "    let lo = {};\n    let cell = {};\n    let dims = vec3<i32>({dx}, {dy}, {dz});",
        vec3_lit(grid.lo),
        vec3_lit(grid.cell)
    );
    let _ = writeln!(s, "    let outside = length(max(max(lo - p, p - (lo + cell * vec3<f32>(dims))), vec3<f32>(0.0)));");
    let _ = writeln!(
        s,
        "    if (outside > 0.0) {{\n        return {};\n    }}",
        if hit { super::expr::hit_value(scene, &format!("outside + {margin}"), "0u", "p") } else { format!("outside + {margin}") }
    );
    let _ = writeln!(s, "    let c = clamp(vec3<i32>(floor((p - lo) / cell)), vec3<i32>(0), dims - vec3<i32>(1));");
    let _ = writeln!(s, "    let ci = u32(c.x + dims.x * (c.y + dims.y * c.z));");
    let _ = writeln!(s, "    let cmin = lo + vec3<f32>(c) * cell;\n    let w = min(p - cmin, cmin + cell - p);");
    let _ = writeln!(s, "    let listed_margin = select({margin}, {camera_margin}, sdfc_cull_camera);");
    let _ = writeln!(s, "    var d = max(bitcast<f32>(sdfc_cull[{far}u + ci]), listed_margin + max(min(w.x, min(w.y, w.z)), 0.0));");
    let _ = writeln!(s, "    let end = select(sdfc_cull[{starts}u + ci + 1u], sdfc_cull[{camera_ends}u + ci], sdfc_cull_camera);");
    let _ = writeln!(s, "    for (var k = sdfc_cull[{starts}u + ci]; k < end; k = k + 1u) {{");
    let _ = writeln!(s, "        let r = {records}u + sdfc_cull[{items}u + k] * {RECORD_WORDS}u;");
    if hit && layout.groups {
        s.push_str("        let ch = sdfc_cull_child_hit(r, p);\n        let dc = ch.distance;\n        if (dc < d) {\n            h.material = ch.material;\n        }\n");
    } else {
        let _ = writeln!(s, "        let dc = {};", child_eval(layout, mode, "r"));
        if hit {
            let _ = writeln!(s, "        if (dc < d) {{\n            h.material = sdfc_cull[r + {}u];\n        }}", RECORD_WORDS - 1);
        }
    }
    s.push_str("        d = min(d, dc);\n    }\n");
    if hit {
        s.push_str("    h.distance = d;\n");
    }
    s
}

/// The distance of the child whose record is at word `r`: a primitive's, or where the scene has
/// groups, `sdfc_cull_child`'s (which counts its members itself).
fn child_eval(layout: &CullLayout, mode: &Mode, r: &str) -> String {
    match (!layout.groups, mode.count) {
        (false, _) => format!("sdfc_cull_child({r}, p)"),
        (true, true) => format!("sdfc_counted(sdfc_cull_prim({r}, p))"),
        (true, false) => format!("sdfc_cull_prim({r}, p)"),
    }
}

/// `sdfc_screen_select(x, y)`, which `sdfc_main` calls per pixel: the pixel's tile list from
/// `sdfc_screen`, where the scene has a culled union for camera rays and the frame lists.
pub(crate) fn screen_select_wgsl(mode: &Mode) -> String {
    let mut s = format!(
        "// The tile list of pixel (x, y) camera rays read (sdfc_screen, binding 3).\nvar<private> sdfc_screen_start: u32;\nvar<private> sdfc_screen_count: u32;\n\nfn sdfc_screen_select(x: u32, y: u32) {{\n    sdfc_screen_count = {UNLISTED}u;\n"
    );
    if mode.screen.is_some() && mode.cull.is_some() {
        let tile = sdfc_ir::screen::TILE;
        let _ = writeln!(
            s,
            "    let across = sdfc_screen[0];\n    if (across != 0u) {{\n        let at = 1u + 2u * ((y / {tile}u) * across + x / {tile}u);"
        );
        s.push_str("        sdfc_screen_start = sdfc_screen[at];\n        sdfc_screen_count = sdfc_screen[at + 1u];\n    }\n");
    }
    s.push_str("}\n\n");
    s
}
