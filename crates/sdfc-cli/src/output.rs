//! Writing outputs: atomically (a temporary file in the same directory, renamed into place), never
//! over an input file, and never leaving a partial file behind.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Where an output goes: a file, or stdout for `-` / no `-o`.
#[derive(Clone, Debug)]
pub enum Target {
    Stdout,
    File(PathBuf),
}

impl Target {
    pub fn from_arg(arg: Option<&Path>) -> Target {
        match arg {
            None => Target::Stdout,
            Some(p) if p.as_os_str() == "-" => Target::Stdout,
            Some(p) => Target::File(p.to_path_buf()),
        }
    }
}

/// Checks, before any work, that `path` can be written and is none of `inputs`.
pub fn check_writable(path: &Path, inputs: &[PathBuf]) -> Result<(), String> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(format!("cannot write {}: the directory {} does not exist", path.display(), dir.display()));
    }
    if path.is_dir() {
        return Err(format!("cannot write {}: it is a directory", path.display()));
    }
    if let Ok(canon) = path.canonicalize()
        && inputs.iter().any(|i| *i == canon)
    {
        return Err(format!("refusing to write the output over the input file {}", path.display()));
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // A replaced file keeps its permissions; a new one gets the usual rw-r--r--, not the 0600 of
    // a temporary file.
    let perms = match std::fs::metadata(path) {
        Ok(m) => m.permissions(),
        Err(_) => default_permissions(),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".sdfc-")
        .permissions(perms)
        .tempfile_in(&dir)
        .map_err(|e| format!("cannot write {}: {}", path.display(), crate::loader::io_message(&e)))?;
    tmp.write_all(bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    tmp.as_file().sync_all().ok();
    tmp.persist(path).map_err(|e| format!("cannot write {}: {}", path.display(), e.error))?;
    Ok(())
}

pub fn write(target: &Target, bytes: &[u8]) -> Result<(), String> {
    match target {
        Target::Stdout => {
            let mut out = std::io::stdout().lock();
            out.write_all(bytes).and_then(|_| out.flush()).map_err(|e| format!("cannot write to stdout: {e}"))
        }
        Target::File(p) => write_atomic(p, bytes),
    }
}

#[cfg(unix)]
fn default_permissions() -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    std::fs::Permissions::from_mode(0o644)
}

#[cfg(not(unix))]
fn default_permissions() -> std::fs::Permissions {
    tempfile::tempfile().and_then(|f| f.metadata()).map(|m| m.permissions()).expect("a temporary file can be made")
}
