//! Blocks of shapes: `scene`, `union`/`intersection`/`difference` with their blends, `field`,
//! block-scoped `let`s and `for` loops unrolled (up to the limit).

use super::names::{Binding, Implicit};
use super::{Elaborator, Value, limits};
use sdfc_ir::blend::BlendKind;
use sdfc_ir::builtins;
use sdfc_ir::expr::ExprId;
use sdfc_ir::scene::*;
use sdfc_syntax::ast::{self, BlockItem};
use sdfc_syntax::{Diagnostic, Span};

/// One shape of a block, and whether it is a profile (contract §5b).
pub(super) struct Member {
    pub node: NodeId,
    pub profile: bool,
    pub span: Span,
}

impl<'a, 'd> Elaborator<'a, 'd> {
    pub(super) fn block_shape(
        &mut self,
        sig: &builtins::Signature,
        callee: &ast::Ident,
        args: &[ast::Arg],
        block: Option<&ast::Block>,
        span: Span,
    ) -> Value {
        let name = sig.name;
        let Some(block) = block else {
            return self
                .error(Diagnostic::error("syntax", format!("`{name}` needs a block: `{name} {{ … }}`")).at(callee.span, "no block"));
        };
        let values = self.eval_args(args);
        // `union(0.3)` could mean any of the blends: only `field` has one argument to give by position.
        if name == "value" {
            if let Some(a) = args.first() {
                return self.error(
                    Diagnostic::error("arguments", "`value { … }` takes no arguments").at(a.value.span, "not an argument of `value`"),
                );
            }
            return self.let_body(name, "value", block);
        }
        let written = name == "field" || name == "profile";
        let Some(bound) = self.bind_builtin(name, sig.params, written, args, values, callee.span) else { return Value::Error };
        if written {
            let lip = bound[0].clone().map(|(v, s)| (self.const_num(&v, s, "a field's lipschitz bound"), s));
            let lipschitz = match lip {
                Some((Some(l), s)) if l <= 0.0 => {
                    return self.error(Diagnostic::error("range", "lipschitz must be positive").at(s, "not positive"));
                }
                Some((Some(l), _)) => l,
                _ => return Value::Error,
            };
            let profile = name == "profile";
            let Some(expr) = self.field_body(name, block, if profile { 2 } else { 3 }) else { return Value::Error };
            let node = self.push_node(NodeKind::Field { expr, lipschitz }, span);
            return if profile { Value::Profile(node) } else { Value::Shape(node) };
        }
        let op = match name {
            "union" => CombineOp::Union,
            "intersection" => CombineOp::Intersection,
            _ => CombineOp::Difference,
        };
        let get = |i: usize| bound[i].clone();
        let mut blend = Blend::Hard;
        let mut given = vec![];
        for (i, p) in sig.params.iter().enumerate() {
            let Some(kind) = BlendKind::by_name(p.name) else { continue };
            let Some((v, s)) = get(i) else { continue };
            given.push((p.name, s));
            let Some(k) = self.to_num(&v, s) else { return Value::Error };
            if let Some(c) = self.scene.exprs.as_const(k)
                && c < 0.0
            {
                return self.error(Diagnostic::error("range", format!("`{}` must not be negative, found {c}", p.name)).at(s, "negative"));
            }
            let second = match kind.def().second {
                None => k,
                Some((second, default)) => match sig.params.iter().position(|q| q.name == second).and_then(get) {
                    Some((v, s)) => match self.to_num(&v, s) {
                        Some(n) => n,
                        None => return Value::Error,
                    },
                    None => self.scene.exprs.constant(default),
                },
            };
            blend = Blend::Soft { kind, k, second };
        }
        if given.len() > 1 {
            return self.error(
                Diagnostic::error("arguments", format!("`{name}` takes one blend, found `{}` and `{}`", given[0].0, given[1].0))
                    .at(given[1].1, "second blend")
                    .with(given[0].1, "first blend"),
            );
        }
        // A blend's second argument without the blend (`steps` without `stairs`).
        for b in sdfc_ir::blend::BLENDS {
            let Some((second, _)) = b.second else { continue };
            let used = matches!(blend, Blend::Soft { kind, .. } if kind.def().name == b.name);
            if let (Some((_, s)), false) = (sig.params.iter().position(|q| q.name == second).and_then(get), used) {
                return self.error(
                    Diagnostic::error("arguments", format!("`{second}` goes with `{}: k`", b.name)).at(s, format!("no `{}` blend", b.name)),
                );
            }
        }
        let members = self.block_shapes(block);
        let profiles = members.iter().filter(|m| m.profile).count();
        if profiles > 0 && profiles < members.len() {
            let p = members.iter().find(|m| m.profile).expect("counted");
            let s = members.iter().find(|m| !m.profile).expect("counted");
            return self.error(
                Diagnostic::error("type", format!("`{name}` mixes a profile with a shape"))
                    .at(p.span, "a 2D profile")
                    .with(s.span, "a 3D shape")
                    .note("help: lift the profile into a solid first, with `.extrude(height)` or `.revolve(offset)`"),
            );
        }
        let profile = profiles > 0;
        let children: Vec<NodeId> = members.into_iter().map(|m| m.node).collect();
        let node = match (op, children.len()) {
            (CombineOp::Union, 0) => self.push_node(NodeKind::Empty, span),
            (_, 0) => {
                return self.error(Diagnostic::error("empty", format!("`{name}` needs at least one shape")).at(block.span, "empty block"));
            }
            (_, 1) => children[0],
            _ => self.push_node(NodeKind::Combine { op, blend, children }, span),
        };
        if profile { Value::Profile(node) } else { Value::Shape(node) }
    }

