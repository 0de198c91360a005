//! `sdfc fmt`: the formatter's properties over every scene the repository and the conformance
//! suite hold, the book's code blocks and generated programs with comments sprinkled in
//! (idempotent, the same AST, every comment kept), and the command's behaviour (`--check`,
//! stdin, refusing files that do not parse).

use crate::support::programs;
use crate::support::*;
use proptest::strategy::{Strategy, ValueTree};
use sdfc_syntax::FileId;
use sdfc_syntax::format::{comments, format, shape};
use std::path::{Path, PathBuf};

/// The formatter's properties on one text that parses: formatting is idempotent, keeps the AST
/// (spans aside) and every comment in order. Returns the formatted text.
fn check(what: &str, src: &str) -> String {
    let out = format(FileId(0), src).unwrap_or_else(|d| panic!("{what}: refused: {d:?}\n{src}"));
    let again = format(FileId(0), &out).unwrap_or_else(|d| panic!("{what}: output refused: {d:?}\n{out}"));
    assert_eq!(again, out, "{what}: formatting twice changes the text");
    let (before, _) = sdfc_syntax::parse(FileId(0), src);
    let (after, diags) = sdfc_syntax::parse(FileId(0), &out);
    assert!(diags.is_empty(), "{what}: the output does not parse: {diags:?}\n{out}");
    assert_eq!(shape(&after), shape(&before), "{what}: the AST changed\n{out}");
    let texts = |s: &str| comments(s).into_iter().map(|c| c.text).collect::<Vec<_>>();
    assert_eq!(texts(&out), texts(src), "{what}: comments changed");
    assert!(out.lines().all(|l| l == l.trim_end()), "{what}: trailing spaces");
    out
}

fn sdf_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            sdf_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "sdf") {
            out.push(p);
        }
    }
}

/// The ```sdf blocks of the book's pages (not the included scene files).
fn book_blocks() -> Vec<(String, String)> {
    let mut pages = vec![];
    let mut md = vec![];
    fn walk(dir: &Path, md: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, md);
            } else if p.extension().is_some_and(|x| x == "md") {
                md.push(p);
            }
        }
    }
    walk(&root().join("book/src"), &mut md);
    for page in md {
        let text = std::fs::read_to_string(&page).unwrap();
        for (i, part) in text.split("```sdf").skip(1).enumerate() {
            let (tag, body) = part.split_at(part.find('\n').unwrap());
            let code = &body[1..body.find("\n```").unwrap() + 1];
            if !code.trim_start().starts_with("{{#include") {
                pages.push((format!("{} block {i}{}", page.display(), tag), code.to_string()));
            }
        }
    }
    pages
}

#[test]
fn every_scene_formats_idempotently_keeping_its_meaning_and_comments() {
    let mut files = vec![];
    for dir in ["examples", "book", "bench", "tests/diagnostics", "crates/sdfc-syntax/tests/parse"] {
        sdf_files(&root().join(dir), &mut files);
    }
    sdf_files(&conformance_dir(), &mut files);
    let mut checked = 0;
    for file in &files {
        let src = std::fs::read_to_string(file).unwrap();
        // The diagnostics tests hold files that do not parse on purpose: those must be refused.
        if sdfc_syntax::diagnostic::has_errors(&sdfc_syntax::parse(FileId(0), &src).1) {
            assert!(format(FileId(0), &src).is_err(), "{}: a file with syntax errors was formatted", file.display());
            continue;
        }
        check(&file.display().to_string(), &src);
        checked += 1;
    }
    for (what, code) in book_blocks() {
        if !sdfc_syntax::diagnostic::has_errors(&sdfc_syntax::parse(FileId(0), &code).1) {
            check(&what, &code);
            checked += 1;
        }
    }
    assert!(checked >= 150, "only {checked} scenes formatted");
}

