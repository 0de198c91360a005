//! The lexer: source text to tokens with byte spans (logos).
//!
//! Lexing never fails: a character that starts no token becomes `Token::Error` and a diagnostic,
//! and the parser carries on, so one run reports every problem.

use crate::diagnostic::Diagnostic;
use crate::span::{FileId, Span};
use logos::Logos;

#[derive(Logos, Clone, Copy, Debug, PartialEq)]
#[logos(skip r"[ \t\r\n\f]+")]
#[logos(skip(r"//[^\n]*", allow_greedy = true))]
pub enum Token<'src> {
    /// A character that starts no token, or an unterminated block comment.
    Error,

    #[token("/*", block_comment)]
    BlockComment,

    #[regex(r"[0-9]+\.[0-9]+([eE][+-]?[0-9]+)?", |lex| lex.slice())]
    #[regex(r"\.[0-9]+([eE][+-]?[0-9]+)?", |lex| lex.slice())]
    #[regex(r"[0-9]+([eE][+-]?[0-9]+)?", |lex| lex.slice())]
    #[regex(r"[0-9]+\.", |lex| lex.slice())]
    Number(&'src str),

    /// `0..` lexes as one token so that `0..10` is not read as `0.` and `.10`; `lex` splits it into
    /// `Number` and `DotDot` again, so the parser never sees this variant.
    #[regex(r"[0-9]+\.\.", |lex| lex.slice())]
    NumberDotDot(&'src str),

    #[regex(r"#[0-9A-Za-z]+", |lex| lex.slice())]
    Color(&'src str),

    #[regex(r#""[^"\n]*""#, |lex| { let s = lex.slice(); &s[1..s.len() - 1] })]
    Str(&'src str),

    #[regex(r"[A-Za-z_][A-Za-z0-9_]*", |lex| lex.slice())]
    Ident(&'src str),

    #[token("let")]
    Let,
    #[token("param")]
    Param,
    #[token("fn")]
    Fn,
    #[token("for")]
    For,
    #[token("in")]
    In,
    #[token("import")]
    Import,
    #[token("scene")]
    Scene,
    #[token("camera")]
    Camera,
    #[token("light")]
    Light,
    #[token("material")]
    Material,
    #[token("render")]
    Render,
    #[token("true")]
    True,
    #[token("false")]
    False,

    #[token("(")]
    LParen,
    #[token(")")]
    RParen,
    #[token("[")]
    LBracket,
    #[token("]")]
    RBracket,
    #[token("{")]
    LBrace,
    #[token("}")]
    RBrace,
    #[token(",")]
    Comma,
    #[token(";")]
    Semi,
    #[token(":")]
    Colon,
    #[token("..")]
    DotDot,
    #[token(".")]
    Dot,
    #[token("=")]
    Eq,
    #[token("+")]
    Plus,
    #[token("-")]
    Minus,
    #[token("*")]
    Star,
    #[token("/")]
    Slash,
    #[token("%")]
    Percent,
    #[token("|")]
    Pipe,
    #[token("&")]
    Amp,
}

/// Skips a block comment, nesting included. An unterminated comment runs to the end of the file
/// and is reported by `lex`.
fn block_comment<'src>(lex: &mut logos::Lexer<'src, Token<'src>>) -> logos::FilterResult<(), ()> {
    let rest = lex.remainder().as_bytes();
    let mut depth = 1usize;
    let mut i = 0;
    while i < rest.len() {
        if rest[i..].starts_with(b"/*") {
            depth += 1;
            i += 2;
        } else if rest[i..].starts_with(b"*/") {
            depth -= 1;
            i += 2;
            if depth == 0 {
                lex.bump(i);
                return logos::FilterResult::Skip;
            }
        } else {
            i += 1;
        }
    }
    lex.bump(rest.len());
    logos::FilterResult::Error(())
}

/// The keywords, for the grammar tables and tests.
pub const KEYWORDS: &[&str] =
    &["let", "param", "fn", "for", "in", "import", "scene", "camera", "light", "material", "render", "true", "false"];

impl Token<'_> {
    /// How the token is shown in "expected …, found …".
    pub fn describe(&self) -> String {
        match self {
            Token::Error => "an invalid character".into(),
            Token::BlockComment => "a comment".into(),
            Token::Number(s) | Token::NumberDotDot(s) => format!("number `{s}`"),
            Token::Color(s) => format!("colour `{s}`"),
            Token::Str(s) => format!("string \"{s}\""),
            Token::Ident(s) => format!("`{s}`"),
            other => format!("`{}`", other.text()),
        }
    }

    /// The source text of a fixed token.
    pub fn text(&self) -> &'static str {
        match self {
            Token::Let => "let",
            Token::Param => "param",
            Token::Fn => "fn",
            Token::For => "for",
            Token::In => "in",
            Token::Import => "import",
            Token::Scene => "scene",
            Token::Camera => "camera",
            Token::Light => "light",
            Token::Material => "material",
            Token::Render => "render",
            Token::True => "true",
            Token::False => "false",
            Token::LParen => "(",
            Token::RParen => ")",
            Token::LBracket => "[",
            Token::RBracket => "]",
            Token::LBrace => "{",
            Token::RBrace => "}",
            Token::Comma => ",",
            Token::Semi => ";",
            Token::Colon => ":",
            Token::DotDot => "..",
            Token::Dot => ".",
            Token::Eq => "=",
            Token::Plus => "+",
            Token::Minus => "-",
            Token::Star => "*",
            Token::Slash => "/",
            Token::Percent => "%",
            Token::Pipe => "|",
            Token::Amp => "&",
            _ => "",
        }
    }

    /// Keywords are ordinary names right after a `.` (`.material(gold)`).
    pub fn keyword_text(&self) -> Option<&'static str> {
        let t = self.text();
        KEYWORDS.contains(&t).then_some(t)
    }
}

