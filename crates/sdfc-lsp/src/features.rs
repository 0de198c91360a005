//! What the server answers, computed from an [`Analysis`]: hover, completion and signature help
//! from the compiler's own tables (`sdfc_ir::builtins`, `sdfc_ir::prim`: no second copy of the
//! docs), definitions, references and rename from the index, symbols, and formatting by
//! `sdfc_syntax::format` (the same code as `sdfc fmt`). Offsets here are bytes; the server
//! converts them to positions.

use crate::analysis::{Analysis, DefKind};
use sdfc_ir::builtins;
use sdfc_syntax::ast::ItemKind;
use sdfc_syntax::lexer::{Token, lex};
use sdfc_syntax::{FileId, Span};

/// A completion candidate.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    pub label: String,
    pub kind: CandidateKind,
    pub detail: String,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CandidateKind {
    Shape,
    Function,
    Method,
    Key,
    Argument,
    Name,
    Constant,
    Material,
    Keyword,
}

/// The tokens of `text` that end at or before `offset`, without a word the cursor is in the
/// middle or at the end of.
fn tokens_before(file: FileId, text: &str, offset: usize) -> Vec<(Token<'_>, Span)> {
    let (tokens, _) = lex(file, text);
    let mut before: Vec<_> = tokens.into_iter().filter(|(_, s)| (s.end as usize) <= offset).collect();
    if let Some((t, s)) = before.last()
        && s.end as usize == offset
        && (matches!(t, Token::Ident(_)) || t.keyword_text().is_some())
    {
        before.pop();
    }
    before
}

/// The brackets open at the end of `tokens`: the index of each opening token, innermost last.
fn open_brackets(tokens: &[(Token<'_>, Span)]) -> Vec<usize> {
    let mut stack = Vec::new();
    for (i, (t, _)) in tokens.iter().enumerate() {
        match t {
            Token::LParen | Token::LBracket | Token::LBrace => stack.push(i),
            Token::RParen | Token::RBracket | Token::RBrace => {
                stack.pop();
            }
            _ => {}
        }
    }
    stack
}

/// The settings block (`camera`, `material`, …) a `{` at `open` starts, if it starts one.
fn settings_block(tokens: &[(Token<'_>, Span)], open: usize, depth: usize) -> Option<&'static str> {
    let before = |k: usize| open.checked_sub(k).map(|i| tokens[i].0);
    match before(1)? {
        Token::Camera => Some("camera"),
        Token::Light => Some("light"),
        Token::Render => Some("render"),
        Token::Ident("sky") if depth == 1 && !matches!(before(2), Some(Token::Eq)) => Some("sky"),
        Token::Ident("volume") if depth == 1 && !matches!(before(2), Some(Token::Eq)) => Some("volume"),
        Token::Ident(_) if before(2) == Some(Token::Material) => Some("material"),
        _ => None,
    }
}

/// The call whose parentheses are innermost open: its name, whether it is a method, and how many
/// commas precede the cursor in it.
struct OpenCall<'s> {
    name: &'s str,
    method: bool,
    argument: usize,
}

fn open_call<'s>(tokens: &[(Token<'s>, Span)], stack: &[usize]) -> Option<OpenCall<'s>> {
    let &open = stack.last()?;
    if tokens[open].0 != Token::LParen || open == 0 {
        return None;
    }
    let name = match tokens[open - 1].0 {
        Token::Ident(n) => n,
        t => t.keyword_text()?,
    };
    let method = open >= 2 && tokens[open - 2].0 == Token::Dot;
    let mut depth = 0usize;
    let mut argument = 0;
    for (t, _) in &tokens[open + 1..] {
        match t {
            Token::LParen | Token::LBracket | Token::LBrace => depth += 1,
            Token::RParen | Token::RBracket | Token::RBrace => depth = depth.saturating_sub(1),
            Token::Comma if depth == 0 => argument += 1,
            _ => {}
        }
    }
    Some(OpenCall { name, method, argument })
}

