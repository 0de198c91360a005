//! Writing outputs, the way coreutils does and a user expects of `-o`:
//!
//! - a new path or a regular file is replaced atomically (a temporary file beside it, renamed
//!   into place), so that a reader sees the old file or the new one, never a part;
//! - a symbolic link is followed, and the file it names replaced the same way (the link stays);
//! - a device, FIFO or socket (`/dev/null`, `/dev/stdout`, a named pipe) is opened and written
//!   in place, never replaced by a regular file;
//! - a directory is refused, and so is an input of the run.
//!
//! A new file gets the mode the umask gives (`0666 & !umask`), a replaced one keeps its own.
//! Every temporary is registered with [`crate::signals`], which removes it when SIGINT, SIGTERM
//! or SIGHUP stops the run; one that a SIGKILL left behind carries its process id and host in its
//! name, and the next run that writes into that directory removes it.

use std::fs::File;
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

/// What an output path names, once symbolic links are followed.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Destination {
    /// A regular file or a new path: replaced atomically.
    Replace(PathBuf),
    /// A device, FIFO or socket: written in place.
    InPlace(PathBuf),
}

/// Most symbolic links followed for one path, as Linux's `MAXSYMLINKS`.
const MAX_LINKS: usize = 40;

/// Follows `path`'s symbolic links to what is written: the error says why it cannot be.
fn resolve(path: &Path) -> Result<Destination, String> {
    let mut at = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        let meta = match std::fs::symlink_metadata(&at) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Destination::Replace(at)),
            Err(e) => return Err(format!("cannot write {}: {}", path.display(), crate::loader::io_message(&e))),
        };
        let kind = meta.file_type();
        if kind.is_symlink() && is_magic(&at) {
            // /dev/stdout and /proc/self/fd/N name an open file, not a path to rename over.
            return match std::fs::metadata(&at) {
                Ok(m) if m.is_dir() => Err(format!("cannot write {}: it is a directory", path.display())),
                Ok(_) => Ok(Destination::InPlace(at)),
                Err(e) => Err(format!("cannot write {}: {}", path.display(), crate::loader::io_message(&e))),
            };
        }
        if kind.is_symlink() {
            let link = std::fs::read_link(&at).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            at = if link.is_absolute() { link } else { parent_of(&at).join(link) };
            continue;
        }
        if kind.is_dir() {
            return Err(if at == path {
                format!("cannot write {}: it is a directory", path.display())
            } else {
                format!("cannot write {}: it links to the directory {}", path.display(), at.display())
            });
        }
        if kind.is_file() {
            return Ok(Destination::Replace(at));
        }
        return Ok(Destination::InPlace(at));
    }
    Err(format!("cannot write {}: too many levels of symbolic links", path.display()))
}

/// Whether `path` is one of the kernel's links to open files (`/proc/…/fd/N`, `/dev/fd/N`),
/// whose target is no path to follow.
fn is_magic(path: &Path) -> bool {
    path.starts_with("/proc") || path.starts_with("/dev/fd")
}

/// The directory a path's temporary goes in (`.` for a bare name).
fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Checks, before any work, that `path` can be written and is none of `inputs`.
pub fn check_writable(path: &Path, inputs: &[PathBuf]) -> Result<(), String> {
    let dest = resolve(path)?;
    let (Destination::Replace(file) | Destination::InPlace(file)) = &dest;
    if let Destination::Replace(file) = &dest {
        let dir = parent_of(file);
        if !dir.is_dir() {
            return Err(format!("cannot write {}: the directory {} does not exist", path.display(), dir.display()));
        }
        if !directory_is_writable(&dir) {
            return Err(format!("cannot write {}: the directory {} is not writable (permission denied)", path.display(), dir.display()));
        }
    }
    if let Ok(canon) = file.canonicalize()
        && inputs.iter().any(|i| *i == canon)
    {
        return Err(format!("refusing to write the output over the input file {}", path.display()));
    }
    Ok(())
}