impl std::fmt::Display for Token<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe())
    }
}

/// Lexes a whole file. Errors become `Token::Error` tokens plus diagnostics.
pub fn lex(file: FileId, src: &str) -> (Vec<(Token<'_>, Span)>, Vec<Diagnostic>) {
    let mut tokens = Vec::new();
    let mut diags = Vec::new();
    let mut lexer = Token::lexer(src);
    while let Some(result) = lexer.next() {
        let range = lexer.span();
        let span = Span::new(file, range.clone());
        match result {
            Ok(Token::NumberDotDot(s)) => {
                let n = s.len() - 2;
                tokens.push((Token::Number(&s[..n]), Span::new(file, range.start..range.start + n)));
                tokens.push((Token::DotDot, Span::new(file, range.start + n..range.end)));
            }
            Ok(tok) => tokens.push((tok, span)),
            Err(()) => {
                let text = &src[range.clone()];
                let d = if text.starts_with("/*") {
                    Diagnostic::error("syntax", "unterminated block comment")
                        .at(Span::new(file, range.start..range.start + 2), "this comment is never closed")
                        .note("help: close it with `*/` (block comments nest)")
                } else {
                    let ch = text.chars().next().unwrap_or('?');
                    Diagnostic::error("syntax", format!("unexpected character `{}`", ch.escape_debug())).at(span, "not part of any token")
                };
                diags.push(d);
                tokens.push((Token::Error, span));
            }
        }
    }
    (tokens, diags)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(src: &str) -> Vec<Token<'_>> {
        lex(FileId(0), src).0.into_iter().map(|(t, _)| t).collect()
    }

    #[test]
    fn range_is_not_a_number() {
        assert_eq!(kinds("0..10"), vec![Token::Number("0"), Token::DotDot, Token::Number("10")]);
        assert_eq!(
            kinds("2. .5 1e-3 6.02E23"),
            vec![Token::Number("2."), Token::Number(".5"), Token::Number("1e-3"), Token::Number("6.02E23")]
        );
    }

    #[test]
    fn block_comments_nest() {
        assert_eq!(kinds("a /* b /* c */ d */ e // f\ng"), vec![Token::Ident("a"), Token::Ident("e"), Token::Ident("g")]);
        let (_, diags) = lex(FileId(0), "a /* /* */");
        assert_eq!(diags.len(), 1);
    }
}
