//! The parser: tokens to AST (chumsky), recovering from errors so that one run reports them all.
//!
//! Precedence, tightest first: postfix (call, `.method(…)`, `.x`), unary `-`, `* / %`, `+ -`, `&`,
//! `|`; all binary operators are left-associative (contract §3).

use crate::ast::*;
use crate::diagnostic::Diagnostic;
use crate::lexer::{Token, lex};
use crate::span::{FileId, Span, Spanned};
use chumsky::error::{Rich, RichPattern, RichReason};
use chumsky::input::{Input as _, ValueInput};
use chumsky::prelude::*;

/// Brackets nested deeper than this are refused before parsing, so that no input can exhaust the
/// stack of the recursive-descent parser or of the later tree walks.
pub const MAX_NESTING: usize = 256;

/// Names that start an item at the top level (`sky { … }`, `volume { … }`) and stay free as names
/// everywhere else.
pub const CONTEXTUAL_ITEMS: &[&str] = &["sky", "volume"];

/// The names that take a `{ … }` block after them.
pub const BLOCK_CALLS: &[&str] = &["union", "intersection", "difference", "field", "profile", "value"];

type Extra<'t, 's> = extra::Err<Rich<'t, Token<'s>, Span>>;

/// Parses one file. Always returns a (possibly partial) AST; errors are in the diagnostics.
pub fn parse(file: FileId, src: &str) -> (File, Vec<Diagnostic>) {
    let (tokens, mut diags) = lex(file, src);
    if let Some(d) = check_nesting(&tokens) {
        diags.push(d);
        return (File::default(), diags);
    }
    // The end of the input is reported where the text ends, after its last token, so that
    // the position in the message and the excerpt's caret agree.
    let end = tokens.last().map_or(0, |(_, s)| s.end as usize);
    let eoi = Span::new(file, end..end);
    let input = tokens.as_slice().map(eoi, |(t, s)| (t, s));
    let (ast, errors) = file_parser().parse(input).into_output_errors();
    // A lexer error already explains the `Error` token it produced; do not report it twice.
    let had_errors = !errors.is_empty();
    diags.extend(errors.into_iter().filter(|e| e.found() != Some(&Token::Error)).map(|e| rich_to_diagnostic(&e, &tokens, src)));
    let mut ast = ast.unwrap_or_default();
    if had_errors {
        ast.unparsed_names = unparsed_names(&tokens, &ast);
    }
    (ast, diags)
}

