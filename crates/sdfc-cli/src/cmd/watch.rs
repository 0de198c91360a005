//! `sdfc watch`: render, then render again on every save of the scene or of a file it imports.

use crate::args::RenderArgs;
use crate::failure::Failure;
use crate::loader::Files;
use crate::report::Reporter;
use crate::session::Session;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Watch mode: every change to a file the scene read triggers a new render in a fresh session.
pub fn run(first: Session, args: RenderArgs) -> Result<(), Failure> {
    use notify::{RecursiveMode, Watcher};
    let (tx, rx) = std::sync::mpsc::channel();
    let mut watcher = notify::recommended_watcher(move |e: notify::Result<notify::Event>| {
        if let Ok(e) = e
            && (e.kind.is_modify() || e.kind.is_create())
        {
            let _ = tx.send(e.paths);
        }
    })
    .map_err(|e| Failure::user(format!("cannot watch files: {e}")))?;
    let (reporter, opt_level) = (first.reporter, first.opt_level);
    let mut watched: Vec<PathBuf> = vec![];
    let output = args.output.canonicalize().unwrap_or_else(|_| args.output.clone());
    // The scene's own directory is watched before the first render; directories of imports
    // are added once a render has read them.
    let main_input = args.input.canonicalize().unwrap_or_else(|_| args.input.clone());
    if let Some(dir) = main_input.parent()
        && watcher.watch(dir, RecursiveMode::NonRecursive).is_ok()
    {
        watched.push(dir.to_path_buf());
    }
    loop {
        let started = std::time::SystemTime::now();
        let mut session = Session { files: Files::default(), reporter: Reporter { ..reporter }, opt_level };
        match super::render::run(&mut session, args.clone()) {
            Ok(()) => eprintln!("watch: rendered {}", args.output.display()),
            Err(f) => {
                if let Some(m) = f.message {
                    eprintln!("{m}");
                }
                eprintln!("watch: kept the last good image; waiting for changes");
            }
        }
        // Watch the directories of every file read (editors often replace files on save).
        let mut inputs = session.input_paths();
        if inputs.is_empty() {
            inputs.push(args.input.canonicalize().unwrap_or_else(|_| args.input.clone()));
        }
        for p in &inputs {
            let dir = p.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
            if !watched.contains(&dir) && watcher.watch(&dir, RecursiveMode::NonRecursive).is_ok() {
                watched.push(dir);
            }
        }
        // A file saved after the render began but before its directory was watched sent no
        // event: render again at once.
        let missed = inputs.iter().any(|p| std::fs::metadata(p).and_then(|m| m.modified()).is_ok_and(|m| m > started));
        // Otherwise wait for a change to one of the inputs (not our own output), then let a
        // burst of events from one save settle.
        while !missed {
            let paths = rx.recv().map_err(|_| Failure::user("the file watcher stopped"))?;
            let relevant = paths.iter().any(|p| {
                let c = p.canonicalize().unwrap_or_else(|_| p.clone());
                c != output && inputs.iter().any(|i| *i == c)
            });
            if relevant {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(50));
        while rx.try_recv().is_ok() {}
    }
}
