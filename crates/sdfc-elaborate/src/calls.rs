//! Calls: user `fn`s (bound by the one binder and evaluated in their own scope), built-in
//! functions, block shapes, and primitives, bound from their definitions in [`sdfc_ir::prim`] and
//! checked against their parameters' domains.

use super::bind::{Callee, Formal};
use super::names::Resolved;
use super::scope::{item_name, item_name_span};
use super::{Elaborator, Global, GlobalKind, Value, limits};
use sdfc_ir::builtins::{self, ArgTy, Domain, MIN_POSITIVE};
use sdfc_ir::expr::{Binary, ExprId};
use sdfc_ir::prim::{PrimDef, PrimKind};
use sdfc_ir::scene::*;
use sdfc_syntax::ast::{self, ItemKind};
use sdfc_syntax::{Diagnostic, Span};

impl<'a, 'd> Elaborator<'a, 'd> {
    pub(super) fn call(&mut self, callee: &ast::Ident, args: Option<&[ast::Arg]>, block: Option<&ast::Block>, span: Span) -> Value {
        let name = callee.node.as_str();
        let no_args: &[ast::Arg] = &[];
        let arg_list = args.unwrap_or(no_args);
        // A local is never callable (`names` said so), and a name that refers to nothing was
        // reported there.
        match self.names.at(callee.span) {
            Some(Resolved::Def(d)) if self.names.defs[d].scope.is_none() => {}
            Some(Resolved::Builtin) => {}
            _ => return Value::Error,
        }
        if let Some(g) = self.globals.get(name).copied() {
            self.used.insert(item_name(g.item));
            if let GlobalKind::Fn = g.kind {
                return self.call_fn(g, arg_list, span);
            }
            return self.error(
                Diagnostic::error("type", format!("`{name}` is not a function"))
                    .at(callee.span, "called here")
                    .with(item_name_span(g.item), "defined here"),
            );
        }
        if let Some(sig) = builtins::block_shape(name) {
            return self.block_shape(sig, callee, arg_list, block, span);
        }
        if block.is_some() {
            unreachable!("the parser attaches blocks only to block shapes");
        }
        if name == "polygon" {
            return self.polygon(arg_list, span);
        }
        if name == "mesh" {
            return self.mesh(arg_list, span);
        }
        if name == "levelset" {
            return self.levelset(arg_list, span);
        }
        if let Some(def) = builtins::primitive(name) {
            let values = self.eval_args(arg_list);
            let Some(bound) = self.bind_builtin(name, def.params, true, arg_list, values, span) else { return Value::Error };
            return self.primitive(def, bound, span);
        }
        if let Some(arity) = builtins::function(name) {
            let values = self.eval_args(arg_list);
            if arg_list.iter().any(|a| a.name.is_some()) {
                return self.error(
                    Diagnostic::error("arguments", format!("built-in `{name}` takes positional arguments only")).at(span, "named argument"),
                );
            }
            let optional = if name == "fbm" { 2 } else { 0 };
            if values.len() > arity || values.len() + optional < arity {
                return self.error(
                    Diagnostic::error(
                        "arguments",
                        if optional > 0 {
                            format!("`{name}` takes {} to {arity} arguments, found {}", arity - optional, values.len())
                        } else {
                            format!("`{name}` takes {arity} argument{}, found {}", super::bind::plural(arity), values.len())
                        },
                    )
                    .at(span, "wrong number of arguments"),
                );
            }
            if values.iter().any(|v| matches!(v, Value::Error)) {
                return Value::Error;
            }
            let spans: Vec<Span> = arg_list.iter().map(|a| a.value.span).collect();
            let r = self.builtin_fn(name, &values, &spans, span);
            return self.check_finite(r, span);
        }
        unreachable!("`names` resolves a callee to a built-in only if it is one")
    }

    fn call_fn(&mut self, g: Global<'a>, args: &[ast::Arg], span: Span) -> Value {
        let ItemKind::Fn { name, params, body } = &g.item.kind else { unreachable!() };
        // The language has no conditions, so a call of a function already being called never
        // ends: said once, at the first call that closes the circle, before its body runs again.
        if let Some(at) = self.calling.iter().position(|n| *n == name.node.as_str()) {
            if !self.recursion_reported.insert(name.node.as_str()) {
                return Value::Error;
            }
            let through: Vec<String> = self.calling[at + 1..].iter().map(|n| format!("`{n}`")).collect();
            let how = if through.is_empty() { "calls itself".to_string() } else { format!("calls itself through {}", through.join(", ")) };
            return self.error(
                Diagnostic::error("recursion", format!("`{}` {how}; a function may not be recursive", name.node))
                    .at(span, "this call never ends")
                    .with(name.span, "this function")
                    .note("help: the language has no conditions to stop a recursion; repeat a shape with `for`, `.repeat` or `.repeat_polar` instead"),
            );
        }
        if self.call_depth >= limits::MAX_CALL_DEPTH {
            // The unused-item lint would name every function past the limit.
            self.quiet_cascades = true;
            return self.error(
                Diagnostic::error("limit", format!("calls nested deeper than {}", limits::MAX_CALL_DEPTH))
                    .at(span, "too deep")
                    .with(name.span, "this function"),
            );
        }
        let values = self.eval_args(args);
        let callee = Callee {
            what: name.node.clone(),
            formals: params.iter().map(|p| Formal { name: &p.name.node, required: p.default.is_none(), decl: Some(p.name.span) }).collect(),
            decl: Some(name.span),
            signature: None,
            positional: true,
            vector_first: false,
        };
        let Some(mut bound) = self.bind(&callee, args, values, span) else { return Value::Error };
        // Defaults are evaluated in the function's own scope: globals and the earlier parameters.
        let saved = std::mem::take(&mut self.locals);
        self.call_depth += 1;
        self.calling.push(name.node.as_str());
        for (i, p) in params.iter().enumerate() {
            let v = match bound[i].take() {
                Some((v, _)) => v,
                None => self.expr(p.default.as_ref().expect("the binder reported missing required arguments")),
            };
            self.locals.push(self.binding(&p.name), v);
        }
        let result = self.expr(body);
        self.calling.pop();
        self.call_depth -= 1;
        self.locals = saved;
        result
    }

