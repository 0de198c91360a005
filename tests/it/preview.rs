//! `sdfc preview` over HTTP, as a browser and as an attacker would talk to it: every route, 404s,
//! a missing or wrong token, a foreign `Host` header, path traversal, the listening address; the
//! reload event after a save, the diagnostics of a broken edit and the recovery after the fix.

use crate::support::*;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::time::Duration;

/// A running `sdfc preview`, stopped (by its PID) when dropped.
/// One raw HTTP/1.1 request; returns the status and the body.
fn request(port: u16, method: &str, path: &str, host: Option<&str>, extra: &str, body: &str) -> (u16, String) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let host = host.map(|h| format!("Host: {h}\r\n")).unwrap_or_default();
    write!(s, "{method} {path} HTTP/1.1\r\n{host}{extra}Content-Length: {}\r\nConnection: close\r\n\r\n{body}", body.len()).unwrap();
    let mut out = String::new();
    let _ = s.read_to_string(&mut out);
    let status = out.split_whitespace().nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    let body = out.split_once("\r\n\r\n").map(|(_, b)| b.to_string()).unwrap_or_default();
    (status, body)
}

fn get(s: &PreviewServer, path: &str) -> (u16, String) {
    let sep = if path.contains('?') { '&' } else { '?' };
    request(s.port, "GET", &format!("{path}{sep}token={}", s.token), Some(&format!("127.0.0.1:{}", s.port)), "", "")
}

const SCENE: &str = "param r = 0.5 in 0.1..1\ncamera { position: [0, 1, 4], target: [0, 0, 0] }\nscene { sphere(r).color(#ff8800) }\n";

