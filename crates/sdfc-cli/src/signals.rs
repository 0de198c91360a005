//! What a signal that ends the run does first: SIGINT, SIGTERM and SIGHUP remove every
//! temporary file this process made (see [`crate::output`]) and stop the programs it started
//! (ffmpeg), then end the process as that signal would, so that no partial output is left and
//! the exit status still says which signal it was. SIGXFSZ (a write past `ulimit -f`) is ignored
//! so that the write fails with an error that is reported, instead of killing the process.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporaries to remove, and the child processes to stop, when a signal ends the run.
struct Owned {
    temporaries: Vec<PathBuf>,
    children: Vec<u32>,
}

static OWNED: Mutex<Owned> = Mutex::new(Owned { temporaries: Vec::new(), children: Vec::new() });

fn owned() -> std::sync::MutexGuard<'static, Owned> {
    OWNED.lock().unwrap_or_else(|p| p.into_inner())
}

pub fn register_temporary(path: &Path) {
    owned().temporaries.push(path.to_path_buf());
}

pub fn unregister_temporary(path: &Path) {
    owned().temporaries.retain(|p| p != path);
}

pub fn register_child(pid: u32) {
    owned().children.push(pid);
}

pub fn unregister_child(pid: u32) {
    owned().children.retain(|&p| p != pid);
}

/// Starts the thread that waits for the signals. Called once, first thing in `main`.
pub fn install() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
        // SAFETY: ignoring a signal installs no handler code; nothing runs in signal context.
        unsafe { libc::signal(SIGXFSZ, libc::SIG_IGN) };
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else { return };
        let _ = std::thread::Builder::new().name("sdfc-signals".into()).spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let mut owned = owned();
                for &pid in &owned.children {
                    if let Ok(pid) = libc::pid_t::try_from(pid) {
                        // SAFETY: kill has no memory preconditions; the pid is our own child.
                        unsafe { libc::kill(pid, libc::SIGKILL) };
                    }
                }
                for &pid in &owned.children {
                    if let Ok(pid) = libc::pid_t::try_from(pid) {
                        // SAFETY: reaps our own child, so that it has stopped writing before the
                        // temporaries go; a null status pointer is allowed.
                        unsafe { libc::waitpid(pid, std::ptr::null_mut(), 0) };
                    }
                }
                for path in owned.temporaries.drain(..) {
                    let _ = std::fs::remove_file(path);
                }
                // Ends the process the way the signal does by default (its status says which).
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        });
    }
}
