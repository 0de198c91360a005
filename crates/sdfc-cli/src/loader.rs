//! Source files on disk: the CLI's implementation of the elaborator's `SourceLoader`.
//!
//! Keeps every file it read (path and text) so that diagnostics can show any of them, and so that
//! watch mode knows which files a scene depends on.

use sdfc_elaborate::SourceLoader;
use sdfc_ir::imported::ImportedMesh;
use sdfc_syntax::FileId;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest source file sdfc reads.
pub use sdfc_ir::limits::MAX_SOURCE_BYTES;

pub struct SourceFile {
    /// As shown in diagnostics.
    pub name: String,
    /// Canonical path, `None` for stdin.
    pub path: Option<PathBuf>,
    pub text: String,
}

#[derive(Default)]
pub struct Files {
    pub files: Vec<SourceFile>,
}

impl Files {
    pub fn add(&mut self, name: String, path: Option<PathBuf>, text: String) -> FileId {
        self.files.push(SourceFile { name, path, text });
        FileId(self.files.len() as u32 - 1)
    }

    pub fn get(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }

    /// The directory imports of `id` are relative to.
    fn base_dir(&self, id: FileId) -> PathBuf {
        match &self.get(id).path {
            Some(p) => p.parent().map(Path::to_path_buf).unwrap_or_default(),
            None => std::env::current_dir().unwrap_or_default(),
        }
    }
}

/// Reads a source file as UTF-8 text, refusing huge, binary or non-UTF-8 files.
pub fn read_source(path: &Path) -> Result<String, String> {
    decode_source(read_bounded(path, MAX_SOURCE_BYTES)?)
}

/// The bytes of `path`, refused past `limit` bytes. Reads at most `limit + 1` bytes whatever
/// the file is, so that a device or a pipe that never ends (`/dev/zero`) is refused as soon
/// as it passes the limit, not read until memory runs out.
pub fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(|e| io_message(&e))?;
    if meta.is_dir() {
        return Err("it is a directory".into());
    }
    if meta.len() > limit {
        return Err(format!("it is {} bytes; the limit is {limit} bytes", meta.len()));
    }
    let mut bytes = vec![];
    std::fs::File::open(path).and_then(|f| f.take(limit + 1).read_to_end(&mut bytes)).map_err(|e| io_message(&e))?;
    if bytes.len() as u64 > limit {
        return Err(format!("it is more than {limit} bytes, the limit"));
    }
    Ok(bytes)
}

pub fn decode_source(mut bytes: Vec<u8>) -> Result<String, String> {
    if bytes.len() as u64 > MAX_SOURCE_BYTES {
        return Err(format!("it is more than {MAX_SOURCE_BYTES} bytes, the limit"));
    }
    // Editors on Windows start UTF-8 files with a byte order mark; it carries no text.
    if bytes.starts_with(b"\xEF\xBB\xBF") {
        bytes.drain(..3);
    }
    if bytes.contains(&0) {
        return Err("it is a binary file, not .sdf text".into());
    }
    String::from_utf8(bytes).map_err(|e| format!("it is not valid UTF-8 (at byte {})", e.utf8_error().valid_up_to()))
}

pub fn io_message(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        _ => e.to_string(),
    }
}

impl SourceLoader for Files {
    fn load(&mut self, from: FileId, path: &str) -> Result<(FileId, String), String> {
        let full = self.base_dir(from).join(path);
        // Shown as the user would write it: the importing file's name, joined with the import path.
        let shown = match Path::new(&self.get(from).name).parent() {
            Some(dir) if self.get(from).path.is_some() => dir.join(path),
            _ => PathBuf::from(path),
        };
        let canon = full.canonicalize().map_err(|e| format!("{} ({})", io_message(&e), shown.display()))?;
        if let Some(i) = self.files.iter().position(|f| f.path.as_deref() == Some(canon.as_path())) {
            return Ok((FileId(i as u32), self.files[i].text.clone()));
        }
        let text = read_source(&canon).map_err(|e| format!("{e} ({})", shown.display()))?;
        let id = self.add(shown.display().to_string(), Some(canon), text.clone());
        Ok((id, text))
    }

    /// Reads the mesh file for `mesh(path)` ([`sdfc_mesh::read::imported_mesh`]), listed with
    /// the files so that watch mode and the preview follow it.
    fn load_mesh(&mut self, from: FileId, path: &str) -> Result<Arc<ImportedMesh>, String> {
        let canon = self.base_dir(from).join(path).canonicalize().map_err(|e| io_message(&e))?;
        if !self.files.iter().any(|f| f.path.as_deref() == Some(canon.as_path())) {
            self.add(path.to_string(), Some(canon.clone()), String::new());
        }
        let bytes = read_bounded(&canon, sdfc_ir::limits::MAX_MESH_FILE_BYTES)?;
        sdfc_mesh::read::imported_mesh(path, &bytes)
    }

    fn load_field(&mut self, from: FileId, path: &str) -> Result<Arc<sdfc_ir::imported::field::ImportedField>, String> {
        let canon = self.base_dir(from).join(path).canonicalize().map_err(|e| io_message(&e))?;
        if !self.files.iter().any(|f| f.path.as_deref() == Some(canon.as_path())) {
            self.add(path.to_string(), Some(canon.clone()), String::new());
        }
        let bytes = read_bounded(&canon, sdfc_ir::limits::MAX_MESH_FILE_BYTES)?;
        sdfc_3mf::read::level_set(&bytes, path).map(Arc::new).map_err(|e| e.0)
    }
}