#[cfg(unix)]
fn directory_is_writable(dir: &Path) -> bool {
    use std::os::unix::ffi::OsStrExt;
    let Ok(c) = std::ffi::CString::new(dir.as_os_str().as_bytes()) else { return false };
    // SAFETY: `c` is a valid NUL-terminated path; access has no other preconditions.
    unsafe { libc::access(c.as_ptr(), libc::W_OK | libc::X_OK) == 0 }
}

#[cfg(not(unix))]
fn directory_is_writable(_: &Path) -> bool {
    true
}

/// The file beside `output` with the extension `ext` (an OBJ's `.mtl`, the grids' `.cull`).
/// It needs `output` to be a file: beside a device or a pipe there is no place for it.
pub fn sidecar(output: &Path, ext: &str, what: &str) -> Result<PathBuf, String> {
    if let Destination::InPlace(_) = resolve(output)? {
        return Err(format!("{} is not a file, and {what} goes beside the output in a .{ext} file: give -o a file", output.display()));
    }
    Ok(output.with_extension(ext))
}

/// Writes `bytes` to `path` by the rules at the top of this file.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let cannot = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", path.display());
    match resolve(path)? {
        Destination::InPlace(to) => write_in_place(&to, bytes).map_err(|e| cannot(&io_text(&e))),
        Destination::Replace(to) => {
            let mut tmp = Temporary::beside(&to, "").map_err(|e| cannot(&e))?;
            tmp.file.write_all(bytes).map_err(|e| cannot(&io_text(&e)))?;
            tmp.commit(&to).map_err(|e| cannot(&e))
        }
    }
}

pub fn write(target: &Target, bytes: &[u8]) -> Result<(), String> {
    match target {
        Target::Stdout => {
            let mut out = std::io::stdout().lock();
            out.write_all(bytes).and_then(|_| out.flush()).map_err(|e| format!("cannot write to stdout: {e}"))
        }
        Target::File(p) => write_file(p, bytes),
    }
}

/// An output written over time (an animation): a temporary file until [`OutputFile::commit`].
/// A device or FIFO is written only at the commit, from a temporary in the system's temporary
/// directory, so that a failed run writes nothing to it and a program such as ffmpeg can seek.
pub struct OutputFile {
    path: PathBuf,
    dest: Destination,
    tmp: Temporary,
}

impl OutputFile {
    /// Starts the output `path`; the temporary's name ends in `suffix` (`.mp4`), which tells
    /// encoders the format.
    pub fn create(path: &Path, suffix: &str) -> Result<OutputFile, String> {
        let cannot = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", path.display());
        let dest = resolve(path)?;
        let tmp = match &dest {
            Destination::Replace(to) => Temporary::beside(to, suffix),
            Destination::InPlace(_) => Temporary::in_dir(&std::env::temp_dir(), suffix, None),
        }
        .map_err(|e| cannot(&e))?;
        Ok(OutputFile { path: path.to_path_buf(), dest, tmp })
    }

    /// The temporary, for a program that writes it by name.
    pub fn temporary_path(&self) -> &Path {
        self.tmp.path()
    }

    /// A second handle on the temporary, for an encoder that owns its writer.
    pub fn reopen(&self) -> Result<File, String> {
        self.tmp.file.try_clone().map_err(|e| format!("cannot write {}: {e}", self.path.display()))
    }

    /// Makes sure the temporary ends with `trailer`, writing it where an encoder could not (an
    /// encoder that writes its last bytes when dropped loses their error): the error of that
    /// write is the one reported.
    pub fn ensure_ends_with(&self, trailer: &[u8]) -> Result<(), String> {
        use std::io::{Read, Seek, SeekFrom};
        let cannot = |e: &std::io::Error| format!("cannot write {}: {}", self.path.display(), io_text(e));
        let mut f = &self.tmp.file;
        let len = f.seek(SeekFrom::End(0)).map_err(|e| cannot(&e))?;
        if len >= trailer.len() as u64 {
            let mut end = vec![0; trailer.len()];
            f.seek(SeekFrom::End(-(trailer.len() as i64))).and_then(|_| f.read_exact(&mut end)).map_err(|e| cannot(&e))?;
            if end == trailer {
                return Ok(());
            }
        }
        f.seek(SeekFrom::End(0)).and_then(|_| f.write_all(trailer)).map_err(|e| cannot(&e))
    }

