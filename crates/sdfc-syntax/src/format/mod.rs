//! `sdfc fmt`: the one canonical layout of a `.sdf` file (book, Editor support).
//!
//! The AST is printed through `doc`'s layout engine, with the comments ([`comments`]) put back
//! where they were written and blank lines between items kept (collapsed to one). Numbers and
//! strings keep the text the user wrote (`.5` is written `0.5`, colours in lower case), so values
//! never pass through a float conversion. A file with syntax errors is refused.
//!
//! Invariant, checked on every call before the text is returned: the output parses to the same
//! AST (spans aside) and holds the same comments in the same order. A layout that would break
//! either is an internal error, never a rewritten file.

mod comments;
mod doc;

use crate::ast::*;
use crate::diagnostic::{Diagnostic, has_errors};
use crate::span::{FileId, Span};
use comments::Comment;
use doc::{Doc, concat, group, nest, text};

pub use comments::comments;

/// The line width the layout aims for.
pub const WIDTH: usize = 100;

/// Formats `src` (file `file`, for the diagnostics). Errors when the file does not parse.
pub fn format(file: FileId, src: &str) -> Result<String, Vec<Diagnostic>> {
    let (ast, diags) = crate::parse(file, src);
    if has_errors(&diags) {
        return Err(diags);
    }
    let mut printer = Printer { src, comments: comments::comments(src), next: 0 };
    let doc = printer.file(&ast);
    let out = doc::print(&doc, WIDTH);
    let out = if ast.items.is_empty() && printer.comments.is_empty() { String::new() } else { out };
    // The proof that nothing was lost: same tree, same comments.
    let (again, again_diags) = crate::parse(file, &out);
    let same_comments = comments::comments(&out).iter().map(|c| &c.text).eq(printer.comments.iter().map(|c| &c.text));
    if has_errors(&again_diags) || shape(&again) != shape(&ast) || !same_comments {
        return Err(vec![
            Diagnostic::error("internal", "the formatter's layout of this file would change its meaning; it was left as it is")
                .note("note: this is a bug in sdfc fmt; please report it with the file"),
        ]);
    }
    Ok(out)
}

/// The AST as text with every span left out: two files have the same meaning to the compiler
/// exactly when their shapes are equal.
pub fn shape(file: &File) -> String {
    let debug = format!("{:?}", file.items);
    // Spans print as ` @ a..b` (Spanned) and `span: a..b` (nodes).
    let mut out = String::with_capacity(debug.len());
    let mut rest = debug.as_str();
    while let Some(i) = rest.find("..") {
        let before = &rest[..i];
        let digits_before = before.len() - before.trim_end_matches(|c: char| c.is_ascii_digit()).len();
        let after = &rest[i + 2..];
        let digits_after = after.len() - after.trim_start_matches(|c: char| c.is_ascii_digit()).len();
        if digits_before > 0 && digits_after > 0 {
            out.push_str(&before[..before.len() - digits_before]);
            out.push('_');
            rest = &after[digits_after..];
        } else {
            out.push_str(&rest[..i + 2]);
            rest = after;
        }
    }
    out.push_str(rest);
    out
}

struct Printer<'s> {
    src: &'s str,
    comments: Vec<Comment>,
    next: usize,
}

/// Operator precedence for parentheses: higher binds tighter (contract §3).
fn prec(e: &Expr) -> u8 {
    match &e.kind {
        ExprKind::Binary(op, ..) => binop_prec(*op),
        ExprKind::Neg(_) => 5,
        ExprKind::Method { .. } | ExprKind::Member { .. } => 6,
        _ => 7,
    }
}

fn binop_prec(op: BinOp) -> u8 {
    match op {
        BinOp::Union => 1,
        BinOp::Intersect => 2,
        BinOp::Add | BinOp::Sub => 3,
        BinOp::Mul | BinOp::Div | BinOp::Mod => 4,
    }
}

/// The first character `expr` prints as, to know when two block items need a separator.
fn first_char(e: &Expr) -> char {
    match &e.kind {
        ExprKind::Neg(_) => '-',
        ExprKind::Binary(op, l, _) => {
            if prec(l) < binop_prec(*op) {
                '('
            } else {
                first_char(l)
            }
        }
        ExprKind::Method { receiver, .. } | ExprKind::Member { receiver, .. } => {
            if prec(receiver) < 6 || matches!(receiver.kind, ExprKind::Number(_)) { '(' } else { first_char(receiver) }
        }
        ExprKind::Vector(_) => '[',
        _ => 'a',
    }
}

