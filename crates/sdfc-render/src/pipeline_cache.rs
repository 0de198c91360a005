//! The pipeline cache on disk: wgpu's `PipelineCache` (Vulkan's `VkPipelineCache`), loaded
//! before a tracer's pipeline is built and saved after, so that a second render of a scene
//! does not pay the driver's compilation again where the driver keeps it there.
//!
//! One file per adapter (`wgpu::util::pipeline_cache_key`: backend, vendor, device) in the
//! user's cache directory: `$SDFC_CACHE_DIR`, else `$XDG_CACHE_HOME/sdfc`, else
//! `~/.cache/sdfc` (`%LOCALAPPDATA%\sdfc` on Windows). `SDFC_PIPELINE_CACHE=off` turns it off.
//!
//! Nothing here can fail a render. The file is our header (a magic word, a format version, the
//! data's length and its FNV-1a hash) and wgpu's data: a file that is short, corrupt, of
//! another version or another adapter is ignored (and replaced on the next save); wgpu and the
//! driver check their own headers too (adapter, driver version), and `fallback` makes them
//! start empty instead of failing. Saves write a temporary file and rename it, so a reader
//! never sees half a file; a cache grown past [`MAX_BYTES`] starts again empty.

use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"SDFCPIPE";
const VERSION: u32 = 1;
const HEADER: usize = 8 + 4 + 8 + 8;
/// Past this size (many scenes' pipelines accumulated) the cache starts again empty.
pub const MAX_BYTES: usize = 64 << 20;

/// Where the cache of this adapter lives, if it has a key and caching is on.
pub fn path(info: &wgpu::AdapterInfo) -> Option<PathBuf> {
    if std::env::var("SDFC_PIPELINE_CACHE").is_ok_and(|v| v == "off" || v == "0") {
        return None;
    }
    let key = wgpu::util::pipeline_cache_key(info)?;
    let dir = match std::env::var_os("SDFC_CACHE_DIR").filter(|d| !d.is_empty()) {
        Some(d) => PathBuf::from(d),
        None => user_cache_dir()?.join("sdfc"),
    };
    Some(dir.join(format!("{key}.bin")))
}

fn user_cache_dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    if cfg!(windows) {
        return var("LOCALAPPDATA");
    }
    var("XDG_CACHE_HOME").or_else(|| var("HOME").map(|h| h.join(".cache")))
}

fn fnv1a(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// wgpu's data from the file at `path`, if it is whole and ours.
pub fn load(path: &Path) -> Option<Vec<u8>> {
    let bytes = std::fs::read(path).ok()?;
    decode(&bytes)
}

/// wgpu's data inside a cache file's bytes, if they are whole and ours.
pub fn decode(bytes: &[u8]) -> Option<Vec<u8>> {
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return None;
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().ok()?);
    let len = u64::from_le_bytes(bytes[12..20].try_into().ok()?) as usize;
    let hash = u64::from_le_bytes(bytes[20..28].try_into().ok()?);
    let data = &bytes[HEADER..];
    (version == VERSION && data.len() == len && len <= MAX_BYTES && fnv1a(data) == hash).then(|| data.to_vec())
}

/// The bytes of a cache file holding `data`.
pub fn encode(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + data.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(data.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a(data).to_le_bytes());
    out.extend_from_slice(data);
    out
}

/// Writes `data` to `path` (a temporary file, then a rename); a failure only means no cache.
pub fn save(path: &Path, data: &[u8]) {
    if data.is_empty() || data.len() > MAX_BYTES {
        let _ = std::fs::remove_file(path);
        return;
    }
    let Some(dir) = path.parent() else { return };
    if std::fs::create_dir_all(dir).is_err() {
        return;
    }
    let tmp = dir.join(format!(".{}.{}.tmp", path.file_name().and_then(|n| n.to_str()).unwrap_or("cache"), std::process::id()));
    if std::fs::write(&tmp, encode(data)).is_ok() && std::fs::rename(&tmp, path).is_ok() {
        return;
    }
    let _ = std::fs::remove_file(&tmp);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_round_trip_and_damaged_ones_are_ignored() {
        let data: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 251) as u8).collect();
        let file = encode(&data);
        assert_eq!(decode(&file), Some(data.clone()));
        // Truncated, a flipped bit, another version, another program's file, empty.
        assert_eq!(decode(&file[..file.len() - 1]), None);
        let mut flipped = file.clone();
        flipped[HEADER + 500] ^= 4;
        assert_eq!(decode(&flipped), None);
        let mut other = file.clone();
        other[8] = 2;
        assert_eq!(decode(&other), None);
        assert_eq!(decode(b"\x89PNG\r\n\x1a\n and so on, for a while longer"), None);
        assert_eq!(decode(&[]), None);
    }
}
