//! The command line's types: commands, their arguments, and the parsers of argument values.

use crate::report::Format;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "sdfc", version, about = "Compile signed-distance-field scenes (.sdf) to validated WGSL, and render them.")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// How diagnostics are printed.
    #[arg(long, global = true, value_enum, default_value = "human", help_heading = "Global options")]
    pub diagnostic_format: Format,
    /// Colour in diagnostics (`auto` honours NO_COLOR and whether stderr is a terminal).
    #[arg(long, global = true, value_enum, default_value = "auto", help_heading = "Global options")]
    pub color: ColorChoice,
    /// Optimization level: 0 (straight lowering), 1 (flatten, fold transforms), 2 (also
    /// limited repetition of regular grids).
    #[arg(short = 'O', global = true, default_value_t = 2, value_parser = clap::value_parser!(u8).range(0..=2), help_heading = "Global options")]
    pub opt_level: u8,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum ColorChoice {
    Auto,
    Always,
    Never,
}

#[derive(Subcommand)]
pub enum Command {
    /// Check a scene and print its diagnostics.
    Check {
        /// The scene (`-` for stdin).
        input: PathBuf,
    },
    /// Compile a scene to WGSL (validated by naga).
    Compile(CompileArgs),
    /// Render a scene to an image (PNG, JPEG) or an animation (GIF, APNG, MP4, WebM), on the GPU
    /// (or lavapipe) or the CPU backend.
    Render(RenderArgs),
    /// Render, then render again on every save of the scene or of any file it imports. Errors
    /// are printed and the last good image kept; stop with Ctrl-C.
    Watch(RenderArgs),
    /// Evaluate the scene's distance at points on the CPU; one distance per line.
    Eval(EvalArgs),
    /// Export the scene's surface as a closed, manifold triangle mesh (STL, OBJ, PLY, GLB or 3MF
    /// by the output's extension).
    Mesh(MeshArgs),
    /// Export the scene itself, not a mesh of it: its distance as a 3MF implicit function with a
    /// level set over its bounds (the 3MF Volumetric and Implicit extensions).
    Export(ExportArgs),
    /// Find the values of the scene's params that put its surface through a target: points on
    /// a surface (a scan) or a mesh. Prints them as `--set` lines; `--write` makes them the
    /// params' defaults in the scene file.
    Fit(FitArgs),
    /// Certify a mesh file (STL, OBJ, PLY or GLB): closed, manifold, consistently oriented, no
    /// self-intersections, no degenerate triangles, and with `--scene` its distance to the
    /// scene's surface. Exits 1 if a promise is broken.
    Verify(VerifyArgs),
    /// Preview the scene live in the browser (WebGPU): orbit, slide its params, scrub its time;
    /// it reloads on every save. Runs until Ctrl-C.
    Preview(PreviewArgs),
    /// Join the region PNGs of one frame (`sdfc render --region`) into the full image, refusing
    /// gaps, overlaps and parts of different frames.
    Stitch(StitchArgs),
    /// The language server, over stdio (for editors: see the book's Editor support chapter).
    Lsp,
    /// Rewrite scenes in the canonical layout (comments kept); directories stand for every
    /// `.sdf` file under them.
    Fmt {
        /// Files or directories (`-` formats stdin to stdout).
        inputs: Vec<PathBuf>,
        /// Change nothing: list the files that are not formatted and exit 1 if there are any.
        #[arg(long)]
        check: bool,
    },
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum Emit {
    /// The compute tracer that `sdfc render` runs (same as `compute`).
    Wgsl,
    /// Functions, constants and structs only, to paste or include in any WGSL module.
    Library,
    /// Vertex + fragment shader with one documented uniform struct.
    Standalone,
    /// The compute tracer that `sdfc render` runs.
    Compute,
    /// The library as a naga_oil module (`#define_import_path`), for Bevy.
    NagaOil,
    /// The library as a WESL module.
    Wesl,
    /// GLSL `mainImage` for Shadertoy.
    Shadertoy,
    /// JSON for hosts: the ABI version, params (defaults, ranges, packing), materials, lights,
    /// camera, bounds and the standalone flavour's uniform layout.
    Manifest,
    /// The parsed syntax tree.
    Ast,
    /// The scene IR as elaborated.
    Ir,
    /// The scene IR after the optimizer.
    IrOpt,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum TargetArg {
    Wgsl,
    Spirv,
    Glsl,
    Msl,
    Hlsl,
}

#[derive(Args, Clone)]
pub struct InputArgs {
    /// Value of `time`, in seconds.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_finite)]
    pub time: f64,
    /// Set a param: `name=value` (repeatable).
    #[arg(long = "set", value_parser = parse_set)]
    pub set: Vec<(String, f64)>,
}

#[derive(Args, Clone)]
pub struct RenderArgs {
    pub input: PathBuf,
    /// The file to write: .png or .jpg for a still or numbered frames (out_%04d.png), .gif,
    /// .apng, .mp4, .webm, .mov or .mkv for an animation, `-` for a PNG on stdout.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Image width (overrides the render block).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height (overrides the render block).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel (overrides the render block).
    #[arg(long)]
    pub samples: Option<u32>,
    /// What to write: the shaded image, or a geometric output.
    #[arg(long, value_enum, default_value = "color")]
    pub aov: AovArg,
    /// Use the adapter whose name contains this text.
    #[arg(long)]
    pub adapter: Option<String>,
    /// Where to render: `auto` uses a GPU adapter and falls back to the CPU (with a warning)
    /// when there is none, and renders a scene with a culled union (a big union of scattered
    /// shapes) on the CPU when the adapter is a software one (lavapipe), several times faster
    /// there; `gpu` requires an adapter; `cpu` uses all cores.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendArg,
    /// Print time per stage and the adapter used (`--stats json` for one JSON object).
    #[arg(long, num_args = 0..=1, default_missing_value = "text", value_enum)]
    pub stats: Option<StatsFormat>,
    /// The frames to draw: a count (`48`: frames 0 to 47) or a spec of absolute frame numbers
    /// (`1-100`, `1-100x2`, `3,5,10-20`); `-o` then holds a `%04d` (or `####`) pattern, filled
    /// with the frame number, or names one animation file.
    #[arg(long)]
    pub frames: Option<String>,
    /// The first frame of a range (with --frame-end; frame f is drawn at time + f / fps).
    #[arg(long)]
    pub frame_start: Option<u64>,
    /// The last frame of a range (inclusive).
    #[arg(long)]
    pub frame_end: Option<u64>,
    /// Every how many frames in the range.
    #[arg(long)]
    pub frame_step: Option<u64>,
    /// Draw shard I of N: every N-th frame of the list, from the I-th (0 <= I < N).
    #[arg(long)]
    pub shard: Option<String>,
    /// Leave out the frames whose file exists (files are written whole or not at all).
    #[arg(long)]
    pub skip_existing: bool,
    /// Append one JSON line per finished frame to this file (frame, time, file, bytes, SHA-256
    /// of the pixels, adapter, seconds).
    #[arg(long)]
    pub manifest: Option<PathBuf>,
    /// Draw only the crop X,Y,W,H of the full frame (the same pixels as the full render's), as
    /// a PNG that `sdfc stitch` joins with the others.
    #[arg(long)]
    pub region: Option<String>,
    /// Draw the section of the scene on the plane AXIS=VALUE (`z=0`, `y=0.5`, `x=-1`) instead of
    /// a camera's view: the distance picture, or with `--aov mask` white inside. A 2D field or
    /// profile is drawn as the image it is.
    #[arg(long, value_name = "AXIS=VALUE")]
    pub section: Option<String>,
    /// With --section: the rectangle U0,V0,U1,V1 of the plane the image covers (U to the right,
    /// V up); by default the scene's bounds across the plane, or [-1, 1] high.
    #[arg(long, value_name = "U0,V0,U1,V1", requires = "section", allow_hyphen_values = true)]
    pub window: Option<String>,
    /// Frames per second of an animation (`time` advances by 1/fps per frame).
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true, value_parser = parse_finite)]
    pub fps: f64,
    /// Over-relaxation factor of the tracer's steps, from 1 (off) to 1.9; a relaxed step that
    /// overshoots falls back to the safe one.
    #[arg(long, default_value_t = sdfc_ir::scene::DEFAULT_RELAXATION, allow_hyphen_values = true, value_parser = parse_finite)]
    pub relaxation: f64,
    /// Do not march near misses again with half steps.
    #[arg(long)]
    pub no_refine: bool,
    /// The camera's position `x,y,z`, instead of the scene's.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub camera_position: Option<[f64; 3]>,
    /// The point the camera looks at, `x,y,z`.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub camera_target: Option<[f64; 3]>,
    /// The camera's up direction, `x,y,z`.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub camera_up: Option<[f64; 3]>,
    /// The vertical field of view, in degrees.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_finite)]
    pub fov: Option<f64>,
    #[command(flatten)]
    pub inputs: InputArgs,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Debug)]
