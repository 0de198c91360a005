//! Every handler of the language server, in process, through `lsp-server`'s in-memory
//! connection: a client sends what an editor sends, and each answer is checked (hover texts and
//! completion lists as insta snapshots).

use lsp_server::{Connection, Message, Notification, Request, RequestId, Response};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::Duration;

struct Client {
    conn: Connection,
    server: Option<std::thread::JoinHandle<sdfc_lsp::Exit>>,
    next: i32,
    dir: PathBuf,
}

impl Client {
    fn start(name: &str, utf8: bool) -> Client {
        let dir = std::env::temp_dir().join(format!("sdfc-lsp-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (server, client) = Connection::memory();
        let handle = std::thread::spawn(move || sdfc_lsp::run(&server));
        let mut c = Client { conn: client, server: Some(handle), next: 0, dir };
        let encodings = if utf8 { json!(["utf-8", "utf-16"]) } else { json!(["utf-16"]) };
        let init = c.request("initialize", json!({ "capabilities": { "general": { "positionEncodings": encodings } } }));
        assert_eq!(init["capabilities"]["positionEncoding"], if utf8 { "utf-8" } else { "utf-16" });
        c.notify("initialized", json!({}));
        c
    }

    fn uri(&self, name: &str) -> String {
        format!("file://{}", self.dir.join(name).display())
    }

    fn send_request(&mut self, method: &str, params: Value) -> Response {
        self.next += 1;
        let id = RequestId::from(self.next);
        self.conn.sender.send(Message::Request(Request { id: id.clone(), method: method.into(), params })).unwrap();
        loop {
            match self.conn.receiver.recv_timeout(Duration::from_secs(20)).expect("the server answers") {
                Message::Response(r) if r.id == id => return r,
                _ => {}
            }
        }
    }

    fn request(&mut self, method: &str, params: Value) -> Value {
        let r = self.send_request(method, params);
        assert!(r.error.is_none(), "{method}: {:?}", r.error);
        r.result.unwrap_or(Value::Null)
    }

    fn notify(&self, method: &str, params: Value) {
        self.conn.sender.send(Message::Notification(Notification { method: method.into(), params })).unwrap();
    }

    /// Opens `name` with `text` and returns the diagnostics published for it.
    fn open(&mut self, name: &str, text: &str) -> Vec<Value> {
        self.notify(
            "textDocument/didOpen",
            json!({ "textDocument": { "uri": self.uri(name), "languageId": "sdf", "version": 1, "text": text } }),
        );
        self.diagnostics_for(name)
    }

    fn change(&mut self, name: &str, text: &str) -> Vec<Value> {
        self.notify(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": self.uri(name), "version": 2 }, "contentChanges": [{ "text": text }] }),
        );
        self.diagnostics_for(name)
    }

    fn diagnostics_for(&mut self, name: &str) -> Vec<Value> {
        let uri = self.uri(name);
        loop {
            match self.conn.receiver.recv_timeout(Duration::from_secs(20)).expect("diagnostics are published") {
                Message::Notification(n) if n.method == "textDocument/publishDiagnostics" && n.params["uri"] == uri => {
                    return n.params["diagnostics"].as_array().unwrap().clone();
                }
                _ => {}
            }
        }
    }

    /// `line:character` of the first `marker` in `text` (UTF-16 or UTF-8 columns).
    fn at(&self, name: &str, line: u32, character: u32) -> Value {
        json!({ "textDocument": { "uri": self.uri(name) }, "position": { "line": line, "character": character } })
    }

    fn stop(mut self) -> sdfc_lsp::Exit {
        self.request("shutdown", Value::Null);
        let after = self.send_request("textDocument/hover", self.at("a.sdf", 0, 0));
        assert_eq!(after.error.map(|e| e.code), Some(lsp_server::ErrorCode::InvalidRequest as i32), "requests after shutdown are refused");
        self.notify("exit", Value::Null);
        self.server.take().unwrap().join().unwrap()
    }
}

/// Line and UTF-16 column of the first `needle` in `text`, plus `delta` characters.
fn pos(text: &str, needle: &str, delta: u32) -> (u32, u32) {
    let i = text.find(needle).unwrap_or_else(|| panic!("{needle} not in the text"));
    let line = text[..i].matches('\n').count() as u32;
    let start = text[..i].rfind('\n').map_or(0, |n| n + 1);
    (line, text[start..i].encode_utf16().count() as u32 + delta)
}

const LIB: &str = "// Shared parts.\nlet radius = 0.25 * 2\nmaterial gold { color: #ffcc44, metallic: 1 }\nfn pillar(h, r = 0.3) = cylinder(r, h).round(0.05)\n";
const MAIN: &str = "import \"lib.sdf\"\ncamera { position: [0, 2, 6], fov: 40 }\nscene {\n    let s = radius\n    sphere(s).material(gold)\n    pillar(2).translate([2, 0, 0])\n}\n";

fn hover_text(c: &mut Client, name: &str, text: &str, needle: &str, delta: u32) -> String {
    let (l, ch) = pos(text, needle, delta);
    let h = c.request("textDocument/hover", c.at(name, l, ch));
    h["contents"]["value"].as_str().unwrap_or("<no hover>").to_string()
}

fn labels(v: &Value) -> Vec<String> {
    v.as_array().unwrap().iter().map(|i| i["label"].as_str().unwrap().to_string()).collect()
}

#[test]
fn diagnostics_follow_every_change_and_imports_come_from_unsaved_documents() {
    let mut c = Client::start("diagnostics", false);
    // lib.sdf exists only in the editor, never on disk.
    let lib = c.open("lib.sdf", LIB);
    assert!(lib.is_empty(), "a library has no scene and is not told so: {lib:?}");
    let main = c.open("main.sdf", MAIN);
    assert!(main.is_empty(), "{main:?}");
    let broken = MAIN.replace("sphere(s)", "spere(s)");
    let d = c.change("main.sdf", &broken);
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(d[0]["message"].as_str().unwrap().contains("unknown function or shape `spere`"), "{d:?}");
    let (l, ch) = pos(&broken, "spere", 0);
    assert_eq!(d[0]["range"]["start"], json!({ "line": l, "character": ch }));
    assert_eq!(d[0]["severity"], 1);
    // An edit of the open library re-checks its importer.
    c.change("main.sdf", MAIN);
    c.notify("textDocument/didChange", json!({ "textDocument": { "uri": c.uri("lib.sdf"), "version": 3 }, "contentChanges": [{ "text": LIB.replace("let radius", "let radios") }] }));
    let d = c.diagnostics_for("main.sdf");
    assert!(d.iter().any(|x| x["message"].as_str().unwrap().contains("unknown name `radius`")), "{d:?}");
    assert_eq!(c.stop(), sdfc_lsp::Exit::Clean);
}

/// A scene that imports a mesh from the disk has the compiler's diagnostics in the editor:
/// none for a good mesh, the compiler's warning for an open one, its error for a missing one.
#[test]
fn imported_meshes_are_read_from_the_disk() {
    let mut c = Client::start("meshes", false);
    let tetra = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";
    std::fs::write(c.dir.join("closed.obj"), tetra).unwrap();
    std::fs::write(c.dir.join("open.obj"), &tetra[..tetra.rfind("f 3").unwrap()]).unwrap();
    assert!(c.open("a.sdf", "scene {\n    mesh(\"closed.obj\").round(0.1)\n}\n").is_empty());
    let d = c.change("a.sdf", "scene {\n    mesh(\"open.obj\")\n}\n");
    assert!(
        d.len() == 1 && d[0]["severity"] == 2 && d[0]["message"].as_str().unwrap().contains("3 edges border only one triangle"),
        "{d:?}"
    );
    let d = c.change("a.sdf", "scene {\n    mesh(\"gone.obj\")\n}\n");
    assert!(d.len() == 1 && d[0]["severity"] == 1 && d[0]["message"].as_str().unwrap().contains("cannot import the mesh"), "{d:?}");
    assert_eq!(c.stop(), sdfc_lsp::Exit::Clean);
}

#[test]
fn hover_explains_built_ins_from_the_compiler_tables_and_user_names_with_their_values() {
    let mut c = Client::start("hover", false);
    c.open("lib.sdf", LIB);
    c.open("main.sdf", MAIN);
    let mut out = String::new();
    for (needle, delta) in [("sphere", 1), (".material", 2), ("radius", 2), ("gold", 1), ("pillar", 1), ("fov", 1), ("let s", 4)] {
        out.push_str(&format!("## {needle}\n{}\n\n", hover_text(&mut c, "main.sdf", MAIN, needle, delta)));
    }
    for (needle, delta) in [("cylinder", 1), ("round", 1), ("h)", 0)] {
        out.push_str(&format!("## lib: {needle}\n{}\n\n", hover_text(&mut c, "lib.sdf", LIB, needle, delta)));
    }
    insta::assert_snapshot!(out);
    c.stop();
}

#[test]
fn definitions_references_and_rename_cross_imports() {
    let mut c = Client::start("definition", false);
    c.open("lib.sdf", LIB);
    c.open("main.sdf", MAIN);
    let (l, ch) = pos(MAIN, "radius", 1);
    let def = c.request("textDocument/definition", c.at("main.sdf", l, ch));
    assert_eq!(def["uri"], c.uri("lib.sdf"));
    assert_eq!(def["range"]["start"], json!({ "line": 1, "character": 4 }));

    let mut params = c.at("main.sdf", l, ch);
    params["context"] = json!({ "includeDeclaration": true });
    let refs = c.request("textDocument/references", params);
    let files: Vec<_> =
        refs.as_array().unwrap().iter().map(|r| r["uri"].as_str().unwrap().rsplit('/').next().unwrap().to_string()).collect();
    assert_eq!(files, ["lib.sdf", "main.sdf"]);

    let (l, ch) = pos(MAIN, "pillar", 0);
    let mut params = c.at("main.sdf", l, ch);
    params["newName"] = json!("column");
    let edit = c.request("textDocument/rename", params.clone());
    let changes = edit["changes"].as_object().unwrap();
    assert_eq!(changes.len(), 2, "{edit}");
    assert_eq!(changes[&c.uri("lib.sdf")][0]["newText"], "column");
    params["newName"] = json!("scene");
    let refused = c.send_request("textDocument/rename", params);
    assert!(refused.error.unwrap().message.contains("not a name"));
    // A local shadows nothing outside its block; its references stay in it.
    let (l, ch) = pos(MAIN, "let s", 4);
    let mut params = c.at("main.sdf", l, ch);
    params["context"] = json!({ "includeDeclaration": false });
    let refs = c.request("textDocument/references", params);
    assert_eq!(refs.as_array().unwrap().len(), 1);
    c.stop();
}

#[test]
fn names_mean_what_the_compiler_means() {
    // `d` inside `sky` is the view direction and inside the loop the loop variable, not the
    // top-level `d`; the uncalled function's use is one.
    const TEXT: &str = "let d = 0.5\nfn unused_yet(x) = sphere(x + d)\nsky { color: [0.2, 0.3, d.y] }\nscene {\n    sphere(d)\n    union { for d in 0..2 { box(0.1).translate([d, 1, 0]) } }\n}\n";
    let mut c = Client::start("scoping", false);
    c.open("main.sdf", TEXT);
    let (l, ch) = pos(TEXT, "sphere(d)", 7);
    let mut params = c.at("main.sdf", l, ch);
    params["newName"] = json!("r");
    let edit = c.request("textDocument/rename", params);
    let mut lines: Vec<u64> =
        edit["changes"][&c.uri("main.sdf")].as_array().unwrap().iter().map(|e| e["range"]["start"]["line"].as_u64().unwrap()).collect();
    lines.sort();
    assert_eq!(lines, [0, 1, 4], "{edit}");
    // The sky's `d` is not a user name: there is nothing to go to.
    let (l, ch) = pos(TEXT, "d.y", 0);
    let def = c.request("textDocument/definition", c.at("main.sdf", l, ch));
    assert!(def.is_null(), "{def}");
    // The loop's `d` goes to the loop variable.
    let (l, ch) = pos(TEXT, "[d, 1", 1);
    let def = c.request("textDocument/definition", c.at("main.sdf", l, ch));
    assert_eq!(def["range"]["start"], json!({ "line": 5, "character": 16 }), "{def}");
    c.stop();
}

#[test]
fn completion_knows_methods_keys_arguments_materials_and_names() {
    let mut c = Client::start("completion", false);
    c.open("lib.sdf", LIB);
    let text = "import \"lib.sdf\"\ncamera { fov: 40,  }\nmaterial m { }\nscene {\n    let s = 1\n    box([1, 1, 1], ).material()\n    sphere(s).\n    \n}\n";
    c.open("main.sdf", text);
    let mut out = String::new();
    let cases = [
        ("after a dot", "sphere(s).", 10),
        ("camera keys", "fov: 40, ", 9),
        ("material keys", "m { ", 4),
        ("box arguments", "box([1, 1, 1], ", 15),
        ("material names", ".material()", 10),
    ];
    for (what, needle, delta) in cases {
        let (l, ch) = pos(text, needle, delta);
        let list = c.request("textDocument/completion", c.at("main.sdf", l, ch));
        let mut ls = labels(&list);
        ls.truncate(24);
        out.push_str(&format!("## {what}\n{}\n\n", ls.join(" ")));
    }
    insta::assert_snapshot!(out);
    // In an expression: the names in scope (the local `s`, the imported `radius`), the shapes,
    // the functions.
    let text = "import \"lib.sdf\"\nscene {\n    let s = 1\n    union {\n        sphere(s)\n        \n    }\n}\n";
    c.change("main.sdf", text);
    let (l, ch) = pos(text, "        \n", 8);
    let all = labels(&c.request("textDocument/completion", c.at("main.sdf", l, ch)));
    for want in ["s", "radius", "pillar", "gold", "sphere", "union", "smoothstep", "pi", "noise"] {
        assert!(all.iter().any(|l| l == want), "{want} missing from {all:?}");
    }
    // Outside any block: the items.
    let top = labels(&c.request("textDocument/completion", c.at("main.sdf", 0, 0)));
    assert!(top.contains(&"scene".to_string()) && top.contains(&"material".to_string()));
    c.stop();
}

/// After `.`, a solid is offered no `.extrude` / `.revolve`, a profile only its own methods.
#[test]
fn completion_after_a_dot_knows_solids_from_profiles() {
    let mut c = Client::start("completion-dims", false);
    let mut at = |text: &str| {
        c.open("main.sdf", &format!("scene {{\n    {text}\n}}\n"));
        labels(&c.request("textDocument/completion", c.at("main.sdf", 1, 4 + text.encode_utf16().count() as u32)))
    };
    let solid = at("sphere(1).translate([1, 0, 0]).");
    assert!(
        solid.contains(&"twist".to_string()) && !solid.contains(&"extrude".to_string()) && !solid.contains(&"revolve".to_string()),
        "{solid:?}"
    );
    let profile = at("circle(0.5).");
    assert!(
        profile.contains(&"extrude".to_string()) && profile.contains(&"revolve".to_string()) && !profile.contains(&"twist".to_string()),
        "{profile:?}"
    );
    let lifted = at("circle(0.5).round(0.1).extrude(1).");
    assert!(lifted.contains(&"twist".to_string()) && !lifted.contains(&"extrude".to_string()), "{lifted:?}");
    c.stop();
}

#[test]
fn signature_help_symbols_and_formatting() {
    let mut c = Client::start("signature", false);
    c.open("lib.sdf", LIB);
    let text = "import \"lib.sdf\"\nscene {\n    box([1, 1, 1], radius: 0.1)\n    pillar(2, )\n}\n";
    c.open("main.sdf", text);
    let (l, ch) = pos(text, "radius: 0.1", 2);
    let sig = c.request("textDocument/signatureHelp", c.at("main.sdf", l, ch));
    assert_eq!(sig["signatures"][0]["label"], "box(size, radius = 0)");
    assert_eq!(sig["activeParameter"], 1);
    let (l, ch) = pos(text, "pillar(2, ", 10);
    let sig = c.request("textDocument/signatureHelp", c.at("main.sdf", l, ch));
    assert_eq!(sig["signatures"][0]["label"], "pillar(h, r = 0.3)");
    assert_eq!(sig["activeParameter"], 1);

    let syms = c.request("textDocument/documentSymbol", json!({ "textDocument": { "uri": c.uri("lib.sdf") } }));
    let names: Vec<_> = syms.as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap().to_string()).collect();
    assert_eq!(names, ["radius", "gold", "pillar"]);

    c.change("main.sdf", "scene{sphere(1) box(1)}");
    let edits = c.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": c.uri("main.sdf") }, "options": { "tabSize": 4, "insertSpaces": true } }),
    );
    assert_eq!(edits[0]["newText"], "scene {\n    sphere(1)\n    box(1)\n}\n");
    c.change("main.sdf", "scene{sphere(1}");
    let refused = c.send_request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": c.uri("main.sdf") }, "options": { "tabSize": 4, "insertSpaces": true } }),
    );
    assert!(refused.error.unwrap().message.contains("syntax errors"));
    c.stop();
}

