//! Names, resolved once and lexically (contract §4), before anything is evaluated: every use of a
//! name to the definition it refers to, and every name that refers to nothing reported.
//!
//! Invariant: each name the program writes is resolved here exactly once, where it is written —
//! in a `fn` body whether or not the function is called, in a loop body whether or not the loop
//! runs — and a name that refers to nothing is reported here, once. The evaluator reads the
//! resolutions by span and never looks a name up itself, so the language server's index and the
//! compiler cannot disagree about what a name means.
//!
//! The scoping: the top-level names of every file of the program form one namespace (the first
//! definition of a name is the one; a second is an error); a function's parameters are seen by
//! its body and by the defaults of the parameters after them; a block's `let` by the items after
//! it and inside them; a loop variable by its body; `p` inside `field { … }` and `profile { … }` (a vec2 there), `.displace(…)`'s
//! expression, `.color(…)`, `material` and `volume` blocks, and `d` inside `sky`. Inner names
//! shadow outer ones. Only the main file's settings and scene are read; imported files
//! contribute names.

use sdfc_ir::builtins;
use sdfc_syntax::ast::{self, BlockItem, ExprKind, ItemKind};
use sdfc_syntax::diagnostic::did_you_mean;
use sdfc_syntax::{Diagnostic, FileId, Span};
use std::collections::HashMap;

/// A definition's index in [`Names::defs`].
pub type DefId = usize;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefKind {
    Let,
    Fn,
    Param,
    Material,
    /// A `let` inside a block.
    Local,
    LoopVar,
    FnParam,
}

impl DefKind {
    pub fn word(self) -> &'static str {
        match self {
            DefKind::Let => "let",
            DefKind::Fn => "fn",
            DefKind::Param => "param",
            DefKind::Material => "material",
            DefKind::Local => "let (local)",
            DefKind::LoopVar => "loop variable",
            DefKind::FnParam => "parameter",
        }
    }
}

/// A name the program defines.
#[derive(Clone, Debug)]
pub struct Def {
    pub name: String,
    pub kind: DefKind,
    /// The name where it is defined.
    pub span: Span,
    /// The whole definition (the item, or `let name = value` in a block).
    pub whole: Span,
    /// Where the name can be seen, for locals (top-level names: everywhere).
    pub scope: Option<Span>,
}

/// The names that the language binds without a definition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Implicit {
    /// `p`, the point.
    Point,
    /// `d`, the sky's direction.
    Direction,
}

impl Implicit {
    pub fn name(self) -> &'static str {
        match self {
            Implicit::Point => "p",
            Implicit::Direction => "d",
        }
    }
}

/// What one written name refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Resolved {
    Def(DefId),
    Implicit(Implicit),
    /// `pi`, `tau`, `time`.
    Constant,
    /// A callee that is a primitive, a block shape or a built-in function.
    Builtin,
}

/// Every definition of a program and every use of one.
#[derive(Default)]
pub struct Names {
    pub defs: Vec<Def>,
    /// Every use of a user name: its span and the definition it refers to.
    pub uses: Vec<(Span, DefId)>,
    resolved: HashMap<Span, Resolved>,
    /// Each definition by the span of its name.
    by_span: HashMap<Span, DefId>,
    /// The top-level names: each one's first definition, with its file's and item's index.
    globals: HashMap<String, (DefId, usize, usize)>,
}

impl Names {
    /// The definition whose name or one of whose uses is at `offset` in `file`.
    pub fn def_at(&self, file: FileId, offset: usize) -> Option<DefId> {
        let hit = |s: &Span| s.file == file && (s.start as usize) <= offset && offset <= s.end as usize;
        self.defs.iter().position(|d| hit(&d.span)).or_else(|| self.uses.iter().find(|(s, _)| hit(s)).map(|(_, d)| *d))
    }

    /// The definition's name and every use of it.
    pub fn occurrences(&self, def: DefId) -> Vec<Span> {
        let mut v = vec![self.defs[def].span];
        v.extend(self.uses.iter().filter(|(_, d)| *d == def).map(|(s, _)| *s));
        v
    }

