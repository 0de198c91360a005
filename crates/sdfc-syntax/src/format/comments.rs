//! The comments of a file, recovered from the gaps between its tokens (the lexer skips them).
//!
//! Invariant: every comment of the source appears here once, in order, with its exact text, so
//! the formatter can prove that it printed them all.

use crate::lexer::lex;
use crate::span::FileId;

#[derive(Clone, Debug, PartialEq)]
pub struct Comment {
    pub start: usize,
    pub end: usize,
    /// The text, `//` or `/*` included; a line comment without its trailing spaces.
    pub text: String,
    pub line: bool,
}

/// The comments of `src`, a file that lexes without errors.
pub fn comments(src: &str) -> Vec<Comment> {
    let (tokens, _) = lex(FileId(0), src);
    let mut gaps = Vec::new();
    let mut at = 0usize;
    for (_, span) in &tokens {
        gaps.push(at..span.start as usize);
        at = span.end as usize;
    }
    gaps.push(at..src.len());
    let mut out = Vec::new();
    for gap in gaps {
        let bytes = src.as_bytes();
        let mut i = gap.start;
        while i < gap.end {
            if bytes[i..].starts_with(b"//") {
                let end = src[i..gap.end].find('\n').map_or(gap.end, |n| i + n);
                out.push(Comment { start: i, end, text: src[i..end].trim_end().to_string(), line: true });
                i = end;
            } else if bytes[i..].starts_with(b"/*") {
                let mut depth = 0usize;
                let mut j = i;
                while j < gap.end {
                    if bytes[j..].starts_with(b"/*") {
                        depth += 1;
                        j += 2;
                    } else if bytes[j..].starts_with(b"*/") {
                        depth -= 1;
                        j += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        j += 1;
                    }
                }
                out.push(Comment { start: i, end: j, text: src[i..j].to_string(), line: false });
                i = j;
            } else {
                i += 1;
            }
        }
    }
    out
}
