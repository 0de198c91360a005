//! Imports: each file a program imports is read once through the [`SourceLoader`], parsed,
//! and added to the program's files; cycles, missing files and depth are reported with the
//! import chain.

use super::{SourceLoader, limits};
use sdfc_syntax::ast::{self, ItemKind};
use sdfc_syntax::{Diagnostic, FileId, Span};
use std::collections::HashMap;

pub(super) fn load_imports(
    at: usize,
    files: &mut Vec<(FileId, ast::File)>,
    index: &mut HashMap<FileId, usize>,
    chain: &mut Vec<FileId>,
    chain_spans: &mut Vec<Span>,
    loader: &mut dyn SourceLoader,
    diags: &mut Vec<Diagnostic>,
) {
    let from = files[at].0;
    let imports: Vec<_> = files[at]
        .1
        .items
        .iter()
        .filter_map(|i| match &i.kind {
            ItemKind::Import { path } => Some(path.clone()),
            _ => None,
        })
        .collect();
    for path in imports {
        let with_chain = |mut d: Diagnostic, spans: &[Span]| {
            for s in spans.iter().rev() {
                d = d.with(*s, "imported from here");
            }
            d
        };
        if chain.len() > limits::MAX_IMPORT_DEPTH {
            diags.push(with_chain(
                Diagnostic::error("limit", format!("imports nested deeper than {}", limits::MAX_IMPORT_DEPTH))
                    .at(path.span, "this import is too deep"),
                chain_spans,
            ));
            return;
        }
        match loader.load(from, &path.node) {
            Err(msg) => diags.push(with_chain(
                Diagnostic::error("import", format!("cannot import \"{}\": {msg}", path.node))
                    .at(path.span, "this file cannot be read")
                    .note("note: import paths are relative to the importing file"),
                chain_spans,
            )),
            Ok((id, text)) => {
                if chain.contains(&id) {
                    diags.push(with_chain(
                        Diagnostic::error("import-cycle", format!("import cycle: \"{}\" is already being imported", path.node))
                            .at(path.span, "this import closes the cycle")
                            .note("note: a file cannot import itself, directly or through other files"),
                        chain_spans,
                    ));
                    continue;
                }
                if index.contains_key(&id) {
                    continue;
                }
                let (ast, d) = sdfc_syntax::parse(id, &text);
                diags.extend(d);
                files.push((id, ast));
                let new_at = files.len() - 1;
                index.insert(id, new_at);
                chain.push(id);
                chain_spans.push(path.span);
                load_imports(new_at, files, index, chain, chain_spans, loader, diags);
                chain.pop();
                chain_spans.pop();
            }
        }
    }
}
