//! `sdfc stitch`: joins the region PNGs of one frame (`sdfc render --region`) into the full
//! image. Each part carries its place in a `sdfc-region` text chunk (`x,y,w,h of W,H`); the
//! parts must be of one frame size and pixel format and cover it exactly once.

use crate::args::StitchArgs;
use crate::failure::Failure;
use crate::output;

/// The text chunk's keyword.
pub const REGION_KEY: &str = "sdfc-region";

struct Part {
    rect: [u32; 4],
    full: [u32; 2],
    color: png::ColorType,
    depth: png::BitDepth,
    bytes_per_pixel: usize,
    data: Vec<u8>,
}

fn read_part(path: &std::path::Path) -> Result<Part, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|e| format!("{}: not a PNG sdfc can read ({e})", path.display()))?;
    let text = reader.info().uncompressed_latin1_text.iter().find(|t| t.keyword == REGION_KEY).map(|t| t.text.clone());
    let Some(text) = text else {
        return Err(format!("{}: not a region (it has no `{REGION_KEY}` chunk: render it with --region)", path.display()));
    };
    let bad = || format!("{}: its `{REGION_KEY}` chunk `{text}` is not `x,y,w,h of W,H`", path.display());
    let (rect, full) = text.split_once(" of ").ok_or_else(bad)?;
    let rect: Vec<u32> = rect.split(',').map(|c| c.trim().parse()).collect::<Result<_, _>>().map_err(|_| bad())?;
    let full: Vec<u32> = full.split(',').map(|c| c.trim().parse()).collect::<Result<_, _>>().map_err(|_| bad())?;
    if rect.len() != 4 || full.len() != 2 {
        return Err(bad());
    }
    let (color, depth) = reader.output_color_type();
    let mut data = vec![0u8; reader.output_buffer_size().ok_or_else(|| format!("{}: too large", path.display()))?];
    let info = reader.next_frame(&mut data).map_err(|e| format!("{}: {e}", path.display()))?;
    if (info.width, info.height) != (rect[2], rect[3]) {
        return Err(format!("{}: {}x{} pixels, but its chunk says {}x{}", path.display(), info.width, info.height, rect[2], rect[3]));
    }
    data.truncate(info.buffer_size());
    let bytes_per_pixel = color.samples() * if depth == png::BitDepth::Sixteen { 2 } else { 1 };
    Ok(Part { rect: [rect[0], rect[1], rect[2], rect[3]], full: [full[0], full[1]], color, depth, bytes_per_pixel, data })
}

pub fn run(args: StitchArgs) -> Result<(), Failure> {
    output::check_writable(&args.output, &args.parts).map_err(Failure::user)?;
    let parts: Vec<Part> =
        args.parts.iter().map(|p| read_part(p)).collect::<Result<_, _>>().map_err(|e| Failure::user(format!("error: {e}")))?;
    let first = &parts[0];
    let [fw, fh] = first.full;
    for (p, path) in parts.iter().zip(&args.parts) {
        if p.full != first.full || p.color != first.color || p.depth != first.depth {
            return Err(Failure::user(format!(
                "error: {} is a part of a {}x{} {:?} image, {} of a {fw}x{fh} {:?} one: parts of different frames or outputs",
                path.display(),
                p.full[0],
                p.full[1],
                p.color,
                args.parts[0].display(),
                first.color
            )));
        }
        let [x, y, w, h] = p.rect;
        if x as u64 + w as u64 > fw as u64 || y as u64 + h as u64 > fh as u64 {
            return Err(Failure::user(format!("error: {} lies outside the {fw}x{fh} frame", path.display())));
        }
    }
    if fw as u64 * fh as u64 > (sdfc_ir::limits::MAX_IMAGE_SIDE as u64).pow(2) {
        return Err(Failure::user(format!("error: a {fw}x{fh} frame is over the image size limit")));
    }
    let bpp = first.bytes_per_pixel;
    let mut owner: Vec<u32> = vec![u32::MAX; fw as usize * fh as usize];
    let mut image = vec![0u8; fw as usize * fh as usize * bpp];
    for (k, p) in parts.iter().enumerate() {
        let [x, y, w, h] = p.rect;
        for row in 0..h {
            for col in 0..w {
                let at = ((y + row) * fw + x + col) as usize;
                if owner[at] != u32::MAX {
                    return Err(Failure::user(format!(
                        "error: {} and {} overlap at pixel ({}, {})",
                        args.parts[owner[at] as usize].display(),
                        args.parts[k].display(),
                        x + col,
                        y + row
                    )));
                }
                owner[at] = k as u32;
                let src = ((row * w + col) as usize) * bpp;
                image[at * bpp..(at + 1) * bpp].copy_from_slice(&p.data[src..src + bpp]);
            }
        }
    }
    if let Some(gap) = owner.iter().position(|&o| o == u32::MAX) {
        let missing = owner.iter().filter(|&&o| o == u32::MAX).count();
        return Err(Failure::user(format!(
            "error: the parts leave {missing} pixels of the {fw}x{fh} frame uncovered, the first at ({}, {})",
            gap as u32 % fw,
            gap as u32 / fw
        )));
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, fw, fh);
        enc.set_color(first.color);
        enc.set_depth(first.depth);
        let mut writer = enc.write_header().map_err(|e| Failure::user(format!("error: cannot encode the PNG: {e}")))?;
        writer.write_image_data(&image).map_err(|e| Failure::user(format!("error: cannot encode the PNG: {e}")))?;
    }
    output::write_file(&args.output, &out).map_err(Failure::user)
}

/// A PNG with a `tEXt` chunk (`keyword`, `text`) after its header.
pub fn with_text_chunk(png: &[u8], keyword: &str, text: &str) -> Vec<u8> {
    // The signature (8 bytes) and the IHDR chunk (4 + 4 + 13 + 4) come first.
    let at = 8 + 25;
    let mut data = keyword.as_bytes().to_vec();
    data.push(0);
    data.extend_from_slice(text.as_bytes());
    let mut chunk = (data.len() as u32).to_be_bytes().to_vec();
    let mut typed = b"tEXt".to_vec();
    typed.extend_from_slice(&data);
    chunk.extend_from_slice(&typed);
    chunk.extend_from_slice(&crc32(&typed).to_be_bytes());
    let mut out = png[..at].to_vec();
    out.extend_from_slice(&chunk);
    out.extend_from_slice(&png[at..]);
    out
}

/// CRC-32 (ISO 3309, as PNG uses it).
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}
