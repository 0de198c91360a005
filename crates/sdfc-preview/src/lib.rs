//! `sdfc-preview`: the live preview's server. It serves the built-in page (one HTML file and
//! plain ES modules, no build step, no CDN), the scene as JSON (its WGSL, params, camera), and a
//! stream of server-sent events that says when the scene changed; it watches the scene's files
//! and recompiles through the [`Compiler`] the caller gives it.
//!
//! Security, since every page the user has open can reach a local server:
//! - it binds to loopback only (127.0.0.1 and ::1) unless a host is given explicitly;
//! - a request whose `Host` header is not that address and port is refused (DNS rebinding);
//! - every request needs the random token, from the URL's query or the cookie the page gets;
//! - only the fixed routes exist: no path from a request reaches the file system, and no
//!   request writes a file (the self-test's frames are kept in memory).

mod routes;
mod watch;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, Condvar, Mutex};

/// What one compilation gives: the scene (as the page's JSON) or the diagnostics, and the
/// files that were read (to watch).
pub struct Compilation {
    pub result: Result<serde_json::Value, serde_json::Value>,
    pub inputs: Vec<PathBuf>,
}

/// Compiles the scene again, from its files as they are now.
pub trait Compiler: Send + 'static {
    fn compile(&mut self) -> Compilation;
}

/// Where the server listens.
#[derive(Clone, Debug)]
pub struct Config {
    /// An interface other than loopback, only when the user asks for it.
    pub host: Option<String>,
    /// 0 lets the system choose.
    pub port: u16,
}

/// The state the routes share: the latest compilation and the frames posted by a self-test.
pub(crate) struct State {
    pub token: String,
    /// `Host` header values accepted (address and port).
    pub hosts: Vec<String>,
    pub shared: Mutex<Shared>,
    pub changed: Condvar,
    /// Open `/events` connections.
    pub event_streams: std::sync::atomic::AtomicUsize,
}

pub(crate) struct Shared {
    /// Increases with every compilation.
    pub version: u64,
    /// `{"version": n, "ok": true, "scene": …}` or `{"version": n, "ok": false, "diagnostics": …}`.
    pub scene: String,
    /// The last frame (or report) a self-test posted.
    pub frame: Option<Vec<u8>>,
}

/// A running preview server.
pub struct Preview {
    state: Arc<State>,
    servers: Vec<Arc<tiny_http::Server>>,
    pub port: u16,
}

/// The largest body a request may send (a self-test frame of 512×512 RGBA in base64 fits).
pub(crate) const MAX_BODY: usize = 8 << 20;

impl Preview {
    /// Binds the listeners and compiles the scene once.
    pub fn start(config: &Config, mut compiler: Box<dyn Compiler>) -> std::io::Result<(Preview, Box<dyn Compiler>, Vec<PathBuf>)> {
        let mut token_bytes = [0u8; 16];
        getrandom::fill(&mut token_bytes).map_err(|e| std::io::Error::other(format!("no random token: {e}")))?;
        let token: String = token_bytes.iter().map(|b| format!("{b:02x}")).collect();
        let hosts_to_bind: Vec<String> = match &config.host {
            Some(h) => vec![h.clone()],
            None => vec!["127.0.0.1".into(), "::1".into()],
        };
        let mut servers = vec![];
        let mut port = config.port;
        for host in &hosts_to_bind {
            let addr: SocketAddr = match host.parse::<std::net::IpAddr>() {
                Ok(ip) => SocketAddr::new(ip, port),
                Err(_) => {
                    format!("{host}:{port}").parse().map_err(|e| std::io::Error::other(format!("`{host}` is not an address: {e}")))?
                }
            };
            match tiny_http::Server::http(addr) {
                Ok(s) => {
                    if let Some(a) = s.server_addr().to_ip() {
                        // The second listener takes the port the first got.
                        port = a.port();
                    }
                    servers.push(Arc::new(s));
                }
                // Loopback over IPv6 may be missing; IPv4 is enough.
                Err(_) if host == "::1" && !servers.is_empty() => {}
                Err(e) => {
                    return Err(std::io::Error::other(format!("cannot listen on {addr}: {e}")));
                }
            }
        }
        let mut hosts = vec![];
        for h in &hosts_to_bind {
            if h.contains(':') {
                hosts.push(format!("[{h}]:{port}"));
            } else {
                hosts.push(format!("{h}:{port}"));
            }
        }
        if config.host.is_none() {
            hosts.push(format!("localhost:{port}"));
        }
        let first = compiler.compile();
        let inputs = first.inputs.clone();
        let state = Arc::new(State {
            token,
            hosts,
            shared: Mutex::new(Shared { version: 1, scene: scene_text(1, &first.result), frame: None }),
            changed: Condvar::new(),
            event_streams: Default::default(),
        });
        Ok((Preview { state, servers, port }, compiler, inputs))
    }

    /// The URL to open, with the token.
    pub fn url(&self) -> String {
        format!("http://{}/?token={}", self.state.hosts[0], self.state.token)
    }

    pub fn token(&self) -> &str {
        &self.state.token
    }

    /// Serves requests and recompiles on every change to `inputs`, until the process ends.
    pub fn run(self, compiler: Box<dyn Compiler>, inputs: Vec<PathBuf>) -> std::io::Result<()> {
        for server in &self.servers {
            let server = server.clone();
            let state = self.state.clone();
            std::thread::spawn(move || {
                for request in server.incoming_requests() {
                    let state = state.clone();
                    // One thread per request: the event stream holds its connection open.
                    std::thread::spawn(move || routes::handle(&state, request));
                }
            });
        }
        watch::watch(&self.state, compiler, inputs)
    }
}

/// The scene route's body for one compilation.
pub(crate) fn scene_text(version: u64, result: &Result<serde_json::Value, serde_json::Value>) -> String {
    let v = match result {
        Ok(scene) => serde_json::json!({ "version": version, "ok": true, "scene": scene }),
        Err(diagnostics) => {
            serde_json::json!({ "version": version, "ok": false, "diagnostics": diagnostics })
        }
    };
    v.to_string()
}
