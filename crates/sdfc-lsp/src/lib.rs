//! `sdfc-lsp`: the language server of the `.sdf` language, `sdfc lsp` (an edge crate: it talks
//! over stdio and reads imported files from disk).
//!
//! Built on `lsp-server` (rust-analyzer's synchronous protocol layer) and `lsp-types`: the pure
//! crates are synchronous, so there is no async runtime. Every request re-analyses the program
//! from the current texts ([`analysis`]): the whole check of an example takes a few milliseconds,
//! so nothing is cached and nothing can go stale.
//!
//! - [`documents`]: open documents, file ids, URIs, the loader, position encodings.
//! - [`analysis`]: diagnostics, folded values, the index of names.
//! - [`features`]: the answers, from the compiler's tables.
//!
//! The server never exits on a bad document or request: a handler that fails (or panics) answers
//! with an error and the loop goes on. `shutdown` then `exit` ends it with status 0; `exit`
//! without `shutdown` with status 1, as the protocol says.

pub mod analysis;
pub mod documents;
pub mod features;
pub mod transport;

use documents::{Documents, Encoding, LineIndex, path_to_uri, uri_to_path};
use lsp_server::{Connection, ErrorCode, Message, Notification, Request, Response};
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use lsp_types::*;
use sdfc_syntax::{FileId, Severity, Span};
use std::collections::HashMap;
use std::panic::AssertUnwindSafe;
use std::path::PathBuf;

/// How the server ended.
#[derive(Debug, PartialEq, Eq)]
pub enum Exit {
    /// `exit` after `shutdown`: status 0.
    Clean,
    /// `exit` without `shutdown`, or the client went away: status 1.
    Abrupt,
}

/// Runs the server over stdio until `exit`.
pub fn run_stdio() -> Exit {
    let (connection, threads) = transport::stdio();
    let exit = run(&connection);
    drop(connection);
    // The reader may be blocked on stdin after `exit`; the writer has flushed everything once
    // the connection is gone.
    let mut threads = threads.into_iter();
    let _reader = threads.next();
    for t in threads {
        let _ = t.join();
    }
    exit
}

/// Runs the server on `connection` (stdio, or the in-memory one of the tests).
pub fn run(connection: &Connection) -> Exit {
    let Ok((id, params)) = connection.initialize_start() else { return Exit::Abrupt };
    let params: InitializeParams = serde_json::from_value(params).unwrap_or_default();
    let utf8 = params
        .capabilities
        .general
        .as_ref()
        .and_then(|g| g.position_encodings.as_ref())
        .is_some_and(|e| e.contains(&PositionEncodingKind::UTF8));
    let encoding = if utf8 { Encoding::Utf8 } else { Encoding::Utf16 };
    let capabilities = ServerCapabilities {
        position_encoding: Some(if utf8 { PositionEncodingKind::UTF8 } else { PositionEncodingKind::UTF16 }),
        text_document_sync: Some(TextDocumentSyncCapability::Kind(TextDocumentSyncKind::FULL)),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        definition_provider: Some(OneOf::Left(true)),
        references_provider: Some(OneOf::Left(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec![".".into(), "(".into(), ",".into(), "{".into()]),
            ..Default::default()
        }),
        signature_help_provider: Some(SignatureHelpOptions {
            trigger_characters: Some(vec!["(".into(), ",".into()]),
            ..Default::default()
        }),
        document_symbol_provider: Some(OneOf::Left(true)),
        document_formatting_provider: Some(OneOf::Left(true)),
        rename_provider: Some(OneOf::Left(true)),
        ..Default::default()
    };
    let result = serde_json::json!({
        "capabilities": capabilities,
        "serverInfo": { "name": "sdfc", "version": env!("CARGO_PKG_VERSION") },
    });
    // `initialized` is then an ordinary notification (ignored): a client that skips it is
    // served all the same.
    if connection.sender.send(Response::new_ok(id, result).into()).is_err() {
        return Exit::Abrupt;
    }
    let mut server = Server { docs: Documents::default(), encoding, published: HashMap::new(), shut_down: false };
    for msg in &connection.receiver {
        match msg {
            Message::Request(req) => {
                let id = req.id.clone();
                let response = if server.shut_down {
                    Response::new_err(id, ErrorCode::InvalidRequest as i32, "the server is shutting down".into())
                } else if req.method == request::Shutdown::METHOD {
                    server.shut_down = true;
                    Response::new_ok(id, ())
                } else {
                    match std::panic::catch_unwind(AssertUnwindSafe(|| server.request(&req))) {
                        Ok(Ok(value)) => Response { id, result: Some(value), error: None },
                        Ok(Err((code, message))) => Response::new_err(id, code as i32, message),
                        Err(_) => Response::new_err(id, ErrorCode::InternalError as i32, format!("sdfc lsp failed on {}", req.method)),
                    }
                };
                if connection.sender.send(response.into()).is_err() {
                    return Exit::Abrupt;
                }
            }
            Message::Notification(n) => {
                if n.method == notification::Exit::METHOD {
                    return if server.shut_down { Exit::Clean } else { Exit::Abrupt };
                }
                let out = std::panic::catch_unwind(AssertUnwindSafe(|| server.notification(&n))).unwrap_or_default();
                for n in out {
                    if connection.sender.send(n.into()).is_err() {
                        return Exit::Abrupt;
                    }
                }
            }
            Message::Response(_) => {}
        }
    }
    Exit::Abrupt
}