pub enum StatsFormat {
    Text,
    Json,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Debug)]
pub enum BackendArg {
    Auto,
    Gpu,
    Cpu,
}

impl BackendArg {
    /// The request `sdfc_render::backend::Picking` decides on (its policy is `auto`'s).
    pub fn request(self) -> sdfc_render::backend::Request {
        match self {
            BackendArg::Auto => sdfc_render::backend::Request::Auto,
            BackendArg::Gpu => sdfc_render::backend::Request::Gpu,
            BackendArg::Cpu => sdfc_render::backend::Request::Cpu,
        }
    }
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Debug)]
pub enum AovArg {
    /// The shaded image (RGB).
    Color,
    /// 255 where the camera ray hits the scene, 0 elsewhere (8-bit grey).
    Mask,
    /// Distance along the ray / max_distance (16-bit grey).
    Depth,
    /// Surface normal as RGB.
    Normal,
    /// Tracer steps as a heat map.
    Steps,
    /// A flat colour per material id.
    Material,
    /// The volumes' transmittance along the ray, 1 where nothing dims it (16-bit grey).
    Transmittance,
}

impl AovArg {
    pub fn aov(self) -> sdfc_render::Aov {
        match self {
            AovArg::Color => sdfc_render::Aov::Color,
            AovArg::Mask => sdfc_render::Aov::Mask,
            AovArg::Depth => sdfc_render::Aov::Depth,
            AovArg::Normal => sdfc_render::Aov::Normal,
            AovArg::Steps => sdfc_render::Aov::Steps,
            AovArg::Material => sdfc_render::Aov::Material,
            AovArg::Transmittance => sdfc_render::Aov::Transmittance,
        }
    }
}

