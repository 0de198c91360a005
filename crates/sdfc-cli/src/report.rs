//! Rendering diagnostics for people (ariadne) and for tools (short lines, JSON).

use crate::loader::Files;
use ariadne::{Color, Config, IndexType, Label, Report, ReportKind};
use sdfc_syntax::{Diagnostic, Severity, Span};
use std::io::Write;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Source excerpts with the spans underlined.
    Human,
    /// One `file:line:col: severity: message` line per diagnostic.
    Short,
    /// One JSON object per line.
    Json,
}

#[derive(Clone, Copy)]
pub struct Reporter {
    pub format: Format,
    pub color: bool,
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..text.floor_char_boundary(offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn json_str(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

impl Reporter {
    pub fn emit(&self, files: &Files, diags: &[Diagnostic], w: &mut dyn Write) {
        // One source cache for the whole report, not one per diagnostic.
        let mut cache = ariadne::sources(files.files.iter().map(|f| (f.name.clone(), f.text.clone())));
        for d in diags {
            let _ = match self.format {
                Format::Human => self.human(files, d, &mut cache, w),
                Format::Short => self.short(files, d, w),
                Format::Json => self.json(files, d, w),
            };
        }
    }

    /// One diagnostic as a JSON value for the preview page: where (file, line, column), how bad,
    /// the message and the notes.
    pub fn to_json_value(&self, files: &Files, d: &Diagnostic) -> serde_json::Value {
        let sev = if d.severity == Severity::Error { "error" } else { "warning" };
        let (file, line, column) = d.primary_span().map_or((String::new(), 0, 0), |s| self.location(files, s));
        serde_json::json!({ "file": file, "line": line, "column": column, "severity": sev, "message": d.message, "notes": d.notes })
    }

    fn location(&self, files: &Files, span: Span) -> (String, usize, usize) {
        let f = files.get(span.file);
        let (l, c) = line_col(&f.text, span.start as usize);
        (f.name.clone(), l, c)
    }

    fn short(&self, files: &Files, d: &Diagnostic, w: &mut dyn Write) -> std::io::Result<()> {
        let sev = if d.severity == Severity::Error { "error" } else { "warning" };
        match d.primary_span() {
            Some(s) => {
                let (f, l, c) = self.location(files, s);
                writeln!(w, "{f}:{l}:{c}: {sev}: {}", d.message)?;
                // The help and notes follow on lines of their own at the same place, as
                // compilers' one-line formats print them, so that editors attach them.
                for n in &d.notes {
                    writeln!(w, "{f}:{l}:{c}: {}", note_line(n))?;
                }
                Ok(())
            }
            None => {
                writeln!(w, "{sev}: {}", d.message)?;
                for n in &d.notes {
                    writeln!(w, "{}", note_line(n))?;
                }
                Ok(())
            }
        }
    }

    fn json(&self, files: &Files, d: &Diagnostic, w: &mut dyn Write) -> std::io::Result<()> {
        let sev = if d.severity == Severity::Error { "error" } else { "warning" };
        let labels: Vec<String> = d
            .labels
            .iter()
            .map(|l| {
                let (f, line, col) = self.location(files, l.span);
                format!(
                    "{{\"file\":{},\"line\":{line},\"column\":{col},\"start\":{},\"end\":{},\"primary\":{},\"message\":{}}}",
                    json_str(&f),
                    l.span.start,
                    l.span.end,
                    l.primary,
                    json_str(&l.message)
                )
            })
            .collect();
        let notes: Vec<String> = d.notes.iter().map(|n| json_str(n)).collect();
        writeln!(
            w,
            "{{\"severity\":\"{sev}\",\"code\":{},\"message\":{},\"labels\":[{}],\"notes\":[{}]}}",
            json_str(d.code),
            json_str(&d.message),
            labels.join(","),
            notes.join(",")
        )
    }

    fn human(&self, files: &Files, d: &Diagnostic, cache: &mut impl ariadne::Cache<String>, w: &mut dyn Write) -> std::io::Result<()> {
        let kind = if d.severity == Severity::Error { ReportKind::Error } else { ReportKind::Warning };
        let Some(primary) = d.primary_span() else {
            let sev = if d.severity == Severity::Error { "error" } else { "warning" };
            return writeln!(w, "{sev}: {}", d.message);
        };
        let name = |s: Span| files.get(s.file).name.clone();
        let (f, l, c) = self.location(files, primary);
        let mut report = Report::build(kind, (name(primary), primary.range()))
            .with_config(Config::default().with_index_type(IndexType::Byte).with_color(self.color))
            .with_message(format!("{} ({f}:{l}:{c})", d.message));
        for label in &d.labels {
            let color = if label.primary { Color::Red } else { Color::Blue };
            report = report.with_label(Label::new((name(label.span), label.span.range())).with_message(&label.message).with_color(color));
        }
        for n in &d.notes {
            if let Some(h) = n.strip_prefix("help: ") {
                report = report.with_help(h);
            } else {
                report = report.with_note(n.strip_prefix("note: ").unwrap_or(n));
            }
        }
        let mut out = vec![];
        report.finish().write(cache, &mut out)?;
        // The header's kind in lower case, as the short format, rustc and the book write it
        // (ariadne's own kinds are capitalised, and its custom kinds ignore the colour setting).
        let text = String::from_utf8_lossy(&out);
        let text =
            if d.severity == Severity::Error { text.replacen("Error:", "error:", 1) } else { text.replacen("Warning:", "warning:", 1) };
        w.write_all(text.as_bytes())
    }
}

/// A note as the short format prints it: `help: …` and `note: …` as they are, others as notes.
fn note_line(n: &str) -> String {
    if n.starts_with("help: ") || n.starts_with("note: ") { n.to_string() } else { format!("note: {n}") }
}
