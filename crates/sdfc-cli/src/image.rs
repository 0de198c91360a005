//! Images out: PNG encoding of every AOV, and frame-numbered file names.

use sdfc_render::Aov;
use std::path::{Path, PathBuf};

/// The file name of frame `i` from a pattern with `%d` or `%0Nd`.
pub fn frame_path(pattern: &Path, i: u32) -> Option<PathBuf> {
    let s = pattern.to_str()?;
    let start = s.find('%')?;
    let rest = &s[start + 1..];
    let end = rest.find('d')?;
    let spec = &rest[..end];
    if !spec.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    let width: usize = spec.parse().unwrap_or(0);
    Some(PathBuf::from(format!("{}{:0width$}{}", &s[..start], i, &rest[end + 1..])))
}

pub fn encode_png(pixels: &[u32], w: u32, h: u32, aov: Aov) -> Result<Vec<u8>, String> {
    use image::{ExtendedColorType, ImageEncoder, codecs::png::PngEncoder};
    let mut out = Vec::new();
    let enc = PngEncoder::new(&mut out);
    let r = match aov {
        Aov::Mask => {
            let data: Vec<u8> = pixels.iter().map(|&p| if p != 0 { 255 } else { 0 }).collect();
            enc.write_image(&data, w, h, ExtendedColorType::L8)
        }
        Aov::Depth => {
            // `image` takes 16-bit samples in native byte order and writes them big-endian, as
            // PNG stores them.
            let data: Vec<u8> = pixels.iter().flat_map(|&p| (p.min(65535) as u16).to_ne_bytes()).collect();
            enc.write_image(&data, w, h, ExtendedColorType::L16)
        }
        _ => {
            let data: Vec<u8> = pixels.iter().flat_map(|&p| [p as u8, (p >> 8) as u8, (p >> 16) as u8]).collect();
            enc.write_image(&data, w, h, ExtendedColorType::Rgb8)
        }
    };
    r.map_err(|e| format!("cannot encode the PNG: {e}"))?;
    Ok(out)
}
