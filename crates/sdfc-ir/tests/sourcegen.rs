//! Generated text, checked against the compiler's own tables (as rust-analyzer's `sourcegen`
//! does): the word lists of `grammar/sdf.tmLanguage.json` (and its copy in the VS Code
//! extension), the summary tables of `book/src/reference/primitives.md` and
//! `book/src/reference/transforms.md`, and the function table of `expressions.md`. A stale file fails the test with the command that
//! regenerates it: `SDFC_UPDATE_GENERATED=1 cargo test -p sdfc-ir --test sourcegen`.

use sdfc_ir::{blend, builtins, prim, warp};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Compares `path`'s text with `want`; rewrites it when asked to, fails otherwise.
fn ensure_file(path: &str, have: &str, want: &str) {
    if have == want {
        return;
    }
    if std::env::var_os("SDFC_UPDATE_GENERATED").is_some() {
        std::fs::write(root().join(path), want).unwrap();
        return;
    }
    let diff = similar::TextDiff::from_lines(have, want).unified_diff().header("in the repository", "generated").to_string();
    panic!("{path} is stale; run `SDFC_UPDATE_GENERATED=1 cargo test -p sdfc-ir --test sourcegen`\n{diff}");
}

/// A word list for a TextMate regex: longest first, so no word shadows a longer one.
fn words<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    let mut v: Vec<&str> = names.into_iter().collect();
    v.sort_by(|a, b| b.len().cmp(&a.len()).then(a.cmp(b)));
    v.dedup();
    v.join("|")
}

/// `text` with the word list of rule `rule`'s match (the `\\b(…)` group) replaced.
fn with_words(text: &str, rule: &str, list: &str) -> String {
    let at = text.find(&format!("\"{rule}\": {{")).unwrap_or_else(|| panic!("the grammar has a rule {rule}"));
    let start = at + text[at..].find("\\\\b(").unwrap_or_else(|| panic!("rule {rule} has a word list")) + 4;
    let end = start + text[start..].find(')').unwrap();
    format!("{}{list}{}", &text[..start], &text[end..])
}

#[test]
fn textmate_grammar_lists_the_compiler_names() {
    let path = "grammar/sdf.tmLanguage.json";
    let have = std::fs::read_to_string(root().join(path)).unwrap();
    let mut keywords: Vec<&str> = sdfc_syntax::lexer::KEYWORDS.to_vec();
    keywords.retain(|k| *k != "true" && *k != "false");
    let mut constants: Vec<&str> = builtins::CONSTANTS.to_vec();
    constants.push("p");
    let mut want = have.clone();
    for (rule, list) in [
        ("primitives", words(builtins::primitive_names())),
        ("blocks", words(builtins::BLOCK_SHAPES.iter().map(|s| s.name))),
        ("methods", words(builtins::METHODS.iter().map(|s| s.name))),
        ("functions", words(builtins::FUNCTIONS.iter().map(|f| f.name))),
        ("constants", words(constants)),
        ("keywords", words(keywords)),
        ("items", words(sdfc_syntax::parser::CONTEXTUAL_ITEMS.iter().copied())),
    ] {
        want = with_words(&want, rule, &list);
    }
    ensure_file(path, &have, &want);
    // The VS Code extension carries the same grammar.
    let copy = "editors/vscode/syntaxes/sdf.tmLanguage.json";
    ensure_file(copy, &std::fs::read_to_string(root().join(copy)).unwrap(), &want);
    // Valid JSON, and every rule included from the top level.
    let g: serde_json::Value = serde_json::from_str(&have).expect("valid JSON");
    assert_eq!(g["scopeName"], "source.sdf");
    let included: std::collections::BTreeSet<String> =
        g["patterns"].as_array().unwrap().iter().map(|p| p["include"].as_str().unwrap().trim_start_matches('#').to_string()).collect();
    let defined: std::collections::BTreeSet<String> = g["repository"].as_object().unwrap().keys().cloned().collect();
    assert_eq!(included, defined);
}

const TABLE_START: &str = "<!-- generated from crates/sdfc-ir/src/prim/ by crates/sdfc-ir/tests/sourcegen.rs: do not edit -->\n";
const TABLE_END: &str = "<!-- end of generated table -->\n";

