//! `sdfc lsp` end to end: the real binary, spoken to over its stdio in framed JSON-RPC as an
//! editor does (initialize, didOpen of a file with an error and the published diagnostic,
//! hover, definition across an import, completion after `.`, formatting, shutdown, exit), every
//! answer awaited with a timeout, and the exit status checked.

use crate::support::*;
use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn frame(v: &Value) -> Vec<u8> {
    let body = serde_json::to_vec(v).unwrap();
    let mut out = format!("Content-Length: {}\r\n\r\n", body.len()).into_bytes();
    out.extend(body);
    out
}

/// Reads framed messages from the server's stdout into a channel.
fn reader(stdout: std::process::ChildStdout) -> mpsc::Receiver<Value> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut r = BufReader::new(stdout);
        loop {
            let mut length = None;
            loop {
                let mut line = String::new();
                if r.read_line(&mut line).unwrap_or(0) == 0 {
                    return;
                }
                let line = line.trim_end();
                if line.is_empty() {
                    break;
                }
                if let Some(n) = line.strip_prefix("Content-Length: ") {
                    length = n.parse::<usize>().ok();
                }
            }
            let mut body = vec![0; length.expect("a Content-Length header")];
            if r.read_exact(&mut body).is_err() {
                return;
            }
            if tx.send(serde_json::from_slice(&body).expect("the server sends JSON")).is_err() {
                return;
            }
        }
    });
    rx
}

fn wait_for(rx: &mpsc::Receiver<Value>, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let msg = rx.recv_timeout(left).unwrap_or_else(|_| panic!("no {what} within 30 s"));
        if pred(&msg) {
            return msg;
        }
    }
}

#[test]
fn sdfc_lsp_speaks_the_protocol_over_stdio() {
    let dir = scratch("lsp-e2e");
    std::fs::write(dir.join("parts.sdf"), "let radius = 0.5\nmaterial gold { color: #ffcc44 }\n").unwrap();
    let main = dir.join("main.sdf");
    let text = "import \"parts.sdf\"\nscene {\n    sphere(radius).material(gold)\n    spere(1)\n}\n";
    std::fs::write(&main, text).unwrap();
    let uri = format!("file://{}", main.display());

    let mut child = Command::new(env!("CARGO_BIN_EXE_sdfc"))
        .arg("lsp")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let rx = reader(child.stdout.take().unwrap());
    let mut send = |v: Value| stdin.write_all(&frame(&v)).and_then(|_| stdin.flush()).unwrap();
    let response = |id: i64| move |m: &Value| m["id"] == id && m.get("method").is_none();

    send(json!({ "jsonrpc": "2.0", "id": 1, "method": "initialize", "params": { "capabilities": {} } }));
    let init = wait_for(&rx, "initialize response", response(1));
    assert_eq!(init["result"]["capabilities"]["positionEncoding"], "utf-16");
    assert_eq!(init["result"]["serverInfo"]["name"], "sdfc");
    send(json!({ "jsonrpc": "2.0", "method": "initialized", "params": {} }));

    send(
        json!({ "jsonrpc": "2.0", "method": "textDocument/didOpen", "params": { "textDocument": { "uri": uri, "languageId": "sdf", "version": 1, "text": text } } }),
    );
    let diags = wait_for(&rx, "diagnostics", |m| m["method"] == "textDocument/publishDiagnostics" && m["params"]["uri"] == uri);
    let d = &diags["params"]["diagnostics"];
    assert_eq!(d.as_array().unwrap().len(), 1, "{d}");
    assert!(d[0]["message"].as_str().unwrap().contains("spere"), "{d}");
    assert_eq!(d[0]["range"]["start"], json!({ "line": 3, "character": 4 }));

    let at = |line: u32, character: u32| json!({ "textDocument": { "uri": uri }, "position": { "line": line, "character": character } });
    send(json!({ "jsonrpc": "2.0", "id": 2, "method": "textDocument/hover", "params": at(2, 6) }));
    let hover = wait_for(&rx, "hover", response(2));
    assert!(hover["result"]["contents"]["value"].as_str().unwrap().contains("A ball of `radius`"), "{hover}");

    send(json!({ "jsonrpc": "2.0", "id": 3, "method": "textDocument/definition", "params": at(2, 13) }));
    let def = wait_for(&rx, "definition", response(3));
    assert!(def["result"]["uri"].as_str().unwrap().ends_with("/parts.sdf"), "{def}");
    assert_eq!(def["result"]["range"]["start"], json!({ "line": 0, "character": 4 }));

    send(json!({ "jsonrpc": "2.0", "id": 4, "method": "textDocument/completion", "params": at(2, 19) }));
    let completion = wait_for(&rx, "completion", response(4));
    let labels: Vec<&str> = completion["result"].as_array().unwrap().iter().map(|i| i["label"].as_str().unwrap()).collect();
    assert!(labels.contains(&"translate") && labels.contains(&"material"), "{labels:?}");

    send(
        json!({ "jsonrpc": "2.0", "id": 5, "method": "textDocument/formatting", "params": { "textDocument": { "uri": uri }, "options": { "tabSize": 4, "insertSpaces": true } } }),
    );
    let fmt = wait_for(&rx, "formatting", response(5));
    assert_eq!(fmt["result"], json!([]), "the file is already formatted: {fmt}");

    send(json!({ "jsonrpc": "2.0", "id": 6, "method": "shutdown" }));
    let shut = wait_for(&rx, "shutdown response", response(6));
    assert!(shut.get("error").is_none(), "{shut}");
    send(json!({ "jsonrpc": "2.0", "method": "exit" }));
    drop(send);
    drop(stdin);
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < deadline, "sdfc lsp did not exit after `exit`");
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    assert_eq!(status.code(), Some(0), "stderr: {stderr}");
}

