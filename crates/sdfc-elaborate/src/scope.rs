//! Names: globals (of every file), `let`s evaluated on first use with cycle detection, locals
//! of blocks, loops and calls, and the built-in constants.

use super::{Elaborator, GlobalKind, LetState, Value};
use sdfc_ir::builtins;
use sdfc_syntax::ast::{self, ItemKind};
use sdfc_syntax::diagnostic::did_you_mean;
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

    /// Whether `name` is an item whose definition did not parse: the syntax error is the one
    /// to fix, and its uses are not reported as unknown as well.
    pub(super) fn lost_to_syntax_error(&self, name: &str) -> bool {
        self.files.iter().any(|(_, f)| f.unparsed_names.iter().any(|n| n == name))
    }

    pub(super) fn lookup(&mut self, name: &str, span: Span) -> Value {
        if let Some((_, v)) = self.locals.iter().rev().find(|(n, _)| n == name) {
            return v.clone();
        }
        if let Some(g) = self.globals.get(name).copied() {
            let gname: &'a str = item_name(g.item);
            self.used.insert(gname);
            return match g.kind {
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
            };
        }
        match name {
            "pi" => return Value::Num(self.scene.exprs.constant(std::f64::consts::PI)),
            "tau" => return Value::Num(self.scene.exprs.constant(std::f64::consts::TAU)),
            "time" => {
                self.scene.uses_time = true;
                return Value::Num(self.scene.exprs.time());
            }
            _ => {}
        }
        if builtins::primitive(name).is_some() || builtins::block_shape(name).is_some() {
            // After a syntax error this is the parser's recovery (a call whose arguments did
            // not parse), not a second mistake.
            if self.quiet_cascades {
                return Value::Error;
            }
            return self.error(
                Diagnostic::error("syntax", format!("`{name}` is a shape; call it with its arguments"))
                    .at(span, format!("write `{name}(…)`")),
            );
        }
        if name == "p" {
            return self.error(
                Diagnostic::error(
                    "unknown-name",
                    "`p` is only defined inside `field { … }`, `.displace(…)`, `.color(…)` and `material` blocks",
                )
                .at(span, "not inside a field, displacement or material"),
            );
        }
        if self.lost_to_syntax_error(name) {
            return Value::Error;
        }
        let mut candidates: Vec<String> = self.locals.iter().map(|(n, _)| n.clone()).collect();
        candidates.extend(self.globals.keys().map(|s| s.to_string()));
        candidates.extend(builtins::CONSTANTS.iter().map(|s| s.to_string()));
        let mut d = Diagnostic::error("unknown-name", format!("unknown name `{name}`")).at(span, "not defined");
        if let Some(s) = did_you_mean(name, candidates.iter().map(String::as_str)) {
            d = d.note(format!("help: did you mean `{s}`?"));
        }
        self.error(d)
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
