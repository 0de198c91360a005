//! `grammar/sdf.tmLanguage.json` is valid JSON, its regexes hold the compiler's own name tables,
//! and nothing else: editors colour exactly the names sdfc knows.

use sdfc_ir::builtins;
use std::collections::BTreeSet;

fn names_in(grammar: &serde_json::Value, rule: &str) -> BTreeSet<String> {
    let m = grammar["repository"][rule]["match"].as_str().unwrap_or_else(|| panic!("rule {rule} has a match"));
    let start = m.find("\\b(").unwrap_or_else(|| panic!("rule {rule} has a word list")) + 3;
    let end = start + m[start..].find(')').unwrap();
    m[start..end].split('|').map(str::to_string).collect()
}

fn set<'a>(it: impl IntoIterator<Item = &'a str>) -> BTreeSet<String> {
    it.into_iter().map(str::to_string).collect()
}

#[test]
fn textmate_grammar_matches_the_compiler_tables() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../grammar/sdf.tmLanguage.json");
    let g: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).expect("valid JSON");
    assert_eq!(g["scopeName"], "source.sdf");
    assert_eq!(names_in(&g, "primitives"), set(builtins::PRIMITIVES.iter().map(|s| s.name)));
    assert_eq!(names_in(&g, "blocks"), set(builtins::BLOCK_SHAPES.iter().map(|s| s.name)));
    assert_eq!(names_in(&g, "methods"), set(builtins::METHODS.iter().map(|s| s.name)));
    assert_eq!(names_in(&g, "functions"), set(builtins::FUNCTIONS.iter().map(|(n, _)| *n)));
    let mut consts = set(builtins::CONSTANTS.iter().copied());
    consts.insert("p".into());
    assert_eq!(names_in(&g, "constants"), consts);
    let mut kw = set(sdfc_syntax::lexer::KEYWORDS.iter().copied());
    kw.remove("true");
    kw.remove("false");
    assert_eq!(names_in(&g, "keywords"), kw);
    // Every pattern is included from the top level.
    let included: BTreeSet<String> =
        g["patterns"].as_array().unwrap().iter().map(|p| p["include"].as_str().unwrap().trim_start_matches('#').to_string()).collect();
    let defined: BTreeSet<String> = g["repository"].as_object().unwrap().keys().cloned().collect();
    assert_eq!(included, defined);
}
