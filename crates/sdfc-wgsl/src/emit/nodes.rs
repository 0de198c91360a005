//! Distance and hit functions, one per IR node (`sdfc_d<N>`, `sdfc_h<N>`): primitives inlined into
//! their parents where they have one, combinations chained in chunks of [`CHUNK`] children so
//! that no function grows long (naga's front end is quadratic in statements per function).

use super::Mode;
use super::cull::cull_walk;
use super::expr::{Body, Helper, Helpers, hit_type, hit_value};
use super::transform::transform_code;
use sdfc_ir::*;
use std::fmt::Write as _;

/// Children per emitted function when a combination is split into chunks.
pub const CHUNK: usize = 32;

const SIG: &str = "(p: vec3<f32>, inp: SdfcInputs) -> f32";

/// One step of a combination's left fold in WGSL: `a ∘ b`.
fn combine_expr(op: CombineOp, blend: &Blend, a: &str, b: &str, body: &mut Body, used: &mut Helpers) -> String {
    let (sa, sb, flip) = match op {
        CombineOp::Union => (a.to_string(), b.to_string(), false),
        CombineOp::Intersection => (format!("-{a}"), format!("-({b})"), true),
        CombineOp::Difference => (format!("-{a}"), b.to_string(), true),
    };
    let u = match blend {
        Blend::Hard => {
            return match op {
                CombineOp::Union => format!("min({sa}, {sb})"),
                CombineOp::Intersection => format!("max({a}, {b})"),
                CombineOp::Difference => format!("max({a}, -({b}))"),
            };
        }
        Blend::Soft { kind, k, second } => {
            used.insert(Helper::Blend(*kind));
            let k = body.expr(*k, used);
            match kind.def().second {
                Some(_) => format!("{}({sa}, {sb}, {k}, {})", kind.def().helper(), body.expr(*second, used)),
                None => format!("{}({sa}, {sb}, {k})", kind.def().helper()),
            }
        }
    };
    if flip { format!("-{u}") } else { u }
}

/// A primitive's helper called at the point `pt`, its arguments as the helper takes them.
fn prim_code(prim: &Prim, b: &mut Body, used: &mut Helpers, pt: &str) -> String {
    used.insert(Helper::Prim(prim.kind));
    let def = prim.def();
    let args = super::transform::scalar_args(def.params, &prim.args, b, used);
    b.counted(format!("{}({pt}{args})", def.helper()))
}

/// Whether `id` is a primitive under one transform: a leaf its parents inline at `p` rather than
/// call. A union of thousands of moved primitives then has a function per chunk, not per child
/// (naga's front end compacts its functions in time quadratic in their number).
fn inlined_leaf(scene: &Scene, id: NodeId) -> bool {
    matches!(&scene.node(id).kind, NodeKind::Transform { child, .. } if matches!(scene.node(*child).kind, NodeKind::Prim(_)))
}

/// The distance of `child` at the point `pt`: a call of its function, or a primitive (at `p`,
/// also one under a transform) inlined.
fn child_distance(scene: &Scene, child: NodeId, pt: &str, b: &mut Body, used: &mut Helpers) -> String {
    match &scene.node(child).kind {
        NodeKind::Prim(prim) => prim_code(prim, b, used, pt),
        NodeKind::Transform { transform, child: leaf } if pt == "p" && inlined_leaf(scene, child) => {
            let NodeKind::Prim(prim) = &scene.node(*leaf).kind else { unreachable!("an inlined leaf holds a primitive") };
            let q = format!("q{}", child.0);
            let (code, scale, corr) = transform_code(transform, b, used);
            // A child listed twice in one body shares its point.
            if !b.lets.contains(&format!("let {q} = ")) {
                let _ = writeln!(b.lets, "    let {q} = {code};");
            }
            let d = prim_code(prim, b, used, &q);
            if scale == "1.0" { format!("{d}{corr}") } else { format!("{scale} * {d}{corr}") }
        }
        _ => format!("sdfc_d{}({pt}, inp)", child.0),
    }
}

