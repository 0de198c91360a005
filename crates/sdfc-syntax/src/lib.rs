//! `sdfc-syntax`: the front end of sdfc. Text in, AST and diagnostics out; no files, no printing.
//!
//! - [`span`]: the one span type ([`Span`], [`FileId`]).
//! - [`diagnostic`]: the one diagnostic type ([`Diagnostic`]).
//! - [`lexer`]: logos tokens.
//! - [`parser`]: chumsky grammar with error recovery, producing [`ast::File`].
//! - [`format`](mod@format): the canonical layout (`sdfc fmt`), comments kept.

pub mod ast;
pub mod diagnostic;
pub mod format;
pub mod lexer;
pub mod parser;
pub mod span;

pub use diagnostic::{Diagnostic, Label, Severity};
pub use parser::parse;
pub use span::{FileId, Span, Spanned};
