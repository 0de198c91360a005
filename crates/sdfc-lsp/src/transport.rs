//! The stdio transport: framed JSON-RPC in and out, forgiving of a client that sends a bad
//! message. lsp-server's own stdio reader ends the connection on the first malformed message;
//! this one answers as JSON-RPC 2.0 says and reads on:
//!
//! - a body that is not JSON: `-32700` (parse error), with a null id;
//! - JSON that is not a request, notification or response: `-32600` (invalid request), with the
//!   message's id when it has one;
//! - a header block without `Content-Length` (misspelled, say): the JSON value that follows is
//!   read to stay in step, and answered with `-32600`;
//! - a body over [`MAX_MESSAGE_BYTES`]: skipped, and answered with `-32600`.
//!
//! Each is also logged on stderr. Messages the server sends go out through one lock on stdout, so
//! that these answers and the server's never interleave.

use lsp_server::{Connection, ErrorCode, Message, RequestId, Response};
use std::io::{BufRead, Read, Write};
use std::sync::{Arc, Mutex};

/// The largest message body read; a bigger one is skipped unread.
pub const MAX_MESSAGE_BYTES: usize = 64 << 20;

/// One framed message as read: the message, or what to answer instead.
#[derive(Debug)]
pub enum Incoming {
    Message(Message),
    /// A message that cannot be taken: the error to answer, with the id if one was readable.
    Bad {
        id: Option<RequestId>,
        code: ErrorCode,
        message: String,
    },
}

/// Reads the next framed message; `None` at the end of the input.
pub fn read_incoming(input: &mut impl BufRead) -> std::io::Result<Option<Incoming>> {
    let mut length: Option<usize> = None;
    let mut bad_length = None;
    let mut any_header = false;
    loop {
        let mut line = String::new();
        if input.read_line(&mut line)? == 0 {
            return Ok(None);
        }
        let line = line.trim_end_matches(['\r', '\n']);
        if line.is_empty() {
            if any_header {
                break;
            }
            // Blank lines between messages carry nothing.
            continue;
        }
        any_header = true;
        if let Some((name, value)) = line.split_once(':')
            && name.trim().eq_ignore_ascii_case("content-length")
        {
            match value.trim().parse::<usize>() {
                Ok(n) => length = Some(n),
                Err(_) => bad_length = Some(value.trim().to_string()),
            }
        }
    }
    let Some(length) = length else {
        // Keep in step: the body is the JSON value that follows the headers.
        let value = serde_json::Deserializer::from_reader(&mut *input).into_iter::<serde_json::Value>().next();
        let id = value.as_ref().and_then(|v| v.as_ref().ok()).and_then(id_of);
        let why = match bad_length {
            Some(v) => format!("the Content-Length header is not a number: {v:?}"),
            None => "the message has no Content-Length header".into(),
        };
        return Ok(Some(Incoming::Bad { id, code: ErrorCode::InvalidRequest, message: why }));
    };
    if length > MAX_MESSAGE_BYTES {
        std::io::copy(&mut input.take(length as u64), &mut std::io::sink())?;
        return Ok(Some(Incoming::Bad {
            id: None,
            code: ErrorCode::InvalidRequest,
            message: format!("the message is {length} bytes; the limit is {MAX_MESSAGE_BYTES}"),
        }));
    }
    let mut body = vec![0; length];
    input.read_exact(&mut body)?;
    let value: serde_json::Value = match serde_json::from_slice(&body) {
        Ok(v) => v,
        Err(e) => {
            return Ok(Some(Incoming::Bad { id: None, code: ErrorCode::ParseError, message: format!("the message is not JSON: {e}") }));
        }
    };
    let id = id_of(&value);
    // lsp-server reads any object with an id as a response; JSON-RPC wants a method, or a
    // result or an error.
    if !["method", "result", "error"].iter().any(|k| value.get(k).is_some()) {
        return Ok(Some(Incoming::Bad {
            id,
            code: ErrorCode::InvalidRequest,
            message: "the message has no method, result or error".into(),
        }));
    }
    Ok(Some(match serde_json::from_value::<Message>(value) {
        Ok(m) => Incoming::Message(m),
        Err(e) => {
            Incoming::Bad { id, code: ErrorCode::InvalidRequest, message: format!("not a JSON-RPC request, notification or response: {e}") }
        }
    }))
}

/// The id of a message, when it has a readable one.
fn id_of(v: &serde_json::Value) -> Option<RequestId> {
    match v.get("id")? {
        serde_json::Value::Number(n) => n.as_i64().and_then(|n| i32::try_from(n).ok()).map(RequestId::from),
        serde_json::Value::String(s) => Some(RequestId::from(s.clone())),
        _ => None,
    }
}