type Failed = (ErrorCode, String);

/// The name [`Server::at_with_marker`] types at the cursor.
const COMPLETION_MARKER: &str = "sdfc_completion_marker";

struct Server {
    docs: Documents,
    encoding: Encoding,
    /// The files each open document last published diagnostics for, to clear them.
    published: HashMap<PathBuf, Vec<PathBuf>>,
    shut_down: bool,
}

fn params<P: serde::de::DeserializeOwned>(req: &Request) -> Result<P, Failed> {
    serde_json::from_value(req.params.clone()).map_err(|e| (ErrorCode::InvalidParams, format!("bad parameters for {}: {e}", req.method)))
}

fn json<T: serde::Serialize>(v: T) -> Result<serde_json::Value, Failed> {
    Ok(serde_json::to_value(v).expect("protocol types serialize"))
}

impl Server {
    fn path(&self, uri: &Uri) -> Result<PathBuf, Failed> {
        uri_to_path(uri).ok_or_else(|| (ErrorCode::InvalidParams, format!("not a file URI: {}", uri.as_str())))
    }

    /// The analysis of the program of `uri`, and the byte offset of `pos` in it.
    fn at(&mut self, uri: &Uri, pos: Position) -> Result<(analysis::Analysis, FileId, usize), Failed> {
        let path = self.path(uri)?;
        let a = analysis::analyze(&mut self.docs, &path);
        let file = a.main;
        let offset = LineIndex::new(a.text(file).unwrap_or(""), self.encoding).offset(pos);
        Ok((a, file, offset))
    }

    /// [`Server::at`] on the text with a name typed at the cursor, as rust-analyzer does for
    /// completion: the half-written `sphere(1).` then parses, and the names in scope are known.
    fn at_with_marker(&mut self, uri: &Uri, pos: Position) -> Result<(analysis::Analysis, FileId, usize), Failed> {
        let path = self.path(uri)?;
        let saved = self.docs.open.get(&path).cloned();
        let text = match &saved {
            Some(t) => t.clone(),
            None => self.docs.text(&path).unwrap_or_default(),
        };
        let offset = LineIndex::new(&text, self.encoding).offset(pos);
        let mut marked = text.clone();
        marked.insert_str(offset, COMPLETION_MARKER);
        self.docs.open.insert(path.clone(), marked);
        let a = analysis::analyze(&mut self.docs, &path);
        match saved {
            Some(t) => self.docs.open.insert(path, t),
            None => self.docs.open.remove(&path),
        };
        let file = a.main;
        Ok((a, file, offset))
    }

    fn location(&self, a: &analysis::Analysis, span: Span) -> Option<Location> {
        let text = a.text(span.file)?;
        Some(Location { uri: path_to_uri(self.docs.path(span.file)), range: LineIndex::new(text, self.encoding).range(span) })
    }

