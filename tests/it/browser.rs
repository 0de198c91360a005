//! The preview in a real browser: headless Chromium with WebGPU on its software adapter
//! (SwiftShader). The page, in self-test mode, renders a frame at the scene's camera, reads the
//! pixels back and posts them to the server: they must match `sdfc render --backend cpu`; an
//! edit must show in the next frame, a broken edit as its diagnostic. And every example's WGSL is
//! compiled by the browser's own WGSL compiler (not naga): any message it rejects is a bug.
//!
//! Chromium must be installed (`.ci/run` installs Debian's `chromium`); without it these tests
//! fail, they do not skip.

use crate::support::*;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A child process stopped by its PID when dropped.
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn chromium() -> String {
    if let Ok(c) = std::env::var("SDFC_CHROMIUM") {
        return c;
    }
    for c in ["chromium", "chromium-browser", "google-chrome"] {
        if Command::new(c).arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok_and(|s| s.success()) {
            return c.to_string();
        }
    }
    panic!("no Chromium: install Debian's `chromium` (.ci/run does), or set SDFC_CHROMIUM");
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Headless Chromium with WebGPU on SwiftShader, its DevTools on `debug_port`, at `url`.
fn browser(url: &str, debug_port: u16, profile: &std::path::Path) -> Killed {
    chromium_with(
        &[
            "--enable-unsafe-webgpu",
            "--enable-features=Vulkan",
            "--use-vulkan=swiftshader",
            "--use-webgpu-adapter=swiftshader",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-vulkan-surface",
        ],
        url,
        debug_port,
        profile,
    )
}

fn chromium_with(webgpu: &[&str], url: &str, debug_port: u16, profile: &std::path::Path) -> Killed {
    let child = Command::new(chromium())
        .args(["--headless=new", "--no-sandbox"])
        .args(webgpu)
        .args([
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            // Tabs opened through DevTools are background tabs: keep them at full speed.
            "--disable-background-timer-throttling",
            "--disable-renderer-backgrounding",
            "--disable-backgrounding-occluded-windows",
            &format!("--user-data-dir={}", profile.display()),
            &format!("--remote-debugging-port={debug_port}"),
            url,
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("Chromium starts");
    Killed(child)
}

fn http(port: u16, method: &str, path: &str) -> (u16, String) {
    let Ok(mut s) = TcpStream::connect(("127.0.0.1", port)) else {
        return (0, String::new());
    };
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let _ = write!(s, "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
    // Read the head, then the body by its length: Chromium's DevTools server keeps the
    // connection open after answering.
    let mut r = BufReader::new(s);
    let mut status_line = String::new();
    let _ = r.read_line(&mut status_line);
    let status = status_line.split_whitespace().nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    let mut length = None;
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).unwrap_or(0) == 0 || line == "\r\n" {
            break;
        }
        if let Some((k, v)) = line.split_once(':')
            && k.eq_ignore_ascii_case("content-length")
        {
            length = v.trim().parse::<usize>().ok();
        }
    }
    let mut body = vec![];
    match length {
        Some(n) => {
            body.resize(n, 0);
            let _ = r.read_exact(&mut body);
        }
        None => {
            let _ = r.read_to_end(&mut body);
        }
    }
    (status, String::from_utf8_lossy(&body).into_owned())
}

/// Waits for the page to post a report of at least `version`.
fn report(p: &PreviewServer, version: u64) -> serde_json::Value {
    let v = any_report(p, version);
    assert_ne!(v["kind"], "unsupported", "the browser has no WebGPU adapter");
    assert_ne!(v["kind"], "error", "the page failed: {}", v["message"]);
    v
}

fn any_report(p: &PreviewServer, version: u64) -> serde_json::Value {
    let start = Instant::now();
    loop {
        let (code, body) = http(p.port, "GET", &format!("/frame?token={}", p.token));
        if code == 200 {
            let v: serde_json::Value = serde_json::from_str(&body).unwrap();
            if v["version"].as_u64().unwrap_or(0) >= version {
                return v;
            }
        }
        assert!(start.elapsed() < Duration::from_secs(90), "no report of version {version} from the page");
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn base64(s: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        _ => 63,
    };
    let bytes: Vec<u8> = s.bytes().filter(|&c| c != b'=').map(value).collect();
    bytes
        .chunks(4)
        .flat_map(|c| {
            let n = c.iter().enumerate().fold(0u32, |acc, (i, &v)| acc | (v as u32) << (18 - 6 * i));
            let all = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
            all[..c.len() - 1].to_vec()
        })
        .collect()
}

/// Pixels (RGB) off by more than 16 levels in any channel between the page's frame and a PNG.
fn differing(frame: &serde_json::Value, png: &std::path::Path) -> usize {
    let rgba = base64(frame["rgba"].as_str().unwrap());
    let img = image::open(png).unwrap().to_rgb8();
    assert_eq!((frame["width"].as_u64().unwrap() as u32, frame["height"].as_u64().unwrap() as u32), img.dimensions());
    img.pixels().zip(rgba.chunks(4)).filter(|(a, b)| (0..3).any(|c| (a.0[c] as i32 - b[c] as i32).abs() > 16)).count()
}

fn cpu_render(scene: &std::path::Path, out: &std::path::Path) {
    cpu_render_at(scene, out, 0.0);
}

fn cpu_render_at(scene: &std::path::Path, out: &std::path::Path, time: f64) {
    let t = time.to_string();
    let args = [
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--width",
        "96",
        "--height",
        "54",
        "--samples",
        "1",
        "--time",
        &t,
    ];
    let run = sdfc(&args);
    assert_eq!(run.code, 0, "{}", run.stderr);
}

const SCENE: &str = "material clay { color: #d07a3f, roughness: 0.5 }\n\
camera { position: [0, 1.6, 4], target: [0, 0.4, 0], fov: 40 }\n\
light { direction: [-0.5, 1, 0.4], shadow: 12 }\n\
param r = 0.6 in 0.2..1\n\
scene { plane().color(#8a8f98) sphere(r).translate([0, r, 0]).material(clay) box(0.6).rotate([0, 30, 0]).translate([1.2, 0.3, -0.3]).color(#3a6fd0) }\n";

#[test]
fn the_page_renders_like_the_cpu_backend_and_follows_edits() {
    let dir = scratch("browser-selftest");
    let scene = dir.join("scene.sdf");
    std::fs::write(&scene, SCENE).unwrap();
    let p = preview_server(&scene);
    let url = format!("http://127.0.0.1:{}/?token={}&selftest=1&w=96&h=54", p.port, p.token);
    let _chromium = browser(&url, free_port(), &dir.join("profile"));

    let first = report(&p, 1);
    assert_eq!(first["kind"], "frame", "{first}");
    cpu_render(&scene, &dir.join("cpu1.png"));
    let off = differing(&first, &dir.join("cpu1.png"));
    assert!(off * 50 <= 96 * 54, "{off} pixels of the browser's frame differ from the CPU backend's");

    // An edit: the sphere turns green in the next frame.
    std::fs::write(&scene, SCENE.replace("#d07a3f", "#30c050")).unwrap();
    let second = report(&p, 2);
    assert_eq!(second["kind"], "frame", "{second}");
    cpu_render(&scene, &dir.join("cpu2.png"));
    let off = differing(&second, &dir.join("cpu2.png"));
    assert!(off * 50 <= 96 * 54, "{off} pixels of the edited frame differ from the CPU backend's");
    let changed = differing(&second, &dir.join("cpu1.png"));
    assert!(changed > 200, "the edit changed only {changed} pixels");

    // A broken edit: the page reports the diagnostic.
    std::fs::write(&scene, SCENE.replace("sphere(r)", "sphere(radius: r, size: 2)")).unwrap();
    let third = report(&p, 3);
    assert_eq!(third["kind"], "diagnostics", "{third}");
    let d = &third["diagnostics"][0];
    assert!(d["message"].as_str().unwrap().contains("has no argument `size`"), "{d}");
    assert_eq!(d["line"], 5, "{d}");
}

/// An imported mesh in the page: its grid reaches the browser beside the shader, and the frame
/// is the CPU backend's (whose distance is exact) but for a few pixels.
#[test]
fn the_page_draws_an_imported_mesh_like_the_cpu_backend() {
    let dir = scratch("browser-mesh");
    let tetra = "v -1 0 -1\nv 1 0 -1\nv 0 0 1\nv 0 1.4 0\nf 1 2 3\nf 1 4 2\nf 2 4 3\nf 3 4 1\n";
    std::fs::write(dir.join("part.obj"), tetra).unwrap();
    let scene = dir.join("scene.sdf");
    std::fs::write(
        &scene,
        "camera { position: [2.5, 2, 3], target: [0, 0.5, 0], fov: 45 }\nlight { direction: [-0.5, 1, 0.4], shadow: 12 }\n\nscene {\n    mesh(\"part.obj\").round(0.05).color(#d07a3f)\n}\n",
    )
    .unwrap();
    let p = preview_server(&scene);
    let url = format!("http://127.0.0.1:{}/?token={}&selftest=1&w=96&h=54", p.port, p.token);
    let _chromium = browser(&url, free_port(), &dir.join("profile"));
    let first = report(&p, 1);
    assert_eq!(first["kind"], "frame", "{first}");
    cpu_render(&scene, &dir.join("cpu.png"));
    let off = differing(&first, &dir.join("cpu.png"));
    assert!(off * 50 <= 96 * 54, "{off} pixels of the browser's frame differ from the CPU backend's");
}

#[test]
fn every_example_passes_the_browsers_wgsl_compiler() {
    let dir = scratch("browser-compile");
    let debug = free_port();
    let _chromium = browser("about:blank", debug, &dir.join("profile"));
    let mut checked = 0;
    for ex in example_scenes() {
        let p = preview_server(&ex);
        // The DevTools endpoint decodes the URL and keeps it only up to a raw `&`: `%26`.
        let url = format!("http://127.0.0.1:{}/?check=1%26token={}", p.port, p.token);
        // A new tab through the DevTools HTTP endpoint.
        let start = Instant::now();
        let target = loop {
            let (code, body) = http(debug, "PUT", &format!("/json/new?{url}"));
            if code == 200 {
                break serde_json::from_str::<serde_json::Value>(&body).unwrap();
            }
            assert!(start.elapsed() < Duration::from_secs(30), "Chromium's DevTools did not answer");
            std::thread::sleep(Duration::from_millis(200));
        };
        let r = report(&p, 1);
        assert_eq!(r["kind"], "compilation", "{}: {r}", ex.display());
        let errors: Vec<&serde_json::Value> = r["messages"].as_array().unwrap().iter().filter(|m| m["type"] == "error").collect();
        assert!(errors.is_empty(), "{}: the browser's WGSL compiler rejects the shader: {errors:?}", ex.display());
        let _ = http(debug, "GET", &format!("/json/close/{}", target["id"].as_str().unwrap()));
        checked += 1;
    }
    assert!(checked >= 15);
}

#[test]
fn without_webgpu_the_page_says_so_and_offers_sdfc_watch() {
    let dir = scratch("browser-no-webgpu");
    let scene = dir.join("plain.sdf");
    std::fs::write(&scene, SCENE).unwrap();
    let p = preview_server(&scene);
    let url = format!("http://127.0.0.1:{}/?token={}&selftest=1", p.port, p.token);
    let _chromium = chromium_with(&["--disable-features=WebGPU"], &url, free_port(), &dir.join("profile"));
    let r = any_report(&p, 1);
    assert_eq!(r["kind"], "unsupported", "{r}");
    assert_eq!(r["shown"], true, "{r}");
    let text = r["text"].as_str().unwrap();
    assert!(text.contains("WebGPU"), "{text}");
    assert!(text.contains(&format!("sdfc watch {} -o ", scene.display())), "{text}");
}

/// A camera that orbits with time and a textured floor: the page follows the scene's camera in
/// the shader, reads it back for orbiting, and draws the texture as the CPU backend does.
const MOVING: &str = "param radius = 4 in 2..8\n\
camera { position: [radius * sin(radians(time * 40)), 1.8, radius * cos(radians(time * 40))], target: [0, 0.5, 0], fov: 40 }\n\
light { direction: [-0.5, 1, 0.4], intensity: 1 + 0.2 * time, shadow: 12 }\n\
material checker { color: mix(#202020, #d0d0d0, step(0, sin(pi * p.x) * sin(pi * p.z))), roughness: 0.8 }\n\
scene { plane().material(checker) box(0.8).translate([0, 0.4, 0]).color([0.3 + 0.3 * step(0, p.y), 0.3, 0.8]).translate([0.6, 0, 0]) }\n";

#[test]
fn a_moving_camera_and_textures_in_the_page_match_the_cpu_backend() {
    let dir = scratch("browser-moving");
    let scene = dir.join("moving.sdf");
    std::fs::write(&scene, MOVING).unwrap();
    let p = preview_server(&scene);
    let url = format!("http://127.0.0.1:{}/?token={}&selftest=1&w=96&h=54&t=1.5", p.port, p.token);
    let _chromium = browser(&url, free_port(), &dir.join("profile"));
    let frame = report(&p, 1);
    assert_eq!(frame["kind"], "frame", "{frame}");
    cpu_render_at(&scene, &dir.join("cpu.png"), 1.5);
    let off = differing(&frame, &dir.join("cpu.png"));
    assert!(off * 50 <= 96 * 54, "{off} pixels of the browser's frame at time 1.5 differ from the CPU backend's");
    cpu_render_at(&scene, &dir.join("cpu0.png"), 0.0);
    assert!(differing(&frame, &dir.join("cpu0.png")) > 300, "the camera did not move between time 0 and 1.5");
    // The camera the page starts orbiting from is the scene's at that time.
    let a = (1.5f64 * 40.0).to_radians();
    let want = [4.0 * a.sin(), 1.8, 4.0 * a.cos()];
    let got: Vec<f64> = frame["camera"]["position"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-4), "camera read back at {got:?}, expected {want:?}");
    assert!((frame["camera"]["fov"].as_f64().unwrap() - 40.0).abs() < 1e-3, "{}", frame["camera"]);
}