#[test]
fn routes_answer_and_everything_else_is_refused() {
    let dir = scratch("preview-routes");
    let scene = dir.join("s.sdf");
    std::fs::write(&scene, SCENE).unwrap();
    let s = preview_server(&scene);
    let host = format!("127.0.0.1:{}", s.port);
    for (path, needle) in [
        ("/", "<canvas"),
        ("/app.js", "getCompilationInfo"),
        ("/camera.js", "export class Camera"),
        ("/style.css", "#panel"),
        ("/scene", "\"ok\":true"),
    ] {
        let (code, body) = get(&s, path);
        assert_eq!(code, 200, "{path}");
        assert!(body.contains(needle), "{path}: {}", &body[..body.len().min(200)]);
    }
    // The scene carries what the page needs.
    let (_, body) = get(&s, "/scene");
    let v: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert!(v["scene"]["wgsl"].as_str().unwrap().contains("fn sdfc_preview_fs"));
    assert_eq!(v["scene"]["params"][0]["name"], "r");
    assert_eq!(v["scene"]["camera"]["position"][2], 4.0);
    // The page's cookie carries the token for the modules and events.
    let mut c = TcpStream::connect(("127.0.0.1", s.port)).unwrap();
    write!(c, "GET /?token={} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n", s.token).unwrap();
    let mut head = String::new();
    c.read_to_string(&mut head).unwrap();
    assert!(head.contains(&format!("Set-Cookie: sdfc_preview={}; Path=/; SameSite=Strict; HttpOnly", s.token)), "{head}");
    // Other sites may not frame the page or have it load anything but its own modules.
    assert!(
        head.contains("X-Frame-Options: DENY") && head.contains("frame-ancestors 'none'") && head.contains("default-src 'self'"),
        "{head}"
    );
    let (code, _) = request(s.port, "GET", "/app.js", Some(&host), &format!("Cookie: sdfc_preview={}\r\n", s.token), "");
    assert_eq!(code, 200);
    // No token, a wrong token, a wrong cookie.
    for (path, extra) in
        [("/", ""), ("/scene", ""), ("/?token=0123", ""), ("/scene?token=", ""), ("/app.js", "Cookie: sdfc_preview=nope\r\n")]
    {
        let (code, _) = request(s.port, "GET", path, Some(&host), extra, "");
        assert_eq!(code, 403, "{path} {extra}");
    }
    // A foreign or missing Host header (DNS rebinding), even with the token.
    for h in [Some("evil.example:80"), Some(&format!("evil.example:{}", s.port) as &str), Some("127.0.0.1:1"), None] {
        let (code, _) = request(s.port, "GET", &format!("/?token={}", s.token), h, "", "");
        assert_eq!(code, 403, "{h:?}");
    }
    let (code, _) = request(s.port, "GET", &format!("/scene?token={}", s.token), Some(&format!("localhost:{}", s.port)), "", "");
    assert_eq!(code, 200);
    // Only the fixed routes: no path reaches a file.
    for path in [
        "/../Cargo.toml",
        "/%2e%2e/%2e%2e/etc/passwd",
        "//etc/passwd",
        "/app.js/../../Cargo.toml",
        "/s.sdf",
        "/index.html",
        "/page/app.js",
        "/frame/../scene.sdf",
    ] {
        let (code, body) = get(&s, path);
        assert_eq!(code, 404, "{path}: {body}");
    }
    // Methods.
    let (code, _) = request(s.port, "POST", &format!("/scene?token={}", s.token), Some(&host), "", "{}");
    assert_eq!(code, 405);
    let (code, _) = request(s.port, "DELETE", &format!("/?token={}", s.token), Some(&host), "", "");
    assert_eq!(code, 405);
    // The self-test's frame is kept in memory, not written anywhere.
    let (code, _) = get(&s, "/frame");
    assert_eq!(code, 404);
    let (code, _) = request(s.port, "POST", &format!("/frame?token={}", s.token), Some(&host), "", "{\"kind\":\"frame\"}");
    assert_eq!(code, 200);
    assert_eq!(get(&s, "/frame"), (200, "{\"kind\":\"frame\"}".to_string()));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "the preview wrote a file");
    // It listens on loopback only: the kernel's table of listening sockets says so.
    let tcp = std::fs::read_to_string("/proc/net/tcp").unwrap();
    let port_hex = format!(":{:04X}", s.port);
    let listening: Vec<&str> = tcp
        .lines()
        .filter(|l| l.split_whitespace().nth(1).is_some_and(|a| a.ends_with(&port_hex)) && l.split_whitespace().nth(3) == Some("0A"))
        .collect();
    assert!(!listening.is_empty(), "no listening socket on port {}", s.port);
    for l in listening {
        assert_eq!(l.split_whitespace().nth(1).unwrap(), format!("0100007F{port_hex}"), "listening beyond loopback: {l}");
    }
}

/// The server's event stream, read with a timeout.
fn event_stream(s: &PreviewServer) -> BufReader<TcpStream> {
    let mut stream = TcpStream::connect(("127.0.0.1", s.port)).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(15))).unwrap();
    write!(stream, "GET /events?token={} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n", s.token, s.port).unwrap();
    BufReader::new(stream)
}

/// Reads server-sent events until one named `scene` arrives; returns its data (the version).
fn next_event(reader: &mut BufReader<TcpStream>) -> u64 {
    let mut name = String::new();
    // The stream's keep-alives arrive within the read timeout: the deadline is on the event.
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    loop {
        assert!(std::time::Instant::now() < deadline, "no scene event within 30 s");
        let mut line = String::new();
        if reader.read_line(&mut line).unwrap() == 0 {
            panic!("the event stream ended");
        }
        // Chunked encoding puts the chunk sizes on lines of their own.
        let line = line.trim_end();
        if let Some(n) = line.strip_prefix("event: ") {
            name = n.to_string();
        } else if let Some(d) = line.strip_prefix("data: ")
            && name == "scene"
        {
            return d.parse().unwrap();
        }
    }
}