    fn request(&mut self, req: &Request) -> Result<serde_json::Value, Failed> {
        match req.method.as_str() {
            request::HoverRequest::METHOD => {
                let p: HoverParams = params(req)?;
                let tdp = p.text_document_position_params;
                let (a, file, offset) = self.at(&tdp.text_document.uri, tdp.position)?;
                json(features::hover(&a, file, offset).map(|(md, span)| Hover {
                    contents: HoverContents::Markup(MarkupContent { kind: MarkupKind::Markdown, value: md }),
                    range: Some(LineIndex::new(a.text(file).unwrap_or(""), self.encoding).range(span)),
                }))
            }
            request::GotoDefinition::METHOD => {
                let p: GotoDefinitionParams = params(req)?;
                let tdp = p.text_document_position_params;
                let (a, file, offset) = self.at(&tdp.text_document.uri, tdp.position)?;
                json(features::definition(&a, file, offset).and_then(|s| self.location(&a, s)).map(GotoDefinitionResponse::Scalar))
            }
            request::References::METHOD => {
                let p: ReferenceParams = params(req)?;
                let tdp = p.text_document_position;
                let (a, file, offset) = self.at(&tdp.text_document.uri, tdp.position)?;
                let spans = features::references(&a, file, offset, p.context.include_declaration);
                json(spans.into_iter().filter_map(|s| self.location(&a, s)).collect::<Vec<_>>())
            }
            request::Completion::METHOD => {
                let p: CompletionParams = params(req)?;
                let tdp = p.text_document_position;
                let (a, file, offset) = self.at_with_marker(&tdp.text_document.uri, tdp.position)?;
                let items = features::completion(&a, file, offset)
                    .into_iter()
                    .map(|c| CompletionItem {
                        label: c.label,
                        kind: Some(match c.kind {
                            features::CandidateKind::Shape => CompletionItemKind::CLASS,
                            features::CandidateKind::Function => CompletionItemKind::FUNCTION,
                            features::CandidateKind::Method => CompletionItemKind::METHOD,
                            features::CandidateKind::Key => CompletionItemKind::PROPERTY,
                            features::CandidateKind::Argument => CompletionItemKind::FIELD,
                            features::CandidateKind::Name => CompletionItemKind::VARIABLE,
                            features::CandidateKind::Constant => CompletionItemKind::CONSTANT,
                            features::CandidateKind::Material => CompletionItemKind::COLOR,
                            features::CandidateKind::Keyword => CompletionItemKind::KEYWORD,
                        }),
                        detail: Some(c.detail),
                        ..Default::default()
                    })
                    .collect::<Vec<_>>();
                json(CompletionResponse::Array(items))
            }
            request::SignatureHelpRequest::METHOD => {
                let p: SignatureHelpParams = params(req)?;
                let tdp = p.text_document_position_params;
                let (a, file, offset) = self.at(&tdp.text_document.uri, tdp.position)?;
                json(features::signature(&a, file, offset).map(|(label, ps, active)| SignatureHelp {
                    signatures: vec![SignatureInformation {
                            label,
                            documentation: None,
                            parameters: Some(
                                ps.into_iter()
                                    .map(|p| ParameterInformation { label: ParameterLabel::Simple(p), documentation: None })
                                    .collect(),
                            ),
                            active_parameter: Some(active as u32),
                        }],
                    active_signature: Some(0),
                    active_parameter: Some(active as u32),
                }))
            }
            request::DocumentSymbolRequest::METHOD => {
                let p: DocumentSymbolParams = params(req)?;
                let path = self.path(&p.text_document.uri)?;
                let a = analysis::analyze(&mut self.docs, &path);
                let index = LineIndex::new(a.text(a.main).unwrap_or(""), self.encoding);
                #[allow(deprecated)]
                let symbols: Vec<DocumentSymbol> = features::symbols(&a)
                    .into_iter()
                    .map(|(name, kind, whole, name_span)| DocumentSymbol {
                        name,
                        detail: Some(kind.into()),
                        kind: match kind {
                            "let" => SymbolKind::CONSTANT,
                            "fn" => SymbolKind::FUNCTION,
                            "param" => SymbolKind::PROPERTY,
                            "material" => SymbolKind::STRUCT,
                            "import" => SymbolKind::MODULE,
                            "scene" => SymbolKind::NAMESPACE,
                            _ => SymbolKind::OBJECT,
                        },
                        tags: None,
                        deprecated: None,
                        range: index.range(whole),
                        selection_range: index.range(name_span),
                        children: None,
                    })
                    .collect();
                json(DocumentSymbolResponse::Nested(symbols))
            }
            request::Formatting::METHOD => {
                let p: DocumentFormattingParams = params(req)?;
                let path = self.path(&p.text_document.uri)?;
                let text = self.docs.text(&path).map_err(|e| (ErrorCode::RequestFailed, e))?;
                let out = sdfc_syntax::format::format(FileId(0), &text).map_err(|_| {
                    (ErrorCode::RequestFailed, "the file has syntax errors; it is formatted once they are fixed".to_string())
                })?;
                if out == text {
                    return json(Vec::<TextEdit>::new());
                }
                let end = LineIndex::new(&text, self.encoding).position(text.len());
                json(vec![TextEdit { range: Range { start: Position::new(0, 0), end }, new_text: out }])
            }
            request::Rename::METHOD => {
                let p: RenameParams = params(req)?;
                let tdp = p.text_document_position;
                let (a, file, offset) = self.at(&tdp.text_document.uri, tdp.position)?;
                let spans = features::rename(&a, file, offset, &p.new_name).map_err(|e| (ErrorCode::RequestFailed, e))?;
                let mut changes: HashMap<Uri, Vec<TextEdit>> = HashMap::new();
                for s in spans {
                    if let Some(loc) = self.location(&a, s) {
                        changes.entry(loc.uri).or_default().push(TextEdit { range: loc.range, new_text: p.new_name.clone() });
                    }
                }
                json(WorkspaceEdit { changes: Some(changes), ..Default::default() })
            }
            other => Err((ErrorCode::MethodNotFound, format!("sdfc lsp does not answer {other}"))),
        }
    }

