//! `sdfc fmt`: rewrites scenes in the canonical layout (`sdfc_syntax::format`), atomically; with
//! `--check`, lists the files that would change and fails; `-` formats stdin to stdout.
//!
//! A directory stands for every `.sdf` file under it. A file that does not parse is reported
//! with its diagnostics and left untouched; the other files are still formatted.

use crate::failure::Failure;
use crate::session::Session;
use std::io::Write;
use std::path::{Path, PathBuf};

pub fn run(session: &mut Session, inputs: &[PathBuf], check: bool) -> Result<(), Failure> {
    if inputs.is_empty() {
        return Err(Failure::usage("error: give the files to format (or `-` for stdin)"));
    }
    if inputs.iter().any(|p| p.as_os_str() == "-") {
        if inputs.len() > 1 {
            return Err(Failure::usage("error: `-` (stdin) cannot be mixed with files"));
        }
        let id = session.read_main(Path::new("-"))?;
        let text = session.files.get(id).text.clone();
        let out = format_one(session, id, &text)?;
        if check {
            return if out == text { Ok(()) } else { Err(Failure::user("<stdin> is not formatted")) };
        }
        std::io::stdout().write_all(out.as_bytes()).map_err(|e| Failure::user(format!("cannot write stdout: {e}")))?;
        return Ok(());
    }
    let mut files = Vec::new();
    for input in inputs {
        collect(input, &mut files)?;
    }
    let mut failed = false;
    let mut unformatted = Vec::new();
    for path in &files {
        let id = match session.read_main(path) {
            Ok(id) => id,
            Err(f) => {
                eprintln!("{}", f.message.unwrap_or_default());
                failed = true;
                continue;
            }
        };
        let text = session.files.get(id).text.clone();
        let Ok(out) = format_one(session, id, &text) else {
            failed = true;
            continue;
        };
        if out == text {
            continue;
        }
        if check {
            println!("{}", path.display());
            unformatted.push(path);
        } else if let Err(e) = crate::output::write_file(path, out.as_bytes()) {
            eprintln!("error: {e}");
            failed = true;
        }
    }
    if !unformatted.is_empty() {
        return Err(Failure::user(format!("{} of {} files are not formatted; run `sdfc fmt` on them", unformatted.len(), files.len())));
    }
    if failed { Err(Failure::errors()) } else { Ok(()) }
}

fn format_one(session: &Session, id: sdfc_syntax::FileId, text: &str) -> Result<String, Failure> {
    sdfc_syntax::format::format(id, text).map_err(|diags| {
        session.report(&diags);
        Failure::errors()
    })
}

/// `path` itself, or every `.sdf` file under it (sorted, hidden directories and `target` left out).
fn collect(path: &Path, out: &mut Vec<PathBuf>) -> Result<(), Failure> {
    if !path.is_dir() {
        out.push(path.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(|e| Failure::user(format!("cannot read {}: {}", path.display(), crate::loader::io_message(&e))))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for entry in entries {
        let name = entry.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if entry.is_dir() {
            if !name.starts_with('.') && name != "target" {
                collect(&entry, out)?;
            }
        } else if entry.extension().is_some_and(|x| x == "sdf") {
            out.push(entry);
        }
    }
    Ok(())
}
