//! Every limit that keeps an input bounded, defined once (the book's *Limits* page lists them).
//! The elaborator, the render crate and the command line all read them from here.

/// Brackets and blocks nested in one expression (checked by the parser).
pub use sdfc_syntax::parser::MAX_NESTING;

/// Shapes produced by unrolling `for` loops, in total.
pub const MAX_UNROLLED_SHAPES: usize = 100_000;
/// Nested `import`s.
pub const MAX_IMPORT_DEPTH: usize = 64;
/// Nested `fn` calls. Recursion is refused by itself (it has no base case in this language);
/// this bounds the depth of chains of distinct functions.
pub const MAX_CALL_DEPTH: usize = 256;
/// Shape nodes in one scene.
pub const MAX_NODES: usize = 1_000_000;
/// Iterations of a fractal primitive.
pub const MAX_ITERATIONS: u32 = 64;
/// Bytes of one source file (or of standard input).
pub const MAX_SOURCE_BYTES: u64 = 16 * 1024 * 1024;
/// Bytes of a mesh file read by `sdfc verify` or imported by `mesh(path)` (fifty million
/// triangles of binary STL).
pub const MAX_MESH_FILE_BYTES: u64 = 2560 * 1024 * 1024;
/// Triangles of one mesh a scene imports with `mesh(path)`: twenty million, the BVH and the
/// winding-number clusters of which take about 3 GiB.
pub const MAX_IMPORTED_TRIANGLES: usize = 20_000_000;
/// Cells along the longest side of an imported mesh's sampled grid (`render { mesh_cells }`):
/// past it, the grid of a large part outgrows the storage buffers GPUs bind.
pub const MAX_MESH_CELLS: u32 = 512;
/// Points of a fit's target (`sdfc fit --points`, `--samples`): all of them are held, with
/// their partials, at once.
pub const MAX_FIT_POINTS: usize = 10_000_001;
/// Bytes of one line of a points file (`sdfc eval --points`).
pub const MAX_POINT_LINE_BYTES: u64 = 4096;
/// Pixels per side of an image.
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// Samples per pixel.
pub const MAX_SAMPLES: u32 = 1024;
/// Tracer steps per ray (`max_steps`).
pub const MAX_STEPS: u32 = 100_000;
/// Frames of one animation run.
pub const MAX_FRAMES: u32 = 100_000;
/// Bytes of one generated shader: past it, naga and GPU drivers take minutes to compile, so a
/// scene that needs more is refused as a limit of the scene, not a bug.
pub const MAX_SHADER_BYTES: usize = 16 << 20;