    /// The body of `field { … }` or `profile { … }`: `let`s of the point, then the one expression
    /// that is the distance. The point `p` has `dimensions` components (3, or 2 in a profile).
    fn field_body(&mut self, name: &str, block: &ast::Block, dimensions: u8) -> Option<ExprId> {
        let p: Vec<ExprId> = (0..dimensions).map(|i| self.scene.exprs.point(i)).collect();
        let mark = self.locals.len();
        self.locals.push(Binding::Implicit(Implicit::Point), Value::Vec(p));
        let v = self.let_body(name, "distance", block);
        self.locals.truncate(mark);
        let last = match block.items.last() {
            Some(BlockItem::Expr(e)) => e.span,
            _ => block.span,
        };
        self.to_num(&v, last)
    }

    /// A body of `let`s and then one expression, whose value is the body's (`what` says what it
    /// is: a field's distance, a `value { … }`'s value). A `let` is elaborated once, into the
    /// expression arena, whose hash-consing shares it wherever it is used: the body is a DAG
    /// however often its names are read.
    pub(super) fn let_body(&mut self, name: &str, what: &str, block: &ast::Block) -> Value {
        let example = if name == "value" { "value { let r = length(q.xz); r - 1 }" } else { "field { let r = length(p); r - 1 }" };
        let Some((BlockItem::Expr(last), lets)) = block.items.split_last() else {
            let at = match block.items.last() {
                Some(BlockItem::Let { name, value }) => name.span.to(value.span),
                Some(BlockItem::For { span, .. }) => *span,
                _ => block.span,
            };
            return self.error(
                Diagnostic::error("syntax", format!("`{name} {{ … }}` ends with the expression of its {what}"))
                    .at(at, format!("expected the {what} after this"))
                    .note(format!("help: write `{example}`")),
            );
        };
        let mark = self.locals.len();
        let mut ok = true;
        for item in lets {
            match item {
                BlockItem::Let { name, value } => {
                    let v = self.expr(value);
                    self.locals.push(self.binding(name), v);
                }
                BlockItem::For { span, .. } => {
                    ok = false;
                    self.diags.push(
                        Diagnostic::error("syntax", format!("a `for` in `{name} {{ … }}` yields shapes, and a {name} is one expression"))
                            .at(*span, "not allowed here")
                            .note(
                                "help: unroll the sum or minimum by hand, or put the loop in a block of shapes, such as `union { for … }`",
                            ),
                    );
                }
                BlockItem::Expr(e) => {
                    ok = false;
                    self.diags.push(
                        Diagnostic::error("syntax", format!("`{name} {{ … }}` holds `let`s and then one expression"))
                            .at(e.span, "a second expression")
                            .note("help: name it with `let`, or combine the two with `min` or `max`"),
                    );
                }
            }
        }
        let v = self.expr(last);
        self.locals.truncate(mark);
        if ok { v } else { Value::Error }
    }

