//! A readable text form of the scene IR, for `sdfc compile --emit ir` and snapshot tests.
//!
//! One line per node reachable from the root, children before parents, with expressions written
//! out (constants as numbers, run-time values by name).

use crate::expr::{Binary, Expr, ExprId, Ternary, Unary};
use crate::scene::*;
use std::fmt::Write;

pub fn expr(scene: &Scene, e: ExprId) -> String {
    match scene.exprs.get(e) {
        Expr::Const(c) => num(c),
        Expr::Time => "time".into(),
        Expr::Param(i) => scene.params[i as usize].name.clone(),
        Expr::Point(i) => format!("p.{}", ["x", "y", "z"][i as usize]),
        Expr::Unary(Unary::Neg, a) => format!("-{}", expr(scene, a)),
        Expr::Unary(op, a) => format!("{}({})", format!("{op:?}").to_lowercase(), expr(scene, a)),
        Expr::Binary(op, a, b) => {
            let (a, b) = (expr(scene, a), expr(scene, b));
            match op {
                Binary::Add => format!("({a} + {b})"),
                Binary::Sub => format!("({a} - {b})"),
                Binary::Mul => format!("({a} * {b})"),
                Binary::Div => format!("({a} / {b})"),
                Binary::Mod => format!("({a} % {b})"),
                _ => format!("{}({a}, {b})", format!("{op:?}").to_lowercase()),
            }
        }
        Expr::Ternary(Ternary::Select, a, b, c) => format!("select({} < 0, {}, {})", expr(scene, a), expr(scene, b), expr(scene, c)),
        Expr::Ternary(op, a, b, c) => {
            let f = match op {
                Ternary::Clamp => "clamp",
                Ternary::Mix => "mix",
                Ternary::Smoothstep => "smoothstep",
                Ternary::Noise => "noise",
                Ternary::Worley => "worley",
                Ternary::Select => unreachable!("printed above"),
            };
            format!("{f}({}, {}, {})", expr(scene, a), expr(scene, b), expr(scene, c))
        }
    }
}

fn num(c: f64) -> String {
    let r = (c * 1e9).round() / 1e9;
    let r = if r == 0.0 { 0.0 } else { r };
    format!("{r}")
}

fn v3(scene: &Scene, v: &V3) -> String {
    format!("[{}, {}, {}]", expr(scene, v[0]), expr(scene, v[1]), expr(scene, v[2]))
}

/// A primitive's arguments as written: required ones by position, optional ones by name where
/// the primitive also has required ones.
fn prim_args(scene: &Scene, p: &Prim) -> String {
    let def = p.def();
    let has_required = def.params.iter().any(|q| q.default == crate::builtins::Default::Required);
    let mut at = 0;
    let mut parts = vec![];
    for q in def.params {
        let text = if q.ty == crate::builtins::ArgTy::Vec3 {
            let v = [p.args[at], p.args[at + 1], p.args[at + 2]];
            at += 3;
            v3(scene, &v)
        } else if q.ty == crate::builtins::ArgTy::Int {
            at += 1;
            format!("{}", scene.exprs.as_const(p.args[at - 1]).unwrap_or(0.0) as u32)
        } else {
            at += 1;
            expr(scene, p.args[at - 1])
        };
        let named = has_required && q.default != crate::builtins::Default::Required;
        parts.push(if named { format!("{}: {text}", q.name) } else { text });
    }
    parts.join(", ")
}