    /// Moves the finished temporary into place.
    pub fn commit(self) -> Result<(), String> {
        let cannot = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", self.path.display());
        match &self.dest {
            Destination::Replace(to) => self.tmp.commit(to).map_err(|e| cannot(&e)),
            Destination::InPlace(to) => {
                let bytes = std::fs::read(self.tmp.path()).map_err(|e| cannot(&e))?;
                write_in_place(to, &bytes).map_err(|e| cannot(&io_text(&e)))
            }
        }
    }
}

/// Opens a device, FIFO or socket and writes `bytes` to it.
fn write_in_place(to: &Path, bytes: &[u8]) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if std::fs::metadata(to)?.file_type().is_socket() {
            let mut s = std::os::unix::net::UnixStream::connect(to)?;
            return s.write_all(bytes).and_then(|_| s.flush());
        }
    }
    // A regular file reached through /dev/stdout is written from its start, as a shell's `>`.
    let regular = std::fs::metadata(to)?.is_file();
    let mut f = std::fs::OpenOptions::new().write(true).truncate(regular).open(to)?;
    f.write_all(bytes)?;
    f.flush()
}

/// The message of an encoder's error: its I/O cause in [`io_text`]'s words where it has one.
pub fn error_text(e: &(dyn std::error::Error + 'static)) -> String {
    let mut at: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(err) = at {
        if let Some(io) = err.downcast_ref::<std::io::Error>() {
            return io_text(io);
        }
        // These wrap an I/O error without giving it as their source.
        if let Some(image::ImageError::IoError(io)) = err.downcast_ref::<image::ImageError>() {
            return io_text(io);
        }
        if let Some(png::EncodingError::IoError(io)) = err.downcast_ref::<png::EncodingError>() {
            return io_text(io);
        }
        at = err.source();
    }
    e.to_string()
}

/// The message of a write error, with the cause a user acts on first.
fn io_text(e: &std::io::Error) -> String {
    #[cfg(unix)]
    if matches!(e.raw_os_error(), Some(libc::ENOSPC) | Some(libc::EDQUOT)) {
        return "no space left on the device".into();
    } else if e.raw_os_error() == Some(libc::EFBIG) {
        return "the file is larger than the size limit allows (ulimit -f)".into();
    }
    crate::loader::io_message(e)
}

/// A temporary file of this process: registered for removal on a signal, removed on drop unless
/// committed.
struct Temporary {
    file: File,
    /// `None` once committed.
    path: Option<tempfile::TempPath>,
}

impl Temporary {
    /// A temporary beside `to`, in its directory (so that the rename is atomic), with `to`'s
    /// permissions if it exists and the umask's otherwise.
    fn beside(to: &Path, suffix: &str) -> Result<Temporary, String> {
        let keep = std::fs::metadata(to).ok().map(|m| m.permissions());
        Temporary::in_dir(&parent_of(to), suffix, keep)
    }

    fn in_dir(dir: &Path, suffix: &str, keep: Option<std::fs::Permissions>) -> Result<Temporary, String> {
        remove_abandoned(dir);
        let named = tempfile::Builder::new()
            .prefix(&temporary_prefix())
            .suffix(suffix)
            .permissions(new_file_permissions())
            .tempfile_in(dir)
            .map_err(|e| io_text(&e))?;
        let (file, path) = named.into_parts();
        crate::signals::register_temporary(&path);
        if let Some(perms) = keep {
            // The umask narrowed the mode given to open; a replaced file keeps its exact mode.
            file.set_permissions(perms).map_err(|e| io_text(&e))?;
        }
        Ok(Temporary { file, path: Some(path) })
    }

    fn path(&self) -> &Path {
        self.path.as_deref().expect("a temporary not yet committed")
    }

    /// Flushes the temporary and renames it to `to`.
    fn commit(mut self, to: &Path) -> Result<(), String> {
        self.file.sync_all().map_err(|e| io_text(&e))?;
        let path = self.path.take().expect("a temporary is committed once");
        let registered = path.to_path_buf();
        // On failure the error hands the path back, and dropping it removes the file.
        let result = path.persist(to).map(drop).map_err(|e| io_text(&e.error));
        crate::signals::unregister_temporary(&registered);
        result
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        if let Some(path) = self.path.take() {
            let registered = path.to_path_buf();
            // Removed first, then forgotten: a signal in between finds nothing to remove.
            drop(path);
            crate::signals::unregister_temporary(&registered);
        }
    }
}

/// `.sdfc-<pid>@<host>-`: the start of every temporary's name, so that a later run can tell a
/// temporary of a process that no longer runs from one still being written.
fn temporary_prefix() -> String {
    format!(".sdfc-{}@{}-", std::process::id(), host_name())
}

fn host_name() -> String {
    #[cfg(unix)]
    {
        let mut buf = [0u8; 256];
        // SAFETY: the buffer is writable for its length; gethostname NUL-terminates within it or fails.
        if unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len() - 1) } == 0 {
            let end = buf.iter().position(|&b| b == 0).unwrap_or(0);
            let name: String =
                String::from_utf8_lossy(&buf[..end]).chars().filter(|c| c.is_ascii_alphanumeric() || *c == '.' || *c == '_').collect();
            if !name.is_empty() {
                return name;
            }
        }
    }
    "localhost".into()
}