    pub(super) fn with_point(&mut self, f: impl FnOnce(&mut Self) -> Value) -> Value {
        self.with_point_values(f)
    }

    /// Runs `f` with the point `p` in scope (fields, displacements, materials).
    pub(super) fn with_point_values<T>(&mut self, f: impl FnOnce(&mut Self) -> T) -> T {
        let p: Vec<ExprId> = (0..3).map(|i| self.scene.exprs.point(i)).collect();
        self.locals.push(Binding::Implicit(Implicit::Point), Value::Vec(p));
        let v = f(self);
        self.locals.pop();
        v
    }

    /// The shapes (or profiles) of a block, loops unrolled and lets scoped to the block.
    pub(super) fn block_shapes(&mut self, block: &ast::Block) -> Vec<Member> {
        let mark = self.locals.len();
        let mut out = vec![];
        self.block_items(&block.items, &mut out);
        self.locals.truncate(mark);
        out
    }

    pub(super) fn block_items(&mut self, items: &[BlockItem], out: &mut Vec<Member>) {
        for item in items {
            match item {
                BlockItem::Let { name, value } => {
                    let v = self.expr(value);
                    self.locals.push(self.binding(name), v);
                }
                BlockItem::Expr(e) => match self.expr(e) {
                    v @ (Value::Shape(_) | Value::Profile(_)) => {
                        let (node, profile) = match v {
                            Value::Shape(s) => (s, false),
                            Value::Profile(s) => (s, true),
                            _ => unreachable!(),
                        };
                        out.push(Member { node, profile, span: e.span });
                        if self.loop_depth > 0 {
                            self.unrolled += 1;
                        }
                    }
                    Value::Error => {}
                    other => {
                        let t = other.type_name();
                        self.diags.push(
                            Diagnostic::error("type", format!("a block holds shapes, found {t}"))
                                .at(e.span, format!("this is {t}, not a shape")),
                        );
                    }
                },
                BlockItem::For { var, start, end, body, span } => {
                    let a = self.expr(start);
                    let b = self.expr(end);
                    let (Some(a), Some(b)) = (self.const_num(&a, start.span, "a loop bound"), self.const_num(&b, end.span, "a loop bound"))
                    else {
                        continue;
                    };
                    let n = if b > a { (b - a).ceil() } else { 0.0 };
                    if n > limits::MAX_UNROLLED_SHAPES as f64 {
                        self.report_unroll(*span);
                        continue;
                    }
                    self.loop_depth += 1;
                    for k in 0..n as usize {
                        if self.unroll_reported {
                            break;
                        }
                        let i = self.scene.exprs.constant(a + k as f64);
                        let mark = self.locals.len();
                        self.locals.push(self.binding(var), Value::Num(i));
                        self.block_items(&body.items, out);
                        self.locals.truncate(mark);
                        if self.unrolled > limits::MAX_UNROLLED_SHAPES {
                            self.report_unroll(*span);
                            break;
                        }
                    }
                    self.loop_depth -= 1;
                }
            }
        }
    }

    pub(super) fn report_unroll(&mut self, span: Span) {
        if !self.unroll_reported {
            self.unroll_reported = true;
            self.diags.push(
                Diagnostic::error("limit", format!("loops unroll to more than {} shapes", limits::MAX_UNROLLED_SHAPES))
                    .at(span, "this loop goes over the limit")
                    .note("help: use `.repeat(spacing, count: n)` for regular arrays of shapes"),
            );
        }
    }

    pub(super) fn union_of(&mut self, children: Vec<NodeId>, span: Span) -> NodeId {
        match children.len() {
            0 => self.push_node(NodeKind::Empty, span),
            // Wrapped anyway so that the root is the last node.
            _ => self.push_node(NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children }, span),
        }
    }
}
