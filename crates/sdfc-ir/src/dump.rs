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
        Expr::Ternary(op, a, b, c) => {
            let f = match op {
                Ternary::Clamp => "clamp",
                Ternary::Mix => "mix",
                Ternary::Smoothstep => "smoothstep",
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

fn node_text(scene: &Scene, kind: &NodeKind) -> String {
    let e = |x: &ExprId| expr(scene, *x);
    let ids = |c: &[NodeId]| c.iter().map(|n| format!("n{}", n.0)).collect::<Vec<_>>().join(", ");
    match kind {
        NodeKind::Empty => "empty".into(),
        NodeKind::Prim(p) => {
            let args = match p {
                Prim::Sphere { radius } => e(radius),
                Prim::Box { size, radius } => format!("{}, radius: {}", v3(scene, size), e(radius)),
                Prim::BoxFrame { size, thickness } => format!("{}, {}", v3(scene, size), e(thickness)),
                Prim::Torus { major, minor } => format!("{}, {}", e(major), e(minor)),
                Prim::Link { length, major, minor } => format!("{}, {}, {}", e(length), e(major), e(minor)),
                Prim::Cylinder { radius, height } | Prim::Capsule { radius, height } => format!("{}, {}", e(radius), e(height)),
                Prim::Cone { radius, height, top } => format!("{}, {}, top: {}", e(radius), e(height), e(top)),
                Prim::Plane { normal, offset } => format!("{}, {}", v3(scene, normal), e(offset)),
                Prim::Ellipsoid { radii } => v3(scene, radii),
                Prim::Octahedron { radius } => e(radius),
                Prim::HexPrism { radius, height } | Prim::TriPrism { radius, height } => format!("{}, {}", e(radius), e(height)),
                Prim::Pyramid { base, height } => format!("{}, {}", e(base), e(height)),
                Prim::Gyroid { scale, thickness } => format!("{}, {}", e(scale), e(thickness)),
                Prim::Mandelbulb { power, iterations } => format!("{}, {iterations}", e(power)),
                Prim::Menger { size, iterations } | Prim::Sierpinski { size, iterations } => format!("{}, {iterations}", e(size)),
            };
            format!("{}({args})", p.name())
        }
        NodeKind::Combine { op, blend, children } => {
            let b = match blend {
                Blend::Hard => String::new(),
                Blend::Smooth(k) => format!(" smooth {}", e(k)),
                Blend::Chamfer(k) => format!(" chamfer {}", e(k)),
                Blend::Round(k) => format!(" round {}", e(k)),
                Blend::Stairs { radius, steps } => format!(" stairs {} steps {}", e(radius), e(steps)),
            };
            format!("{}{b} {{ {} }}", format!("{op:?}").to_lowercase(), ids(children))
        }
        NodeKind::Culled { children, grid } => format!(
            "culled union {:?} cells, margin {}, {} listed {{ {} }}",
            grid.dims,
            grid.margin,
            grid.items.len(),
            ids(children)
        ),
        NodeKind::Transform { transform, child } => {
            let t = match transform {
                Transform::Translate(v) => format!("translate {}", v3(scene, v)),
                Transform::Rotate(m) => format!("rotate [{}]", m.iter().map(|x| e(x)).collect::<Vec<_>>().join(", ")),
                Transform::Scale(s) => format!("scale {}", e(s)),
                Transform::ScaleVec(v) => format!("scale {}", v3(scene, v)),
                Transform::Mirror(a) => format!("mirror {a:?}"),
                Transform::Repeat(s) => format!("repeat {:?}", s.map(|x| x.map(|x| e(&x)))),
                Transform::RepeatCount { spacing, count } => {
                    format!("repeat {:?} count {}", spacing.map(|x| x.map(|x| e(&x))), v3(scene, count))
                }
                Transform::RepeatPolar(n) => format!("repeat_polar {}", e(n)),
                Transform::Twist(k) => format!("twist {}", e(k)),
                Transform::Bend(k) => format!("bend {}", e(k)),
                Transform::Elongate(v) => format!("elongate {}", v3(scene, v)),
                Transform::Rigid { rotation, translation } => format!(
                    "rigid [{}] + {}",
                    rotation.iter().map(|x| e(x)).collect::<Vec<_>>().join(", "),
                    v3(scene, translation)
                ),
            };
            format!("{t} n{}", child.0)
        }
        NodeKind::Round { radius, child } => format!("round {} n{}", e(radius), child.0),
        NodeKind::Onion { thickness, child } => format!("onion {} n{}", e(thickness), child.0),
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
        let c = m.color.map(num);
        let _ = writeln!(
            out,
            "material #{i} {}: color [{}, {}, {}] roughness {} metallic {}",
            m.name.as_deref().unwrap_or("-"),
            c[0],
            c[1],
            c[2],
            num(m.roughness),
            num(m.metallic)
        );
    }
    for p in &scene.params {
        let _ = writeln!(out, "param {} = {} in {}..{}", p.name, num(p.default), num(p.min), num(p.max));
    }
    out
}