    /// The user names visible at `offset` in `file`.
    pub fn visible(&self, file: FileId, offset: usize) -> impl Iterator<Item = &Def> {
        self.defs.iter().filter(move |d| match d.scope {
            None => true,
            Some(s) => s.file == file && (s.start as usize) <= offset && offset <= s.end as usize && d.span.end as usize <= offset,
        })
    }

    /// What the name written at `span` refers to; `None` for a name already reported.
    pub(crate) fn at(&self, span: Span) -> Option<Resolved> {
        self.resolved.get(&span).copied()
    }

    /// The definition whose name is at `span`.
    pub(crate) fn def_named_at(&self, span: Span) -> Option<DefId> {
        self.by_span.get(&span).copied()
    }

    /// The top-level definitions that are the ones (first of their name), as (file index, item index).
    pub(crate) fn global_items(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.globals.values().map(|&(_, f, i)| (f, i))
    }
}

/// Whether argument `index` (`arg`) of method `method` is written in terms of the point `p`:
/// `.color`'s arguments and `.displace`'s expression.
pub(crate) fn method_arg_sees_point(method: &str, index: usize, arg: &ast::Arg) -> bool {
    match method {
        "color" => true,
        "displace" => arg.name.as_ref().map_or(index == 0, |n| n.node == "expr"),
        _ => false,
    }
}

/// Resolves every name of a program. `files` holds the main file first. `quiet` (after a syntax
/// error) holds back the reports that are most likely the parser's recovery.
pub(crate) fn resolve(files: &[(FileId, ast::File)], quiet: bool, diags: &mut Vec<Diagnostic>) -> Names {
    let mut r = Resolver { names: Names::default(), scope: Default::default(), files, quiet, diags };
    r.globals();
    for (f, (_, file)) in files.iter().enumerate() {
        for item in &file.items {
            r.item(item, f == 0);
        }
    }
    r.names
}

/// A name bound in a scope: a definition, or one the language binds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Binding {
    Def(DefId),
    Implicit(Implicit),
}

struct Resolver<'a, 'd> {
    names: Names,
    /// The names in scope, innermost last.
    scope: crate::shadowing::Shadowing<&'a str, Binding>,
    files: &'a [(FileId, ast::File)],
    quiet: bool,
    diags: &'d mut Vec<Diagnostic>,
}

