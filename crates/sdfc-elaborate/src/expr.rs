//! Expressions: numbers, vectors, colours, names, arithmetic with broadcasting, shape operators,
//! swizzles; constants fold as they are built.

use super::{Elaborator, Value};
use sdfc_ir::builtins;
use sdfc_ir::expr::{Binary, ExprId};
use sdfc_ir::scene::*;
use sdfc_syntax::ast::{self, BinOp, ExprKind};
use sdfc_syntax::diagnostic::did_you_mean;
use sdfc_syntax::{Diagnostic, Span};

impl<'a, 'd> Elaborator<'a, 'd> {
    pub(super) fn expr(&mut self, e: &ast::Expr) -> Value {
        match &e.kind {
            ExprKind::Number(v) => Value::Num(self.scene.exprs.constant(*v)),
            ExprKind::Bool(b) => Value::Bool(*b),
            ExprKind::Str(_) => self.error(
                Diagnostic::error("type", "a string is only the path of a mesh here")
                    .at(e.span, "a string")
                    .note("help: `mesh(\"part.stl\")` imports a mesh; files are imported with `import \"file.sdf\"`"),
            ),
            ExprKind::Color(c) => Value::Vec(c.iter().map(|&x| self.scene.exprs.constant(x)).collect()),
            ExprKind::Vector(items) => {
                if !(2..=4).contains(&items.len()) {
                    return self.error(
                        Diagnostic::error("type", format!("a vector has 2, 3 or 4 components, found {}", items.len()))
                            .at(e.span, "this vector"),
                    );
                }
                let mut comps = vec![];
                for it in items {
                    match self.expr(it) {
                        Value::Num(x) => comps.push(x),
                        Value::Error => return Value::Error,
                        other => {
                            let t = other.type_name();
                            return self.error(
                                Diagnostic::error("type", format!("vector components must be numbers, found {t}"))
                                    .at(it.span, format!("this is {t}")),
                            );
                        }
                    }
                }
                Value::Vec(comps)
            }
            ExprKind::Name(n) => self.lookup(n, e.span),
            ExprKind::Neg(inner) => match self.expr(inner) {
                Value::Num(x) => Value::Num(self.scene.exprs.neg(x)),
                Value::Vec(v) => Value::Vec(v.into_iter().map(|x| self.scene.exprs.neg(x)).collect()),
                Value::Error => Value::Error,
                other => {
                    let t = other.type_name();
                    self.error(Diagnostic::error("type", format!("cannot negate {t}")).at(e.span, format!("this is {t}")))
                }
            },
            ExprKind::Binary(op, a, b) => {
                let va = self.expr(a);
                let vb = self.expr(b);
                self.binary(*op, va, vb, e.span, a.span, b.span)
            }
            ExprKind::Call { callee, args, block } => self.call(callee, args.as_deref(), block.as_ref(), e.span),
            ExprKind::Method { receiver, name, args } => {
                let recv = self.expr(receiver);
                self.method(recv, receiver.span, name, args, e.span)
            }
            ExprKind::Member { receiver, name } => {
                let recv = self.expr(receiver);
                self.member(recv, receiver.span, name)
            }
            ExprKind::Error => Value::Error,
        }
    }

    pub(super) fn check_finite(&mut self, v: Value, span: Span) -> Value {
        let bad = match &v {
            Value::Num(x) => self.scene.exprs.as_const(*x).is_some_and(|c| !c.is_finite()),
            Value::Vec(xs) => xs.iter().any(|x| self.scene.exprs.as_const(*x).is_some_and(|c| !c.is_finite())),
            _ => false,
        };
        if bad {
            return self.error(
                Diagnostic::error("const-eval", "this expression has no finite value (division by zero, or a function outside its domain)")
                    .at(span, "evaluates to infinity or NaN at compile time"),
            );
        }
        v
    }

    pub(super) fn binary(&mut self, op: BinOp, a: Value, b: Value, span: Span, sa: Span, sb: Span) -> Value {
        use Value::*;
        if matches!(a, Error) || matches!(b, Error) {
            return Error;
        }
        let arith = match op {
            BinOp::Add => Some(Binary::Add),
            BinOp::Sub => Some(Binary::Sub),
            BinOp::Mul => Some(Binary::Mul),
            BinOp::Div => Some(Binary::Div),
            BinOp::Mod => Some(Binary::Mod),
            _ => None,
        };
        match (&a, &b) {
            (Shape(_), Profile(_)) | (Profile(_), Shape(_)) => {
                let (ps, which) = if matches!(a, Profile(_)) { (sa, "this is a profile") } else { (sb, "this is a profile") };
                self.error(
                    Diagnostic::error("type", format!("`{}` cannot combine a profile with a shape", op.symbol()))
                        .at(span, "a 2D profile and a 3D shape")
                        .with(ps, which)
                        .note("help: lift the profile into a solid first, with `.extrude(height)` or `.revolve(offset)`"),
                )
            }
            (Shape(x), Shape(y)) | (Profile(x), Profile(y)) => {
                let cop = match op {
                    BinOp::Union => CombineOp::Union,
                    BinOp::Intersect => CombineOp::Intersection,
                    BinOp::Sub => CombineOp::Difference,
                    _ => {
                        return self.error(
                            Diagnostic::error("type", format!("`{}` does not apply to shapes", op.symbol()))
                                .at(span, "shapes combine with `|` (union), `&` (intersection) and `-` (difference)"),
                        );
                    }
                };
                let profile = matches!(a, Profile(_));
                let id = self.push_node(NodeKind::Combine { op: cop, blend: Blend::Hard, children: vec![*x, *y] }, span);
                if profile { Profile(id) } else { Shape(id) }
            }
            _ if arith.is_some() => {
                let bop = arith.unwrap();
                let r = self.zip(&a, &b, span, sa, sb, op.symbol(), |ex, x, y| ex.binary(bop, x, y));
                self.check_finite(r, span)
            }
            _ => {
                let (ta, tb) = (a.type_name(), b.type_name());
                self.error(
                    Diagnostic::error("type", format!("`{}` needs two shapes, found {ta} and {tb}", op.symbol()))
                        .at(span, "here")
                        .with(sa, ta)
                        .with(sb, tb),
                )
            }
        }
    }