/// The parameters of a built-in or user call, as `(label, default shown)`.
fn call_params(a: &Analysis, call: &OpenCall<'_>) -> Option<(String, Vec<String>)> {
    let spec_params = |params: &[builtins::ParamSpec]| params.iter().map(|p| builtins::signature_text(std::slice::from_ref(p))).collect();
    if call.method {
        let m = builtins::method(call.name)?;
        return Some((format!(".{}", m.name), spec_params(m.params)));
    }
    if let Some(p) = builtins::primitive(call.name) {
        return Some((p.name.to_string(), spec_params(p.params)));
    }
    if let Some(b) = builtins::block_shape(call.name) {
        return Some((b.name.to_string(), spec_params(b.params)));
    }
    if let Some(f) = builtins::FUNCTIONS.iter().find(|f| f.name == call.name) {
        return Some((f.name.to_string(), f.params.split(", ").map(str::to_string).collect()));
    }
    for (_, text, file) in &a.files {
        for item in &file.items {
            if let ItemKind::Fn { name, params, .. } = &item.kind
                && name.node == call.name
            {
                let ps = params
                    .iter()
                    .map(|p| match &p.default {
                        Some(d) => format!("{} = {}", p.name.node, &text[d.span.range()]),
                        None => p.name.node.clone(),
                    })
                    .collect();
                return Some((name.node.clone(), ps));
            }
        }
    }
    None
}

/// Signature help: the label `name(a, b = 1)`, the parameters' labels, the active one.
pub fn signature(a: &Analysis, file: FileId, offset: usize) -> Option<(String, Vec<String>, usize)> {
    let text = a.text(file)?;
    let tokens = tokens_before(file, text, offset);
    let stack = open_brackets(&tokens);
    let call = open_call(&tokens, &stack)?;
    let (name, params) = call_params(a, &call)?;
    let label = format!("{name}({})", params.join(", "));
    let active = call.argument.min(params.len().saturating_sub(1));
    Some((label, params, active))
}

