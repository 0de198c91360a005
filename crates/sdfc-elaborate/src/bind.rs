//! The one argument binder: positional arguments first, then named ones, against a list of
//! formal parameters, for primitives, methods, block shapes and user `fn`s alike, so that every
//! callee reports the same mistakes the same way.

use super::{Elaborator, Value};
use sdfc_ir::builtins::{self, ParamSpec};
use sdfc_syntax::ast;
use sdfc_syntax::diagnostic::did_you_mean;
use sdfc_syntax::{Diagnostic, Span};

/// A formal parameter as the binder sees it.
pub(super) struct Formal<'n> {
    pub name: &'n str,
    pub required: bool,
    /// Where a user `fn` declares it.
    pub decl: Option<Span>,
}

/// What is being called, for binding and for messages.
pub(super) struct Callee<'n> {
    /// How messages name it: `sphere`, `.translate`, `post`.
    pub what: String,
    pub formals: Vec<Formal<'n>>,
    /// Where a user `fn` is declared.
    pub decl: Option<Span>,
    /// The signature a built-in's notes show.
    pub signature: Option<String>,
    /// Block shapes with a choice of blends take named arguments only.
    pub positional: bool,
    /// Whether the first parameter is a vector (so that `(1, 2, 3)` was likely meant as one).
    pub vector_first: bool,
}