/// Removes the temporaries in `dir` that a process of this host left when it was killed
/// (SIGKILL, a power cut): those whose process no longer exists. Once per directory and run, so
/// that a long numbered sequence does not read its growing directory at every frame.
fn remove_abandoned(dir: &Path) {
    static CLEANED: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());
    {
        let mut cleaned = CLEANED.lock().unwrap_or_else(|p| p.into_inner());
        if cleaned.iter().any(|d| d == dir) {
            return;
        }
        cleaned.push(dir.to_path_buf());
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let host = format!("@{}-", host_name());
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(rest) = name.strip_prefix(".sdfc-") else { continue };
        let Some(at) = rest.find('@') else { continue };
        let Ok(pid) = rest[..at].parse::<u32>() else { continue };
        if !rest[at..].starts_with(&host) || pid == std::process::id() || process_exists(pid) {
            continue;
        }
        if entry.file_type().is_ok_and(|t| t.is_file()) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(unix)]
fn process_exists(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else { return true };
    // SAFETY: signal 0 only checks that the process exists; it sends nothing.
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

#[cfg(not(unix))]
fn process_exists(_: u32) -> bool {
    true
}

/// The mode a new file is created with; open applies the umask to it.
#[cfg(unix)]
fn new_file_permissions() -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    std::fs::Permissions::from_mode(0o666)
}

#[cfg(not(unix))]
fn new_file_permissions() -> std::fs::Permissions {
    tempfile::tempfile().and_then(|f| f.metadata()).map(|m| m.permissions()).expect("a temporary file can be made")
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn links_are_followed_to_what_they_name() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.png");
        std::fs::write(&file, b"x").unwrap();
        let link = dir.path().join("link.png");
        std::os::unix::fs::symlink("a.png", &link).unwrap();
        assert_eq!(resolve(&link), Ok(Destination::Replace(file)));
        let dangling = dir.path().join("dangling.png");
        std::os::unix::fs::symlink("sub/new.png", &dangling).unwrap();
        assert_eq!(resolve(&dangling), Ok(Destination::Replace(dir.path().join("sub/new.png"))));
        let looped = dir.path().join("loop");
        std::os::unix::fs::symlink("loop", &looped).unwrap();
        assert!(resolve(&looped).unwrap_err().contains("too many levels"));
        assert_eq!(resolve(Path::new("/dev/null")), Ok(Destination::InPlace("/dev/null".into())));
        assert!(resolve(dir.path()).unwrap_err().contains("is a directory"));
    }
}
