//! Recompiling on every save: the directories of the scene's files are watched (editors often
//! replace a file on save), and a change to one of the files the last compilation read starts a
//! new compilation, whose result the event stream announces.

use crate::{Compiler, State, scene_text};
use notify::{RecursiveMode, Watcher};
use std::path::PathBuf;
use std::time::Duration;

pub(crate) fn watch(state: &State, mut compiler: Box<dyn Compiler>, mut inputs: Vec<PathBuf>) -> std::io::Result<()> {
    let (tx, rx) = std::sync::mpsc::channel();
    let mut watcher = notify::recommended_watcher(move |e: notify::Result<notify::Event>| {
        if let Ok(e) = e
            && (e.kind.is_modify() || e.kind.is_create() || e.kind.is_remove())
        {
            let _ = tx.send(e.paths);
        }
    })
    .map_err(|e| std::io::Error::other(format!("cannot watch files: {e}")))?;
    let mut watched: Vec<PathBuf> = vec![];
    loop {
        for p in &inputs {
            let dir = p.parent().map(PathBuf::from).unwrap_or_else(|| PathBuf::from("."));
            if !watched.contains(&dir) && watcher.watch(&dir, RecursiveMode::NonRecursive).is_ok() {
                watched.push(dir);
            }
        }
        let canonical: Vec<PathBuf> = inputs.iter().map(|p| p.canonicalize().unwrap_or_else(|_| p.clone())).collect();
        loop {
            let paths = rx.recv().map_err(|_| std::io::Error::other("the file watcher stopped"))?;
            if paths.iter().any(|p| canonical.contains(&p.canonicalize().unwrap_or_else(|_| p.clone()))) {
                break;
            }
        }
        // One save is often several events: let them settle.
        std::thread::sleep(Duration::from_millis(30));
        while rx.try_recv().is_ok() {}
        let compiled = compiler.compile();
        if !compiled.inputs.is_empty() {
            inputs = compiled.inputs.clone();
        }
        let mut shared = state.shared.lock().unwrap_or_else(|p| p.into_inner());
        shared.version += 1;
        shared.scene = scene_text(shared.version, &compiled.result);
        drop(shared);
        state.changed.notify_all();
    }
}
