//! One program seen from the editor: the main document and the files it imports, their
//! diagnostics from the compiler's own checker (`sdfc_elaborate::elaborate`, the same as `sdfc check`),
//! the folded values of its `let`s, and an index of every user name's definition and uses.
//!
//! Invariant: the index follows the elaborator's scoping (contract §4): top-level names of every
//! file of the program form one namespace; a block's `let` is seen by the items after it and
//! inside them; a loop variable by its body; a function's parameters by its body and defaults.

use crate::documents::{Documents, Loader};
use sdfc_syntax::ast::{self, BlockItem, ExprKind, ItemKind};
use sdfc_syntax::{Diagnostic, FileId, Span};
use std::collections::HashMap;
use std::path::Path;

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

#[derive(Clone, Debug)]
pub struct Def {
    pub name: String,
    pub kind: DefKind,
    /// The name where it is defined.
    pub span: Span,
    /// The whole definition (the item, or `let name = value` in a block).
    pub whole: Span,
    /// Where the name can be seen, for locals (globals: everywhere).
    pub scope: Option<Span>,
}

#[derive(Default)]
pub struct Index {
    pub defs: Vec<Def>,
    /// Every use of a user name: its span and the definition it refers to.
    pub uses: Vec<(Span, usize)>,
}

impl Index {
    /// The definition whose name or one of whose uses is at `offset` in `file`.
    pub fn def_at(&self, file: FileId, offset: usize) -> Option<usize> {
        let hit = |s: &Span| s.file == file && (s.start as usize) <= offset && offset <= s.end as usize;
        self.defs.iter().position(|d| hit(&d.span)).or_else(|| self.uses.iter().find(|(s, _)| hit(s)).map(|(_, d)| *d))
    }

    /// The definition's name and every use of it.
    pub fn occurrences(&self, def: usize) -> Vec<Span> {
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
}

pub struct Analysis {
    pub main: FileId,
    /// Every file of the program, the main one first: id, text, AST.
    pub files: Vec<(FileId, String, ast::File)>,
    pub diagnostics: Vec<Diagnostic>,
    pub values: Vec<(Span, String)>,
    pub index: Index,
}

impl Analysis {
    pub fn text(&self, file: FileId) -> Option<&str> {
        self.files.iter().find(|(f, _, _)| *f == file).map(|(_, t, _)| t.as_str())
    }
}

/// Analyses the program whose main file is `path` (an open document or a file on disk).
pub fn analyze(docs: &mut Documents, path: &Path) -> Analysis {
    let main = docs.id(path);
    let text = docs.text(path).unwrap_or_default();
    let mut loader = Loader { docs, texts: HashMap::new() };
    let el = sdfc_elaborate::elaborate(main, &text, &mut loader);
    let mut files = vec![(main, text.clone(), sdfc_syntax::parse(main, &text).0)];
    for id in el.files.iter().skip(1) {
        if let Some(t) = loader.texts.get(id) {
            files.push((*id, t.clone(), sdfc_syntax::parse(*id, t).0));
        }
    }
    let index = build_index(&files);
    let mut diagnostics = el.diagnostics;
    // A library (names, no scene) is complete as it is: it is not missing a scene, and its names
    // are used by the files that import it.
    let main_ast = &files[0].2;
    let is_library = !main_ast.items.iter().any(|i| matches!(i.kind, ItemKind::Scene { .. }))
        && main_ast
            .items
            .iter()
            .any(|i| matches!(i.kind, ItemKind::Let { .. } | ItemKind::Fn { .. } | ItemKind::Material { .. } | ItemKind::Param { .. }));
    if is_library {
        diagnostics.retain(|d| d.code != "no-scene" && d.code != "unused");
    }
    Analysis { main, files, diagnostics, values: el.values, index }
}

fn build_index(files: &[(FileId, String, ast::File)]) -> Index {
    let mut ix = Indexer { index: Index::default(), globals: HashMap::new(), locals: vec![] };
    for (_, _, file) in files {
        for item in &file.items {
            let (name, kind) = match &item.kind {
                ItemKind::Let { name, .. } => (name, DefKind::Let),
                ItemKind::Fn { name, .. } => (name, DefKind::Fn),
                ItemKind::Param { name, .. } => (name, DefKind::Param),
                ItemKind::Material { name, .. } => (name, DefKind::Material),
                _ => continue,
            };
            let id = ix.def(name, kind, item.span, None);
            ix.globals.entry(name.node.clone()).or_insert(id);
        }
    }
    for (_, _, file) in files {
        for item in &file.items {
            ix.item(item);
        }
    }
    ix.index
}

struct Indexer {
    index: Index,
    globals: HashMap<String, usize>,
    /// Names in scope, innermost last.
    locals: Vec<(String, usize)>,
}

impl Indexer {
    fn def(&mut self, name: &ast::Ident, kind: DefKind, whole: Span, scope: Option<Span>) -> usize {
        self.index.defs.push(Def { name: name.node.clone(), kind, span: name.span, whole, scope });
        self.index.defs.len() - 1
    }

