//! `polygon(a, b, c, …)`: a profile (contract §5b, sdfc's addition) bounded by the closed path
//! through its vertices (vec2s, in order, at least 3). It is lowered to an exact distance
//! expression of `p.xy` (Inigo Quilez's polygon: the nearest edge's distance, signed by the
//! crossing number), intersected with the rectangle around its vertices, which leaves the value
//! unchanged (the polygon lies inside it) and gives it bounds.

use super::{Elaborator, Value, limits};
use sdfc_ir::expr::{Binary, ExprId, Exprs, Ternary, Unary};
use sdfc_ir::scene::*;
use sdfc_syntax::ast;
use sdfc_syntax::{Diagnostic, Span};

/// Most vertices a polygon may have (its expression grows with them).
pub const MAX_POLYGON_VERTICES: usize = 256;

impl<'a, 'd> Elaborator<'a, 'd> {
    pub(super) fn polygon(&mut self, args: &[ast::Arg], span: Span) -> Value {
        if let Some(a) = args.iter().find(|a| a.name.is_some()) {
            return self.error(
                Diagnostic::error("arguments", "`polygon` takes its vertices by position: `polygon([0, 0], [1, 0], [0, 1])`")
                    .at(a.value.span, "named argument"),
            );
        }
        let values = self.eval_args(args);
        if values.iter().any(|v| matches!(v, Value::Error)) {
            return Value::Error;
        }
        if values.len() < 3 || values.len() > MAX_POLYGON_VERTICES {
            return self.error(
                Diagnostic::error("arguments", format!("a polygon has 3 to {MAX_POLYGON_VERTICES} vertices, found {}", values.len()))
                    .at(span, "here")
                    .note("help: `polygon([0, 0], [1, 0], [0.5, 1])`, vertices as vec2s in order"),
            );
        }
        let mut vs = vec![];
        for (v, a) in values.iter().zip(args) {
            match v {
                Value::Vec(c) if c.len() == 2 => vs.push([c[0], c[1]]),
                other => {
                    let t = other.type_name();
                    return self.error(
                        Diagnostic::error("type", format!("a polygon's vertices are vec2s, found {t}"))
                            .at(a.value.span, format!("this is {t}")),
                    );
                }
            }
        }
        if self.scene.nodes.len() + 3 >= limits::MAX_NODES {
            return self.error(
                Diagnostic::error("limit", format!("the scene has more than {} shapes", limits::MAX_NODES)).at(span, "too many shapes"),
            );
        }
        let expr = polygon_distance(&mut self.scene.exprs, &vs);
        let field = self.push_node(NodeKind::Field { expr, lipschitz: 1.0 }, span);
        // The rectangle around the vertices, for bounds: where the vertices are constants.
        let consts: Option<Vec<[f64; 2]>> =
            vs.iter().map(|v| Some([self.scene.exprs.as_const(v[0])?, self.scene.exprs.as_const(v[1])?])).collect();
        let Some(consts) = consts else { return Value::Profile(field) };
        let (lo, hi) = consts.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), v| {
            ([lo[0].min(v[0]), lo[1].min(v[1])], [hi[0].max(v[0]), hi[1].max(v[1])])
        });
        let kind = sdfc_ir::prim::PrimKind::of(&sdfc_ir::prim::rectangle::DEF);
        let ex = &mut self.scene.exprs;
        let args = vec![ex.constant(hi[0] - lo[0]), ex.constant(hi[1] - lo[1]), ex.constant(0.0)];
        let rect = self.push_node(NodeKind::Prim(Prim { kind, args }), span);
        let ex = &mut self.scene.exprs;
        let (cx, cy, zero) = (ex.constant((lo[0] + hi[0]) / 2.0), ex.constant((lo[1] + hi[1]) / 2.0), ex.constant(0.0));
        let rect = self.push_node(NodeKind::Transform { transform: Transform::Translate([cx, cy, zero]), child: rect }, span);
        Value::Profile(
            self.push_node(NodeKind::Combine { op: CombineOp::Intersection, blend: Blend::Hard, children: vec![field, rect] }, span),
        )
    }
}

