//! The host side of the embedding contract: the ABI's version, a `#[repr(C)]` twin of the
//! standalone flavour's uniform struct (`SdfcUniforms`) and how params are packed after it, the
//! binary layout of culled unions' buffer and of the `.cull` file ([`cull`]), and the twins of
//! the uniforms of sdfc's own tracer and point shader ([`tracer`]). A host fills a
//! [`StandaloneUniforms`], appends the params with [`standalone_uniform_bytes`] and writes the
//! bytes into the uniform buffer. `tests/it/embedding.rs` checks every offset against naga's layout
//! of the emitted struct, so the twin cannot drift from the WGSL.

pub mod cull;
pub mod tracer;

/// Version of the library ABI: the names, signatures and meaning of everything `emit_library`
/// writes. Bump it with any change a caller could notice (`tests/it/abi.rs` enforces this).
pub const ABI_VERSION: u32 = 1;
/// Additions within [`ABI_VERSION`] (names added, none changed or removed), so that a host can
/// detect them: 1 added the run-time camera (`SdfcCamera`, `sdfc_camera`, `sdfc_ray`), textured
/// materials (`SdfcHitAt`, `sdfc_hit_at`, `sdfc_material_at`, `sdfc_surface_material`) and
/// `sdfc_shade_surface`; 4 added `sdfc_distance_gradient`, the distance with its exact gradient.
pub const ABI_MINOR: u32 = 4;

/// The fixed part of `SdfcUniforms`, byte for byte (WGSL's uniform layout: a `vec3<f32>` is
/// 16-byte aligned, so each is followed by a 4-byte scalar that fills its slot).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StandaloneUniforms {
    /// The target's size in pixels.
    pub resolution: [f32; 2],
    /// Seconds: the scene's `time`.
    pub time: f32,
    /// `tan(fov / 2)` of the vertical field of view, for the host's camera.
    pub tan_half_fov: f32,
    /// The host's camera (ignored when `use_scene_camera` is not 0).
    pub camera_position: [f32; 3],
    /// Not 0: use the scene's own camera, which may move with `time` and params.
    pub use_scene_camera: u32,
    pub camera_target: [f32; 3],
    /// The host's projection for `frag_depth` (see the book's Embedding chapter): the near plane.
    pub depth_near: f32,
    pub camera_up: [f32; 3],
    /// The far plane; 0 with `depth_near > 0` is an infinite reversed-Z projection (Bevy's).
    pub depth_far: f32,
}

/// Bytes of [`StandaloneUniforms`]: the offset of `params`.
pub const STANDALONE_HEADER_BYTES: usize = std::mem::size_of::<StandaloneUniforms>();

/// Where param `i` (in declaration order) lives: `params[i / 4]`, component `i % 4`.
pub fn param_slot(i: usize) -> (usize, usize) {
    (i / 4, i % 4)
}

/// The vec4s of the params array for `n` params (at least 1: WGSL has no empty arrays).
pub fn param_vec4s(n: usize) -> usize {
    n.div_ceil(4).max(1)
}

/// The whole uniform buffer's contents: the header, then the params packed four to a vec4 (the
/// unused components 0), little-endian as every WebGPU implementation stores them.
pub fn standalone_uniform_bytes(u: &StandaloneUniforms, params: &[f32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(STANDALONE_HEADER_BYTES + 16 * param_vec4s(params.len()));
    let words: [u32; STANDALONE_HEADER_BYTES / 4] = [
        u.resolution[0].to_bits(),
        u.resolution[1].to_bits(),
        u.time.to_bits(),
        u.tan_half_fov.to_bits(),
        u.camera_position[0].to_bits(),
        u.camera_position[1].to_bits(),
        u.camera_position[2].to_bits(),
        u.use_scene_camera,
        u.camera_target[0].to_bits(),
        u.camera_target[1].to_bits(),
        u.camera_target[2].to_bits(),
        u.depth_near.to_bits(),
        u.camera_up[0].to_bits(),
        u.camera_up[1].to_bits(),
        u.camera_up[2].to_bits(),
        u.depth_far.to_bits(),
    ];
    for w in words {
        out.extend_from_slice(&w.to_le_bytes());
    }
    for k in 0..param_vec4s(params.len()) * 4 {
        out.extend_from_slice(&params.get(k).copied().unwrap_or(0.0).to_le_bytes());
    }
    out
}