/// Whether the expression that ends the tokens is a solid (`Some(true)`), a profile
/// (`Some(false)`), or unknown (a name, a block): read back through its method chain to the
/// primitive it starts from. `.extrude` and `.revolve` turn a profile into a solid.
fn receiver_is_solid(tokens: &[(Token<'_>, Span)]) -> Option<bool> {
    let mut i = tokens.len();
    let mut lifted = false;
    loop {
        // A call's arguments: back to the matching `(`.
        if i == 0 || tokens[i - 1].0 != Token::RParen {
            return None;
        }
        let mut depth = 0usize;
        loop {
            i -= 1;
            match tokens[i].0 {
                Token::RParen => depth += 1,
                Token::LParen => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                _ => {}
            }
            if i == 0 {
                return None;
            }
        }
        let Some((Token::Ident(name), _)) = i.checked_sub(1).map(|k| &tokens[k]) else { return None };
        i -= 1;
        if i > 0 && tokens[i - 1].0 == Token::Dot {
            lifted |= matches!(*name, "extrude" | "revolve");
            i -= 1;
            continue;
        }
        let p = sdfc_ir::prim::ALL.iter().find(|p| p.name == *name)?;
        return Some(lifted || !p.profile);
    }
}

pub fn completion(a: &Analysis, file: FileId, offset: usize) -> Vec<Candidate> {
    let Some(text) = a.text(file) else { return vec![] };
    let tokens = tokens_before(file, text, offset);
    let prev = tokens.last().map(|(t, _)| *t);
    let stack = open_brackets(&tokens);
    let c = |label: &str, kind, detail: String| Candidate { label: label.to_string(), kind, detail };
    if prev == Some(Token::Dot) {
        // A solid takes no `.extrude` / `.revolve`; a profile takes only its own methods.
        let solid = receiver_is_solid(&tokens[..tokens.len() - 1]);
        return builtins::METHODS
            .iter()
            .filter(|m| match solid {
                Some(true) => !matches!(m.name, "extrude" | "revolve"),
                Some(false) => builtins::PROFILE_METHODS.contains(&m.name),
                None => true,
            })
            .map(|m| c(m.name, CandidateKind::Method, format!(".{}({})", m.name, builtins::signature_text(m.params))))
            .collect();
    }
    let at_key = matches!(prev, Some(Token::LBrace | Token::Comma));
    if let Some(&open) = stack.last()
        && tokens[open].0 == Token::LBrace
        && let Some(block) = settings_block(&tokens, open, stack.len())
    {
        if at_key {
            let keys = builtins::SETTINGS_BLOCKS.iter().find(|(b, _)| *b == block).map_or(&[][..], |(_, k)| *k);
            return keys.iter().map(|k| c(k, CandidateKind::Key, format!("a key of `{block} {{ … }}`"))).collect();
        }
    }
    let mut out = Vec::new();
    if stack.is_empty() {
        for k in ["let", "fn", "param", "import", "material", "camera", "light", "render", "sky", "volume", "scene"] {
            out.push(c(k, CandidateKind::Keyword, "an item".into()));
        }
        return out;
    }
    if let Some(call) = open_call(&tokens, &stack) {
        if call.method && call.name == "material" {
            return a
                .names
                .defs
                .iter()
                .filter(|d| d.kind == DefKind::Material)
                .map(|d| c(&d.name, CandidateKind::Material, "a material".into()))
                .collect();
        }
        if matches!(prev, Some(Token::LParen | Token::Comma))
            && let Some((_, params)) = call_params(a, &call)
        {
            for p in params {
                let name = p.split([' ', ':']).next().unwrap_or("").to_string();
                out.push(Candidate { label: format!("{name}:"), kind: CandidateKind::Argument, detail: p });
            }
        }
    }
    let mut seen = std::collections::HashSet::new();
    for d in a.names.visible(file, offset) {
        if seen.insert(d.name.clone()) {
            out.push(c(&d.name, CandidateKind::Name, d.kind.word().into()));
        }
    }
    for p in sdfc_ir::prim::ALL {
        out.push(c(p.name, CandidateKind::Shape, format!("{}({})", p.name, builtins::signature_text(p.params))));
    }
    for (s, params) in builtins::SHAPES_NOT_IN_THE_REGISTRY {
        out.push(c(s, CandidateKind::Shape, format!("{s}({params})")));
    }
    for b in builtins::BLOCK_SHAPES.iter() {
        out.push(c(b.name, CandidateKind::Shape, format!("{}({}) {{ … }}", b.name, builtins::signature_text(b.params))));
    }
    for f in builtins::FUNCTIONS {
        out.push(c(f.name, CandidateKind::Function, format!("{}({})", f.name, f.params)));
    }
    for (n, what) in builtins::NAMES {
        out.push(c(n, CandidateKind::Constant, what.to_string()));
    }
    out
}

/// Hover text (Markdown) and the span it is about.
pub fn hover(a: &Analysis, file: FileId, offset: usize) -> Option<(String, Span)> {
    if let Some(d) = a.names.def_at(file, offset) {
        let def = &a.names.defs[d];
        let text = a.text(def.whole.file)?;
        let lines = if matches!(def.kind, DefKind::LoopVar | DefKind::FnParam) { 1 } else { 8 };
        let mut source: String = text[def.whole.range()].lines().take(lines).collect::<Vec<_>>().join("\n");
        if def.kind == DefKind::Local {
            source = format!("let {source}");
        }
        if def.kind == DefKind::LoopVar {
            source = source.trim_end_matches('{').trim_end().to_string();
        }
        let mut md = format!("```sdf\n{source}\n```\n{}", def.kind.word());
        if let Some((_, v)) = a.values.iter().find(|(s, _)| *s == def.span) {
            md.push_str(&format!(": `{v}`"));
        }
        let span =
            a.names.occurrences(d).into_iter().find(|s| s.file == file && (s.start as usize) <= offset && offset <= s.end as usize)?;
        return Some((md, span));
    }
    let text = a.text(file)?;
    let (tokens, _) = lex(file, text);
    let at = tokens.iter().position(|(_, s)| (s.start as usize) <= offset && offset <= s.end as usize && s.start < s.end)?;
    let (tok, span) = tokens[at];
    let word = match tok {
        Token::Ident(w) => w,
        t => t.keyword_text()?,
    };
    let after_dot = at > 0 && tokens[at - 1].0 == Token::Dot;
    let code = |sig: String, doc: &str| format!("```sdf\n{sig}\n```\n{doc}");
    if after_dot {
        let m = builtins::method(word)?;
        return Some((code(format!(".{}({})", m.name, builtins::signature_text(m.params)), m.summary), span));
    }
    // A key of a settings block.
    if at + 1 < tokens.len() && tokens[at + 1].0 == Token::Colon {
        let stack = open_brackets(&tokens[..at]);
        if let Some(&open) = stack.last()
            && let Some(block) = settings_block(&tokens[..at], open, stack.len())
        {
            return Some((format!("`{word}`: a key of `{block} {{ … }}` (the reference, Items, gives its type and default)"), span));
        }
    }
    if let Some(p) = builtins::primitive(word) {
        let exact = match p.exactness {
            sdfc_ir::prim::Exactness::Bound => format!("A bound on the distance (Lipschitz {})", p.lipschitz),
            e => format!("Distance: {}", e.text()),
        };
        let kind = if p.profile { "A 2D profile" } else { "A primitive" };
        return Some((
            code(format!("{}({})", p.name, builtins::signature_text(p.params)), &format!("{}\n\n{kind}. {exact}.", p.summary)),
            span,
        ));
    }
    if let Some(b) = builtins::block_shape(word) {
        return Some((code(format!("{}({}) {{ … }}", b.name, builtins::signature_text(b.params)), b.summary), span));
    }
    if let Some(f) = builtins::FUNCTIONS.iter().find(|f| f.name == word) {
        return Some((code(format!("{}({})", f.name, f.params), f.summary), span));
    }
    if let Some((n, what)) = builtins::NAMES.iter().find(|(n, _)| *n == word) {
        return Some((code(n.to_string(), what), span));
    }
    None
}

/// The definition of the name at `offset`.
pub fn definition(a: &Analysis, file: FileId, offset: usize) -> Option<Span> {
    a.names.def_at(file, offset).map(|d| a.names.defs[d].span)
}

/// Every occurrence of the name at `offset`, its definition first (or not, per the request).
pub fn references(a: &Analysis, file: FileId, offset: usize, include_definition: bool) -> Vec<Span> {
    let Some(d) = a.names.def_at(file, offset) else { return vec![] };
    let mut v = a.names.occurrences(d);
    if !include_definition {
        v.remove(0);
    }
    v
}

/// The spans to replace to rename the user name at `offset` to `new_name`.
pub fn rename(a: &Analysis, file: FileId, offset: usize, new_name: &str) -> Result<Vec<Span>, String> {
    let ident = !new_name.is_empty()
        && new_name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && new_name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ident || sdfc_syntax::lexer::KEYWORDS.contains(&new_name) {
        return Err(format!("`{new_name}` is not a name: use letters, digits and `_`, not a keyword"));
    }
    if builtins::NAMES.iter().any(|(n, _)| *n == new_name) {
        return Err(format!("`{new_name}` is a built-in name"));
    }
    let d = a.names.def_at(file, offset).ok_or("only names defined in the scene can be renamed")?;
    let def = &a.names.defs[d];
    if def.scope.is_none() && a.names.defs.iter().any(|o| o.scope.is_none() && o.name == new_name) {
        return Err(format!("`{new_name}` is already a top-level name of this program"));
    }
    Ok(a.names.occurrences(d))
}

/// The main file's items: name, kind and the spans of the whole item and of its name.
pub fn symbols(a: &Analysis) -> Vec<(String, &'static str, Span, Span)> {
    let (_, _, file) = &a.files[0];
    file.items
        .iter()
        .map(|item| match &item.kind {
            ItemKind::Import { path } => (format!("import \"{}\"", path.node), "import", item.span, path.span),
            ItemKind::Let { name, .. } => (name.node.clone(), "let", item.span, name.span),
            ItemKind::Fn { name, .. } => (name.node.clone(), "fn", item.span, name.span),
            ItemKind::Param { name, .. } => (name.node.clone(), "param", item.span, name.span),
            ItemKind::Material { name, .. } => (name.node.clone(), "material", item.span, name.span),
            ItemKind::Camera { .. } => ("camera".into(), "camera", item.span, item.span),
            ItemKind::Light { .. } => ("light".into(), "light", item.span, item.span),
            ItemKind::Render { .. } => ("render".into(), "render", item.span, item.span),
            ItemKind::Sky { .. } => ("sky".into(), "sky", item.span, item.span),
            ItemKind::Volume { .. } => ("volume".into(), "volume", item.span, item.span),
            ItemKind::Scene { .. } => ("scene".into(), "scene", item.span, item.span),
        })
        .collect()
}

#[cfg(test)]
mod receiver_tests {
    use super::*;

    #[test]
    fn receivers_are_read_back_to_their_primitive() {
        let kind = |text: &str| {
            let tokens = tokens_before(FileId(0), text, text.len());
            receiver_is_solid(&tokens[..tokens.len() - 1])
        };
        assert_eq!(kind("scene { sphere(1).translate([1, 0, 0])."), Some(true));
        assert_eq!(kind("scene { circle(0.5)."), Some(false));
        assert_eq!(kind("scene { circle(0.5).round(0.1).extrude(1)."), Some(true));
        assert_eq!(kind("scene { a."), None);
    }
}
