//! What `sdfc render` writes, read back by decoders that are not its encoders' own code paths:
//! PNG to standard output, JPEG, numbered frames into a folder it makes, GIF and animated PNG
//! (`image`'s decoders), MP4 through a real ffmpeg (read back by ffprobe), and the clear errors
//! for formats it cannot write and for a missing ffmpeg.

use crate::support::*;
use image::AnimationDecoder;
use std::process::{Command, Stdio};

/// A scene whose camera orbits with time, so that frames differ.
const ORBIT: &str = "camera { position: [4 * sin(radians(time * 90)), 1.5, 4 * cos(radians(time * 90))], target: [0, 0.3, 0] }\n\
scene { plane().color(#808080) box(0.8).translate([0.8, 0.4, 0]).color(#d03a2f) sphere(0.4).translate([-0.6, 0.4, 0]).color(#3a6fd0) }\n";

fn scene(dir: &std::path::Path) -> String {
    let p = dir.join("orbit.sdf");
    std::fs::write(&p, ORBIT).unwrap();
    p.to_str().unwrap().to_string()
}

fn render(args: &[&str]) -> Run {
    let mut all = vec!["render"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--width", "64", "--height", "36", "--samples", "1"]);
    sdfc(&all)
}

#[test]
fn a_png_goes_to_standard_output() {
    let dir = scratch("images-stdout");
    let s = scene(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_sdfc"))
        .args(["render", &s, "-o", "-", "--width", "40", "--height", "24", "--backend", "cpu"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = image::load_from_memory_with_format(&out.stdout, image::ImageFormat::Png).unwrap();
    assert_eq!((img.width(), img.height()), (40, 24));
    // An animation has nowhere to go on standard output.
    let run = render(&[&s, "-o", "-", "--frames", "2"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("cannot go to standard output"), "{}", run.stderr);
}

#[test]
fn jpeg_by_extension_and_unknown_formats_refused() {
    let dir = scratch("images-jpeg");
    let s = scene(&dir);
    let jpg = dir.join("still.jpg");
    let run = render(&[&s, "-o", jpg.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let bytes = std::fs::read(&jpg).unwrap();
    assert_eq!(image::guess_format(&bytes).unwrap(), image::ImageFormat::Jpeg);
    let png = dir.join("still.png");
    assert_eq!(render(&[&s, "-o", png.to_str().unwrap()]).code, 0);
    // The same picture, within JPEG's loss.
    let (a, b) = (image::open(&jpg).unwrap().to_rgb8(), image::open(&png).unwrap().to_rgb8());
    let mean = a.pixels().zip(b.pixels()).map(|(p, q)| (0..3).map(|c| (p.0[c] as f64 - q.0[c] as f64).abs()).sum::<f64>()).sum::<f64>()
        / (64.0 * 36.0 * 3.0);
    assert!(mean < 6.0, "the JPEG is {mean} levels from the PNG on average");
    for (name, code, text) in [("x.bmp", 2, "cannot write .bmp"), ("noext", 2, "has no extension")] {
        let run = render(&[&s, "-o", dir.join(name).to_str().unwrap()]);
        assert_eq!(run.code, code, "{name}: {}", run.stderr);
        assert!(run.stderr.contains(text), "{name}: {}", run.stderr);
        assert!(!dir.join(name).exists());
    }
    let run = render(&[&s, "-o", dir.join("d.jpg").to_str().unwrap(), "--aov", "depth"]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("16 bits") && !dir.join("d.jpg").exists(), "{}", run.stderr);
}

#[test]
fn numbered_frames_go_into_a_folder_made_for_them() {
    let dir = scratch("images-frames");
    let s = scene(&dir);
    let _ = std::fs::remove_dir_all(dir.join("shot"));
    let pattern = dir.join("shot/010/f_%04d.png");
    let run = render(&[&s, "-o", pattern.to_str().unwrap(), "--frames", "2", "--fps", "4"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let a = image::open(dir.join("shot/010/f_0000.png")).unwrap().to_rgb8();
    let b = image::open(dir.join("shot/010/f_0001.png")).unwrap().to_rgb8();
    assert_ne!(a, b, "the camera did not move between frames");
}

/// Frames of a GIF or an APNG as RGBA images.
fn frames_of(path: &std::path::Path) -> Vec<image::RgbaImage> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let frames = match path.extension().unwrap().to_str().unwrap() {
        "gif" => image::codecs::gif::GifDecoder::new(file).unwrap().into_frames().collect_frames().unwrap(),
        _ => image::codecs::png::PngDecoder::new(file).unwrap().apng().unwrap().into_frames().collect_frames().unwrap(),
    };
    frames.into_iter().map(|f| f.into_buffer()).collect()
}

#[test]
fn gif_and_animated_png_hold_every_frame() {
    let dir = scratch("images-animations");
    let s = scene(&dir);
    let reference = dir.join("ref_%d.png");
    assert_eq!(render(&[&s, "-o", reference.to_str().unwrap(), "--frames", "4", "--fps", "4"]).code, 0);
    for name in ["orbit.gif", "orbit.apng"] {
        let out = dir.join(name);
        let run = render(&[&s, "-o", out.to_str().unwrap(), "--frames", "4", "--fps", "4"]);
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let frames = frames_of(&out);
        assert_eq!(frames.len(), 4, "{name}");
        for (i, f) in frames.iter().enumerate() {
            assert_eq!(f.dimensions(), (64, 36), "{name}");
            let want = image::open(dir.join(format!("ref_{i}.png"))).unwrap().to_rgba8();
            // GIF has 256 colours a frame; APNG is lossless.
            let tolerance = if name.ends_with("gif") { 40 } else { 0 };
            let off =
                f.pixels().zip(want.pixels()).filter(|(a, b)| (0..3).any(|c| (a.0[c] as i32 - b.0[c] as i32).abs() > tolerance)).count();
            assert!(off * 20 <= 64 * 36, "{name}: frame {i} has {off} pixels off the numbered frame");
        }
        assert_ne!(frames[0], frames[1], "{name}: the frames are all the same");
    }
}

#[test]
fn videos_go_through_ffmpeg_and_its_absence_is_a_clear_error() {
    let dir = scratch("images-video");
    let s = scene(&dir);
    let out = dir.join("orbit.mp4");
    let run = render(&[&s, "-o", out.to_str().unwrap(), "--frames", "6", "--fps", "12"]);
    assert_eq!(run.code, 0, "ffmpeg is needed for this test (.ci/run installs it): {}", run.stderr);
    let probe = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-count_frames",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=codec_name,width,height,nb_read_frames",
            "-of",
            "csv=p=0",
        ])
        .arg(&out)
        .output()
        .expect("ffprobe (from ffmpeg) runs");
    let text = String::from_utf8_lossy(&probe.stdout);
    assert_eq!(text.trim(), "h264,64,36,6", "ffprobe says {text:?} ({})", String::from_utf8_lossy(&probe.stderr));
    // Without ffmpeg: the error says what to install, before any frame, and leaves no file.
    let missing = dir.join("missing.mp4");
    let mut args = vec!["render", &s, "-o", missing.to_str().unwrap(), "--frames", "2"];
    args.extend_from_slice(&["--width", "32", "--height", "18"]);
    let run = sdfc_env(&args, &[("SDFC_FFMPEG", "/nonexistent/ffmpeg")]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("needs ffmpeg") && run.stderr.contains("apt-get install ffmpeg"), "{}", run.stderr);
    assert!(!run.stderr.contains("frame 1/2"), "it rendered before finding ffmpeg missing: {}", run.stderr);
    assert!(!missing.exists());
    assert!(
        std::fs::read_dir(&dir).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().starts_with(".sdfc-")),
        "a temporary file was left"
    );
}
