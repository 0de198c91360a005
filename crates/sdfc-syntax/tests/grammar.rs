//! `grammar/sdf.ebnf` cannot drift from the parser: every `(* example: … *)` in it parses.

use sdfc_syntax::{FileId, parse};

#[test]
fn every_grammar_example_parses() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../grammar/sdf.ebnf");
    let text = std::fs::read_to_string(path).unwrap();
    let examples: Vec<&str> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("(* example:"))
        .map(|l| l.trim_end().strip_suffix("*)").expect("an example ends on its line").trim())
        .collect();
    assert!(examples.len() >= 20, "only {} examples in sdf.ebnf", examples.len());
    for ex in examples {
        let (ast, diags) = parse(FileId(0), ex);
        assert!(diags.is_empty(), "grammar example does not parse: {ex}\n{diags:#?}");
        assert!(!ast.items.is_empty(), "grammar example parses to nothing: {ex}");
    }
}

/// The grammar's keyword list is the lexer's.
#[test]
fn grammar_keywords_match_the_lexer() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../grammar/sdf.ebnf");
    let text = std::fs::read_to_string(path).unwrap();
    let start = text.find("keyword      =").unwrap();
    let end = start + text[start..].find(';').unwrap();
    let mut listed: Vec<&str> = text[start..end].split('"').skip(1).step_by(2).collect();
    listed.sort();
    let mut lexer: Vec<&str> = sdfc_syntax::lexer::KEYWORDS.to_vec();
    lexer.sort();
    assert_eq!(listed, lexer);
}
