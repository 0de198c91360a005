//! Run-time values that are not numbers. A shape's argument that depends only on `time` and the
//! `param`s (`sqrt(r - 1)` with `r < 1`) can be NaN or infinite for some values, and the shape
//! then silently vanishes or fills space. Before a render, [`undefined_value`] evaluates every
//! such argument with the render's inputs and names the first one that is not finite, so that
//! the user is told once per render instead of finding an empty picture.

use crate::builtins::ParamSpec;
use crate::expr::{EvalEnv, Expr, ExprId, Exprs, apply_binary, apply_ternary, apply_unary};
use crate::scene::{Blend, NodeKind, Scene, Transform};
use sdfc_syntax::Diagnostic;

/// The warning for the first shape argument that evaluates to NaN or an infinity with these
/// inputs, or `None` when every argument is a finite number.
pub fn undefined_value(scene: &Scene, time: f64, params: &[f64]) -> Option<Diagnostic> {
    let env = EvalEnv { point: [0.0; 3], time, params };
    // Expressions are shared (a DAG): each is evaluated once.
    let mut seen = rustc_hash::FxHashMap::default();
    for node in &scene.nodes {
        for (what, id) in arguments(&node.kind) {
            if scene.exprs.uses_point(id) {
                continue;
            }
            // The value itself, or a NaN on the way to it: `max(sqrt(r), 0)` is 0 for r < 0.
            let (v, nan_inside) = eval_watching(&scene.exprs, id, &env, &mut seen);
            if v.is_finite() && !nan_inside {
                continue;
            }
            let v = if v.is_finite() { f64::NAN } else { v };
            let inputs: Vec<String> = scene.params.iter().zip(params).map(|(p, v)| format!("{} = {v}", p.name)).collect();
            let inputs = if inputs.is_empty() { format!("time = {time}") } else { format!("time = {time}, {}", inputs.join(", ")) };
            let d = Diagnostic::warning(
                "undefined-value",
                format!("{what} is {v} with these inputs ({inputs}), so the shape is not drawn as written"),
            )
            .at(node.span, format!("{what} is {v} here"))
            .note("a square root or logarithm of a negative number, or a division by zero, gives no number; check the params' ranges");
            return Some(d);
        }
    }
    None
}

/// The arguments of a node that are numbers of the scene (not of the point), with a name each.
fn arguments(kind: &NodeKind) -> Vec<(String, ExprId)> {
    let named = |what: &str, ids: &[ExprId]| ids.iter().map(|&id| (what.to_string(), id)).collect::<Vec<_>>();
    match kind {
        NodeKind::Prim(p) => by_parameter(&format!("`{}`", p.def().name), p.def().params, &p.args),
        NodeKind::Combine { blend: Blend::Soft { k, second, .. }, .. } => named("the blend's width", &[*k, *second]),
        NodeKind::Round { radius, .. } => named("`.round`'s radius", &[*radius]),
        NodeKind::Onion { thickness, .. } => named("`.onion`'s thickness", &[*thickness]),
        NodeKind::Extrude { height, .. } => named("`.extrude`'s height", &[*height]),
        NodeKind::Transform { transform, .. } => match transform {
            Transform::Translate(v) => named("`.translate`'s offset", v),
            Transform::Rotate(m) => named("the rotation", m),
            Transform::Scale(s) => named("`.scale`'s factor", &[*s]),
            Transform::ScaleVec(v) => named("`.scale`'s factors", v),
            Transform::Warp(w) => by_parameter(&format!("`.{}`", w.def().name), w.def().params, &w.args),
            Transform::Rigid { rotation, translation } => {
                let mut ids = rotation.to_vec();
                ids.extend(translation);
                named("the placement", &ids)
            }
        },
        NodeKind::Combine { .. }
        | NodeKind::Empty
        | NodeKind::ImportedMesh(_)
        | NodeKind::Displace { .. }
        | NodeKind::Field { .. }
        | NodeKind::Material { .. }
        | NodeKind::Culled { .. } => vec![],
    }
}

/// Scalars flattened from parameters, each named by its parameter: "`what`'s radius".
fn by_parameter(what: &str, params: &[ParamSpec], args: &[ExprId]) -> Vec<(String, ExprId)> {
    let mut out = vec![];
    let mut ids = args.iter();
    for spec in params {
        let name = format!("{what}'s {}", spec.name);
        for &id in ids.by_ref().take(crate::prim::scalar_width(spec.ty)) {
            out.push((name.clone(), id));
        }
    }
    out
}

/// `exprs.eval(id, env)`, and whether any value on the way was NaN; `seen` memoizes.
fn eval_watching(exprs: &Exprs, id: ExprId, env: &EvalEnv<'_>, seen: &mut rustc_hash::FxHashMap<ExprId, (f64, bool)>) -> (f64, bool) {
    if let Some(&r) = seen.get(&id) {
        return r;
    }
    let mut sub = |e: ExprId| eval_watching(exprs, e, env, seen);
    let (v, inside) = match exprs.get(id) {
        Expr::Unary(op, a) => {
            let (a, n) = sub(a);
            (apply_unary(op, a), n)
        }
        Expr::Binary(op, a, b) => {
            let ((a, na), (b, nb)) = (sub(a), sub(b));
            (apply_binary(op, a, b), na || nb)
        }
        Expr::Ternary(op, a, b, c) => {
            let ((a, na), (b, nb), (c, nc)) = (sub(a), sub(b), sub(c));
            (apply_ternary(op, a, b, c), na || nb || nc)
        }
        _ => (exprs.eval(id, env), false),
    };
    let r = (v, inside || v.is_nan());
    seen.insert(id, r);
    r
}
