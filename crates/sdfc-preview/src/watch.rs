//! Recompiling on every save: the directories of the scene's files are watched (editors often
//! replace a file on save), and a change to one of the files the last compilation read starts a
//! new compilation, whose result the event stream announces.

use crate::{Compiler, State, scene_text};
use notify::{RecursiveMode, Watcher};
use std::path::{Path, PathBuf};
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
    // The inputs that were missing at the last compilation, so that the terminal hears once
    // that a file went and once that it came back.
    let mut missing: Vec<PathBuf> = vec![];
    loop {
        // Absolute paths, so that a file deleted and made again (git checkout, some editors)
        // is still recognised by the events, which name absolute paths.
        let canonical: Vec<PathBuf> = inputs.iter().map(|p| absolute(p)).collect();
        for p in &canonical {
            let dir = p.parent().map(PathBuf::from).unwrap_or_else(|| PathBuf::from("/"));
            if !watched.contains(&dir) && watcher.watch(&dir, RecursiveMode::NonRecursive).is_ok() {
                watched.push(dir);
            }
        }
        loop {
            let paths = rx.recv().map_err(|_| std::io::Error::other("the file watcher stopped"))?;
            if paths.iter().any(|p| canonical.contains(&absolute(p))) {
                break;
            }
        }
        // One save is often several events: let them settle.
        std::thread::sleep(Duration::from_millis(30));
        while rx.try_recv().is_ok() {}
        for p in &canonical {
            let there = p.exists();
            if !there && !missing.contains(p) {
                eprintln!("preview: {} was removed; the page keeps the last image and reloads when it is back", p.display());
                missing.push(p.clone());
            } else if there && missing.contains(p) {
                eprintln!("preview: {} is back; reloading", p.display());
                missing.retain(|m| m != p);
            }
        }
        let compiled = compiler.compile();
        if !compiled.inputs.is_empty() {
            inputs = compiled.inputs.clone();
        }
        // Keep watching a removed input until it comes back, whatever the compiler read.
        for m in &missing {
            if !inputs.iter().any(|i| absolute(i) == *m) {
                inputs.push(m.clone());
            }
        }
        let mut shared = state.shared.lock().unwrap_or_else(|p| p.into_inner());
        shared.version += 1;
        shared.scene = scene_text(shared.version, &compiled.result);
        drop(shared);
        state.changed.notify_all();
    }
}

/// `p` canonical where it exists, else made absolute against the working directory.
fn absolute(p: &Path) -> PathBuf {
    p.canonicalize().or_else(|_| std::path::absolute(p)).unwrap_or_else(|_| p.to_path_buf())
}