/// The JSON-RPC error response to a bad message (with `"id": null` when the id is unknown, as the
/// specification asks; lsp-server's `Response` cannot carry a null id).
fn error_response(id: Option<RequestId>, code: ErrorCode, message: &str) -> serde_json::Value {
    let id = match id {
        Some(id) => serde_json::to_value(id).expect("ids serialize"),
        None => serde_json::Value::Null,
    };
    serde_json::json!({ "jsonrpc": "2.0", "id": id, "error": { "code": code as i32, "message": message } })
}

fn write_framed(out: &Mutex<std::io::Stdout>, text: &str) -> std::io::Result<()> {
    let stdout = out.lock().unwrap_or_else(|p| p.into_inner());
    let mut w = stdout.lock();
    write!(w, "Content-Length: {}\r\n\r\n{text}", text.len())?;
    w.flush()
}

/// A connection over stdio whose reader survives malformed messages; the threads end when the
/// input ends or the connection is dropped.
pub fn stdio() -> (Connection, Vec<std::thread::JoinHandle<()>>) {
    let (server, client) = Connection::memory();
    let stdout = Arc::new(Mutex::new(std::io::stdout()));
    let out = stdout.clone();
    let to_server = client.sender;
    let reader = std::thread::spawn(move || {
        let mut input = std::io::stdin().lock();
        loop {
            match read_incoming(&mut input) {
                Ok(None) => break,
                Ok(Some(Incoming::Message(m))) => {
                    let exit = matches!(&m, Message::Notification(n) if n.method == "exit");
                    if to_server.send(m).is_err() || exit {
                        break;
                    }
                }
                Ok(Some(Incoming::Bad { id, code, message })) => {
                    eprintln!("sdfc lsp: {message}");
                    if write_framed(&out, &error_response(id, code, &message).to_string()).is_err() {
                        break;
                    }
                }
                Err(e) => {
                    eprintln!("sdfc lsp: cannot read the client's messages: {e}");
                    break;
                }
            }
        }
    });
    let from_server = client.receiver;
    let writer = std::thread::spawn(move || {
        for m in from_server {
            let text = match m {
                Message::Response(r) => serde_json::to_value(r).map(with_version),
                Message::Request(r) => serde_json::to_value(r).map(with_version),
                Message::Notification(n) => serde_json::to_value(n).map(with_version),
            };
            let Ok(text) = text else { continue };
            if write_framed(&stdout, &text.to_string()).is_err() {
                break;
            }
        }
    });
    (server, vec![reader, writer])
}

fn with_version(mut v: serde_json::Value) -> serde_json::Value {
    if let Some(o) = v.as_object_mut() {
        o.insert("jsonrpc".into(), "2.0".into());
    }
    v
}

/// The answer sent for a request that arrives before `initialize` or after a bad start.
pub fn not_initialized(id: RequestId) -> Response {
    Response::new_err(id, ErrorCode::ServerNotInitialized as i32, "the server is not initialized yet: send `initialize` first".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(input: &str) -> Vec<String> {
        let mut r = std::io::BufReader::new(input.as_bytes());
        let mut out = vec![];
        while let Some(f) = read_incoming(&mut r).unwrap() {
            out.push(match f {
                Incoming::Message(Message::Request(r)) => format!("request {}", r.method),
                Incoming::Message(Message::Notification(n)) => format!("notification {}", n.method),
                Incoming::Message(Message::Response(_)) => "response".into(),
                Incoming::Bad { id, code, .. } => format!("bad {} {}", code as i32, id.map_or("null".into(), |i| i.to_string())),
            });
        }
        out
    }

    fn framed(body: &str) -> String {
        format!("Content-Length: {}\r\n\r\n{body}", body.len())
    }

    #[test]
    fn bad_messages_are_answered_and_reading_goes_on() {
        let good = framed(r#"{"jsonrpc":"2.0","method":"initialized","params":{}}"#);
        let input = [
            framed("{not json"),
            framed(r#"{"jsonrpc":"2.0","id":7,"params":3}"#),
            "Content-Lenght: 40\r\n\r\n{\"jsonrpc\":\"2.0\",\"id\":8,\"method\":\"x\"}".to_string(),
            good.clone(),
        ]
        .concat();
        assert_eq!(frames(&input), ["bad -32700 null", "bad -32600 7", "bad -32600 8", "notification initialized"]);
    }
}