    /// Handles a notification; returns the diagnostics to publish.
    fn notification(&mut self, n: &Notification) -> Vec<Notification> {
        match n.method.as_str() {
            notification::DidOpenTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidOpenTextDocumentParams>(n.params.clone()) else { return vec![] };
                let Some(path) = uri_to_path(&p.text_document.uri) else { return vec![] };
                self.docs.open.insert(path, p.text_document.text);
            }
            notification::DidChangeTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidChangeTextDocumentParams>(n.params.clone()) else { return vec![] };
                let Some(path) = uri_to_path(&p.text_document.uri) else { return vec![] };
                // Full sync: the last change holds the whole text.
                if let Some(change) = p.content_changes.into_iter().last() {
                    self.docs.open.insert(path, change.text);
                }
            }
            notification::DidCloseTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<DidCloseTextDocumentParams>(n.params.clone()) else { return vec![] };
                let Some(path) = uri_to_path(&p.text_document.uri) else { return vec![] };
                self.docs.open.remove(&path);
                let files = self.published.remove(&path).unwrap_or_default();
                return files.into_iter().map(|f| publish(path_to_uri(&f), vec![])).collect();
            }
            _ => return vec![],
        }
        // Every open document is re-checked: an edit to an imported file changes its importers.
        let open: Vec<PathBuf> = self.docs.open.keys().cloned().collect();
        let mut out = Vec::new();
        for path in open {
            out.extend(self.diagnose(&path));
        }
        out
    }

    /// The diagnostics of the program of the open document `path`, by file.
    fn diagnose(&mut self, path: &std::path::Path) -> Vec<Notification> {
        let a = analysis::analyze(&mut self.docs, path);
        let mut by_file: HashMap<FileId, Vec<Diagnostic>> = HashMap::new();
        by_file.insert(a.main, vec![]);
        for d in &a.diagnostics {
            let Some(span) = d.primary_span() else {
                by_file.entry(a.main).or_default().push(Diagnostic {
                    range: Range::default(),
                    severity: Some(severity(d.severity)),
                    code: Some(NumberOrString::String(d.code.into())),
                    source: Some("sdfc".into()),
                    message: message(d),
                    ..Default::default()
                });
                continue;
            };
            let Some(text) = a.text(span.file) else { continue };
            let index = LineIndex::new(text, self.encoding);
            let related = d
                .labels
                .iter()
                .skip(1)
                .filter_map(|l| Some(DiagnosticRelatedInformation { location: self.location(&a, l.span)?, message: l.message.clone() }))
                .collect::<Vec<_>>();
            by_file.entry(span.file).or_default().push(Diagnostic {
                range: index.range(span),
                severity: Some(severity(d.severity)),
                code: Some(NumberOrString::String(d.code.into())),
                source: Some("sdfc".into()),
                message: message(d),
                related_information: (!related.is_empty()).then_some(related),
                ..Default::default()
            });
        }
        // Only the main document's own diagnostics and those of files it imports that are not
        // open themselves (an open file publishes its own).
        let mut out = Vec::new();
        let mut files = Vec::new();
        for (file, diags) in by_file {
            let p = self.docs.path(file).to_path_buf();
            if file != a.main && self.docs.open.contains_key(&p) {
                continue;
            }
            files.push(p.clone());
            out.push(publish(path_to_uri(&p), diags));
        }
        self.published.insert(path.to_path_buf(), files);
        out
    }
}

fn severity(s: Severity) -> DiagnosticSeverity {
    match s {
        Severity::Error => DiagnosticSeverity::ERROR,
        Severity::Warning => DiagnosticSeverity::WARNING,
    }
}

fn message(d: &sdfc_syntax::Diagnostic) -> String {
    let mut m = d.message.clone();
    if let Some(l) = d.labels.first()
        && !l.message.is_empty()
        && l.message != "here"
    {
        m.push_str(&format!(": {}", l.message));
    }
    for n in &d.notes {
        m.push('\n');
        m.push_str(n);
    }
    m
}

fn publish(uri: Uri, diagnostics: Vec<Diagnostic>) -> Notification {
    Notification::new(notification::PublishDiagnostics::METHOD.into(), PublishDiagnosticsParams { uri, diagnostics, version: None })
}
