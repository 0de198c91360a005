//! Images out: the formats `sdfc render` writes, chosen by the output's extension. Stills and
//! numbered frames as PNG (every AOV; depth in 16 bits) or JPEG (8-bit AOVs); animations as one
//! file: GIF, animated PNG (`.apng`), or a video (`.mp4`, `.webm`, `.mov`, `.mkv`) encoded by
//! ffmpeg when it is installed. Animation writers take frames one at a time and write to a
//! temporary file that is renamed at the end, so a failed run leaves no partial file.

use sdfc_render::Aov;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// How a still image (or each numbered frame) is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StillFormat {
    Png,
    Jpeg,
}

/// How an animation is written as one file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnimationFormat {
    Gif,
    Apng,
    /// Through ffmpeg: H.264 in MP4 or MOV and MKV, VP9 in WebM.
    Video,
}

/// What an output path asks for, by its extension.
pub enum Kind {
    Still(StillFormat),
    Animation(AnimationFormat),
}

pub const FORMATS_HELP: &str =
    ".png or .jpg for an image or numbered frames (out_%04d.png); .gif, .apng, .mp4, .webm, .mov or .mkv for an animation in one file";

pub fn kind_of(path: &Path) -> Result<Kind, String> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    Ok(match ext.as_str() {
        "png" => Kind::Still(StillFormat::Png),
        "jpg" | "jpeg" => Kind::Still(StillFormat::Jpeg),
        "gif" => Kind::Animation(AnimationFormat::Gif),
        "apng" => Kind::Animation(AnimationFormat::Apng),
        "mp4" | "webm" | "mov" | "mkv" => Kind::Animation(AnimationFormat::Video),
        "" => return Err(format!("{} has no extension: name the format with one ({FORMATS_HELP})", path.display())),
        other => return Err(format!("sdfc cannot write .{other} files: use {FORMATS_HELP}")),
    })
}

/// A still in `format`. JPEG holds 8-bit outputs only.
pub fn encode_still(pixels: &[u32], w: u32, h: u32, aov: Aov, format: StillFormat) -> Result<Vec<u8>, String> {
    match format {
        StillFormat::Png => encode_png(pixels, w, h, aov),
        StillFormat::Jpeg => {
            if aov.sixteen_bit() {
                return Err("depth and transmittance are written in 16 bits, which JPEG cannot hold: write them as .png".into());
            }
            let mut out = Vec::new();
            let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 92);
            use image::ImageEncoder;
            let r = if aov == Aov::Mask {
                let data: Vec<u8> = pixels.iter().map(|&p| if p != 0 { 255 } else { 0 }).collect();
                enc.write_image(&data, w, h, image::ExtendedColorType::L8)
            } else {
                enc.write_image(&rgb8(pixels), w, h, image::ExtendedColorType::Rgb8)
            };
            r.map_err(|e| format!("cannot encode the JPEG: {e}"))?;
            Ok(out)
        }
    }
}

/// Packed RGBA8 pixels (a mask as white on black) as RGB8 bytes.
fn rgb8(pixels: &[u32]) -> Vec<u8> {
    pixels.iter().flat_map(|&p| [p as u8, (p >> 8) as u8, (p >> 16) as u8]).collect()
}

/// An animation being written, one frame at a time.
pub struct AnimationWriter {
    path: PathBuf,
    out: crate::output::OutputFile,
    w: u32,
    h: u32,
    aov: Aov,
    encoder: Encoder,
}

enum Encoder {
    Gif(image::codecs::gif::GifEncoder<std::fs::File>, u32),
    Apng(png::Writer<std::fs::File>),
    Video(Ffmpeg),
}

/// The ffmpeg process of a video being written; stopped if the writer is dropped unfinished
/// (an error in a later frame), so that it does not go on writing.
struct Ffmpeg(Option<std::process::Child>);

impl Drop for Ffmpeg {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            let _ = child.kill();
            let _ = child.wait();
            crate::signals::unregister_child(child.id());
        }
    }
}

/// The ffmpeg program: `SDFC_FFMPEG`, or `ffmpeg` from the path.
fn ffmpeg_program() -> String {
    std::env::var("SDFC_FFMPEG").unwrap_or_else(|_| "ffmpeg".into())
}