/// Which reachable nodes need a distance function of their own: all but primitives, and
/// primitives under one transform ([`inlined_leaf`]), where every parent inlines them.
pub(crate) fn needs_function(scene: &Scene, reachable: &[bool]) -> Vec<bool> {
    let leaf = |i: usize| matches!(scene.nodes[i].kind, NodeKind::Prim(_)) || inlined_leaf(scene, NodeId(i as u32));
    let mut needs: Vec<bool> = (0..scene.nodes.len()).map(|i| !leaf(i)).collect();
    needs[scene.root.0 as usize] = true;
    // The medium calls each volume's shape by its function.
    for v in &scene.volumes {
        if let Some(s) = v.shape {
            needs[s.0 as usize] = true;
        }
    }
    for (i, node) in scene.nodes.iter().enumerate() {
        if !reachable[i] {
            continue;
        }
        for c in node.kind.children() {
            let inlined = match node.kind {
                // At `p`: a primitive, or one under a transform (a culled union's children are
                // a plain union's where no grid buffer is bound).
                NodeKind::Combine { .. }
                | NodeKind::Culled { .. }
                | NodeKind::Round { .. }
                | NodeKind::Onion { .. }
                | NodeKind::Extrude { .. }
                | NodeKind::Displace { .. }
                | NodeKind::Material { .. } => leaf(c.0 as usize),
                // At the moved point `q`: a primitive only.
                NodeKind::Transform { .. } => matches!(scene.node(c).kind, NodeKind::Prim(_)),
                _ => false,
            };
            if !inlined {
                needs[c.0 as usize] = true;
            }
        }
    }
    needs
}

/// A culled union as the plain hard union it stands for, where no grid buffer is bound.
fn uncull(kind: &NodeKind, mode: &Mode) -> Option<NodeKind> {
    match kind {
        NodeKind::Culled { children, .. } if mode.cull.is_none() => {
            Some(NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children: children.clone() })
        }
        _ => None,
    }
}