#[test]
fn the_repository_scenes_and_the_book_blocks_are_formatted() {
    let dirs = ["examples", "book", "bench"].map(|d| root().join(d).display().to_string());
    let run = sdfc(&["fmt", "--check", &dirs[0], &dirs[1], &dirs[2]]);
    assert_eq!(run.code, 0, "not formatted (run `sdfc fmt examples book bench`):\n{}{}", run.stdout, run.stderr);
    let blocks = book_blocks();
    let mut shown = 0;
    for (i, (what, code)) in blocks.iter().enumerate() {
        if what.ends_with(",unformatted") {
            // A scene shown before formatting: the next block is its layout.
            let (next_what, next) = &blocks[i + 1];
            assert_eq!(&format(FileId(0), code).unwrap(), next, "{next_what} is not what `sdfc fmt` makes of {what}");
            shown += 1;
        } else if let Ok(out) = format(FileId(0), code) {
            assert_eq!(&out, code, "{what} is not formatted");
        }
    }
    assert!(shown >= 1, "the Editor support chapter shows a scene before and after");
}

/// `//` and `/* */` comments put between the tokens of `src`, at its spaces.
fn sprinkle(src: &str, seed: u64) -> String {
    let mut out = String::new();
    let mut state = seed | 1;
    for ch in src.chars() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        if ch == ' ' && state % 5 == 0 {
            out.push_str(if state % 3 == 0 { " // note é 𝄞\n" } else { " /* c /* nested */ */ " });
        } else {
            out.push(ch);
        }
    }
    out
}

#[test]
fn generated_programs_with_comments_format_idempotently() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = programs::program();
    let mut checked = 0;
    for case in 0..300u64 {
        let program = strategy.new_tree(&mut runner).unwrap().current();
        let src = sprinkle(&program, case + 1);
        if !sdfc_syntax::diagnostic::has_errors(&sdfc_syntax::parse(FileId(0), &src).1) {
            check(&format!("generated case {case}"), &src);
            checked += 1;
        }
    }
    assert!(checked >= 150, "only {checked} generated programs parsed");
}

#[test]
fn fmt_rewrites_checks_reads_stdin_and_refuses_broken_files() {
    let dir = scratch("fmt");
    let messy = dir.join("messy.sdf");
    let broken = dir.join("broken.sdf");
    let tidy = dir.join("tidy.sdf");
    let messy_text = "material m{color:#FFF}\nscene{sphere(.5).material(m) box(1)}\n";
    std::fs::write(&messy, messy_text).unwrap();
    std::fs::write(&broken, "scene { sphere(1 }\n").unwrap();
    std::fs::write(&tidy, "scene {\n    sphere(1)\n}\n").unwrap();
    let p = |f: &Path| f.display().to_string();

    let run = sdfc(&["fmt", "--check", &p(&messy), &p(&tidy)]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert_eq!(run.stdout.trim(), p(&messy), "--check lists exactly the unformatted files");
    assert!(run.stderr.contains("1 of 2 files are not formatted"), "{}", run.stderr);
    assert_eq!(std::fs::read_to_string(&messy).unwrap(), messy_text, "--check changed a file");

    let run = sdfc(&["fmt", &p(&messy), &p(&broken)]);
    assert_eq!(run.code, 1, "a file that does not parse fails the run");
    assert!(run.stderr.contains("expected"), "its syntax error is shown: {}", run.stderr);
    assert_eq!(std::fs::read_to_string(&broken).unwrap(), "scene { sphere(1 }\n", "a broken file was rewritten");
    let expected = "material m { color: #fff }\nscene {\n    sphere(0.5).material(m)\n    box(1)\n}\n";
    assert_eq!(std::fs::read_to_string(&messy).unwrap(), expected, "the other file is still formatted");

    let run = sdfc(&["fmt", "--check", &p(&dir.join("messy.sdf")), &p(&tidy)]);
    assert_eq!(run.code, 0, "{}", run.stderr);

    let run = sdfc_with_stdin(&["fmt", "-"], Some(messy_text.as_bytes()));
    assert_eq!((run.code, run.stdout.as_str()), (0, expected));
    let run = sdfc_with_stdin(&["fmt", "--check", "-"], Some(messy_text.as_bytes()));
    assert_eq!(run.code, 1);
    let run = sdfc(&["fmt"]);
    assert_eq!(run.code, 2, "no files is a usage error");
}