pub fn parse_point(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected `x,y,z`, found `{s}`"));
    }
    let mut p = [0.0; 3];
    for (i, part) in parts.iter().enumerate() {
        p[i] = part.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("`{part}` is not a finite number"))?;
    }
    Ok(p)
}

/// A number that is finite as an f64 (`nan`, `inf` and `1e400` are refused, as `--set` does).
pub fn parse_finite(s: &str) -> Result<f64, String> {
    s.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("`{s}` is not a finite number"))
}

pub fn parse_set(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s.split_once('=').ok_or_else(|| format!("expected `name=value`, found `{s}`"))?;
    let v = value.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("`{value}` is not a finite number"))?;
    Ok((name.trim().to_string(), v))
}

#[derive(Args, Clone)]
pub struct CompileArgs {
    pub input: PathBuf,
    /// Output file (`-` or none: stdout).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// What to print: a shader flavour, or an earlier stage.
    #[arg(long, value_enum, default_value = "wgsl")]
    pub emit: Emit,
    /// Shading language of the output (through naga's back ends).
    #[arg(long, value_enum, default_value = "wgsl")]
    pub target: TargetArg,
    /// Prefix of every emitted symbol (lower-case letters and digits).
    #[arg(long, default_value = "sdfc")]
    pub prefix: String,
    /// Bind group of the standalone flavour's uniforms.
    #[arg(long, default_value_t = 0)]
    pub group: u32,
    /// Binding of the standalone flavour's uniforms.
    #[arg(long, default_value_t = 0)]
    pub binding: u32,
    /// `GROUP:BINDING`: the library flavours read culled unions' grids (big unions at -O2) from
    /// a read-only storage buffer there, whose data goes beside the output (`-o scene.wgsl`
    /// writes `scene.cull`; see the book's Embedding chapter); the compute tracer reads them at
    /// 0:2, as in `sdfc render`. Without it they are plain unions.
    #[arg(long, value_parser = parse_binding, value_name = "GROUP:BINDING")]
    pub cull_binding: Option<(u32, u32)>,
}

fn parse_binding(s: &str) -> Result<(u32, u32), String> {
    let (g, b) = s.split_once(':').ok_or_else(|| format!("expected `GROUP:BINDING`, found `{s}`"))?;
    let n = |x: &str| x.trim().parse::<u32>().map_err(|_| format!("`{x}` is not a group or binding number"));
    Ok((n(g)?, n(b)?))
}