impl AnimationWriter {
    /// Starts writing `frames` frames of `w`×`h` at `fps` to `path` (a temporary file beside it
    /// until [`Self::finish`]).
    pub fn new(path: &Path, format: AnimationFormat, w: u32, h: u32, frames: u32, fps: f64, aov: Aov) -> Result<AnimationWriter, String> {
        if aov.sixteen_bit() {
            return Err("depth and transmittance are written in 16 bits: write their frames as numbered PNGs (-o depth_%04d.png)".into());
        }
        let cannot = |e: &(dyn std::error::Error + 'static)| format!("cannot write {}: {}", path.display(), crate::output::error_text(e));
        let out = crate::output::OutputFile::create(path, &format!(".{}", path.extension().and_then(|e| e.to_str()).unwrap_or("tmp")))?;
        let file = || out.reopen();
        let encoder = match format {
            AnimationFormat::Gif => {
                let mut enc = image::codecs::gif::GifEncoder::new_with_speed(file()?, 10);
                enc.set_repeat(image::codecs::gif::Repeat::Infinite).map_err(|e| cannot(&e))?;
                // GIF counts delays in hundredths of a second.
                Encoder::Gif(enc, ((100.0 / fps).round() as u32).max(1))
            }
            AnimationFormat::Apng => {
                let mut enc = png::Encoder::new(file()?, w, h);
                enc.set_color(png::ColorType::Rgb);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_animated(frames, 0).map_err(|e| cannot(&e))?;
                let (num, den) = fps_fraction(fps);
                enc.set_frame_delay(den, num).map_err(|e| cannot(&e))?;
                Encoder::Apng(enc.write_header().map_err(|e| cannot(&e))?)
            }
            AnimationFormat::Video => {
                let webm = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("webm"));
                let codec: &[&str] = if webm {
                    &["-c:v", "libvpx-vp9", "-b:v", "0", "-crf", "32"]
                } else {
                    &["-c:v", "libx264", "-crf", "18", "-preset", "medium"]
                };
                let program = ffmpeg_program();
                let mut command = std::process::Command::new(&program);
                // sdfc ignores SIGXFSZ so that its own writes fail with an error; ffmpeg exits 0
                // after a write past the limit, so it gets the default (it stops, and the run
                // fails) and `-xerror`.
                #[cfg(unix)]
                {
                    use std::os::unix::process::CommandExt;
                    // SAFETY: signal() is async-signal-safe, as code between fork and exec must be.
                    unsafe {
                        command.pre_exec(|| {
                            libc::signal(libc::SIGXFSZ, libc::SIG_DFL);
                            Ok(())
                        })
                    };
                }
                let child = command
                    .args([
                        "-hide_banner",
                        "-loglevel",
                        "error",
                        "-xerror",
                        "-y",
                        "-f",
                        "rawvideo",
                        "-pix_fmt",
                        "rgb24",
                        "-s",
                        &format!("{w}x{h}"),
                        "-r",
                        &fps.to_string(),
                        "-i",
                        "-",
                    ])
                    .args(codec)
                    // Even sizes, as yuv420p needs.
                    .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", "-f", if webm { "webm" } else { "mp4" }])
                    .arg(out.temporary_path())
                    .stdin(std::process::Stdio::piped())
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .map_err(|e| match e.kind() {
                        std::io::ErrorKind::NotFound => format!(
                            "writing {} needs ffmpeg, which is not installed (or not on PATH; SDFC_FFMPEG names another program)\n\
                             help: install it (`apt-get install ffmpeg`), or write .gif, .apng or numbered frames (out_%04d.png) instead",
                            path.display()
                        ),
                        _ => format!("cannot start {program}: {e}"),
                    })?;
                crate::signals::register_child(child.id());
                Encoder::Video(Ffmpeg(Some(child)))
            }
        };
        Ok(AnimationWriter { path: path.to_path_buf(), out, w, h, aov, encoder })
    }