impl<'a> Resolver<'a, '_> {
    fn def(&mut self, name: &ast::Ident, kind: DefKind, whole: Span, scope: Option<Span>) -> DefId {
        self.names.defs.push(Def { name: name.node.clone(), kind, span: name.span, whole, scope });
        let id = self.names.defs.len() - 1;
        self.names.by_span.insert(name.span, id);
        id
    }

    fn globals(&mut self) {
        for (f, (_, file)) in self.files.iter().enumerate() {
            for (i, item) in file.items.iter().enumerate() {
                let (name, kind) = match &item.kind {
                    ItemKind::Let { name, .. } => (name, DefKind::Let),
                    ItemKind::Fn { name, .. } => (name, DefKind::Fn),
                    ItemKind::Param { name, .. } => (name, DefKind::Param),
                    ItemKind::Material { name, .. } => (name, DefKind::Material),
                    _ => continue,
                };
                let id = self.def(name, kind, item.span, None);
                if builtins::CONSTANTS.contains(&name.node.as_str()) || name.node == "p" {
                    self.diags.push(
                        Diagnostic::error("duplicate", format!("`{}` is a built-in name and cannot be redefined", name.node))
                            .at(name.span, "choose another name"),
                    );
                    continue;
                }
                if let Some(&(first, _, _)) = self.names.globals.get(&name.node) {
                    self.diags.push(
                        Diagnostic::error("duplicate", format!("`{}` is defined twice", name.node))
                            .at(name.span, "second definition")
                            .with(self.names.defs[first].span, "first definition")
                            .note("note: top-level names must be unique, imported ones included"),
                    );
                    continue;
                }
                if let ItemKind::Fn { params, .. } = &item.kind {
                    self.check_fn_params(params);
                }
                self.names.globals.insert(name.node.clone(), (id, f, i));
            }
        }
    }

    /// A `fn` whose parameters repeat a name cannot be called meaningfully: reported once, at
    /// the definition.
    fn check_fn_params(&mut self, params: &[ast::FnParam]) {
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for p in params {
            if let Some(first) = seen.insert(&p.name.node, p.name.span) {
                self.diags.push(
                    Diagnostic::error("duplicate", format!("parameter `{}` is declared twice", p.name.node))
                        .at(p.name.span, "second declaration")
                        .with(first, "first declaration"),
                );
            }
        }
    }

    fn item(&mut self, item: &'a ast::Item, main: bool) {
        match &item.kind {
            ItemKind::Import { .. } => {}
            ItemKind::Let { value, .. } => self.expr(value),
            ItemKind::Param { default, min, max, .. } => {
                for e in [default, min, max] {
                    self.expr(e);
                }
            }
            ItemKind::Fn { params, body, .. } => {
                for p in params {
                    if let Some(d) = &p.default {
                        self.expr(d);
                    }
                    let id = self.def(&p.name, DefKind::FnParam, item.span, Some(item.span));
                    self.scope.push(&p.name.node, Binding::Def(id));
                }
                self.expr(body);
                self.scope.clear();
            }
            ItemKind::Material { fields, .. } => self.fields(fields, Some(Implicit::Point)),
            _ if !main => {}
            ItemKind::Volume { fields } => self.fields(fields, Some(Implicit::Point)),
            ItemKind::Sky { fields } => self.fields(fields, Some(Implicit::Direction)),
            ItemKind::Camera { fields } | ItemKind::Light { fields } | ItemKind::Render { fields } => self.fields(fields, None),
            ItemKind::Scene { body } => self.block(body, None),
        }
    }

    fn fields(&mut self, fields: &'a [ast::Setting], implicit: Option<Implicit>) {
        self.with(implicit, |r| fields.iter().for_each(|f| r.expr(&f.value)));
    }

    fn with(&mut self, implicit: Option<Implicit>, f: impl FnOnce(&mut Self)) {
        let mark = self.scope.len();
        if let Some(i) = implicit {
            self.scope.push(i.name(), Binding::Implicit(i));
        }
        f(self);
        self.scope.truncate(mark);
    }

    fn block(&mut self, block: &'a ast::Block, implicit: Option<Implicit>) {
        self.with(implicit, |r| r.block_items(&block.items, block.span));
    }

    fn block_items(&mut self, items: &'a [BlockItem], block: Span) {
        let mark = self.scope.len();
        for item in items {
            match item {
                BlockItem::Let { name, value } => {
                    self.expr(value);
                    let id = self.def(name, DefKind::Local, name.span.to(value.span), Some(block));
                    self.scope.push(&name.node, Binding::Def(id));
                }
                BlockItem::For { var, start, end, body, span } => {
                    self.expr(start);
                    self.expr(end);
                    let id = self.def(var, DefKind::LoopVar, *span, Some(body.span));
                    self.scope.push(&var.node, Binding::Def(id));
                    self.block_items(&body.items, body.span);
                    self.scope.pop();
                }
                BlockItem::Expr(e) => self.expr(e),
            }
        }
        self.scope.truncate(mark);
    }

    fn expr(&mut self, e: &'a ast::Expr) {
        match &e.kind {
            ExprKind::Name(n) => self.name(n, e.span),
            ExprKind::Call { callee, args, block } => {
                self.callee(callee);
                for a in args.iter().flatten() {
                    self.expr(&a.value);
                }
                if let Some(b) = block {
                    let point = matches!(callee.node.as_str(), "field" | "profile").then_some(Implicit::Point);
                    self.block(b, point);
                }
            }
            ExprKind::Method { receiver, name, args } => {
                self.expr(receiver);
                for (i, a) in args.iter().enumerate() {
                    let point = method_arg_sees_point(&name.node, i, a).then_some(Implicit::Point);
                    self.with(point, |r| r.expr(&a.value));
                }
            }
            ExprKind::Member { receiver, .. } => self.expr(receiver),
            ExprKind::Neg(x) => self.expr(x),
            ExprKind::Binary(_, a, b) => {
                self.expr(a);
                self.expr(b);
            }
            ExprKind::Vector(items) => items.iter().for_each(|x| self.expr(x)),
            ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Color(_) | ExprKind::Str(_) | ExprKind::Error => {}
        }
    }

    fn in_scope(&self, name: &str) -> Option<Resolved> {
        let local = self.scope.find(&name).map(|b| match b {
            Binding::Def(d) => Resolved::Def(*d),
            Binding::Implicit(i) => Resolved::Implicit(*i),
        });
        local.or_else(|| self.names.globals.get(name).map(|&(d, _, _)| Resolved::Def(d)))
    }

    fn record(&mut self, span: Span, r: Resolved) {
        self.names.resolved.insert(span, r);
        if let Resolved::Def(d) = r {
            self.names.uses.push((span, d));
        }
    }

    /// Whether `name` is an item whose definition did not parse: the syntax error is the one
    /// to fix, and its uses are not reported as unknown as well.
    fn lost_to_syntax_error(&self, name: &str) -> bool {
        self.files.iter().any(|(_, f)| f.unparsed_names.iter().any(|n| n == name))
    }

    fn name(&mut self, name: &str, span: Span) {
        if let Some(r) = self.in_scope(name) {
            return self.record(span, r);
        }
        if builtins::CONSTANTS.contains(&name) {
            return self.record(span, Resolved::Constant);
        }
        if builtins::primitive(name).is_some() || builtins::block_shape(name).is_some() {
            // After a syntax error this is the parser's recovery (a call whose arguments did
            // not parse), not a second mistake.
            if !self.quiet {
                let d = if builtins::block_shape(name).is_some() {
                    Diagnostic::error("syntax", format!("`{name}` takes a block")).at(span, format!("write `{name} {{ … }}`"))
                } else {
                    Diagnostic::error("syntax", format!("`{name}` is a shape; call it with its arguments"))
                        .at(span, format!("write `{name}(…)`"))
                };
                self.diags.push(d);
            }
            return;
        }
        if name == "p" {
            self.diags.push(
                Diagnostic::error(
                    "unknown-name",
                    "`p` is only defined inside `field { … }`, `profile { … }`, `.displace(…)`, `.color(…)`, `material` and `volume` blocks",
                )
                .at(span, "not inside a field, displacement or material"),
            );
            return;
        }
        if self.lost_to_syntax_error(name) {
            return;
        }
        let mut candidates: Vec<&str> = self.scope.keys().copied().collect();
        candidates.extend(self.names.globals.keys().map(String::as_str));
        candidates.extend(builtins::CONSTANTS.iter().copied());
        let mut d = Diagnostic::error("unknown-name", format!("unknown name `{name}`")).at(span, "not defined");
        if let Some(s) = did_you_mean(name, candidates) {
            d = d.note(format!("help: did you mean `{s}`?"));
        }
        self.diags.push(d);
    }

    fn callee(&mut self, callee: &ast::Ident) {
        let (name, span) = (callee.node.as_str(), callee.span);
        if let Some(r) = self.in_scope(name) {
            let global = matches!(r, Resolved::Def(d) if self.names.defs[d].scope.is_none());
            if !global {
                self.diags.push(Diagnostic::error("type", format!("`{name}` is a value, not a function")).at(span, "not callable"));
            }
            return self.record(span, r);
        }
        if builtins::block_shape(name).is_some()
            || builtins::SHAPES_NOT_IN_THE_REGISTRY.iter().any(|&(shape, _)| shape == name)
            || builtins::primitive(name).is_some()
            || builtins::function(name).is_some()
        {
            return self.record(span, Resolved::Builtin);
        }
        if self.lost_to_syntax_error(name) {
            return;
        }
        let mut candidates: Vec<&str> = self.names.globals.keys().map(String::as_str).collect();
        candidates.extend(builtins::primitive_names().map(|n| -> &str { n }));
        candidates.extend(builtins::BLOCK_SHAPES.iter().map(|s| s.name));
        candidates.extend(builtins::FUNCTIONS.iter().map(|f| f.name));
        let mut d = Diagnostic::error("unknown-name", format!("unknown function or shape `{name}`")).at(span, "not defined");
        if let Some(s) = did_you_mean(name, candidates) {
            d = d.note(format!("help: did you mean `{s}`?"));
        }
        self.diags.push(d);
    }
}