/// Whether `expr` prints ending in a bare name, which a following `(` would turn into a call.
fn ends_in_name(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Name(_) | ExprKind::Member { .. } => true,
        ExprKind::Binary(op, _, r) => prec(r) > binop_prec(*op) && ends_in_name(r),
        ExprKind::Neg(x) => prec(x) >= 5 && ends_in_name(x),
        _ => false,
    }
}

fn block_item_start(item: &BlockItem) -> usize {
    match item {
        BlockItem::Let { name, .. } => name.span.start as usize,
        BlockItem::For { span, .. } => span.start as usize,
        BlockItem::Expr(e) => e.span.start as usize,
    }
}

fn block_item_end(item: &BlockItem) -> usize {
    match item {
        BlockItem::Let { value, .. } => value.span.end as usize,
        BlockItem::For { span, .. } => span.end as usize,
        BlockItem::Expr(e) => e.span.end as usize,
    }
}

impl Printer<'_> {
    fn slice(&self, span: Span) -> &str {
        &self.src[span.range()]
    }

    fn newlines(&self, from: usize, to: usize) -> usize {
        let to = to.min(self.src.len());
        if from >= to { 0 } else { self.src[from..to].matches('\n').count() }
    }

    /// Comments before `pos` not yet printed, inline: a line comment ends its line (and breaks
    /// every group around it); a block comment is followed by a space, or by a newline where the
    /// source had one.
    fn inline(&mut self, pos: usize) -> Doc {
        let mut docs = Vec::new();
        while let Some(c) = self.comments.get(self.next).filter(|c| c.start < pos).cloned() {
            self.next += 1;
            docs.push(text(c.text.clone()));
            if c.line {
                docs.extend([Doc::BreakParent, Doc::Hard]);
            } else if self.newlines(c.end, self.skip_spaces(c.end)) > 0 {
                docs.extend([Doc::BreakParent, Doc::Hard]);
            } else {
                docs.push(text(" "));
            }
        }
        concat(docs)
    }

    fn skip_spaces(&self, from: usize) -> usize {
        from + self.src[from..].len() - self.src[from..].trim_start_matches([' ', '\t', '\r', '\n']).len()
    }

    /// Comments before `pos`, each on its own line, with one blank line where the source had one
    /// or more (from `cursor`, the end of what was printed before them). Returns the doc and
    /// whether a blank line belongs before what comes at `pos`.
    fn lines_before(&mut self, mut cursor: usize, pos: usize, first: bool) -> Doc {
        let mut docs = Vec::new();
        let mut at_start = first;
        while let Some(c) = self.comments.get(self.next).filter(|c| c.start < pos).cloned() {
            self.next += 1;
            if !at_start && self.newlines(cursor, c.start) >= 2 {
                docs.push(Doc::Hard);
            }
            docs.extend([text(c.text.clone()), Doc::BreakParent, Doc::Hard]);
            cursor = c.end;
            at_start = false;
        }
        if !at_start && self.newlines(cursor, pos) >= 2 {
            docs.push(Doc::Hard);
        }
        concat(docs)
    }

    /// Comments after `end` on the same source line (and before `limit`), printed after it.
    fn trailing(&mut self, end: usize, limit: usize) -> (Doc, usize) {
        let mut docs = Vec::new();
        let mut cursor = end;
        while let Some(c) = self.comments.get(self.next).filter(|c| c.start < limit && self.newlines(cursor, c.start) == 0).cloned() {
            self.next += 1;
            docs.extend([text(" "), text(c.text.clone())]);
            if c.line {
                docs.push(Doc::BreakParent);
            }
            cursor = c.end;
        }
        (concat(docs), cursor)
    }

    /// Comments before `pos` left inside a list or block after its last element, each on a line.
    fn dangling(&mut self, pos: usize) -> Doc {
        let mut docs = Vec::new();
        while let Some(c) = self.comments.get(self.next).filter(|c| c.start < pos).cloned() {
            self.next += 1;
            docs.extend([Doc::BreakParent, Doc::Hard, text(c.text.clone())]);
        }
        concat(docs)
    }

    fn file(&mut self, file: &File) -> Doc {
        let mut docs = Vec::new();
        let mut cursor = 0;
        for (i, item) in file.items.iter().enumerate() {
            let start = item.span.start as usize;
            if i > 0 {
                docs.push(Doc::Hard);
            }
            docs.push(self.lines_before(cursor, start, i == 0));
            docs.push(self.item(item));
            let limit = file.items.get(i + 1).map_or(self.src.len(), |n| n.span.start as usize);
            let (trail, end) = self.trailing(item.span.end as usize, limit);
            docs.push(trail);
            cursor = end;
        }
        if self.next < self.comments.len() {
            if !file.items.is_empty() {
                docs.push(Doc::Hard);
            }
            docs.push(self.lines_before(cursor, self.src.len() + 1, file.items.is_empty()));
        }
        concat(docs)
    }

    fn item(&mut self, item: &Item) -> Doc {
        let close = (item.span.end as usize).saturating_sub(1);
        match &item.kind {
            ItemKind::Import { path } => {
                let lead = self.inline(path.span.start as usize);
                concat(vec![text("import "), lead, text(self.slice(path.span).to_string())])
            }
            ItemKind::Let { name, value } => concat(vec![text("let "), self.ident(name), text(" = "), self.expr(value)]),
            ItemKind::Param { name, default, min, max } => concat(vec![
                text("param "),
                self.ident(name),
                text(" = "),
                self.expr(default),
                text(" in "),
                self.expr(min),
                text(".."),
                self.expr(max),
            ]),
            ItemKind::Fn { name, params, body } => {
                let name = self.ident(name);
                let params = self.list(
                    params,
                    "(",
                    ")",
                    false,
                    body.span.start as usize,
                    |p| (p.name.span.start as usize, p.default.as_ref().map_or(p.name.span.end, |d| d.span.end) as usize),
                    |pr, p| match &p.default {
                        None => pr.ident(&p.name),
                        Some(d) => concat(vec![pr.ident(&p.name), text(" = "), pr.expr(d)]),
                    },
                );
                concat(vec![text("fn "), name, params, text(" = "), self.expr(body)])
            }
            ItemKind::Material { name, fields } => concat(vec![text("material "), self.ident(name), text(" "), self.fields(fields, close)]),
            ItemKind::Camera { fields } => concat(vec![text("camera "), self.fields(fields, close)]),
            ItemKind::Light { fields } => concat(vec![text("light "), self.fields(fields, close)]),
            ItemKind::Render { fields } => concat(vec![text("render "), self.fields(fields, close)]),
            ItemKind::Sky { fields } => concat(vec![text("sky "), self.fields(fields, close)]),
            ItemKind::Volume { fields } => concat(vec![text("volume "), self.fields(fields, close)]),
            ItemKind::Scene { body } => concat(vec![text("scene "), self.block(body)]),
        }
    }

    fn ident(&mut self, id: &Ident) -> Doc {
        let lead = self.inline(id.span.start as usize);
        concat(vec![lead, text(id.node.clone())])
    }

    fn fields(&mut self, fields: &[Setting], close: usize) -> Doc {
        self.list(
            fields,
            "{",
            "}",
            true,
            close,
            |f| (f.key.span.start as usize, f.value.span.end as usize),
            |pr, f| concat(vec![pr.ident(&f.key), text(": "), pr.expr(&f.value)]),
        )
    }

    #[allow(clippy::too_many_arguments)]
    /// A bracketed, comma-separated list: on one line when it fits (`spaced` puts spaces inside
    /// the brackets), else one element per line with a trailing comma.
    fn list<T>(
        &mut self,
        elems: &[T],
        open: &str,
        close: &str,
        spaced: bool,
        close_pos: usize,
        span_of: fn(&T) -> (usize, usize),
        doc_of: fn(&mut Self, &T) -> Doc,
    ) -> Doc {
        let edge = || if spaced { Doc::Line } else { Doc::Soft };
        if elems.is_empty() {
            let inner = self.dangling(close_pos);
            return match inner {
                Doc::Concat(ref d) if d.is_empty() => text(format!("{open}{close}")),
                inner => concat(vec![text(open.to_string()), nest(inner), Doc::Hard, text(close.to_string())]),
            };
        }
        let mut inner = vec![edge()];
        for (i, e) in elems.iter().enumerate() {
            let (start, end) = span_of(e);
            inner.push(self.inline(start));
            inner.push(doc_of(self, e));
            let last = i + 1 == elems.len();
            inner.push(if last { Doc::IfBroken(",") } else { text(",") });
            let limit = elems.get(i + 1).map_or(close_pos, |n| span_of(n).0);
            inner.push(self.trailing(end, limit).0);
            if !last {
                inner.push(Doc::Line);
            }
        }
        inner.push(self.dangling(close_pos));
        group(concat(vec![text(open.to_string()), nest(concat(inner)), edge(), text(close.to_string())]))
    }

    /// A block of shapes: one item per line.
    fn block(&mut self, block: &Block) -> Doc {
        let close = (block.span.end as usize).saturating_sub(1);
        if block.items.is_empty() {
            let inner = self.dangling(close);
            return match inner {
                Doc::Concat(ref d) if d.is_empty() => text("{}"),
                inner => concat(vec![text("{"), nest(inner), Doc::Hard, text("}")]),
            };
        }
        let mut inner = Vec::new();
        let mut cursor = block.span.start as usize + 1;
        for (i, item) in block.items.iter().enumerate() {
            let start = block_item_start(item);
            inner.push(Doc::Hard);
            inner.push(self.lines_before(cursor, start, i == 0));
            inner.push(self.block_item(item));
            // Without a separator, `a` then `(b)` would read as the call `a(b)`, and `a` then `-b`
            // as `a - b`.
            if let Some(next) = block.items.get(i + 1) {
                let next_char = match next {
                    BlockItem::Expr(e) => first_char(e),
                    _ => 'a',
                };
                let ends_name = match item {
                    BlockItem::Expr(e) | BlockItem::Let { value: e, .. } => ends_in_name(e),
                    BlockItem::For { .. } => false,
                };
                if next_char == '-' || (next_char == '(' && ends_name) {
                    inner.push(text(";"));
                }
            }
            let limit = block.items.get(i + 1).map_or(close, block_item_start);
            let (trail, end) = self.trailing(block_item_end(item), limit);
            inner.push(trail);
            cursor = end;
        }
        inner.push(self.dangling(close));
        concat(vec![text("{"), nest(concat(inner)), Doc::Hard, text("}")])
    }

    fn block_item(&mut self, item: &BlockItem) -> Doc {
        match item {
            BlockItem::Let { name, value } => concat(vec![text("let "), self.ident(name), text(" = "), self.expr(value)]),
            BlockItem::For { var, start, end, body, .. } => concat(vec![
                text("for "),
                self.ident(var),
                text(" in "),
                self.expr(start),
                text(".."),
                self.expr(end),
                text(" "),
                self.block(body),
            ]),
            BlockItem::Expr(e) => self.expr(e),
        }
    }

    fn args(&mut self, args: &[Arg], close_pos: usize) -> Doc {
        self.list(
            args,
            "(",
            ")",
            false,
            close_pos,
            |a| (a.name.as_ref().map_or(a.value.span.start, |n| n.span.start) as usize, a.value.span.end as usize),
            |pr, a| {
                // An argument holding a block (`value { … }`, a shape block) puts every argument
                // on a line of its own, the block indented once under its call.
                let lead = if holds_block(&a.value) { Doc::BreakParent } else { concat(vec![]) };
                match &a.name {
                    None => concat(vec![lead, pr.expr(&a.value)]),
                    Some(n) => concat(vec![lead, pr.ident(n), text(": "), pr.expr(&a.value)]),
                }
            },
        )
    }

    /// `e`, in parentheses when its precedence is below `min`.
    fn operand(&mut self, e: &Expr, min: u8) -> Doc {
        if prec(e) < min { concat(vec![text("("), self.expr(e), text(")")]) } else { self.expr(e) }
    }

    fn expr(&mut self, e: &Expr) -> Doc {
        let lead = self.inline(e.span.start as usize);
        let body = match &e.kind {
            ExprKind::Number(_) => {
                let s = self.slice(e.span);
                let mut s = if s.starts_with('.') { format!("0{s}") } else { s.to_string() };
                if s.ends_with('.') {
                    s.push('0');
                }
                text(s)
            }
            ExprKind::Bool(b) => text(if *b { "true" } else { "false" }),
            ExprKind::Str(_) => text(self.slice(e.span).to_string()),
            ExprKind::Color(_) => text(self.slice(e.span).to_ascii_lowercase()),
            ExprKind::Name(n) => text(n.clone()),
            ExprKind::Error => text(self.slice(e.span).to_string()),
            ExprKind::Vector(items) => self.list(
                items,
                "[",
                "]",
                false,
                (e.span.end as usize).saturating_sub(1),
                |x| (x.span.start as usize, x.span.end as usize),
                |pr, x| pr.expr(x),
            ),
            ExprKind::Neg(x) => concat(vec![text("-"), self.operand(x, 5)]),
            ExprKind::Binary(op, ..) => {
                let level = binop_prec(*op);
                // The left-nested chain of one precedence level, printed as one group.
                let mut rights = Vec::new();
                let mut left = e;
                while let ExprKind::Binary(op, l, r) = &left.kind {
                    if binop_prec(*op) != level {
                        break;
                    }
                    rights.push((*op, r.as_ref()));
                    left = l;
                }
                rights.reverse();
                let first = self.operand(left, level);
                let mut rest = Vec::new();
                for (op, r) in rights {
                    rest.extend([Doc::Line, text(format!("{} ", op.symbol())), self.operand(r, level + 1)]);
                }
                group(concat(vec![first, nest(concat(rest))]))
            }
            ExprKind::Call { callee, args, block } => {
                let mut docs = vec![self.ident(callee)];
                if let Some(args) = args {
                    let close = match block {
                        Some(b) => b.span.start as usize,
                        None => (e.span.end as usize).saturating_sub(1),
                    };
                    docs.push(self.args(args, close));
                }
                if let Some(b) = block {
                    docs.extend([text(" "), self.block(b)]);
                }
                concat(docs)
            }
            ExprKind::Method { .. } | ExprKind::Member { .. } => self.chain(e),
        };
        concat(vec![lead, body])
    }

    /// `root.a(…).b(…)`: broken before each method call when it does not fit, if there are two
    /// or more; swizzles stay on their receiver.
    fn chain(&mut self, e: &Expr) -> Doc {
        let mut links = Vec::new();
        let mut root = e;
        loop {
            match &root.kind {
                ExprKind::Method { receiver, .. } | ExprKind::Member { receiver, .. } => {
                    links.push(root);
                    root = receiver;
                }
                _ => break,
            }
        }
        links.reverse();
        let methods = links.iter().filter(|l| matches!(l.kind, ExprKind::Method { .. })).count();
        let has_comment =
            |pr: &Self| pr.comments[pr.next..].iter().any(|c| c.start >= root.span.end as usize && c.start < e.span.end as usize);
        let breakable = methods >= 2 || has_comment(self);
        // `1.x` would lex as the number `1.` and a name: a number keeps its parentheses.
        let root_doc = if matches!(root.kind, ExprKind::Number(_)) {
            concat(vec![text("("), self.expr(root), text(")")])
        } else {
            self.operand(root, 6)
        };
        let mut rest = Vec::new();
        let name_start = |l: &Expr| match &l.kind {
            ExprKind::Method { name, .. } | ExprKind::Member { name, .. } => name.span.start as usize,
            _ => l.span.end as usize,
        };
        let limits: Vec<usize> = (0..links.len()).map(|i| links.get(i + 1).map_or(e.span.end as usize, |n| name_start(n))).collect();
        for (link, limit) in links.into_iter().zip(limits) {
            match &link.kind {
                ExprKind::Method { name, args, .. } => {
                    let lead = self.lines_in_chain(name.span.start as usize);
                    if breakable {
                        rest.push(Doc::Soft);
                    }
                    rest.extend([lead, text("."), text(name.node.clone())]);
                    rest.push(self.args(args, (link.span.end as usize).saturating_sub(1)));
                    // `.rotate(…) // why` keeps its comment on its line.
                    if limit < e.span.end as usize {
                        rest.push(self.trailing(link.span.end as usize, limit).0);
                    }
                }
                ExprKind::Member { name, .. } => {
                    let lead = self.inline(name.span.start as usize);
                    rest.extend([text("."), lead, text(name.node.clone())]);
                }
                _ => unreachable!("links are methods and members"),
            }
        }
        group(concat(vec![root_doc, nest(concat(rest))]))
    }

    /// Comments before a method in a chain: each on its own line, above the `.method`.
    fn lines_in_chain(&mut self, pos: usize) -> Doc {
        let mut docs = Vec::new();
        while let Some(c) = self.comments.get(self.next).filter(|c| c.start < pos).cloned() {
            self.next += 1;
            docs.extend([text(c.text.clone()), Doc::BreakParent, Doc::Hard]);
        }
        concat(docs)
    }
}

/// Whether `e` holds a `{ … }` block anywhere.
fn holds_block(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Call { block: Some(_), .. } => true,
        ExprKind::Call { args, .. } => args.iter().flatten().any(|a| holds_block(&a.value)),
        ExprKind::Method { receiver, args, .. } => holds_block(receiver) || args.iter().any(|a| holds_block(&a.value)),
        ExprKind::Member { receiver, .. } | ExprKind::Neg(receiver) => holds_block(receiver),
        ExprKind::Binary(_, a, b) => holds_block(a) || holds_block(b),
        ExprKind::Vector(items) => items.iter().any(holds_block),
        ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Color(_) | ExprKind::Str(_) | ExprKind::Name(_) | ExprKind::Error => false,
    }
}

#[cfg(test)]
mod tests;