    pub fn add(&mut self, pixels: &[u32]) -> Result<(), String> {
        let cannot =
            |e: &(dyn std::error::Error + 'static)| format!("cannot write {}: {}", self.path.display(), crate::output::error_text(e));
        let rgb = if self.aov == Aov::Mask {
            pixels.iter().flat_map(|&p| if p != 0 { [255; 3] } else { [0; 3] }).collect()
        } else {
            rgb8(pixels)
        };
        match &mut self.encoder {
            Encoder::Gif(enc, delay) => {
                let rgba: Vec<u8> = rgb.chunks(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect();
                let buffer = image::RgbaImage::from_raw(self.w, self.h, rgba).ok_or("a frame of the wrong size")?;
                let frame = image::Frame::from_parts(buffer, 0, 0, image::Delay::from_numer_denom_ms(*delay * 10, 1));
                enc.encode_frame(frame).map_err(|e| cannot(&e))
            }
            Encoder::Apng(writer) => writer.write_image_data(&rgb).map_err(|e| cannot(&e)),
            Encoder::Video(Ffmpeg(child)) => {
                let Err(e) = child.as_mut().and_then(|c| c.stdin.as_mut()).expect("ffmpeg's stdin").write_all(&rgb) else { return Ok(()) };
                // ffmpeg stopped: its own words say why.
                let said = child.take().and_then(|c| {
                    crate::signals::unregister_child(c.id());
                    c.wait_with_output().ok()
                });
                let said = said.map(|o| ffmpeg_failure(&o)).filter(|s| !s.is_empty()).unwrap_or_else(|| e.to_string());
                Err(format!("ffmpeg could not write {}: {said}", self.path.display()))
            }
        }
    }

    /// Finishes the file and moves it into place.
    pub fn finish(self) -> Result<(), String> {
        let cannot =
            |e: &(dyn std::error::Error + 'static)| format!("cannot write {}: {}", self.path.display(), crate::output::error_text(e));
        match self.encoder {
            Encoder::Gif(enc, _) => {
                // The GIF's trailer is written when the encoder is dropped, and an error there
                // is lost: a full disk would leave a GIF without its end.
                drop(enc);
                self.out.ensure_ends_with(b";")?;
            }
            Encoder::Apng(writer) => writer.finish().map_err(|e| cannot(&e))?,
            Encoder::Video(mut ffmpeg) => {
                let mut child = ffmpeg.0.take().expect("an unfinished video has its ffmpeg");
                drop(child.stdin.take());
                let pid = child.id();
                let done = child.wait_with_output();
                crate::signals::unregister_child(pid);
                let done = done.map_err(|e| cannot(&e))?;
                if !done.status.success() {
                    return Err(format!("ffmpeg could not write {}: {}", self.path.display(), ffmpeg_failure(&done)));
                }
            }
        }
        self.out.commit()
    }
}

/// What ffmpeg said when it failed, or the signal that stopped it.
fn ffmpeg_failure(out: &std::process::Output) -> String {
    let said = String::from_utf8_lossy(&out.stderr).trim().to_string();
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if out.status.signal() == Some(libc::SIGXFSZ) {
            return "the file is larger than the size limit allows (ulimit -f)".into();
        }
    }
    said
}

/// `fps` as a fraction num/den (frames per second), for APNG's per-frame delay den/num.
fn fps_fraction(fps: f64) -> (u16, u16) {
    for den in [1u16, 2, 4, 5, 10, 100, 1000] {
        let num = fps * den as f64;
        if (num - num.round()).abs() < 1e-6 && num.round() >= 1.0 && num.round() <= u16::MAX as f64 {
            return (num.round() as u16, den);
        }
    }
    ((fps * 100.0).round().clamp(1.0, u16::MAX as f64) as u16, 100)
}

/// The file name of frame `i` from a pattern with `%d`, `%0Nd` or a run of `#` (as many digits
/// as there are `#`s, Blender's way).
pub fn frame_path(pattern: &Path, i: u64) -> Option<PathBuf> {
    let s = pattern.to_str()?;
    if let Some(start) = s.find('%') {
        let rest = &s[start + 1..];
        let end = rest.find('d')?;
        let spec = &rest[..end];
        if !spec.chars().all(|c| c.is_ascii_digit()) {
            return None;
        }
        let width: usize = spec.parse().unwrap_or(0);
        return Some(PathBuf::from(format!("{}{:0width$}{}", &s[..start], i, &rest[end + 1..])));
    }
    let name_start = s.rfind('/').map_or(0, |k| k + 1);
    let start = name_start + s[name_start..].find('#')?;
    let width = s[start..].chars().take_while(|&c| c == '#').count();
    Some(PathBuf::from(format!("{}{:0width$}{}", &s[..start], i, &s[start + width..])))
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
        Aov::Depth | Aov::Transmittance => {
            // `image` takes 16-bit samples in native byte order and writes them big-endian, as
            // PNG stores them.
            let data: Vec<u8> = pixels.iter().flat_map(|&p| (p.min(65535) as u16).to_ne_bytes()).collect();
            enc.write_image(&data, w, h, ExtendedColorType::L16)
        }
        _ => enc.write_image(&rgb8(pixels), w, h, ExtendedColorType::Rgb8),
    };
    r.map_err(|e| format!("cannot encode the PNG: {e}"))?;
    Ok(out)
}