impl<'n> Callee<'n> {
    /// A built-in with these parameters.
    pub fn builtin(what: impl Into<String>, params: &'n [ParamSpec]) -> Callee<'n> {
        Callee {
            what: what.into(),
            formals: params
                .iter()
                .map(|p| Formal { name: p.name, required: p.default == builtins::Default::Required, decl: None })
                .collect(),
            decl: None,
            signature: Some(builtins::signature_text(params)),
            positional: true,
            vector_first: params.first().is_some_and(|p| matches!(p.ty, builtins::ArgTy::Vec3 | builtins::ArgTy::NumOrVec3)),
        }
    }

    fn explain(&self, d: Diagnostic) -> Diagnostic {
        match (&self.signature, self.decl) {
            (Some(sig), _) => d.note(format!("note: `{}({sig})`", self.what)),
            (None, Some(decl)) => d.with(decl, "declared here"),
            (None, None) => d,
        }
    }
}

/// One bound argument: its value and where it was written.
pub(super) type Bound = Option<(Value, Span)>;

impl<'a, 'd> Elaborator<'a, 'd> {
    /// Binds call arguments to `callee`'s formals. Returns one entry per formal (`None` where an
    /// optional one was not given), or `None` after reporting every mistake. A missing argument
    /// is reported only when the arguments given were otherwise right: after an unknown or
    /// misplaced one, it is most likely the same mistake.
    pub(super) fn bind(&mut self, callee: &Callee, args: &[ast::Arg], values: Vec<Value>, call_span: Span) -> Option<Vec<Bound>> {
        let formals = &callee.formals;
        let what = &callee.what;
        let mut out: Vec<Bound> = vec![None; formals.len()];
        let mut ok = true;
        let mut positional = 0;
        let mut seen_named = false;
        // Too many positional arguments are one mistake, reported once over all the extra ones.
        let positional_args: Vec<&ast::Arg> = args.iter().filter(|a| a.name.is_none()).collect();
        if callee.positional && positional_args.len() > formals.len() {
            let extra = &positional_args[formals.len()..];
            let span = extra[0].value.span.to(extra[extra.len() - 1].value.span);
            let n = formals.len();
            let at_most = if formals.iter().any(|f| !f.required) { "at most " } else { "" };
            let label = if extra.len() == 1 { "extra argument" } else { "extra arguments" };
            let mut d = Diagnostic::error(
                "arguments",
                format!("`{what}` takes {at_most}{n} argument{}, found {}", plural(n), positional_args.len()),
            )
            .at(span, label);
            // `.translate(1, 2, 3)`: numbers meant as one vector.
            let all_numbers = args.iter().zip(&values).filter(|(a, _)| a.name.is_none()).all(|(_, v)| matches!(v, Value::Num(_)));
            if callee.vector_first && all_numbers && positional_args.len() == 3 {
                d = d.note(format!("help: a vector is written in brackets: `{what}([{}])`", vec!["…"; positional_args.len()].join(", ")));
            }
            self.diags.push(callee.explain(d));
            ok = false;
        }
        for (arg, v) in args.iter().zip(values) {
            let index = match &arg.name {
                None if !callee.positional => {
                    let first = formals.first().map_or("name", |f| f.name);
                    self.diags.push(
                        Diagnostic::error("arguments", format!("`{what}` takes named arguments only"))
                            .at(arg.value.span, "positional argument")
                            .note(format!("help: name it, as in `{what}({first}: …)`")),
                    );
                    ok = false;
                    continue;
                }
                None if seen_named => {
                    self.diags.push(
                        Diagnostic::error("arguments", "positional arguments must come before named ones")
                            .at(arg.value.span, "positional after named"),
                    );
                    ok = false;
                    continue;
                }
                // Reported above, once for all of them.
                None if positional >= formals.len() => continue,
                None => {
                    positional += 1;
                    positional - 1
                }
                Some(name) => {
                    seen_named = true;
                    match formals.iter().position(|f| f.name == name.node) {
                        Some(i) => i,
                        None => {
                            let mut d = Diagnostic::error("arguments", format!("`{what}` has no argument `{}`", name.node))
                                .at(name.span, "unknown argument");
                            if let Some(s) = did_you_mean(&name.node, formals.iter().map(|f| f.name)) {
                                d = d.note(format!("help: did you mean `{s}`?"));
                            }
                            self.diags.push(callee.explain(d));
                            ok = false;
                            continue;
                        }
                    }
                }
            };
            if out[index].is_some() {
                let at = arg.name.as_ref().map_or(arg.value.span, |n| n.span);
                self.diags.push(
                    Diagnostic::error("arguments", format!("argument `{}` is given twice", formals[index].name)).at(at, "given again here"),
                );
                ok = false;
                continue;
            }
            out[index] = Some((v, arg.value.span));
        }
        if !ok {
            return None;
        }
        for (i, f) in formals.iter().enumerate() {
            if f.required && out[i].is_none() {
                let mut d = Diagnostic::error("arguments", format!("`{what}` is missing its argument `{}`", f.name))
                    .at(call_span, format!("`{}` not given", f.name));
                d = match (f.decl, &callee.signature) {
                    (Some(decl), _) => d.with(decl, "declared here without a default"),
                    (None, Some(sig)) => d.note(format!("note: `{what}({sig})`")),
                    (None, None) => d,
                };
                self.diags.push(d);
                ok = false;
            }
        }
        ok.then_some(out)
    }

    /// [`Elaborator::bind`] for a built-in, with its defaults filled in.
    /// Blocks with a choice of blends take no positional arguments (`positional` false).
    pub(super) fn bind_builtin(
        &mut self,
        what: &str,
        params: &[ParamSpec],
        positional: bool,
        args: &[ast::Arg],
        values: Vec<Value>,
        call_span: Span,
    ) -> Option<Vec<Bound>> {
        let callee = Callee { positional, ..Callee::builtin(what, params) };
        let mut out = self.bind(&callee, args, values, call_span)?;
        for (slot, p) in out.iter_mut().zip(params) {
            if slot.is_none() {
                let ex = &mut self.scene.exprs;
                *slot = match p.default {
                    builtins::Default::Num(x) => Some((Value::Num(ex.constant(x)), call_span)),
                    builtins::Default::Vec3(v) => Some((Value::Vec(v.iter().map(|&x| ex.constant(x)).collect()), call_span)),
                    builtins::Default::Required | builtins::Default::None => None,
                };
            }
        }
        Some(out)
    }

    pub(super) fn eval_args(&mut self, args: &[ast::Arg]) -> Vec<Value> {
        args.iter().map(|a| self.expr(&a.value)).collect()
    }
}

pub(super) fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}