#[test]
fn saves_reload_and_broken_edits_show_their_diagnostics() {
    let dir = scratch("preview-reload");
    let scene = dir.join("s.sdf");
    std::fs::write(&scene, SCENE).unwrap();
    let s = preview_server(&scene);
    let mut events = event_stream(&s);
    assert_eq!(next_event(&mut events), 1);
    // An edit. How soon the event comes is measured by bench/preview.sh, not asserted here.
    std::thread::sleep(Duration::from_millis(200));
    std::fs::write(&scene, SCENE.replace("#ff8800", "#0088ff")).unwrap();
    assert_eq!(next_event(&mut events), 2);
    let (_, body) = get(&s, "/scene");
    assert!(body.contains("\"version\":2") && body.contains("\"ok\":true"), "{body}");
    // A broken edit: the diagnostics, with file, line, column and message.
    std::fs::write(&scene, "param r = 0.5 in 0.1..1\nscene { sphere(r).colr(#ff8800) }\n").unwrap();
    assert_eq!(next_event(&mut events), 3);
    let (_, body) = get(&s, "/scene");
    let v: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(v["ok"], false, "{body}");
    let d = &v["diagnostics"][0];
    assert!(d["file"].as_str().unwrap().ends_with("s.sdf"), "{d}");
    assert_eq!((d["line"].as_u64(), d["column"].as_u64()), (Some(2), Some(19)), "{d}");
    assert!(d["message"].as_str().unwrap().contains("unknown method `.colr`"), "{d}");
    // The fix clears it.
    std::fs::write(&scene, SCENE).unwrap();
    assert_eq!(next_event(&mut events), 4);
    let (_, body) = get(&s, "/scene");
    assert!(body.contains("\"ok\":true"), "{body}");
}

/// `git checkout`, `git stash` and some editors delete the scene and write it again: the preview
/// says so in the terminal, and picks the file up again when it is back, named relative to
/// the directory it was started in.
#[test]
fn a_scene_deleted_and_made_again_is_reloaded() {
    let dir = scratch("preview-recreate");
    let log_dir = scratch("preview-recreate-log");
    std::fs::write(dir.join("r.sdf"), SCENE).unwrap();
    let log = std::fs::File::create(log_dir.join("stderr")).unwrap();
    let s = preview_server_in(Some(&dir), std::path::Path::new("r.sdf"), log.into());
    let mut events = event_stream(&s);
    assert_eq!(next_event(&mut events), 1);
    std::thread::sleep(Duration::from_millis(200));
    std::fs::remove_file(dir.join("r.sdf")).unwrap();
    assert_eq!(next_event(&mut events), 2);
    let (_, body) = get(&s, "/scene");
    assert!(body.contains("\"ok\":false"), "{body}");
    std::thread::sleep(Duration::from_millis(200));
    std::fs::write(dir.join("r.sdf"), SCENE.replace("#ff8800", "#0088ff")).unwrap();
    assert_eq!(next_event(&mut events), 3);
    let (_, body) = get(&s, "/scene");
    assert!(body.contains("\"version\":3") && body.contains("\"ok\":true"), "{body}");
    // Later edits reload too.
    std::thread::sleep(Duration::from_millis(200));
    std::fs::write(dir.join("r.sdf"), SCENE).unwrap();
    assert_eq!(next_event(&mut events), 4);
    drop(s);
    let said = std::fs::read_to_string(log_dir.join("stderr")).unwrap();
    assert!(said.contains("r.sdf was removed") && said.contains("r.sdf is back"), "{said}");
}

