//! The Rust twins of the uniform structs of sdfc's own GPU programs: `SdfcFrame`, the render
//! tracer's frame (`wgsl/compute.wgsl`), and `SdfcEvalFrame`, the point shader's
//! (`wgsl/points.wgsl`). `sdfc-render` fills them and appends the params
//! ([`super::param_vec4s`] vec4s); the test below checks every field against naga's layout of
//! the emitted WGSL, so a twin cannot drift from its struct.

/// The fixed part of `SdfcFrame`, field for field; the params array follows.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TracerFrame {
    /// The full frame's size in pixels.
    pub width: u32,
    pub height: u32,
    /// The tile this dispatch draws: its corner and width (its rows follow from the dispatch).
    pub tile_x: u32,
    pub tile_y: u32,
    pub time: f32,
    /// The output: an `SDFC_AOV_*` code.
    pub aov: u32,
    pub samples: u32,
    pub tile_width: u32,
    pub camera_position: [f32; 3],
    pub tan_half_fov: f32,
    pub camera_forward: [f32; 3],
    /// The distance in focus.
    pub focus: f32,
    pub camera_right: [f32; 3],
    /// The lens's radius (0: a pinhole).
    pub aperture: f32,
    pub camera_up: [f32; 3],
    /// The height of an orthographic view (0: perspective).
    pub ortho: f32,
}

/// The fixed part of `SdfcEvalFrame`; the params array follows.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct EvalFrame {
    /// Points to evaluate.
    pub count: u32,
    pub time: f32,
    pub pad: [u32; 2],
}

#[cfg(test)]
mod tests {
    use super::{EvalFrame, TracerFrame};
    use std::mem::{offset_of, size_of};

    /// naga's layout of struct `name` in `wgsl`: (member, offset).
    fn naga_layout(wgsl: &str, name: &str) -> Vec<(String, usize)> {
        let module = naga::front::wgsl::parse_str(wgsl).expect("the emitted WGSL parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let ty = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("no struct {name}")).1;
        let naga::TypeInner::Struct { members, .. } = &ty.inner else { panic!("{name} is a struct") };
        members.iter().map(|m| (m.name.clone().unwrap(), m.offset as usize)).collect()
    }

    fn scene() -> (sdfc_ir::Scene, sdfc_ir::SceneInfo) {
        let src = "param k = 1 in 0..2\nscene { sphere(k) }";
        let scene = sdfc_elaborate::elaborate(sdfc_syntax::FileId(0), src, &mut sdfc_elaborate::NoImports).scene.unwrap();
        let info = sdfc_ir::SceneInfo::of(&scene);
        (scene, info)
    }

    #[test]
    fn the_tracer_frame_is_laid_out_as_naga_lays_out_sdfc_frame() {
        let (scene, info) = scene();
        let wgsl = crate::emit_compute(&scene, &info);
        let have = vec![
            ("width", offset_of!(TracerFrame, width)),
            ("height", offset_of!(TracerFrame, height)),
            ("tile_x", offset_of!(TracerFrame, tile_x)),
            ("tile_y", offset_of!(TracerFrame, tile_y)),
            ("time", offset_of!(TracerFrame, time)),
            ("aov", offset_of!(TracerFrame, aov)),
            ("samples", offset_of!(TracerFrame, samples)),
            ("tile_width", offset_of!(TracerFrame, tile_width)),
            ("camera_position", offset_of!(TracerFrame, camera_position)),
            ("tan_half_fov", offset_of!(TracerFrame, tan_half_fov)),
            ("camera_forward", offset_of!(TracerFrame, camera_forward)),
            ("focus", offset_of!(TracerFrame, focus)),
            ("camera_right", offset_of!(TracerFrame, camera_right)),
            ("aperture", offset_of!(TracerFrame, aperture)),
            ("camera_up", offset_of!(TracerFrame, camera_up)),
            ("ortho", offset_of!(TracerFrame, ortho)),
            ("params", size_of::<TracerFrame>()),
        ];
        let have: Vec<(String, usize)> = have.into_iter().map(|(n, o)| (n.to_string(), o)).collect();
        assert_eq!(naga_layout(&wgsl, "SdfcFrame"), have);
    }

    #[test]
    fn the_eval_frame_is_laid_out_as_naga_lays_out_sdfc_eval_frame() {
        let (scene, info) = scene();
        let wgsl = crate::emit_points(&scene, &info);
        let layout = naga_layout(&wgsl, "SdfcEvalFrame");
        let at = |name: &str| layout.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no member {name}")).1;
        assert_eq!(at("count"), offset_of!(EvalFrame, count));
        assert_eq!(at("time"), offset_of!(EvalFrame, time));
        assert_eq!(at("_pad0"), offset_of!(EvalFrame, pad));
        assert_eq!(at("_pad1"), offset_of!(EvalFrame, pad) + 4);
        assert_eq!(at("params"), size_of::<EvalFrame>());
    }
}