/// The polygon's signed distance at `p.xy`: `s · sqrt(min over edges of |p − nearest point|²)`,
/// with `s` flipped for each edge `(v[j], v[i])`, `j = i − 1`, where `p.y ≥ v[i].y`,
/// `p.y < v[j].y` and `e.x w.y > e.y w.x` (`e = v[j] − v[i]`, `w = p − v[i]`) are all true or all
/// false.
pub fn polygon_distance(ex: &mut Exprs, vs: &[[ExprId; 2]]) -> ExprId {
    let (px, py) = (ex.point(0), ex.point(1));
    let (one, zero, two, tiny) = (ex.constant(1.0), ex.constant(0.0), ex.constant(2.0), ex.constant(1e-30));
    let d2 = |ex: &mut Exprs, x: ExprId, y: ExprId| {
        let (xx, yy) = (ex.mul(x, x), ex.mul(y, y));
        ex.add(xx, yy)
    };
    let (w0x, w0y) = (ex.sub(px, vs[0][0]), ex.sub(py, vs[0][1]));
    let mut d = d2(ex, w0x, w0y);
    let mut s = one;
    let n = vs.len();
    for i in 0..n {
        let j = (i + n - 1) % n;
        let (ex_, ey) = (ex.sub(vs[j][0], vs[i][0]), ex.sub(vs[j][1], vs[i][1]));
        let (wx, wy) = (ex.sub(px, vs[i][0]), ex.sub(py, vs[i][1]));
        let we = {
            let (a, b) = (ex.mul(wx, ex_), ex.mul(wy, ey));
            ex.add(a, b)
        };
        let ee = d2(ex, ex_, ey);
        let ee = ex.binary(Binary::Max, ee, tiny);
        let q = ex.div(we, ee);
        let h = ex.ternary(Ternary::Clamp, q, zero, one);
        let (hx, hy) = (ex.mul(ex_, h), ex.mul(ey, h));
        let (bx, by) = (ex.sub(wx, hx), ex.sub(wy, hy));
        let bb = d2(ex, bx, by);
        d = ex.binary(Binary::Min, d, bb);
        // The crossing test as 0/1 numbers: step(edge, x) is x >= edge.
        let c1 = ex.binary(Binary::Step, vs[i][1], py);
        let c2 = {
            let t = ex.binary(Binary::Step, vs[j][1], py);
            ex.sub(one, t)
        };
        let c3 = {
            let (a, b) = (ex.mul(ex_, wy), ex.mul(ey, wx));
            let t = ex.binary(Binary::Step, a, b);
            ex.sub(one, t)
        };
        let all = {
            let a = ex.mul(c1, c2);
            ex.mul(a, c3)
        };
        let none = {
            let (n1, n2, n3) = (ex.sub(one, c1), ex.sub(one, c2), ex.sub(one, c3));
            let a = ex.mul(n1, n2);
            ex.mul(a, n3)
        };
        let flip = ex.add(all, none);
        let f2 = ex.mul(two, flip);
        let sign = ex.sub(one, f2);
        s = ex.mul(s, sign);
    }
    let r = ex.unary(Unary::Sqrt, d);
    ex.mul(s, r)
}

#[cfg(test)]
mod tests {
    use crate::{NoImports, elaborate};
    use sdfc_eval::Evaluator;
    use sdfc_syntax::FileId;

    fn eval(src: &str, p: [f64; 3]) -> f64 {
        let scene = elaborate(FileId(0), src, &mut NoImports).scene.unwrap_or_else(|| panic!("{src} compiles"));
        Evaluator::with_inputs(&scene, 0.0, scene.default_params()).distance(p)
    }

    /// A point's distance to a polygon, independently: the nearest segment, inside by ray casting.
    fn reference(vs: &[[f64; 2]], q: [f64; 2]) -> f64 {
        let n = vs.len();
        let mut best = f64::INFINITY;
        let mut inside = false;
        for i in 0..n {
            let (a, b) = (vs[i], vs[(i + 1) % n]);
            let (ab, aq) = ([b[0] - a[0], b[1] - a[1]], [q[0] - a[0], q[1] - a[1]]);
            let t = ((aq[0] * ab[0] + aq[1] * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1])).clamp(0.0, 1.0);
            best = best.min(((aq[0] - ab[0] * t).powi(2) + (aq[1] - ab[1] * t).powi(2)).sqrt());
            if (a[1] > q[1]) != (b[1] > q[1]) && q[0] < a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) {
                inside = !inside;
            }
        }
        if inside { -best } else { best }
    }

    #[test]
    fn polygons_are_exact_distances_to_their_path() {
        let shapes: [&[[f64; 2]]; 3] = [
            &[[0.0, 0.0], [1.0, 0.0], [0.5, 1.0]],
            &[[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [0.2, 0.1], [-1.0, 0.5]],
            &[
                [0.0, 1.0],
                [0.3, 0.3],
                [1.0, 0.2],
                [0.4, -0.2],
                [0.6, -1.0],
                [0.0, -0.4],
                [-0.6, -1.0],
                [-0.4, -0.2],
                [-1.0, 0.2],
                [-0.3, 0.3],
            ],
        ];
        let mut rng = 0x1234_5678u64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64 * 3.0 - 1.5
        };
        for vs in shapes {
            let list: Vec<String> = vs.iter().map(|v| format!("[{}, {}]", v[0], v[1])).collect();
            let src = format!("scene {{ polygon({}).extrude(100) }}", list.join(", "));
            for _ in 0..300 {
                let q = [next(), next()];
                let (got, want) = (eval(&src, [q[0], q[1], 0.0]), reference(vs, q));
                assert!((got - want).abs() < 1e-9, "{src} at {q:?}: {got}, expected {want}");
            }
        }
        // A square polygon is the rectangle.
        for _ in 0..100 {
            let p = [next(), next(), 0.0];
            let a = eval("scene { polygon([-0.5, -0.3], [0.5, -0.3], [0.5, 0.3], [-0.5, 0.3]).extrude(100) }", p);
            let b = eval("scene { rectangle([1, 0.6]).extrude(100) }", p);
            assert!((a - b).abs() < 1e-9, "{p:?}: {a} against {b}");
        }
    }
}