/// The names that follow `let`, `fn`, `param` or `material` at the top level of the tokens but
/// name no parsed item: items lost to a syntax error.
fn unparsed_names(tokens: &[(Token<'_>, Span)], ast: &File) -> Vec<String> {
    let parsed: Vec<&str> = ast
        .items
        .iter()
        .filter_map(|i| match &i.kind {
            ItemKind::Let { name, .. } | ItemKind::Fn { name, .. } | ItemKind::Param { name, .. } | ItemKind::Material { name, .. } => {
                Some(name.node.as_str())
            }
            _ => None,
        })
        .collect();
    let mut depth = 0usize;
    let mut out = vec![];
    for w in tokens.windows(2) {
        match w[0].0 {
            Token::LParen | Token::LBracket | Token::LBrace => depth += 1,
            Token::RParen | Token::RBracket | Token::RBrace => depth = depth.saturating_sub(1),
            Token::Let | Token::Fn | Token::Param | Token::Material if depth == 0 => {
                if let Token::Ident(name) = w[1].0
                    && !parsed.contains(&name)
                {
                    out.push(name.to_string());
                }
            }
            _ => {}
        }
    }
    out
}

/// The bracket still open where `at` begins, with its span, and the token before `at`.
fn open_bracket_before<'t>(tokens: &'t [(Token<'t>, Span)], at: usize) -> (Option<&'t (Token<'t>, Span)>, Option<&'t (Token<'t>, Span)>) {
    let mut stack = vec![];
    let mut prev = None;
    for t in tokens.iter().take_while(|(_, s)| (s.start as usize) < at) {
        match t.0 {
            Token::LParen | Token::LBracket | Token::LBrace => stack.push(t),
            Token::RParen | Token::RBracket | Token::RBrace => {
                stack.pop();
            }
            _ => {}
        }
        prev = Some(t);
    }
    (stack.last().copied(), prev)
}

fn check_nesting(tokens: &[(Token<'_>, Span)]) -> Option<Diagnostic> {
    let mut depth = 0usize;
    for (tok, span) in tokens {
        match tok {
            Token::LParen | Token::LBracket | Token::LBrace => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(
                        Diagnostic::error("limit", format!("brackets nested deeper than {MAX_NESTING} levels"))
                            .at(*span, format!("this is level {}", depth))
                            .note(format!("note: the nesting limit is {MAX_NESTING}; split the expression with `let`")),
                    );
                }
            }
            Token::RParen | Token::RBracket | Token::RBrace => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

fn rich_to_diagnostic(e: &Rich<'_, Token<'_>, Span>, tokens: &[(Token<'_>, Span)], src: &str) -> Diagnostic {
    let span = *e.span();
    match e.reason() {
        RichReason::Custom(msg) => Diagnostic::error("syntax", msg.clone()).at(span, "here"),
        RichReason::ExpectedFound { .. } => {
            let found = e.found().map_or("the end of the file".to_string(), |t| t.describe());
            let mut expected: Vec<String> = e
                .expected()
                .filter_map(|p| match p {
                    RichPattern::Token(t) => Some(t.describe()),
                    RichPattern::Label(l) => Some(l.to_string()),
                    RichPattern::Identifier(i) => Some(format!("`{i}`")),
                    RichPattern::EndOfInput => Some("the end of the file".into()),
                    _ => None,
                })
                .collect();
            // `-` and `a name` are implied by `an expression`; listing them is noise.
            if expected.iter().any(|x| x == "an expression") {
                expected.retain(|x| x != "`-`" && x != "a name");
            }
            expected.sort();
            expected.dedup();
            let want = match expected.len() {
                0 => "something else".to_string(),
                1 => expected[0].clone(),
                n => format!("{} or {}", expected[..n - 1].join(", "), expected[n - 1]),
            };
            // A bracket left open: when the next token is on a later line (or there is none),
            // the mistake is at the end of the line before, and the user needs to see the
            // bracket that is open.
            let (open, prev) = open_bracket_before(tokens, span.start as usize);
            if let (Some((open_tok, open_span)), Some((_, prev_span))) = (open, prev) {
                let closer = match open_tok {
                    Token::LParen => "`)`",
                    Token::LBracket => "`]`",
                    _ => "`}`",
                };
                let between = &src[prev_span.end as usize..(span.start as usize).max(prev_span.end as usize)];
                if expected.iter().any(|x| x == closer) && (e.found().is_none() || between.contains('\n')) {
                    let end = Span::new(span.file, prev_span.end as usize..prev_span.end as usize);
                    let line = src[..open_span.start as usize].matches('\n').count() + 1;
                    return Diagnostic::error(
                        "syntax",
                        format!("expected {closer} to close the {} on line {line}, found {found}", open_tok.describe()),
                    )
                    .at(end, format!("expected {want} here"))
                    .with(*open_span, "this bracket is never closed");
                }
            }
            let mut d = Diagnostic::error("syntax", format!("expected {want}, found {found}")).at(span, format!("expected {want}"));
            for (ctx, ctx_span) in e.contexts() {
                if let RichPattern::Label(l) = ctx {
                    d = d.with(*ctx_span, format!("while parsing this {l}"));
                }
            }
            d
        }
    }
}

/// sRGB hex digits to linear RGB.
fn parse_color(text: &str) -> Option<[f64; 3]> {
    let hex = &text[1..];
    let digit = |c: u8| (c as char).to_digit(16).map(f64::from);
    let bytes = hex.as_bytes();
    let srgb: [f64; 3] = match bytes.len() {
        3 => [digit(bytes[0])? * 17.0, digit(bytes[1])? * 17.0, digit(bytes[2])? * 17.0],
        6 => [
            digit(bytes[0])? * 16.0 + digit(bytes[1])?,
            digit(bytes[2])? * 16.0 + digit(bytes[3])?,
            digit(bytes[4])? * 16.0 + digit(bytes[5])?,
        ],
        _ => return None,
    };
    Some(srgb.map(|c| {
        let c = c / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    }))
}

fn ident<'t, 's: 't, I>() -> impl Parser<'t, I, Ident, Extra<'t, 's>> + Clone
where
    I: ValueInput<'t, Token = Token<'s>, Span = Span>,
{
    select! { Token::Ident(s) => s.to_string() }.map_with(|node, e| Spanned { node, span: e.span() }).labelled("a name")
}

/// A name after `.`: keywords are ordinary method names there.
fn member_name<'t, 's: 't, I>() -> impl Parser<'t, I, Ident, Extra<'t, 's>> + Clone
where
    I: ValueInput<'t, Token = Token<'s>, Span = Span>,
{
    any()
        .try_map(|t: Token<'s>, span| match t {
            Token::Ident(s) => Ok(s.to_string()),
            other => other.keyword_text().map(str::to_string).ok_or_else(|| Rich::custom(span, "")),
        })
        .map_with(|node, e| Spanned { node, span: e.span() })
        .labelled("a method or swizzle name")
}

/// `keyword name = expr`, as in `let` (in a block or at top level) and `param`.
fn binding<'t, 's: 't, I, P>(keyword: Token<'s>, expr: P) -> impl Parser<'t, I, (Ident, Expr), Extra<'t, 's>> + Clone
where
    I: ValueInput<'t, Token = Token<'s>, Span = Span>,
    P: Parser<'t, I, Expr, Extra<'t, 's>> + Clone,
{
    just(keyword).ignore_then(ident()).then_ignore(just(Token::Eq)).then(expr)
}

/// A `{ … }` block of shape children, lets and loops, over a given expression parser.
fn block_parser<'t, 's: 't, I, P>(expr: P) -> impl Parser<'t, I, Block, Extra<'t, 's>> + Clone
where
    I: ValueInput<'t, Token = Token<'s>, Span = Span>,
    P: Parser<'t, I, Expr, Extra<'t, 's>> + Clone + 't,
{
    recursive(move |block: Recursive<dyn Parser<'t, I, Block, Extra<'t, 's>>>| {
        let separator = select! { Token::Comma => (), Token::Semi => () }.repeated();
        let let_item = binding(Token::Let, expr.clone()).map(|(name, value)| BlockItem::Let { name, value });
        let for_item = just(Token::For)
            .ignore_then(ident())
            .then_ignore(just(Token::In))
            .then(expr.clone())
            .then_ignore(just(Token::DotDot))
            .then(expr.clone())
            .then(block.clone())
            .map_with(|(((var, start), end), body), e| BlockItem::For { var, start, end, body, span: e.span() });
        let block_item = choice((let_item, for_item, expr.clone().map(BlockItem::Expr))).boxed();
        separator
            .clone()
            .ignore_then(block_item.then_ignore(separator).repeated().collect::<Vec<_>>())
            .delimited_by(just(Token::LBrace), just(Token::RBrace))
            .map_with(|items, e| Block { items, span: e.span() })
            .recover_with(via_parser(nested_delimiters(
                Token::LBrace,
                Token::RBrace,
                [(Token::LParen, Token::RParen), (Token::LBracket, Token::RBracket)],
                |span| Block { items: vec![], span },
            )))
            .labelled("a block")
            .boxed()
    })
}

fn expr_parser<'t, 's: 't, I>() -> (impl Parser<'t, I, Expr, Extra<'t, 's>> + Clone, impl Parser<'t, I, Block, Extra<'t, 's>> + Clone)
where
    I: ValueInput<'t, Token = Token<'s>, Span = Span>,
{
    let expr = recursive(|expr: Recursive<dyn Parser<'t, I, Expr, Extra<'t, 's>>>| {
        // Built from the closure's handle on `expr`, which chumsky holds weakly: no Rc cycle, so
        // no memory leaks per parse (a `declare`/`define` pair would leak the parser graph).
        let block = block_parser(expr.clone());
        let args = ident()
            .then_ignore(just(Token::Colon))
            .or_not()
            .then(expr.clone())
            .map(|(name, value)| Arg { name, value })
            .separated_by(just(Token::Comma))
            .allow_trailing()
            .collect::<Vec<_>>()
            .delimited_by(just(Token::LParen), just(Token::RParen))
            .recover_with(via_parser(nested_delimiters(
                Token::LParen,
                Token::RParen,
                [(Token::LBracket, Token::RBracket), (Token::LBrace, Token::RBrace)],
                |_| Vec::new(),
            )))
            .labelled("arguments")
            .boxed();

        let number = select! { Token::Number(s) => s }.validate(|s: &str, e, emitter| {
            let v: f64 = s.parse().unwrap_or(f64::NAN);
            if !v.is_finite() {
                emitter.emit(Rich::custom(e.span(), format!("number `{s}` is too large for a float")));
            }
            ExprKind::Number(v)
        });
        let color = select! { Token::Color(s) => s }.validate(|s: &str, e, emitter| match parse_color(s) {
            Some(c) => ExprKind::Color(c),
            None => {
                emitter.emit(Rich::custom(e.span(), format!("`{s}` is not a colour: write `#rgb` or `#rrggbb` with hexadecimal digits")));
                ExprKind::Error
            }
        });
        let boolean = select! { Token::True => ExprKind::Bool(true), Token::False => ExprKind::Bool(false) };
        let string = select! { Token::Str(s) => ExprKind::Str(s.to_string()) };
        let vector = expr
            .clone()
            .separated_by(just(Token::Comma))
            .allow_trailing()
            .collect::<Vec<_>>()
            .delimited_by(just(Token::LBracket), just(Token::RBracket))
            .map(ExprKind::Vector)
            .recover_with(via_parser(nested_delimiters(
                Token::LBracket,
                Token::RBracket,
                [(Token::LParen, Token::RParen), (Token::LBrace, Token::RBrace)],
                |_| ExprKind::Error,
            )));
        // Only the block shapes take a `{ … }` after their name, so that `for i in 0..n { … }` and a
        // name followed by the next child's block never read as one call.
        let block_callee =
            select! { Token::Ident(s) if BLOCK_CALLS.contains(&s) => s.to_string() }.map_with(|node, e| Spanned { node, span: e.span() });
        let block_call = block_callee.then(args.clone().or_not()).then(block.clone().or_not()).map(|((callee, args), block)| {
            if args.is_none() && block.is_none() { ExprKind::Name(callee.node) } else { ExprKind::Call { callee, args, block } }
        });
        let plain_call = ident().then(args.clone().or_not()).map(|(callee, args)| match args {
            None => ExprKind::Name(callee.node),
            Some(args) => ExprKind::Call { callee, args: Some(args), block: None },
        });
        let call = block_call.or(plain_call);
        let atom = choice((number, color, boolean, string, vector, call))
            .map_with(|kind, e| Expr { kind, span: e.span() })
            .or(expr.clone().delimited_by(just(Token::LParen), just(Token::RParen)))
            .recover_with(via_parser(nested_delimiters(
                Token::LParen,
                Token::RParen,
                [(Token::LBracket, Token::RBracket), (Token::LBrace, Token::RBrace)],
                |span| Expr { kind: ExprKind::Error, span },
            )))
            .labelled("an expression")
            .boxed();

        let postfix = atom
            .foldl_with(just(Token::Dot).ignore_then(member_name()).then(args.or_not()).repeated(), |recv, (name, args), e| {
                let receiver = Box::new(recv);
                let kind = match args {
                    Some(args) => ExprKind::Method { receiver, name, args },
                    None => ExprKind::Member { receiver, name },
                };
                Expr { kind, span: e.span() }
            })
            .boxed();

        let unary = just(Token::Minus)
            .map_with(|_, e| e.span())
            .repeated()
            .foldr_with(postfix, |op_span: Span, rhs: Expr, _| {
                let span = op_span.to(rhs.span);
                Expr { kind: ExprKind::Neg(Box::new(rhs)), span }
            })
            .boxed();

        fn level<'t, 's: 't, I, P, O>(operand: P, ops: O) -> impl Parser<'t, I, Expr, Extra<'t, 's>> + Clone
        where
            I: ValueInput<'t, Token = Token<'s>, Span = Span>,
            P: Parser<'t, I, Expr, Extra<'t, 's>> + Clone,
            O: Parser<'t, I, BinOp, Extra<'t, 's>> + Clone,
        {
            operand.clone().foldl_with(ops.then(operand).repeated(), |a: Expr, (op, b): (BinOp, Expr), e| Expr {
                kind: ExprKind::Binary(op, Box::new(a), Box::new(b)),
                span: e.span(),
            })
        }
        let product = level(unary, select! { Token::Star => BinOp::Mul, Token::Slash => BinOp::Div, Token::Percent => BinOp::Mod }).boxed();
        let sum = level(product, select! { Token::Plus => BinOp::Add, Token::Minus => BinOp::Sub }).boxed();
        let inter = level(sum, select! { Token::Amp => BinOp::Intersect }).boxed();
        level(inter, select! { Token::Pipe => BinOp::Union }).boxed()
    });

    let block = block_parser(expr.clone());
    (expr, block)
}

fn file_parser<'t, 's: 't, I>() -> impl Parser<'t, I, File, Extra<'t, 's>>
where
    I: ValueInput<'t, Token = Token<'s>, Span = Span>,
{
    let (expr, block) = expr_parser();

    let fields = ident()
        .then_ignore(just(Token::Colon))
        .then(expr.clone())
        .map(|(key, value)| Setting { key, value })
        .separated_by(just(Token::Comma))
        .allow_trailing()
        .collect::<Vec<_>>()
        .delimited_by(just(Token::LBrace), just(Token::RBrace))
        .recover_with(via_parser(nested_delimiters(
            Token::LBrace,
            Token::RBrace,
            [(Token::LParen, Token::RParen), (Token::LBracket, Token::RBracket)],
            |_| Vec::new(),
        )))
        .boxed();

    let import = just(Token::Import)
        .ignore_then(select! { Token::Str(s) => s.to_string() }.map_with(|node, e| Spanned { node, span: e.span() }))
        .map(|path| ItemKind::Import { path });
    let let_ = binding(Token::Let, expr.clone()).map(|(name, value)| ItemKind::Let { name, value });
    let param = binding(Token::Param, expr.clone())
        .then_ignore(just(Token::In))
        .then(expr.clone())
        .then_ignore(just(Token::DotDot))
        .then(expr.clone())
        .map(|(((name, default), min), max)| ItemKind::Param { name, default, min, max });
    let fn_param = ident().then(just(Token::Eq).ignore_then(expr.clone()).or_not()).map(|(name, default)| FnParam { name, default });
    let fn_ = just(Token::Fn)
        .ignore_then(ident())
        .then(
            fn_param
                .separated_by(just(Token::Comma))
                .allow_trailing()
                .collect::<Vec<_>>()
                .delimited_by(just(Token::LParen), just(Token::RParen)),
        )
        .then_ignore(just(Token::Eq))
        .then(expr.clone())
        .map(|((name, params), body)| ItemKind::Fn { name, params, body });
    let material =
        just(Token::Material).ignore_then(ident()).then(fields.clone()).map(|(name, fields)| ItemKind::Material { name, fields });
    let camera = just(Token::Camera).ignore_then(fields.clone()).map(|fields| ItemKind::Camera { fields });
    let light = just(Token::Light).ignore_then(fields.clone()).map(|fields| ItemKind::Light { fields });
    let render = just(Token::Render).ignore_then(fields.clone()).map(|fields| ItemKind::Render { fields });
    // `sky` is not reserved (programs may name things `sky`): a name `sky` followed by settings.
    let sky = select! { Token::Ident(s) if s == "sky" => () }.ignore_then(fields.clone()).map(|fields| ItemKind::Sky { fields });
    let volume = select! { Token::Ident(s) if s == "volume" => () }.ignore_then(fields).map(|fields| ItemKind::Volume { fields });
    let scene = just(Token::Scene).ignore_then(block).map(|body| ItemKind::Scene { body });

    let item_start = select! {
        Token::Import => (), Token::Let => (), Token::Param => (), Token::Fn => (), Token::Material => (),
        Token::Camera => (), Token::Light => (), Token::Render => (), Token::Scene => (),
    };
    let item = choice((import, let_, param, fn_, material, camera, light, render, sky, volume, scene))
        .map_with(|kind, e| Some(Item { kind, span: e.span() }))
        .labelled("an item (`let`, `fn`, `param`, `import`, `material`, `camera`, `light`, `render`, `sky`, `volume` or `scene`)")
        // A broken item is skipped up to the next item keyword; its error is kept and parsing goes on.
        .recover_with(via_parser(any().then(any().and_is(item_start.not()).repeated()).to(None)));
    item.repeated()
        .collect::<Vec<_>>()
        .then_ignore(end())
        .map(|items| File { items: items.into_iter().flatten().collect(), unparsed_names: vec![] })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contextual_items_start_items_and_stay_names() {
        for word in CONTEXTUAL_ITEMS {
            let (file, diags) = parse(FileId(0), &format!("{word} {{ color: 1 }}\nlet x = {word}\n"));
            assert!(diags.is_empty(), "{word}: {diags:?}");
            assert_eq!(file.items.len(), 2, "{word}");
        }
    }
}