#[derive(Args, Clone)]
pub struct EvalArgs {
    pub input: PathBuf,
    /// A point `x,y,z` (repeatable).
    #[arg(long = "at", value_parser = parse_point, allow_hyphen_values = true)]
    pub at: Vec<[f64; 3]>,
    /// A file of points, one `x y z` per line (`-` for stdin).
    #[arg(long)]
    pub points: Option<PathBuf>,
    /// Evaluate with the emitted WGSL on the GPU (f32) instead of on the CPU (f64).
    #[arg(long)]
    pub gpu: bool,
    /// With `--gpu`: use the adapter whose name contains this text.
    #[arg(long, requires = "gpu")]
    pub adapter: Option<String>,
    /// Print the exact partial derivatives after each distance: `d ∂d/∂x ∂d/∂y ∂d/∂z`, then
    /// `∂d/∂` each param in the scene's order (on the CPU, in f64).
    #[arg(long, conflicts_with = "gpu")]
    pub gradient: bool,
    #[command(flatten)]
    pub inputs: InputArgs,
}

#[derive(Args, Clone)]
pub struct FitArgs {
    pub input: PathBuf,
    /// Points on the surface, one `x y z` per line (`-` for stdin): the loss is their mean
    /// squared distance to the scene's surface.
    #[arg(long, conflicts_with = "mesh")]
    pub points: Option<PathBuf>,
    /// A mesh (STL, OBJ, PLY, GLB or 3MF) whose surface is sampled for the points.
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// With `--mesh`: the points drawn on its surface (by area, with a fixed seed).
    #[arg(long, default_value_t = 100_000)]
    pub samples: usize,
    /// A silhouette seen by the scene's camera: a PNG of the scene's image size, white where
    /// the object is (what `sdfc render --aov mask` writes).
    #[arg(long)]
    pub mask: Option<PathBuf>,
    /// A depth image seen by the scene's camera: a 16-bit grey PNG of the scene's image size,
    /// each pixel its distance along the ray over the scene's `max_distance`, white where the
    /// ray misses (what `sdfc render --aov depth` writes).
    #[arg(long)]
    pub depth: Option<PathBuf>,
    /// The params to fit (repeatable; default: every param not fixed by `--set`).
    #[arg(long)]
    pub param: Vec<String>,
    /// How residuals count: `squared` (least squares), `huber` (noise and some outliers) or
    /// `cauchy` (many outliers). Default: `huber` for points, `squared` for a mask or a depth.
    #[arg(long)]
    pub loss: Option<String>,
    /// Iterations at most.
    #[arg(long, default_value_t = 200)]
    pub max_iterations: usize,
    /// Write the fitted values, the mean squared distance of every iteration and whether it
    /// converged to this JSON file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Make the fitted values the params' defaults in the scene file (formatted, comments kept).
    #[arg(long)]
    pub write: bool,
    /// Plot the loss and the mean squared distance of every iteration to this SVG file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Draw the scene at its starting and its fitted values side by side, under the scene's
    /// camera, with the target's points over both, to this PNG file.
    #[arg(long)]
    pub picture: Option<PathBuf>,
    #[command(flatten)]
    pub inputs: InputArgs,
}

#[derive(Args, Clone)]
pub struct MeshArgs {
    pub input: PathBuf,
    /// The mesh to write: `.stl` (binary), `.obj` (with a `.mtl` beside it), `.ply` (binary, with
    /// normals and colours), `.glb` (glTF 2.0 binary) or `.3mf` (with its colours).
    #[arg(short, long)]
    pub output: PathBuf,
    /// With a `.3mf` output: the unit of the scene's lengths (`micron`, `millimeter`,
    /// `centimeter`, `inch`, `foot`, `meter`).
    #[arg(long, value_parser = parse_unit, default_value = "millimeter")]
    pub unit: sdfc_3mf::Unit,
    /// Cells along the longest side of the bounds.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "cell")]
    pub resolution: Option<i64>,
    /// The size of a cell instead (scene units).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_finite)]
    pub cell: Option<f64>,
    /// The region to mesh, `xmin,ymin,zmin,xmax,ymax,zmax` (needed for unbounded scenes; the
    /// surface is closed where the shape reaches it).
    #[arg(long, value_parser = parse_bounds, allow_hyphen_values = true)]
    pub bounds: Option<[f64; 6]>,
    /// Keep edges and corners sharp (the default).
    #[arg(long, conflicts_with = "smooth")]
    pub sharp: bool,
    /// Place vertices for smooth, organic surfaces instead.
    #[arg(long)]
    pub smooth: bool,
    /// Keep every triangle of flat regions.
    #[arg(long)]
    pub no_simplify: bool,
    /// Print cells visited and pruned, vertices, triangles and time per stage (`--stats json`
    /// for one JSON object).
    #[arg(long, num_args = 0..=1, default_missing_value = "text", value_enum)]
    pub stats: Option<StatsFormat>,
    /// Certify the mesh written (see `sdfc verify`), its distance to the surface included;
    /// exit 1 if a promise is broken.
    #[arg(long)]
    pub verify: bool,
    /// The largest distance from the scene's surface the mesh may have, in scene units:
    /// triangles are merged while they stay within it (default: a tenth of a cell; 0 keeps
    /// every triangle of the extraction). `--verify` holds the mesh to it (without it, to one
    /// cell).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_finite)]
    pub tolerance: Option<f64>,
    #[command(flatten)]
    pub inputs: InputArgs,
}