pub(crate) fn emit_distance_fn(scene: &Scene, mode: &Mode, id: NodeId, node: &Node, used: &mut Helpers, out: &mut String) {
    if let Some(kind) = uncull(&node.kind, mode) {
        return emit_distance_fn(scene, mode, id, &Node { kind, span: node.span }, used, out);
    }
    let n = id.0;
    let mut b = Body::new(scene, mode, "p");
    let ret = match &node.kind {
        NodeKind::Empty => "SDFC_FAR".to_string(),
        NodeKind::Prim(prim) => prim_code(prim, &mut b, used, "p"),
        NodeKind::ImportedMesh(_) if mode.mesh_base(n as usize).is_some() => {
            used.insert(Helper::MeshGrid);
            b.counted(format!("sdfc_mesh_grid({}u, p)", mode.mesh_base(n as usize).unwrap_or_default()))
        }
        // Without the buffer, refused before emission (`crate::check_data_buffer`); the distance to
        // its box is a lower bound, should a caller emit it anyway.
        NodeKind::ImportedMesh(m) => {
            let c: [f64; 3] = std::array::from_fn(|i| (m.bounds.min[i] + m.bounds.max[i]) / 2.0);
            let h: [f64; 3] = std::array::from_fn(|i| (m.bounds.max[i] - m.bounds.min[i]) / 2.0);
            format!("length(max(abs(p - {}) - {}, vec3<f32>(0.0)))", super::expr::vec3_lit(c), super::expr::vec3_lit(h))
        }
        NodeKind::Field { expr, .. } => {
            let e = b.expr(*expr, used);
            b.counted(e)
        }
        NodeKind::Round { radius, child } => {
            let r = b.expr(*radius, used);
            format!("{} - {r}", child_distance(scene, *child, "p", &mut b, used))
        }
        NodeKind::Onion { thickness, child } => {
            let t = b.expr(*thickness, used);
            format!("abs({}) - {t}", child_distance(scene, *child, "p", &mut b, used))
        }
        NodeKind::Extrude { height, child } => {
            let h = b.expr(*height, used);
            let d = child_distance(scene, *child, "p", &mut b, used);
            let _ = writeln!(b.lets, "    let w = vec2<f32>({d}, abs(p.z) - {h} * 0.5);");
            "min(max(w.x, w.y), 0.0) + length(max(w, vec2<f32>(0.0)))".into()
        }
        NodeKind::Displace { expr, child, .. } => {
            let e = b.expr(*expr, used);
            format!("{} + {e}", child_distance(scene, *child, "p", &mut b, used))
        }
        NodeKind::Material { child, .. } => child_distance(scene, *child, "p", &mut b, used),
        NodeKind::Transform { transform, child } => {
            let (q, scale, corr) = transform_code(transform, &mut b, used);
            let _ = writeln!(b.lets, "    let q = {q};");
            let d = child_distance(scene, *child, "q", &mut b, used);
            if scale == "1.0" { format!("{d}{corr}") } else { format!("{scale} * {d}{corr}") }
        }
        NodeKind::Culled { grid, .. } => {
            used.insert(Helper::CullPrim);
            b.lets.push_str(&cull_walk(scene, grid, mode, n, false));
            "d".into()
        }
        NodeKind::Combine { op, blend, children } => {
            // Chunks chain the fold: chunk i takes the running distance from chunk i - 1.
            let chunks: Vec<&[NodeId]> = children[1..].chunks(CHUNK).collect();
            for (ci, chunk) in chunks.iter().enumerate().skip(1) {
                let mut cb = Body::new(scene, mode, "p");
                let mut s = String::new();
                for c in chunk.iter() {
                    let dc = child_distance(scene, *c, "p", &mut cb, used);
                    let e = combine_expr(*op, blend, "d", &dc, &mut cb, used);
                    let _ = writeln!(s, "    d = {e};");
                }
                let _ = write!(
                    out,
                    "fn sdfc_d{n}_{ci}(p: vec3<f32>, inp: SdfcInputs, d0: f32) -> f32 {{\n{}    var d = d0;\n{s}    return d;\n}}\n\n",
                    cb.lets
                );
            }
            let d0 = child_distance(scene, children[0], "p", &mut b, used);
            let mut s = format!("    var d = {d0};\n");
            if let Some(first) = chunks.first() {
                for c in first.iter() {
                    let dc = child_distance(scene, *c, "p", &mut b, used);
                    let e = combine_expr(*op, blend, "d", &dc, &mut b, used);
                    let _ = writeln!(s, "    d = {e};");
                }
            }
            for ci in 1..chunks.len() {
                let _ = writeln!(s, "    d = sdfc_d{n}_{ci}(p, inp, d);");
            }
            b.lets.push_str(&s);
            "d".into()
        }
    };
    let _ = write!(out, "fn sdfc_d{n}{SIG} {{\n{}    return {ret};\n}}\n\n", b.lets);
}

/// The hit (distance and material) of `c` at `pt`: a constant material where its subtree has
/// one, its hit function otherwise.
pub(crate) fn hit_of(scene: &Scene, info: &SceneInfo, c: NodeId, pt: &str, b: &mut Body, used: &mut Helpers) -> String {
    match info.uniform_material[c.0 as usize] {
        Some(m) => hit_value(scene, &child_distance(scene, c, pt, b, used), &format!("{}u", m.0), pt),
        None => format!("sdfc_h{}({pt}, inp)", c.0),
    }
}