#[test]
fn saving_an_imported_file_reloads_and_a_new_import_is_watched_too() {
    let dir = scratch("preview-imports");
    let scene = dir.join("main.sdf");
    std::fs::create_dir_all(dir.join("lib")).unwrap();
    std::fs::write(dir.join("lib/shapes.sdf"), "fn blob(r) = sphere(r)\n").unwrap();
    std::fs::write(dir.join("lib/more.sdf"), "fn slab() = box([1, 0.1, 1])\n").unwrap();
    std::fs::write(&scene, "import \"lib/shapes.sdf\"\nscene { blob(0.5) }\n").unwrap();
    let s = preview_server(&scene);
    let mut events = event_stream(&s);
    assert_eq!(next_event(&mut events), 1);
    std::thread::sleep(Duration::from_millis(200));
    // The imported file, in another directory than the scene.
    std::fs::write(dir.join("lib/shapes.sdf"), "fn blob(r) = sphere(r * 2)\n").unwrap();
    assert_eq!(next_event(&mut events), 2);
    // A file imported only by the new version is watched from then on.
    std::fs::write(&scene, "import \"lib/shapes.sdf\"\nimport \"lib/more.sdf\"\nscene { blob(0.5) | slab() }\n").unwrap();
    assert_eq!(next_event(&mut events), 3);
    std::thread::sleep(Duration::from_millis(200));
    std::fs::write(dir.join("lib/more.sdf"), "fn slab() = box([1, 0.2, 1])\n").unwrap();
    assert_eq!(next_event(&mut events), 4);
    let (_, body) = get(&s, "/scene");
    assert!(body.contains("\"version\":4") && body.contains("\"ok\":true"), "{body}");
}

/// A scene that imports a mesh: the page gets the mesh's grid beside the shader, and saving a
/// new mesh file reloads the scene with the new grid.
#[test]
fn saving_an_imported_mesh_reloads_with_its_new_grid() {
    let dir = scratch("preview-mesh");
    let tetra = |s: f64| format!("v 0 0 0\nv {s} 0 0\nv 0 {s} 0\nv 0 0 {s}\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n");
    std::fs::write(dir.join("part.obj"), tetra(1.0)).unwrap();
    let scene = dir.join("main.sdf");
    std::fs::write(&scene, "scene {\n    mesh(\"part.obj\").round(0.05)\n}\n").unwrap();
    let s = preview_server(&scene);
    let mut events = event_stream(&s);
    assert_eq!(next_event(&mut events), 1);
    let words = |body: &str| -> Vec<u64> {
        let v: serde_json::Value = serde_json::from_str(body).unwrap();
        let data =
            v["scene"]["data"].as_array().or(v["data"].as_array()).unwrap_or_else(|| panic!("no grid in {}", &body[..body.len().min(300)]));
        data.iter().map(|w| w.as_u64().unwrap()).collect()
    };
    let (_, first) = get(&s, "/scene");
    assert!(first.contains("sdfc_mesh_grid") && first.contains("@binding(2) var<storage, read> sdfc_cull"), "the shader reads the grid");
    let before = words(&first);
    std::thread::sleep(Duration::from_millis(200));
    std::fs::write(dir.join("part.obj"), tetra(2.0)).unwrap();
    assert_eq!(next_event(&mut events), 2);
    let (_, second) = get(&s, "/scene");
    assert!(second.contains("\"version\":2") && second.contains("\"ok\":true"), "{}", &second[..second.len().min(300)]);
    assert_ne!(words(&second), before, "the grid follows the file");
}

#[test]
fn event_streams_are_capped() {
    let dir = scratch("preview-streams");
    let scene = dir.join("s.sdf");
    std::fs::write(&scene, SCENE).unwrap();
    let s = preview_server(&scene);
    let open: Vec<BufReader<TcpStream>> = (0..32)
        .map(|_| {
            let mut c = TcpStream::connect(("127.0.0.1", s.port)).unwrap();
            c.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
            write!(c, "GET /events?token={} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n", s.token, s.port).unwrap();
            let mut r = BufReader::new(c);
            assert_eq!(next_event(&mut r), 1);
            r
        })
        .collect();
    let (code, _) = get(&s, "/events");
    assert_eq!(code, 503);
    // Closed streams free their places (noticed at the next write, a keep-alive within 10 s).
    drop(open);
    let start = std::time::Instant::now();
    loop {
        let mut c = TcpStream::connect(("127.0.0.1", s.port)).unwrap();
        c.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        write!(c, "GET /events?token={} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n", s.token, s.port).unwrap();
        let mut line = String::new();
        BufReader::new(c).read_line(&mut line).unwrap();
        if line.contains(" 200 ") {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(30), "closed streams were never freed: {line}");
        std::thread::sleep(Duration::from_millis(500));
    }
}