    /// Component-wise arithmetic with broadcasting of numbers.
    pub(super) fn zip(
        &mut self,
        a: &Value,
        b: &Value,
        span: Span,
        sa: Span,
        sb: Span,
        what: &str,
        f: impl Fn(&mut sdfc_ir::expr::Exprs, ExprId, ExprId) -> ExprId,
    ) -> Value {
        let ex = &mut self.scene.exprs;
        match (a, b) {
            (Value::Num(x), Value::Num(y)) => Value::Num(f(ex, *x, *y)),
            (Value::Vec(xs), Value::Num(y)) => Value::Vec(xs.iter().map(|x| f(ex, *x, *y)).collect()),
            (Value::Num(x), Value::Vec(ys)) => Value::Vec(ys.iter().map(|y| f(ex, *x, *y)).collect()),
            (Value::Vec(xs), Value::Vec(ys)) if xs.len() == ys.len() => Value::Vec(xs.iter().zip(ys).map(|(x, y)| f(ex, *x, *y)).collect()),
            _ => {
                let (ta, tb) = (a.type_name(), b.type_name());
                self.error(
                    Diagnostic::error("type", format!("`{what}` cannot combine {ta} and {tb}"))
                        .at(span, "mismatched operands")
                        .with(sa, ta)
                        .with(sb, tb),
                )
            }
        }
    }

    pub(super) fn member(&mut self, recv: Value, recv_span: Span, name: &ast::Ident) -> Value {
        let comps = match recv {
            Value::Vec(v) => v,
            Value::Error => return Value::Error,
            other => {
                let t = other.type_name();
                let mut d = Diagnostic::error("type", format!("`.{}` needs a vector, found {t}", name.node)).at(name.span, "swizzle");
                if builtins::method(&name.node).is_some() {
                    d = Diagnostic::error("syntax", format!("`.{}` is a method; call it with arguments", name.node))
                        .at(name.span, format!("write `.{}(…)`", name.node));
                }
                return self.error(d.with(recv_span, format!("this is {t}")));
            }
        };
        let letters = name.node.as_bytes();
        if !(1..=4).contains(&letters.len()) {
            return self.bad_swizzle(name, comps.len());
        }
        let mut out = vec![];
        for &l in letters {
            let i = match l {
                b'x' => 0,
                b'y' => 1,
                b'z' => 2,
                b'w' => 3,
                _ => return self.bad_swizzle(name, comps.len()),
            };
            if i >= comps.len() {
                return self.bad_swizzle(name, comps.len());
            }
            out.push(comps[i]);
        }
        if out.len() == 1 { Value::Num(out[0]) } else { Value::Vec(out) }
    }

    fn bad_swizzle(&mut self, name: &ast::Ident, n: usize) -> Value {
        let avail = &"xyzw"[..n.min(4)];
        let mut d = Diagnostic::error("unknown-name", format!("`.{}` is not a swizzle of a vec{n}", name.node))
            .at(name.span, format!("use the letters {avail}"));
        if let Some(s) = did_you_mean(&name.node, builtins::METHODS.iter().map(|m| m.name)) {
            d = d.note(format!("help: did you mean the method `.{s}(…)`?"));
        }
        self.error(d)
    }

    pub(super) fn to_num(&mut self, v: &Value, span: Span) -> Option<ExprId> {
        match v {
            Value::Num(x) => Some(*x),
            Value::Error => None,
            other => {
                let t = other.type_name();
                self.error(Diagnostic::error("type", format!("expected a number, found {t}")).at(span, format!("this is {t}")));
                None
            }
        }
    }

    pub(super) fn to_vec2(&mut self, v: &Value, span: Span) -> Option<[ExprId; 2]> {
        match v {
            Value::Num(x) => Some([*x; 2]),
            Value::Vec(xs) if xs.len() == 2 => Some([xs[0], xs[1]]),
            Value::Error => None,
            other => {
                let t = other.type_name();
                self.error(Diagnostic::error("type", format!("expected a vec2 or a number, found {t}")).at(span, format!("this is {t}")));
                None
            }
        }
    }

    pub(super) fn to_vec3(&mut self, v: &Value, span: Span) -> Option<V3> {
        match v {
            Value::Num(x) => Some([*x; 3]),
            Value::Vec(xs) if xs.len() == 3 => Some([xs[0], xs[1], xs[2]]),
            Value::Error => None,
            other => {
                let t = other.type_name();
                self.error(Diagnostic::error("type", format!("expected a vec3 or a number, found {t}")).at(span, format!("this is {t}")));
                None
            }
        }
    }
}
