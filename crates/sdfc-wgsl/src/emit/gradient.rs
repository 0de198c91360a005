//! `sdfc_distance_gradient` and `sdfc_normal`: the scene's distance with its gradient, printed
//! from the scene's gradient expressions where its normals are analytic (`sdfc_ir::normals`),
//! or taken by central differences on a tetrahedron where they are not, the way the CPU
//! backend takes them.

use super::Mode;
use super::expr::{Body, Helpers, PART_STATEMENTS, Parts};
use sdfc_ir::normals::Normals;
use sdfc_ir::{Scene, SceneInfo};
use std::collections::HashMap;
use std::fmt::Write as _;

/// The name the parts of a big gradient are printed under (`sdfc_partg_0`, `sdfc_spillg`),
/// distinct from the scene's own parts, which are named by expression ids.
const PARTS_NAME: &str = "g";

/// The tetrahedron's corners from the loop index, so that the distance is called from one
/// place: drivers that inline every call (SwiftShader, lavapipe) compile it once.
const TETRAHEDRON: &str = "    let h = SDFC_NORMAL_STEP;
    var n = vec3<f32>(0.0);
    for (var i = sdfc_zero(inp); i < 4u; i = i + 1u) {
        // (1,-1,-1), (-1,-1,1), (-1,1,-1), (1,1,1)
        let k = 2.0 * vec3<f32>(f32(((i + 3u) >> 1u) & 1u), f32((i >> 1u) & 1u), f32(i & 1u)) - vec3<f32>(1.0);
        n = n + k * sdfc_distance(p + k * h, inp);
    }
";

/// The unit normal along the gradient `n`, up where it has no direction (the CPU backend's
/// `unit_normal`).
const NORMALIZE: &str = "    let l = length(n);
    if (!(l >= 1e-20)) {
        return vec3<f32>(0.0, 1.0, 0.0);
    }
    return n / l;
}

";

/// Prints both functions into `out`, adding the helpers their code calls to `used`.
pub(crate) fn emit_gradient(scene: &Scene, info: &SceneInfo, used: &mut Helpers, out: &mut String) {
    match info.normals(scene) {
        Normals::Analytic(g) => {
            let mode = Mode::default();
            let roots = [g.gradient[0], g.gradient[1], g.gradient[2], g.distance];
            let mut body = Body::over(scene, &g.exprs, &mode, "p");
            let statements = g.exprs.post_order(&roots, |_| true).len();
            let mut parts_text = String::new();
            let values: Vec<String> = if statements > PART_STATEMENTS {
                // Past one function's worth, the shared values are computed in parts and
                // handed over in a private array; the roots that are inputs or constants need none.
                let big: Vec<_> = roots.iter().copied().filter(|&r| !body.holds(r)).collect();
                let parts = Parts::of_many(scene, &g.exprs, PARTS_NAME, &big, used);
                for j in 0..parts.count {
                    let _ = writeln!(body.lets, "    sdfc_part{PARTS_NAME}_{j}(p, inp);");
                }
                parts_text = parts.text;
                let slots: HashMap<_, _> = big.iter().zip(&parts.root_slots).collect();
                roots
                    .iter()
                    .map(|r| match slots.get(r) {
                        Some(s) => format!("sdfc_spill{PARTS_NAME}[{s}]"),
                        None => body.expr(*r, used),
                    })
                    .collect()
            } else {
                roots.iter().map(|&r| body.expr(r, used)).collect()
            };
            let _ = write!(
                out,
                "{parts_text}// The scene's distance at p and its gradient: xyz = (∂d/∂x, ∂d/∂y, ∂d/∂z), w = d, exact (the\n\
                 // partials of the scene's expression, one-sided where it is not differentiable).\n\
                 fn sdfc_distance_gradient(p: vec3<f32>, inp: SdfcInputs) -> vec4<f32> {{\n{}    return vec4<f32>({}, {}, {}, {});\n}}\n\n",
                body.lets, values[0], values[1], values[2], values[3]
            );
            let _ = write!(
                out,
                "// The unit normal at p: the direction of the exact gradient.\n\
                 fn sdfc_normal(p: vec3<f32>, inp: SdfcInputs) -> vec3<f32> {{\n    let n = sdfc_distance_gradient(p, inp).xyz;\n{NORMALIZE}"
            );
        }
        Normals::Differences(why) => {
            let why = why.replace('\n', " ");
            let _ = write!(
                out,
                "// The scene's distance at p and its gradient: xyz = (∂d/∂x, ∂d/∂y, ∂d/∂z), w = d; the gradient by\n\
                 // central differences on a tetrahedron SDFC_NORMAL_STEP across, since {why}.\n\
                 fn sdfc_distance_gradient(p: vec3<f32>, inp: SdfcInputs) -> vec4<f32> {{\n{TETRAHEDRON}    return vec4<f32>(n / (4.0 * h), sdfc_distance(p, inp));\n}}\n\n"
            );
            let _ = write!(
                out,
                "// The unit normal at p, from four evaluations on a tetrahedron.\n\
                 fn sdfc_normal(p: vec3<f32>, inp: SdfcInputs) -> vec3<f32> {{\n{TETRAHEDRON}{NORMALIZE}"
            );
        }
    }
}
