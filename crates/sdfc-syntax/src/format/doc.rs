//! A small Wadler-style document printer: the layout engine of `sdfc fmt`.
//!
//! A [`Doc`] describes text with optional line breaks; a [`Doc::Group`] is printed on one line when
//! what follows it up to the next forced break fits in the width, and broken otherwise. Every
//! group is measured where it starts, so a group inside a broken one gets its own chance to stay
//! flat. A [`Doc::BreakParent`] (left by a line comment) makes every group around it break.
//!
//! Written here rather than taken from the `pretty` crate because the formatter needs exactly two
//! things it lacks: text that appears only when its group breaks (trailing commas) and breaks that
//! comments force on every enclosing group; both are a few lines in a printer this size.

#[derive(Clone, Debug)]
pub enum Doc {
    Text(String),
    /// A space when flat, a newline when broken.
    Line,
    /// Nothing when flat, a newline when broken.
    Soft,
    /// Always a newline.
    Hard,
    /// Forces the groups around it to break (a line comment ends its line).
    BreakParent,
    /// Text printed only in a broken group (a trailing comma).
    IfBroken(&'static str),
    /// Its contents indented one level more after each newline.
    Nest(Box<Doc>),
    Group(Box<Doc>),
    Concat(Vec<Doc>),
}

pub const INDENT: usize = 4;

pub fn text(s: impl Into<String>) -> Doc {
    Doc::Text(s.into())
}

pub fn concat(docs: Vec<Doc>) -> Doc {
    Doc::Concat(docs)
}

pub fn nest(doc: Doc) -> Doc {
    Doc::Nest(Box::new(doc))
}

pub fn group(doc: Doc) -> Doc {
    Doc::Group(Box::new(doc))
}

#[derive(Clone, Copy, PartialEq)]
enum Mode {
    Flat,
    Break,
}

/// Prints `doc` within `width` columns. Lines end without trailing spaces.
pub fn print(doc: &Doc, width: usize) -> String {
    let mut out = String::new();
    let mut column = 0usize;
    let mut stack: Vec<(usize, Mode, &Doc)> = vec![(0, Mode::Break, doc)];
    while let Some((indent, mode, doc)) = stack.pop() {
        match doc {
            Doc::Text(s) => {
                out.push_str(s);
                column = match s.rfind('\n') {
                    Some(i) => s.len() - i - 1,
                    None => column + s.chars().count(),
                };
            }
            Doc::Line | Doc::Soft if mode == Mode::Flat => {
                if matches!(doc, Doc::Line) {
                    out.push(' ');
                    column += 1;
                }
            }
            Doc::Line | Doc::Soft | Doc::Hard => {
                while out.ends_with(' ') {
                    out.pop();
                }
                out.push('\n');
                out.extend(std::iter::repeat_n(' ', indent));
                column = indent;
            }
            Doc::BreakParent => {}
            Doc::IfBroken(s) => {
                if mode == Mode::Break {
                    out.push_str(s);
                    column += s.len();
                }
            }
            Doc::Nest(d) => stack.push((indent + INDENT, mode, d)),
            Doc::Group(d) => {
                // A line comment anywhere inside breaks the group, even past a forced newline
                // (where `fits` stops looking).
                let flat = !must_break(d) && fits(width.saturating_sub(column) as isize, (indent, Mode::Flat, d), &stack);
                stack.push((indent, if flat { Mode::Flat } else { Mode::Break }, d));
            }
            Doc::Concat(ds) => stack.extend(ds.iter().rev().map(|d| (indent, mode, d))),
        }
    }
    while out.ends_with(' ') || out.ends_with('\n') {
        out.pop();
    }
    out.push('\n');
    // Blank lines carry no indentation.
    out.lines().map(str::trim_end).collect::<Vec<_>>().join("\n") + "\n"
}

/// Whether `doc` holds a [`Doc::BreakParent`] or a text of several lines.
fn must_break(doc: &Doc) -> bool {
    match doc {
        Doc::BreakParent => true,
        Doc::Text(s) => s.contains('\n'),
        Doc::Nest(d) | Doc::Group(d) => must_break(d),
        Doc::Concat(ds) => ds.iter().any(must_break),
        _ => false,
    }
}

/// Whether `first` printed flat, followed by the rest of the stack up to its first newline, fits in
/// `left` columns.
fn fits(mut left: isize, first: (usize, Mode, &Doc), rest: &[(usize, Mode, &Doc)]) -> bool {
    let mut todo: Vec<(Mode, &Doc)> = vec![(first.1, first.2)];
    let mut rest = rest.iter().rev();
    loop {
        let (mode, doc) = match todo.pop() {
            Some(x) => x,
            None => match rest.next() {
                Some(&(_, m, d)) => (m, d),
                None => return true,
            },
        };
        match doc {
            Doc::Text(s) => {
                if s.contains('\n') {
                    return false;
                }
                left -= s.chars().count() as isize;
            }
            Doc::Line if mode == Mode::Flat => left -= 1,
            Doc::Soft if mode == Mode::Flat => {}
            Doc::Line | Doc::Soft | Doc::Hard => return left >= 0,
            Doc::BreakParent => {
                if mode == Mode::Flat {
                    return false;
                }
            }
            Doc::IfBroken(s) => {
                if mode == Mode::Break {
                    left -= s.len() as isize;
                }
            }
            Doc::Nest(d) => todo.push((mode, d)),
            // Inside the measured group everything is flat; the rest keeps the mode it was given.
            Doc::Group(d) => todo.push((mode, d)),
            Doc::Concat(ds) => todo.extend(ds.iter().rev().map(|d| (mode, d))),
        }
        if left < 0 {
            return false;
        }
    }
}
