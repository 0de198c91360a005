//! The modules of every crate import each other downward only: no circle. A module's imports
//! are the crate paths its code names (`crate::a::b`, `super::c`, `use crate::{a, b}`), comments
//! aside; a module and the modules inside it (its `mod.rs` and their files) count as one place,
//! as a parent declares its children. ARCHITECTURE.md states the rule.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every `.rs` file under `dir`, as its module path (`opt/cull`; `prim` for `prim/mod.rs`).
fn modules(src: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(src).unwrap().with_extension("");
                let mut name = rel.to_string_lossy().replace('\\', "/");
                if let Some(parent) = name.strip_suffix("/mod") {
                    name = parent.to_string();
                }
                let text = std::fs::read_to_string(&path).unwrap();
                // Code only: no comments, and not the tests at the end of a file.
                let code: String = text
                    .split("#[cfg(test)]")
                    .next()
                    .unwrap()
                    .lines()
                    .filter(|l| !l.trim_start().starts_with("//"))
                    .collect::<Vec<_>>()
                    .join("\n");
                out.insert(name, code);
            }
        }
    }
    out
}

/// The longest module path that `path` (`a::b::c`) starts with.
fn resolve(names: &BTreeSet<String>, path: &str) -> Option<String> {
    let parts: Vec<&str> = path.split("::").collect();
    (1..=parts.len()).rev().map(|i| parts[..i].join("/")).find(|m| names.contains(m))
}

/// Whether `a` is `b` or inside it, or `b` inside `a`.
fn nested(a: &str, b: &str) -> bool {
    a == b || a.starts_with(&format!("{b}/")) || b.starts_with(&format!("{a}/"))
}

/// The paths after each `crate::` and `super::` in `code` (`a::b::c`), and the names in each
/// `crate::{a, b::c}`.
fn paths(code: &str) -> Vec<(&'static str, String)> {
    let mut out = vec![];
    for root in ["crate", "super"] {
        let needle = format!("{root}::");
        let mut at = 0;
        while let Some(i) = code[at..].find(&needle) {
            let start = at + i;
            at = start + needle.len();
            if code[..start].chars().next_back().is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            let rest = &code[at..];
            if let Some(group) = rest.strip_prefix('{') {
                for part in group[..group.find('}').unwrap_or(group.len())].split(',') {
                    out.push((root, part.trim().to_string()));
                }
                continue;
            }
            let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')).unwrap_or(rest.len());
            out.push((root, rest[..end].trim_end_matches(':').to_string()));
        }
    }
    out
}

fn edges(mods: &BTreeMap<String, String>) -> BTreeMap<String, BTreeSet<String>> {
    let names: BTreeSet<String> = mods.keys().cloned().collect();
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, code) in mods {
        let parent = m.rsplit_once('/').map_or("", |(p, _)| p);
        let mut to = BTreeSet::new();
        for (root, path) in paths(code) {
            let full = match root {
                "super" if parent.is_empty() => continue,
                "super" => format!("{}::{path}", parent.replace('/', "::")),
                _ => path,
            };
            to.extend(resolve(&names, &full));
        }
        to.retain(|t| !nested(m, t));
        out.insert(m.clone(), to);
    }
    out
}

/// A circle of imports among `edges`, if there is one.
fn circle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    // Depth-first search with the path kept: a back edge closes a circle.
    fn visit(
        m: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(m.to_string(), 1);
        path.push(m.to_string());
        for t in &edges[m] {
            match state.get(t).copied().unwrap_or(0) {
                1 => {
                    let at = path.iter().position(|p| p == t).unwrap();
                    let mut c = path[at..].to_vec();
                    c.push(t.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(t, edges, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(m.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in edges.keys() {
        if state.get(m).copied().unwrap_or(0) == 0
            && let Some(c) = visit(m, edges, &mut state, &mut vec![])
        {
            return Some(c);
        }
    }
    None
}

#[test]
fn no_crate_has_an_import_circle() {
    let mut checked = 0;
    for entry in std::fs::read_dir(root().join("crates")).unwrap() {
        let src = entry.unwrap().path().join("src");
        if !src.is_dir() {
            continue;
        }
        let mods = modules(&src);
        checked += mods.len();
        if let Some(c) = circle(&edges(&mods)) {
            panic!("{}: the modules import each other in a circle: {}", src.display(), c.join(" → "));
        }
    }
    assert!(checked > 100, "only {checked} modules");
}

/// The check finds a circle where there is one.
#[test]
fn a_circle_is_found() {
    let mods: BTreeMap<String, String> = [
        ("a".to_string(), "use crate::b::X;".to_string()),
        ("b".to_string(), "fn f() { crate::c::g() }".to_string()),
        ("c".to_string(), "use crate::{a, d};".to_string()),
        ("d".to_string(), String::new()),
        ("d/e".to_string(), "use super::f;".to_string()),
    ]
    .into();
    assert_eq!(circle(&edges(&mods)), Some(vec!["a".into(), "b".into(), "c".into(), "a".into()]));
    // A parent and its child may name each other.
    let mods: BTreeMap<String, String> =
        [("p".to_string(), "use crate::p::q::X;".to_string()), ("p/q".to_string(), "use super::Y;".to_string())].into();
    assert_eq!(circle(&edges(&mods)), None);
}
