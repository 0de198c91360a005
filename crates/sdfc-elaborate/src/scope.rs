//! The values of names, as `names` resolved them: globals (of every file), `let`s evaluated on
//! first use with cycle detection, the locals of blocks, loops and calls, and the constants.

use super::names::{Binding, Resolved};
use super::{Elaborator, GlobalKind, LetState, Value};
use sdfc_syntax::ast::{self, ItemKind};
use sdfc_syntax::{Diagnostic, Span};

impl<'a, 'd> Elaborator<'a, 'd> {
    pub(super) fn global_let(&mut self, name: &'a str, item: &'a ast::Item) -> Value {
        match self.lets.get(name) {
            Some(LetState::Done(v)) => return v.clone(),
            Some(LetState::InProgress) => {
                let span = item_name_span(item);
                return self.error(
                    Diagnostic::error("cycle", format!("`{name}` is defined in terms of itself"))
                        .at(span, "this definition depends on its own value"),
                );
            }
            None => {}
        }
        let ItemKind::Let { value, .. } = &item.kind else { unreachable!() };
        self.lets.insert(name, LetState::InProgress);
        // A global's body sees only globals, not the locals of whoever asked for it first.
        let saved = std::mem::take(&mut self.locals);
        let depth = std::mem::replace(&mut self.call_depth, 0);
        let v = self.expr(value);
        self.locals = saved;
        self.call_depth = depth;
        self.lets.insert(name, LetState::Done(v.clone()));
        v
    }

    /// The value of the name written at `span`, as `names` resolved it. A name that refers to
    /// nothing was reported there and is an error here.
    pub(super) fn lookup(&mut self, name: &str, span: Span) -> Value {
        let binding = match self.names.at(span) {
            None => return Value::Error,
            Some(Resolved::Constant) => {
                return match name {
                    "pi" => Value::Num(self.scene.exprs.constant(std::f64::consts::PI)),
                    "tau" => Value::Num(self.scene.exprs.constant(std::f64::consts::TAU)),
                    _ => {
                        self.scene.uses_time = true;
                        Value::Num(self.scene.exprs.time())
                    }
                };
            }
            Some(Resolved::Builtin) => return Value::Error,
            Some(Resolved::Implicit(i)) => Binding::Implicit(i),
            Some(Resolved::Def(d)) if self.names.defs[d].scope.is_some() => Binding::Def(d),
            Some(Resolved::Def(_)) => return self.global(name, span),
        };
        match self.locals.find(&binding) {
            Some(v) => v.clone(),
            // The evaluator binds every local whose scope it evaluates: `names` and it disagree.
            None => self.error(
                Diagnostic::error("internal", format!("internal compiler error: `{name}` was resolved to a name not bound here"))
                    .at(span, "this name")
                    .note("note: this is a bug in sdfc, not in your scene; please report it with the scene"),
            ),
        }
    }

    /// The value of the top-level name `name`, used at `span`.
    fn global(&mut self, name: &str, span: Span) -> Value {
        let Some(g) = self.globals.get(name).copied() else { return Value::Error };
        let gname: &'a str = item_name(g.item);
        self.used.insert(gname);
        match g.kind {
            GlobalKind::Let => self.global_let(gname, g.item),
            GlobalKind::Param => match self.params.get(name) {
                Some(&i) => Value::Num(self.scene.exprs.param(i)),
                None => Value::Error,
            },
            GlobalKind::Material => match self.materials_by_name.get(name) {
                Some(&m) => Value::Material(m),
                None => Value::Error,
            },
            GlobalKind::Fn => self.error(
                Diagnostic::error("type", format!("`{name}` is a function; call it with arguments"))
                    .at(span, format!("write `{name}(…)`"))
                    .with(item_name_span(g.item), "defined here"),
            ),
        }
    }

    /// The binding of the definition whose name is at `name`, for the evaluator to push.
    pub(super) fn binding(&self, name: &ast::Ident) -> Binding {
        // Every local definition was seen by `names`; the fallback cannot be looked up.
        Binding::Def(self.names.def_named_at(name.span).unwrap_or(usize::MAX))
    }
}

pub(super) fn item_name(item: &ast::Item) -> &str {
    match &item.kind {
        ItemKind::Let { name, .. } | ItemKind::Fn { name, .. } | ItemKind::Param { name, .. } | ItemKind::Material { name, .. } => {
            &name.node
        }
        _ => "",
    }
}

pub(super) fn item_name_span(item: &ast::Item) -> Span {
    match &item.kind {
        ItemKind::Let { name, .. } | ItemKind::Fn { name, .. } | ItemKind::Param { name, .. } | ItemKind::Material { name, .. } => {
            name.span
        }
        _ => item.span,
    }
}
