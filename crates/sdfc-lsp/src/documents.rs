//! The server's files: open documents (their unsaved text wins over the disk), stable file ids,
//! `file:` URIs, the elaborator's `SourceLoader` over both, and positions in the negotiated
//! encoding (UTF-16 by default, UTF-8 when the client offers it, LSP 3.17 `positionEncoding`).

use lsp_types::{Position, Range, Uri};
use sdfc_elaborate::SourceLoader;
use sdfc_syntax::{FileId, Span};
use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};
use std::str::FromStr;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    Utf8,
    Utf16,
}

#[derive(Default)]
pub struct Documents {
    /// Open documents' texts by path.
    pub open: HashMap<PathBuf, String>,
    paths: Vec<PathBuf>,
    ids: HashMap<PathBuf, FileId>,
}

impl Documents {
    pub fn id(&mut self, path: &Path) -> FileId {
        if let Some(id) = self.ids.get(path) {
            return *id;
        }
        let id = FileId(self.paths.len() as u32);
        self.paths.push(path.to_path_buf());
        self.ids.insert(path.to_path_buf(), id);
        id
    }

    pub fn path(&self, id: FileId) -> &Path {
        &self.paths[id.0 as usize]
    }

    /// The text of `path`: the open document's, else the file on disk.
    pub fn text(&self, path: &Path) -> Result<String, String> {
        if let Some(t) = self.open.get(path) {
            return Ok(t.clone());
        }
        use std::io::Read;
        let limit = sdfc_ir::limits::MAX_SOURCE_BYTES;
        let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
        if meta.len() > limit {
            return Err(format!("it is {} bytes; the limit is {limit} bytes", meta.len()));
        }
        // At most one byte past the limit, whatever the file is (a device never ends).
        let mut bytes = vec![];
        std::fs::File::open(path).and_then(|f| f.take(limit + 1).read_to_end(&mut bytes)).map_err(|e| e.to_string())?;
        if bytes.len() as u64 > limit {
            return Err(format!("it is more than {limit} bytes, the limit"));
        }
        if bytes.starts_with(b"\xEF\xBB\xBF") {
            bytes.drain(..3);
        }
        String::from_utf8(bytes).map_err(|_| "it is not valid UTF-8".to_string())
    }
}

/// The elaborator's loader for one analysis: remembers every text it handed out.
pub struct Loader<'d> {
    pub docs: &'d mut Documents,
    pub texts: HashMap<FileId, String>,
}

impl Loader<'_> {
    /// The bytes of a file a scene imports (a mesh, a level set), relative to file `from`, within
    /// the limit on their size.
    fn imported_bytes(&self, from: FileId, path: &str) -> Result<Vec<u8>, String> {
        use std::io::Read;
        let base = self.docs.path(from).parent().map(Path::to_path_buf).unwrap_or_default();
        let full = normalize(&base.join(path));
        let limit = sdfc_ir::limits::MAX_MESH_FILE_BYTES;
        let mut bytes = vec![];
        std::fs::File::open(&full)
            .and_then(|f| f.take(limit + 1).read_to_end(&mut bytes))
            .map_err(|e| format!("cannot read {}: {e}", full.display()))?;
        if bytes.len() as u64 > limit {
            return Err(format!("it is more than {limit} bytes, the limit"));
        }
        Ok(bytes)
    }
}

impl SourceLoader for Loader<'_> {
    fn load(&mut self, from: FileId, path: &str) -> Result<(FileId, String), String> {
        let base = self.docs.path(from).parent().map(Path::to_path_buf).unwrap_or_default();
        let full = normalize(&base.join(path));
        let text = self.docs.text(&full).map_err(|e| format!("cannot read {}: {e}", full.display()))?;
        let id = self.docs.id(&full);
        self.texts.insert(id, text.clone());
        Ok((id, text))
    }

    /// The mesh `mesh(path)` imports, read from the disk, so that a scene with one has no
    /// false error in the editor.
    fn load_mesh(&mut self, from: FileId, path: &str) -> Result<std::sync::Arc<sdfc_ir::imported::ImportedMesh>, String> {
        sdfc_mesh::read::imported_mesh(path, &self.imported_bytes(from, path)?)
    }

    /// The level set `levelset(path)` imports, read from the disk likewise.
    fn load_field(&mut self, from: FileId, path: &str) -> Result<std::sync::Arc<sdfc_ir::imported::field::ImportedField>, String> {
        sdfc_3mf::read::level_set(&self.imported_bytes(from, path)?, path).map(std::sync::Arc::new).map_err(|e| e.0)
    }
}

/// `a/./b/../c` as `a/c`, without touching the disk (an unsaved document may not exist there).
pub fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// The path of a `file:` URI.
pub fn uri_to_path(uri: &Uri) -> Option<PathBuf> {
    let s = uri.as_str().strip_prefix("file://")?;
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let path = PathBuf::from(String::from_utf8(out).ok()?);
    path.is_absolute().then(|| normalize(&path))
}

pub fn path_to_uri(path: &Path) -> Uri {
    let mut s = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    Uri::from_str(&s).expect("a percent-encoded file URI parses")
}

/// Line starts of one text, for converting byte offsets to and from positions.
pub struct LineIndex<'t> {
    text: &'t str,
    starts: Vec<usize>,
    encoding: Encoding,
}

impl<'t> LineIndex<'t> {
    pub fn new(text: &'t str, encoding: Encoding) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { text, starts, encoding }
    }

    pub fn position(&self, offset: usize) -> Position {
        let offset = offset.min(self.text.len());
        let line = self.starts.partition_point(|&s| s <= offset) - 1;
        let start = self.starts[line];
        let mut end = offset;
        while !self.text.is_char_boundary(end) {
            end -= 1;
        }
        let prefix = &self.text[start..end];
        let character = match self.encoding {
            Encoding::Utf8 => prefix.len(),
            Encoding::Utf16 => prefix.encode_utf16().count(),
        };
        Position { line: line as u32, character: character as u32 }
    }

    /// The byte offset of a position; past the end of a line is its end.
    pub fn offset(&self, pos: Position) -> usize {
        let Some(&start) = self.starts.get(pos.line as usize) else { return self.text.len() };
        let end = self.starts.get(pos.line as usize + 1).map_or(self.text.len(), |&e| e - 1);
        let line = &self.text[start..end.max(start)];
        let mut units = 0usize;
        for (i, ch) in line.char_indices() {
            if units >= pos.character as usize {
                return start + i;
            }
            units += match self.encoding {
                Encoding::Utf8 => ch.len_utf8(),
                Encoding::Utf16 => ch.len_utf16(),
            };
        }
        start + line.len()
    }

    pub fn range(&self, span: Span) -> Range {
        Range { start: self.position(span.start as usize), end: self.position(span.end as usize) }
    }
}