/// `sdfc lsp` started and answered `initialize` (no `initialized` sent): the process, its stdin
/// and its messages.
fn started_and_initialized(stderr: Stdio) -> (std::process::Child, std::process::ChildStdin, mpsc::Receiver<Value>) {
    let mut child =
        Command::new(env!("CARGO_BIN_EXE_sdfc")).arg("lsp").stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(stderr).spawn().unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let rx = reader(child.stdout.take().unwrap());
    stdin.write_all(&frame(&json!({ "jsonrpc": "2.0", "id": 1, "method": "initialize", "params": { "capabilities": {} } }))).unwrap();
    wait_for(&rx, "initialize response", |m| m["id"] == 1);
    (child, stdin, rx)
}

#[test]
fn exit_without_shutdown_ends_with_status_1() {
    let (mut child, mut stdin, _rx) = started_and_initialized(Stdio::null());
    stdin.write_all(&frame(&json!({ "jsonrpc": "2.0", "method": "exit" }))).unwrap();
    drop(stdin);
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(1));
}

/// A malformed message gets its JSON-RPC error and the server reads on: a body that is not JSON,
/// JSON that is no message, a misspelled `Content-Length`, and a client that never sends
/// `initialized`; after all of them a hover still answers and `shutdown`, `exit` end with 0.
#[test]
fn malformed_messages_are_answered_and_the_server_goes_on() {
    let (mut child, mut stdin, rx) = started_and_initialized(Stdio::piped());
    // No `initialized`. A body that is not JSON:
    stdin.write_all(b"Content-Length: 9\r\n\r\n{not json").unwrap();
    let e = wait_for(&rx, "parse error", |m| m.get("error").is_some());
    assert_eq!((e["error"]["code"].as_i64(), &e["id"]), (Some(-32700), &Value::Null), "{e}");
    // JSON that is not a message.
    stdin.write_all(&frame(&json!({ "jsonrpc": "2.0", "id": 2, "params": [] }))).unwrap();
    let e = wait_for(&rx, "invalid request", |m| m.get("error").is_some());
    assert_eq!((e["error"]["code"].as_i64(), &e["id"]), (Some(-32600), &json!(2)), "{e}");
    // A misspelled header: the body is skipped in step with the stream.
    let body = serde_json::to_vec(&json!({ "jsonrpc": "2.0", "id": 3, "method": "shutdown" })).unwrap();
    stdin.write_all(format!("Content-Lenght: {}\r\n\r\n", body.len()).as_bytes()).unwrap();
    stdin.write_all(&body).unwrap();
    let e = wait_for(&rx, "missing length", |m| m.get("error").is_some());
    assert_eq!((e["error"]["code"].as_i64(), &e["id"]), (Some(-32600), &json!(3)), "{e}");
    // Still serving: a document, a hover on it.
    let dir = scratch("lsp-malformed");
    let path = dir.join("a.sdf");
    let uri = format!("file://{}", path.display());
    let text = "scene { sphere(1) }\n";
    std::fs::write(&path, text).unwrap();
    stdin.write_all(&frame(&json!({ "jsonrpc": "2.0", "method": "textDocument/didOpen", "params": { "textDocument": { "uri": uri, "languageId": "sdf", "version": 1, "text": text } } }))).unwrap();
    stdin.write_all(&frame(&json!({ "jsonrpc": "2.0", "id": 4, "method": "textDocument/hover", "params": { "textDocument": { "uri": uri }, "position": { "line": 0, "character": 10 } } }))).unwrap();
    let hover = wait_for(&rx, "hover", |m| m["id"] == 4);
    assert!(hover["result"]["contents"].to_string().contains("sphere"), "{hover}");
    stdin.write_all(&frame(&json!({ "jsonrpc": "2.0", "id": 5, "method": "shutdown" }))).unwrap();
    wait_for(&rx, "shutdown response", |m| m["id"] == 5);
    stdin.write_all(&frame(&json!({ "jsonrpc": "2.0", "method": "exit" }))).unwrap();
    drop(stdin);
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    assert_eq!(status.code(), Some(0), "stderr: {stderr}");
    // Each bad message is logged.
    assert!(stderr.contains("not JSON") && stderr.contains("Content-Length"), "{stderr}");
}

#[test]
fn the_vscode_extension_is_whole() {
    let dir = root().join("editors/vscode");
    let read_json = |name: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}")))
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let package = read_json("package.json");
    let language = &package["contributes"]["languages"][0];
    assert_eq!((language["id"].as_str(), language["extensions"][0].as_str()), (Some("sdf"), Some(".sdf")));
    read_json(language["configuration"].as_str().unwrap());
    let grammar = package["contributes"]["grammars"][0]["path"].as_str().unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.join(grammar)).unwrap(),
        std::fs::read_to_string(root().join("grammar/sdf.tmLanguage.json")).unwrap(),
        "the extension's grammar is a copy of grammar/sdf.tmLanguage.json: copy it again"
    );
    let main = dir.join(package["main"].as_str().unwrap());
    let check = Command::new("node").arg("--check").arg(&main).output().expect("node runs (.ci/run installs it)");
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    let client = std::fs::read_to_string(&main).unwrap();
    assert!(client.contains("args: [\"lsp\"]"), "the client starts `sdfc lsp`");
}