fn node_text(scene: &Scene, kind: &NodeKind) -> String {
    let e = |x: &ExprId| expr(scene, *x);
    let ids = |c: &[NodeId]| c.iter().map(|n| format!("n{}", n.0)).collect::<Vec<_>>().join(", ");
    match kind {
        NodeKind::Empty => "empty".into(),
        NodeKind::Prim(p) => format!("{}({})", p.name(), prim_args(scene, p)),
        NodeKind::ImportedMesh(m) => format!("mesh({:?}, {} triangles)", m.path, m.triangles),
        NodeKind::Combine { op, blend, children } => {
            let b = match blend {
                Blend::Hard => String::new(),
                Blend::Soft { kind, k, second } => match kind.def().second {
                    Some((name, _)) => format!(" {} {} {name} {}", kind.def().name, e(k), e(second)),
                    None => format!(" {} {}", kind.def().name, e(k)),
                },
            };
            format!("{}{b} {{ {} }}", format!("{op:?}").to_lowercase(), ids(children))
        }
        NodeKind::Culled { children, grid } => format!(
            "culled union {:?} cells, margin {} (camera rays {}), {} listed ({} for camera rays) {{ {} }}",
            grid.dims,
            grid.margin,
            grid.camera_margin,
            grid.items.len(),
            grid.camera_ends.iter().zip(&grid.starts).map(|(e, s)| (e - s) as usize).sum::<usize>(),
            ids(children)
        ),
        NodeKind::Transform { transform, child } => {
            let t = match transform {
                Transform::Translate(v) => format!("translate {}", v3(scene, v)),
                Transform::Rotate(m) => format!("rotate [{}]", m.iter().map(|x| e(x)).collect::<Vec<_>>().join(", ")),
                Transform::Scale(s) => format!("scale {}", e(s)),
                Transform::ScaleVec(v) => format!("scale {}", v3(scene, v)),
                Transform::Warp(w) => {
                    let mut ids = w.args.iter();
                    let mut parts = vec![w.def().name.to_string()];
                    for spec in w.def().params {
                        let xs: Vec<String> = ids.by_ref().take(crate::prim::scalar_width(spec.ty)).map(|x| e(x)).collect();
                        parts.push(if xs.len() == 1 { xs[0].clone() } else { format!("[{}]", xs.join(", ")) });
                    }
                    parts.join(" ")
                }
                Transform::Rigid { rotation, translation } => {
                    format!("rigid [{}] + {}", rotation.iter().map(|x| e(x)).collect::<Vec<_>>().join(", "), v3(scene, translation))
                }
            };
            format!("{t} n{}", child.0)
        }
        NodeKind::Round { radius, child } => format!("round {} n{}", e(radius), child.0),
        NodeKind::Onion { thickness, child } => format!("onion {} n{}", e(thickness), child.0),
        NodeKind::Extrude { height, child } => format!("extrude {} n{}", e(height), child.0),
        NodeKind::Displace { expr: x, lipschitz, child } => format!("displace {} lipschitz {lipschitz} n{}", e(x), child.0),
        NodeKind::Field { expr: x, lipschitz } => format!("field lipschitz {lipschitz} {{ {} }}", e(x)),
        NodeKind::Material { material, child } => {
            let m = &scene.materials[material.0 as usize];
            format!("material {} n{}", m.name.clone().unwrap_or_else(|| format!("#{}", material.0)), child.0)
        }
    }
}

/// The whole scene as text.
pub fn dump(scene: &Scene) -> String {
    let mut reach = vec![false; scene.nodes.len()];
    let mut stack = vec![scene.root];
    while let Some(n) = stack.pop() {
        if std::mem::replace(&mut reach[n.0 as usize], true) {
            continue;
        }
        stack.extend(scene.node(n).kind.children());
    }
    let mut out = String::new();
    for (i, node) in scene.nodes.iter().enumerate() {
        if reach[i] {
            let _ = writeln!(out, "n{i} = {}", node_text(scene, &node.kind));
        }
    }
    let _ = writeln!(out, "root = n{}", scene.root.0);
    for (i, m) in scene.materials.iter().enumerate() {
        let _ = writeln!(
            out,
            "material #{i} {}: color {} roughness {} metallic {}",
            m.name.as_deref().unwrap_or("-"),
            v3(scene, &m.color),
            expr(scene, m.roughness),
            expr(scene, m.metallic)
        );
    }
    for p in &scene.params {
        let _ = writeln!(out, "param {} = {} in {}..{}", p.name, num(p.default), num(p.min), num(p.max));
    }
    out
}