#[test]
fn positions_are_utf16_unless_the_client_offers_utf8() {
    // `é` is 2 bytes and 1 UTF-16 unit; `𝄞` is 4 bytes and 2 units.
    let text = "/* é𝄞 */ let ab = 1\nlet \"x\" = 2\nscene { sphere(ab) }\n";
    for utf8 in [false, true] {
        let mut c = Client::start(if utf8 { "utf8" } else { "utf16" }, utf8);
        let d = c.open("a.sdf", text);
        // The string where a name belongs is a syntax error on line 1.
        assert_eq!(d[0]["range"]["start"]["line"], 1, "{d:?}");
        let column = if utf8 { "/* é𝄞 */ let ".len() } else { "/* é𝄞 */ let ".encode_utf16().count() };
        let h = c.request("textDocument/hover", c.at("a.sdf", 0, column as u32 + 1));
        assert!(h["contents"]["value"].as_str().unwrap().contains("let ab = 1"), "{utf8}: {h}");
        assert_eq!(h["range"]["start"]["character"], column as u64);
        let (l, ch) = pos(text, "ab)", 0);
        let ch = if utf8 { ch } else { ch };
        let def = c.request("textDocument/definition", c.at("a.sdf", l, ch));
        assert_eq!(def["range"]["start"]["character"], column as u64, "{utf8}");
        c.stop();
    }
}