#[derive(Args, Clone)]
pub struct ExportArgs {
    pub input: PathBuf,
    /// The file to write: `.3mf`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// The unit of the scene's lengths (`micron`, `millimeter`, `centimeter`, `inch`, `foot`,
    /// `meter`).
    #[arg(long, value_parser = parse_unit, default_value = "millimeter")]
    pub unit: sdfc_3mf::Unit,
    /// The level set's evaluation box, `xmin,ymin,zmin,xmax,ymax,zmax` (needed for unbounded
    /// scenes; default: the scene's bounds, grown by a hundredth of their size).
    #[arg(long, value_parser = parse_bounds, allow_hyphen_values = true)]
    pub bounds: Option<[f64; 6]>,
    #[command(flatten)]
    pub inputs: InputArgs,
}

fn parse_unit(s: &str) -> Result<sdfc_3mf::Unit, String> {
    sdfc_3mf::Unit::by_name(s).ok_or_else(|| {
        let names: Vec<&str> = sdfc_3mf::Unit::ALL.iter().map(|u| u.name()).collect();
        format!("`{s}` is not a 3MF unit: use one of {}", names.join(", "))
    })
}

#[derive(Args, Clone)]
pub struct VerifyArgs {
    /// The mesh file: `.stl`, `.obj`, `.ply` or `.glb`.
    pub mesh: PathBuf,
    /// A scene to measure the mesh against: its distance to the scene's surface at samples on
    /// every triangle.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// With `--scene`: the largest distance from the surface accepted, in scene units (a promise
    /// of its own; without it the distance is reported, not judged).
    #[arg(long, requires = "scene", allow_hyphen_values = true, value_parser = parse_finite)]
    pub tolerance: Option<f64>,
    /// With `--scene`: the spacing of the samples on each triangle (default: the mesh's longest
    /// side over 256).
    #[arg(long, requires = "scene", allow_hyphen_values = true, value_parser = parse_finite)]
    pub spacing: Option<f64>,
    /// Print the certificate as one JSON object.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub inputs: InputArgs,
}

pub fn parse_bounds(s: &str) -> Result<[f64; 6], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 6 {
        return Err(format!("expected `xmin,ymin,zmin,xmax,ymax,zmax`, found `{s}`"));
    }
    let mut b = [0.0; 6];
    for (i, part) in parts.iter().enumerate() {
        b[i] = part.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("`{part}` is not a finite number"))?;
    }
    if (0..3).any(|i| b[i] >= b[i + 3]) {
        return Err(format!("each minimum must be below its maximum, found `{s}`"));
    }
    Ok(b)
}

#[derive(Args, Clone)]
pub struct PreviewArgs {
    pub input: PathBuf,
    /// The port (0: any free one).
    #[arg(long, default_value_t = 7701)]
    pub port: u16,
    /// Listen on this address instead of loopback (127.0.0.1 and ::1): other machines can then
    /// reach the preview, with its token.
    #[arg(long)]
    pub host: Option<String>,
    /// Open the page in the default browser.
    #[arg(long)]
    pub open: bool,
}

pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    parse_point(s)
}

#[derive(Args, Clone)]
pub struct StitchArgs {
    /// The full image to write (PNG).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The region PNGs `sdfc render --region` wrote, in any order.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
}