    fn resolve(&self, name: &str) -> Option<usize> {
        self.locals.iter().rev().find(|(n, _)| n == name).map(|(_, d)| *d).or_else(|| self.globals.get(name).copied())
    }

    fn item(&mut self, item: &ast::Item) {
        match &item.kind {
            ItemKind::Import { .. } => {}
            ItemKind::Let { value, .. } => self.expr(value),
            ItemKind::Param { default, min, max, .. } => {
                for e in [default, min, max] {
                    self.expr(e);
                }
            }
            ItemKind::Fn { params, body, .. } => {
                let mark = self.locals.len();
                for p in params {
                    if let Some(d) = &p.default {
                        self.expr(d);
                    }
                    let id = self.def(&p.name, DefKind::FnParam, item.span, Some(item.span));
                    self.locals.push((p.name.node.clone(), id));
                }
                self.expr(body);
                self.locals.truncate(mark);
            }
            ItemKind::Material { fields, .. }
            | ItemKind::Camera { fields }
            | ItemKind::Light { fields }
            | ItemKind::Render { fields }
            | ItemKind::Sky { fields }
            | ItemKind::Volume { fields } => {
                for f in fields {
                    self.expr(&f.value);
                }
            }
            ItemKind::Scene { body } => self.block(body),
        }
    }

    fn block(&mut self, block: &ast::Block) {
        let mark = self.locals.len();
        for item in &block.items {
            match item {
                BlockItem::Let { name, value } => {
                    self.expr(value);
                    let id = self.def(name, DefKind::Local, name.span.to(value.span), Some(block.span));
                    self.locals.push((name.node.clone(), id));
                }
                BlockItem::For { var, start, end, body, span } => {
                    self.expr(start);
                    self.expr(end);
                    let id = self.def(var, DefKind::LoopVar, *span, Some(body.span));
                    self.locals.push((var.node.clone(), id));
                    self.block(body);
                    self.locals.pop();
                }
                BlockItem::Expr(e) => self.expr(e),
            }
        }
        self.locals.truncate(mark);
    }

    fn expr(&mut self, e: &ast::Expr) {
        match &e.kind {
            ExprKind::Name(n) => {
                if let Some(d) = self.resolve(n) {
                    self.index.uses.push((e.span, d));
                }
            }
            ExprKind::Call { callee, args, block } => {
                if let Some(d) = self.resolve(&callee.node) {
                    self.index.uses.push((callee.span, d));
                }
                for a in args.iter().flatten() {
                    self.expr(&a.value);
                }
                if let Some(b) = block {
                    self.block(b);
                }
            }
            ExprKind::Method { receiver, args, .. } => {
                self.expr(receiver);
                for a in args {
                    self.expr(&a.value);
                }
            }
            ExprKind::Member { receiver, .. } => self.expr(receiver),
            ExprKind::Neg(x) => self.expr(x),
            ExprKind::Binary(_, a, b) => {
                self.expr(a);
                self.expr(b);
            }
            ExprKind::Vector(items) => items.iter().for_each(|x| self.expr(x)),
            ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Color(_) | ExprKind::Error => {}
        }
    }
}