#[test]
fn bad_requests_get_errors_and_the_server_goes_on() {
    let mut c = Client::start("robust", false);
    let r = c.send_request("textDocument/hover", json!({ "nonsense": true }));
    assert_eq!(r.error.unwrap().code, lsp_server::ErrorCode::InvalidParams as i32);
    let r = c.send_request("workspace/unknownThing", json!({}));
    assert_eq!(r.error.unwrap().code, lsp_server::ErrorCode::MethodNotFound as i32);
    let r = c.send_request(
        "textDocument/hover",
        json!({ "textDocument": { "uri": "https://example.com/x.sdf" }, "position": { "line": 0, "character": 0 } }),
    );
    assert!(r.error.is_some());
    // Junk, huge positions, a file that is neither open nor on disk: answers, no crash.
    let d = c.open("a.sdf", "}}}} ((( \u{0} let 1e999 = #zz scene { for i in 0..1e9 { sphere(i) } }");
    assert!(!d.is_empty());
    for method in ["textDocument/hover", "textDocument/completion", "textDocument/signatureHelp", "textDocument/definition"] {
        let r = c.send_request(method, c.at("a.sdf", 9999, 9999));
        assert!(r.error.is_none(), "{method}: {:?}", r.error);
        let r = c.send_request(method, c.at("missing.sdf", 0, 3));
        assert!(r.error.is_none(), "{method}: {:?}", r.error);
    }
    c.notify("textDocument/didChange", json!({ "garbage": 1 }));
    let d = c.change("a.sdf", "scene { sphere(1) }");
    assert!(d.is_empty(), "{d:?}");
    assert_eq!(c.stop(), sdfc_lsp::Exit::Clean);
}

#[test]
fn exit_without_shutdown_is_abrupt() {
    let c = Client::start("abrupt", false);
    c.notify("exit", Value::Null);
    let mut c = c;
    assert_eq!(c.server.take().unwrap().join().unwrap(), sdfc_lsp::Exit::Abrupt);
    let _ = Path::new(&c.dir);
}