    /// Bound arguments of a built-in with parameters (a primitive's, a warp's), converted to
    /// the parameters' types and flattened to scalars, with constants checked against each
    /// parameter's domain (an error) and run-time values taken into it (`max(x, 0)`), so that
    /// every formula is total on every backend; a parameter marked constant must be one. `what`
    /// names the callee in messages (`` `sphere` ``, `` `.twist` ``). Returns the scalars,
    /// their constant values and each parameter's span, or `None` after reporting.
    pub(super) fn lower_scalars(
        &mut self,
        what: &str,
        params: &[builtins::ParamSpec],
        bound: Vec<super::bind::Bound>,
    ) -> Option<(Vec<ExprId>, Vec<Option<f64>>, Vec<Span>)> {
        let mut args: Vec<ExprId> = vec![];
        let mut consts: Vec<Option<f64>> = vec![];
        let mut param_spans: Vec<Span> = vec![];
        let mut ok = true;
        for (p, arg) in params.iter().zip(bound) {
            let (v, s) = arg.expect("a built-in's scalar parameters are required or have defaults");
            param_spans.push(s);
            let scalars: Option<Vec<ExprId>> = match p.ty {
                ArgTy::Vec3 => self.to_vec3(&v, s).map(|x| x.to_vec()),
                ArgTy::Vec2 => self.to_vec2(&v, s).map(|x| x.to_vec()),
                ArgTy::Int => match self.const_num(&v, s, "an iteration count") {
                    Some(n) if n.fract() == 0.0 && (0.0..=limits::MAX_ITERATIONS as f64).contains(&n) => {
                        Some(vec![self.scene.exprs.constant(n)])
                    }
                    Some(n) => {
                        self.diags.push(
                            Diagnostic::error(
                                "range",
                                format!("iterations must be a whole number from 0 to {}, found {n}", limits::MAX_ITERATIONS),
                            )
                            .at(s, "out of range"),
                        );
                        None
                    }
                    None => None,
                },
                _ => self.to_num(&v, s).map(|x| vec![x]),
            };
            let Some(scalars) = scalars else {
                ok = false;
                continue;
            };
            if p.constant && scalars.iter().any(|&x| self.scene.exprs.as_const(x).is_none()) {
                self.runtime_error(s, &format!("{what}'s {}", p.name));
                ok = false;
                continue;
            }
            let mut reported = false;
            for x in scalars {
                let c = self.scene.exprs.as_const(x);
                let (bad, floor) = match p.domain {
                    Domain::Any => (false, None),
                    Domain::NonNegative => (c.is_some_and(|c| c < 0.0), Some(0.0)),
                    Domain::Positive => (c.is_some_and(|c| c <= 0.0), Some(MIN_POSITIVE)),
                };
                if bad && !reported {
                    reported = true;
                    ok = false;
                    let (must, label) =
                        if p.domain == Domain::Positive { ("be positive", "not positive") } else { ("not be negative", "negative") };
                    self.diags.push(
                        Diagnostic::error("range", format!("{what}'s {} must {must}, found {}", p.name, c.unwrap_or(0.0))).at(s, label),
                    );
                }
                let x = match (c, floor) {
                    (None, Some(f)) => {
                        let f = self.scene.exprs.constant(f);
                        self.scene.exprs.binary(Binary::Max, x, f)
                    }
                    _ => x,
                };
                consts.push(c);
                args.push(x);
            }
        }
        ok.then_some((args, consts, param_spans))
    }

    /// A primitive node from bound arguments ([`Elaborator::lower_scalars`]), checked by its
    /// definition.
    fn primitive(&mut self, def: &'static PrimDef, bound: Vec<super::bind::Bound>, span: Span) -> Value {
        let Some((args, consts, param_spans)) = self.lower_scalars(&format!("`{}`", def.name), def.params, bound) else {
            return Value::Error;
        };
        if let Err(problem) = (def.check)(&consts) {
            return self.error(Diagnostic::error("range", problem.message).at(param_spans[problem.param], "here"));
        }
        if self.scene.nodes.len() >= limits::MAX_NODES {
            return self.error(
                Diagnostic::error("limit", format!("the scene has more than {} shapes", limits::MAX_NODES)).at(span, "too many shapes"),
            );
        }
        let kind = PrimKind::by_name(def.name).expect("every definition is in the registry");
        let node = self.push_node(NodeKind::Prim(Prim { kind, args }), span);
        if def.profile { Value::Profile(node) } else { Value::Shape(node) }
    }
}