/// One child folded into the running hit `h` of a combination.
fn fold_hit(
    scene: &Scene,
    info: &SceneInfo,
    op: CombineOp,
    blend: &Blend,
    c: NodeId,
    i: usize,
    b: &mut Body,
    used: &mut Helpers,
) -> String {
    let hc = hit_of(scene, info, c, "p", b, used);
    let d = combine_expr(op, blend, "h.distance", &format!("c{i}.distance"), b, used);
    let pick = match op {
        CombineOp::Union => Some(format!("c{i}.distance < h.distance")),
        CombineOp::Intersection => Some(format!("c{i}.distance > h.distance")),
        CombineOp::Difference => None,
    };
    let (m, at) = match &pick {
        Some(pick) => (format!("select(h.material, c{i}.material, {pick})"), format!("select(h.point, c{i}.point, {pick})")),
        None => ("h.material".into(), "h.point".into()),
    };
    format!("    let c{i} = {hc};\n    h = {};\n", hit_value(scene, &d, &m, &at))
}

pub(crate) fn emit_hit_fn(scene: &Scene, info: &SceneInfo, mode: &Mode, id: NodeId, node: &Node, used: &mut Helpers, out: &mut String) {
    if let Some(kind) = uncull(&node.kind, mode) {
        return emit_hit_fn(scene, info, mode, id, &Node { kind, span: node.span }, used, out);
    }
    let n = id.0;
    let mut b = Body::new(scene, mode, "p");
    let ret = match &node.kind {
        NodeKind::Transform { transform, child } => {
            let (q, scale, corr) = transform_code(transform, &mut b, used);
            let _ = writeln!(b.lets, "    let q = {q};");
            let h = hit_of(scene, info, *child, "q", &mut b, used);
            let _ = writeln!(b.lets, "    let h = {h};");
            hit_value(scene, &format!("{scale} * h.distance{corr}"), "h.material", "h.point")
        }
        NodeKind::Round { child, .. }
        | NodeKind::Onion { child, .. }
        | NodeKind::Extrude { child, .. }
        | NodeKind::Displace { child, .. } => {
            let h = hit_of(scene, info, *child, "p", &mut b, used);
            let _ = writeln!(b.lets, "    let h = {h};");
            hit_value(scene, &format!("sdfc_d{n}(p, inp)"), "h.material", "h.point")
        }
        NodeKind::Culled { grid, .. } => {
            used.insert(Helper::CullPrim);
            b.lets.push_str(&cull_walk(scene, grid, mode, n, true));
            "h".into()
        }
        NodeKind::Combine { op, blend, children } => {
            // Chunked like the distance: chunk i folds its children into the hit of chunk i - 1.
            let chunks: Vec<&[NodeId]> = children[1..].chunks(CHUNK).collect();
            for (ci, chunk) in chunks.iter().enumerate().skip(1) {
                let mut cb = Body::new(scene, mode, "p");
                let mut s = String::new();
                for (i, c) in chunk.iter().enumerate() {
                    s.push_str(&fold_hit(scene, info, *op, blend, *c, i, &mut cb, used));
                }
                let _ = write!(
                    out,
                    "fn sdfc_h{n}_{ci}(p: vec3<f32>, inp: SdfcInputs, h0: {ty}) -> {ty} {{\n{}    var h = h0;\n{s}    return h;\n}}\n\n",
                    cb.lets,
                    ty = hit_type(scene)
                );
            }
            let h0 = hit_of(scene, info, children[0], "p", &mut b, used);
            let mut s = format!("    var h = {h0};\n");
            if let Some(first) = chunks.first() {
                for (i, c) in first.iter().enumerate() {
                    s.push_str(&fold_hit(scene, info, *op, blend, *c, i, &mut b, used));
                }
            }
            for ci in 1..chunks.len() {
                let _ = writeln!(s, "    h = sdfc_h{n}_{ci}(p, inp, h);");
            }
            b.lets.push_str(&s);
            "h".into()
        }
        // Material nodes, primitives and fields always have a uniform material.
        _ => unreachable!("only combinations and wrappers can mix materials"),
    };
    let _ = write!(out, "fn sdfc_h{n}(p: vec3<f32>, inp: SdfcInputs) -> {} {{\n{}    return {ret};\n}}\n\n", hit_type(scene), b.lets);
}