/// Text for a Markdown table cell: a `|` (as in `|x|`) would end the cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The book's table of every primitive and blend, from their definitions.
fn reference_table() -> String {
    let mut t = String::from(TABLE_START);
    t.push_str("\n| call | shape | distance | Lipschitz bound |\n|---|---|---|---|\n");
    let row = |d: &prim::PrimDef| {
        format!(
            "| `{}({})` | {} | {} | {} |\n",
            d.name,
            builtins::signature_text(d.params),
            cell(d.summary),
            d.exactness.text(),
            if d.lipschitz == 1.0 { "1".to_string() } else { format!("{:.4}", d.lipschitz) }
        )
    };
    for d in prim::ALL.iter().filter(|d| !d.profile) {
        t.push_str(&row(d));
    }
    t.push_str("\nProfiles, 2D shapes that [`.extrude` and `.revolve`](profiles.md) make into solids:\n\n| call | profile | distance | Lipschitz bound |\n|---|---|---|---|\n");
    for d in prim::ALL.iter().filter(|d| d.profile) {
        t.push_str(&row(d));
    }
    t.push_str("\nBlends, as the named argument of a `union`, `intersection` or `difference` block:\n\n| blend | effect | Lipschitz factor |\n|---|---|---|\n");
    for b in blend::BLENDS {
        let args = match b.second {
            Some((s, v)) => format!("{}: k, {s}: n = {v}", b.name),
            None => format!("{}: k", b.name),
        };
        let f = if b.lipschitz == 1.0 { "1".to_string() } else { format!("{:.4}", b.lipschitz) };
        t.push_str(&format!("| `{args}` | {} | {f} |\n", cell(b.summary)));
    }
    t.push('\n');
    t.push_str(TABLE_END);
    t
}

const FUNCTIONS_START: &str = "<!-- generated from crates/sdfc-ir/src/builtins.rs by crates/sdfc-ir/tests/sourcegen.rs: do not edit -->\n";

/// The book's table of every built-in function, from `builtins::FUNCTIONS`.
fn functions_table() -> String {
    let mut t = String::from(FUNCTIONS_START);
    t.push_str("\n| call | value |\n|---|---|\n");
    for f in builtins::FUNCTIONS {
        t.push_str(&format!("| `{}({})` | {} |\n", f.name, f.params, cell(f.summary)));
    }
    t.push('\n');
    t.push_str(TABLE_END);
    t
}

#[test]
fn the_books_function_table_lists_every_function() {
    let path = "book/src/reference/expressions.md";
    let have = std::fs::read_to_string(root().join(path)).unwrap();
    let start = have.find(FUNCTIONS_START).expect("the page has the generated table's start marker");
    let end = start + have[start..].find(TABLE_END).expect("the page has the generated table's end marker") + TABLE_END.len();
    let want = format!("{}{}{}", &have[..start], functions_table(), &have[end..]);
    ensure_file(path, &have, &want);
}

#[test]
fn the_books_primitive_table_lists_every_definition() {
    let path = "book/src/reference/primitives.md";
    let have = std::fs::read_to_string(root().join(path)).unwrap();
    let start = have.find(TABLE_START).expect("the page has the generated table's start marker");
    let end = have.find(TABLE_END).expect("the page has the generated table's end marker") + TABLE_END.len();
    let want = format!("{}{}{}", &have[..start], reference_table(), &have[end..]);
    ensure_file(path, &have, &want);
}

const WARPS_START: &str = "<!-- generated from crates/sdfc-ir/src/warp/ by crates/sdfc-ir/tests/sourcegen.rs: do not edit -->\n";

/// The book's table of every warp, from its definition.
fn warps_table() -> String {
    let mut t = String::from(WARPS_START);
    t.push_str("\n| method | effect | distance |\n|---|---|---|\n");
    for w in warp::ALL {
        let distance = if w.exact { "exact when the shape's is" } else { "a bound" };
        t.push_str(&format!("| `.{}({})` | {} | {distance} |\n", w.name, builtins::signature_text(w.params), cell(w.summary)));
    }
    t.push('\n');
    t.push_str(TABLE_END);
    t
}

#[test]
fn the_books_warp_table_lists_every_warp() {
    let path = "book/src/reference/transforms.md";
    let have = std::fs::read_to_string(root().join(path)).unwrap();
    let start = have.find(WARPS_START).expect("the page has the generated table's start marker");
    let end = start + have[start..].find(TABLE_END).expect("the page has the generated table's end marker") + TABLE_END.len();
    let want = format!("{}{}{}", &have[..start], warps_table(), &have[end..]);
    ensure_file(path, &have, &want);
}

/// The registries' files are declared by their lists' macros (`primitives!`, `warps!`,
/// `blends!`), where `cargo fmt` does not look: they are checked here with the repository's
/// `rustfmt.toml`, as `cargo fmt --check` checks the rest.
#[test]
fn registry_files_are_formatted() {
    let mut files = vec![];
    for dir in ["prim", "warp", "blend"] {
        let path = root().join("crates/sdfc-ir/src").join(dir);
        for entry in std::fs::read_dir(&path).unwrap() {
            let file = entry.unwrap().path();
            if file.extension().is_some_and(|e| e == "rs") && file.file_name().is_some_and(|n| n != "mod.rs") {
                files.push(file);
            }
        }
    }
    assert!(files.len() > 30, "only {} registry files", files.len());
    let out = std::process::Command::new("rustfmt")
        .args(["--check", "--edition", "2024", "--config-path"])
        .arg(root().join("rustfmt.toml"))
        .args(&files)
        .output()
        .expect("rustfmt runs (.ci/run installs it)");
    assert!(
        out.status.success(),
        "registry files are not formatted; run `rustfmt --edition 2024 --config-path rustfmt.toml crates/sdfc-ir/src/{{prim,warp,blend}}/*.rs`\n{}",
        String::from_utf8_lossy(&out.stdout)
    );
}
