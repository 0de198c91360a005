//! The fixed routes, and the checks every request passes first: its `Host` header names this
//! server (no DNS rebinding), it carries the token, and it asks for a route that exists with
//! the method that route takes.
//!
//! | route | method | what |
//! |---|---|---|
//! | `/` | GET | the page; sets the token's cookie (`SameSite=Strict`) |
//! | `/app.js`, `/camera.js`, `/style.css` | GET | the page's modules and style |
//! | `/scene` | GET | the latest compilation: the scene's WGSL, params and camera, or its diagnostics |
//! | `/events` | GET | server-sent events: `scene` with the version after every compilation |
//! | `/frame` | POST, GET | the self-test's frame or report, kept in memory |

use crate::{MAX_BODY, State};
use std::io::Read;
use std::sync::atomic::Ordering;
use std::time::Duration;
use tiny_http::{Header, Method, Request, Response, StatusCode};

const INDEX_HTML: &str = include_str!("page/index.html");
const APP_JS: &str = include_str!("page/app.js");
const CAMERA_JS: &str = include_str!("page/camera.js");
const STYLE_CSS: &str = include_str!("page/style.css");

fn header(name: &str, value: &str) -> Header {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("a valid header")
}

fn text(status: u16, body: &str, kind: &str) -> Response<std::io::Cursor<Vec<u8>>> {
    // With its length, never chunked: every answer is whole in memory, and a length lets a
    // client (or a test) read exactly the body.
    Response::from_string(body)
        .with_chunked_threshold(usize::MAX)
        .with_status_code(StatusCode(status))
        .with_header(header("Content-Type", kind))
        .with_header(header("Cache-Control", "no-store"))
        .with_header(header("X-Content-Type-Options", "nosniff"))
        .with_header(header("Referrer-Policy", "no-referrer"))
        // The page loads only its own modules and talks only to this server; no other site
        // may frame it (clickjacking the buttons).
        .with_header(header("Content-Security-Policy", CONTENT_SECURITY_POLICY))
        .with_header(header("X-Frame-Options", "DENY"))
}

pub(crate) const CONTENT_SECURITY_POLICY: &str =
    "default-src 'self'; img-src 'self' blob: data:; object-src 'none'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

/// Event streams hold a thread and a connection each: a page that opens them in a loop gets a
/// 503 past this many.
const MAX_EVENT_STREAMS: usize = 32;

/// Compares without returning early, so the time taken says nothing about the token.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn query_token(url: &str) -> Option<&str> {
    let query = url.split_once('?')?.1;
    query.split('&').find_map(|kv| kv.strip_prefix("token="))
}

fn cookie_token(request: &Request) -> Option<String> {
    let cookies = request.headers().iter().find(|h| h.field.equiv("Cookie"))?.value.as_str().to_string();
    cookies.split(';').find_map(|c| c.trim().strip_prefix("sdfc_preview=").map(str::to_string))
}

pub(crate) fn handle(state: &State, mut request: Request) {
    let host = request.headers().iter().find(|h| h.field.equiv("Host")).map(|h| h.value.as_str().to_string());
    if !host.as_deref().is_some_and(|h| state.hosts.iter().any(|ok| ok.eq_ignore_ascii_case(h))) {
        let _ = request.respond(text(403, "forbidden: this preview answers only to its own address\n", "text/plain"));
        return;
    }
    let url = request.url().to_string();
    let from_query = query_token(&url).is_some_and(|t| same(t, &state.token));
    let from_cookie = cookie_token(&request).is_some_and(|t| same(&t, &state.token));
    if !(from_query || from_cookie) {
        let _ = request.respond(text(403, "forbidden: the token is missing or wrong; open the URL sdfc printed\n", "text/plain"));
        return;
    }
    let path = url.split('?').next().unwrap_or("");
    let method = request.method().clone();
    let response = match (path, &method) {
        ("/", Method::Get) => text(200, INDEX_HTML, "text/html; charset=utf-8")
            .with_header(header("Set-Cookie", &format!("sdfc_preview={}; Path=/; SameSite=Strict; HttpOnly", state.token))),
        ("/app.js", Method::Get) => text(200, APP_JS, "text/javascript; charset=utf-8"),
        ("/camera.js", Method::Get) => text(200, CAMERA_JS, "text/javascript; charset=utf-8"),
        ("/style.css", Method::Get) => text(200, STYLE_CSS, "text/css; charset=utf-8"),
        ("/scene", Method::Get) => {
            let scene = state.shared.lock().unwrap_or_else(|p| p.into_inner()).scene.clone();
            text(200, &scene, "application/json")
        }
        ("/events", Method::Get) => {
            if state.event_streams.fetch_add(1, Ordering::SeqCst) >= MAX_EVENT_STREAMS {
                state.event_streams.fetch_sub(1, Ordering::SeqCst);
                text(503, "too many event streams\n", "text/plain")
            } else {
                // Written straight to the connection (tiny_http would buffer a streamed body),
                // and closed by the client.
                events(state, request.into_writer());
                state.event_streams.fetch_sub(1, Ordering::SeqCst);
                return;
            }
        }
        ("/frame", Method::Post) => {
            let mut body = vec![];
            let read = request.as_reader().take(MAX_BODY as u64 + 1).read_to_end(&mut body);
            if read.is_err() || body.len() > MAX_BODY {
                text(413, "too large\n", "text/plain")
            } else {
                state.shared.lock().unwrap_or_else(|p| p.into_inner()).frame = Some(body);
                text(200, "{}", "application/json")
            }
        }
        ("/frame", Method::Get) => match state.shared.lock().unwrap_or_else(|p| p.into_inner()).frame.clone() {
            Some(f) => Response::from_data(f)
                .with_chunked_threshold(usize::MAX)
                .with_header(header("Content-Type", "application/json"))
                .with_header(header("Cache-Control", "no-store")),
            None => text(404, "no frame yet\n", "text/plain"),
        },
        ("/" | "/app.js" | "/camera.js" | "/style.css" | "/scene" | "/events" | "/frame", _) => {
            text(405, "method not allowed\n", "text/plain")
        }
        _ => text(404, "not found\n", "text/plain"),
    };
    let _ = request.respond(response);
}

/// The event stream: one `scene` event per compilation (the first at once), a comment every
/// few seconds so that a closed connection is noticed, until a write fails.
fn events(state: &State, mut out: Box<dyn std::io::Write + Send>) {
    use std::io::Write;
    if out.write_all(b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n").is_err() {
        return;
    }
    let mut sent = 0;
    loop {
        let message = {
            let shared = state.shared.lock().unwrap_or_else(|p| p.into_inner());
            let (shared, _) =
                state.changed.wait_timeout_while(shared, Duration::from_secs(10), |s| s.version == sent).unwrap_or_else(|p| p.into_inner());
            if shared.version != sent {
                sent = shared.version;
                format!("event: scene\ndata: {sent}\n\n")
            } else {
                ": still here\n\n".to_string()
            }
        };
        if out.write_all(message.as_bytes()).and_then(|_| out.flush()).is_err() {
            return;
        }
    }
}
