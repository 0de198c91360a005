//! Parser snapshots: each `tests/parse/*.sdf` with its AST and diagnostics, in one snapshot.

use sdfc_syntax::{FileId, parse};

#[test]
fn parse_snapshots() {
    insta::glob!("parse/*.sdf", |path| {
        let src = std::fs::read_to_string(path).unwrap();
        let (ast, diags) = parse(FileId(0), &src);
        let diags: Vec<String> =
            diags.iter().map(|d| format!("{:?} {}: {} {:?}", d.severity, d.code, d.message, d.primary_span())).collect();
        insta::assert_snapshot!(format!("{src}\n---- ast ----\n{ast:#?}\n---- diagnostics ----\n{}", diags.join("\n")));
    });
}

#[test]
fn deep_nesting_is_refused_not_a_stack_overflow() {
    let src = format!("let x = {}1{}\nscene {{ sphere(x) }}", "(".repeat(100_000), ")".repeat(100_000));
    let (_, diags) = parse(FileId(0), &src);
    assert_eq!(diags.len(), 1);
    assert!(diags[0].message.contains("nested deeper than 256"), "{}", diags[0].message);
    // Blocks, and unclosed ones, the same.
    for src in [
        format!("scene {{ {}sphere(1){} }}", "union { ".repeat(100_000), " }".repeat(100_000)),
        format!("scene {{ {}", "union { ".repeat(100_000)),
        format!("scene {{ {}", "[".repeat(100_000)),
    ] {
        let (_, diags) = parse(FileId(0), &src);
        assert!(diags.iter().any(|d| d.message.contains("nested deeper than 256")), "{diags:?}");
    }
}

#[test]
fn keywords_are_method_names_after_a_dot() {
    let (_, diags) = parse(FileId(0), "scene { sphere(1).material(gold).render }");
    assert!(diags.is_empty(), "{diags:?}");
}
