//! One program seen from the editor: the main document and the files it imports, their
//! diagnostics from the compiler's own checker (`sdfc_elaborate::elaborate`, the same as `sdfc check`),
//! the folded values of its `let`s, and every user name's definition and uses.
//!
//! Invariant: the names are the elaborator's own resolution (`sdfc_elaborate::Names`): the
//! server has no scoping of its own, so go-to-definition, references and rename mean what the
//! compiler means.

use crate::documents::{Documents, Loader};
pub use sdfc_elaborate::{DefKind, Names};
use sdfc_syntax::ast::{self, ItemKind};
use sdfc_syntax::{Diagnostic, FileId};
use std::collections::HashMap;
use std::path::Path;

pub struct Analysis {
    pub main: FileId,
    /// Every file of the program, the main one first: id, text, AST.
    pub files: Vec<(FileId, String, ast::File)>,
    pub diagnostics: Vec<Diagnostic>,
    pub values: Vec<(sdfc_syntax::Span, String)>,
    pub names: Names,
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
    // The elaborator's own syntax trees: nothing is parsed twice.
    let mut files = vec![];
    for (id, ast) in el.parsed {
        let t = if id == main { Some(&text) } else { loader.texts.get(&id) };
        if let Some(t) = t {
            files.push((id, t.clone(), ast));
        }
    }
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
    Analysis { main, files, diagnostics, values: el.values, names: el.names }
}
