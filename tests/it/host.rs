//! The host side of the embedding contract (the book's Embedding chapter): the standalone
//! flavour's uniform layout against its `#[repr(C)]` Rust twin and naga's layout, the JSON
//! manifest against the scene it describes, `frag_depth` against the host's own projection
//! matrix on a real adapter (lavapipe in CI), and the naga-oil flavour composed by naga_oil
//! itself, as Bevy does.

use crate::support::*;
use sdfc_wgsl::abi::{self, StandaloneUniforms};
use std::mem::offset_of;

/// naga's layout of `SdfcUniforms` in a standalone module: (member, offset), and the size.
fn naga_layout(wgsl: &str) -> (Vec<(String, u32)>, u32) {
    let module = naga::front::wgsl::parse_str(wgsl).expect("the standalone flavour parses");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let ty = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("SdfcUniforms")).expect("SdfcUniforms").1;
    let naga::TypeInner::Struct { members, span } = &ty.inner else { panic!("SdfcUniforms is a struct") };
    (members.iter().map(|m| (m.name.clone().unwrap(), m.offset)).collect(), *span)
}

fn scene_with_params(n: usize) -> String {
    let params: String = (0..n).map(|i| format!("param k{i} = {}.5 in 0..10\n", i)).collect();
    let sum: String = (0..n).map(|i| format!(" + 0.01 * k{i}")).collect();
    format!("{params}scene {{ sphere(1{sum}) }}\n")
}

/// Every field of the twin sits where naga puts the WGSL field, the params follow it, and the
/// manifest reports the same layout; the bytes a host writes put each param where the shader
/// reads it.
#[test]
fn the_uniform_layout_matches_its_rust_twin_and_the_manifest() {
    let dir = scratch("host-layout");
    for n in [0usize, 2, 5, 9] {
        let src = dir.join(format!("p{n}.sdf"));
        std::fs::write(&src, scene_with_params(n)).unwrap();
        let run = sdfc(&["compile", src.to_str().unwrap(), "--emit", "standalone"]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let (members, size) = naga_layout(&run.stdout);
        let twin = [
            ("resolution", offset_of!(StandaloneUniforms, resolution)),
            ("time", offset_of!(StandaloneUniforms, time)),
            ("tan_half_fov", offset_of!(StandaloneUniforms, tan_half_fov)),
            ("camera_position", offset_of!(StandaloneUniforms, camera_position)),
            ("use_scene_camera", offset_of!(StandaloneUniforms, use_scene_camera)),
            ("camera_target", offset_of!(StandaloneUniforms, camera_target)),
            ("depth_near", offset_of!(StandaloneUniforms, depth_near)),
            ("camera_up", offset_of!(StandaloneUniforms, camera_up)),
            ("depth_far", offset_of!(StandaloneUniforms, depth_far)),
            ("params", abi::STANDALONE_HEADER_BYTES),
        ];
        let have: Vec<(String, u32)> = twin.iter().map(|(n, o)| (n.to_string(), *o as u32)).collect();
        assert_eq!(members, have, "{n} params: naga's layout against the Rust twin");
        assert_eq!(size as usize, abi::STANDALONE_HEADER_BYTES + 16 * abi::param_vec4s(n), "{n} params: the struct's size");

        // Param i is read at `params[i / 4]` component `i % 4`; the host's bytes put it there.
        let params: Vec<f32> = (0..n).map(|i| 100.0 + i as f32).collect();
        let bytes = abi::standalone_uniform_bytes(&StandaloneUniforms { time: 2.5, ..Default::default() }, &params);
        assert_eq!(bytes.len(), size as usize);
        assert_eq!(&bytes[8..12], &2.5f32.to_le_bytes());
        for i in 0..n {
            assert!(
                run.stdout.contains(&format!("u.params[{}].{}", i / 4, ["x", "y", "z", "w"][i % 4])),
                "param {i} is read where it is packed"
            );
            let at = abi::STANDALONE_HEADER_BYTES + 16 * (i / 4) + 4 * (i % 4);
            assert_eq!(&bytes[at..at + 4], &params[i].to_le_bytes(), "param {i}");
        }

        let m = sdfc(&["compile", src.to_str().unwrap(), "--emit", "manifest"]);
        assert_eq!(m.code, 0, "{}", m.stderr);
        let m: serde_json::Value = serde_json::from_str(&m.stdout).unwrap();
        let fields: Vec<(String, u32)> = m["uniforms"]["standalone"]["fields"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| (f["name"].as_str().unwrap().to_string(), f["offset"].as_u64().unwrap() as u32))
            .collect();
        assert_eq!(fields, members, "{n} params: the manifest's layout");
        assert_eq!(m["uniforms"]["standalone"]["size"], size);
        for i in 0..n {
            assert_eq!(m["params"][i]["uniform"]["index"], i / 4);
            assert_eq!(m["params"][i]["uniform"]["component"], ["x", "y", "z", "w"][i % 4]);
        }
    }
}

const MANIFEST_SCENE: &str = r#"
param height = 1.5 in 0.5..3
material gold { color: [1, 0.8, 0.3], roughness: 0.2, metallic: 1 }
material checker { color: mix([0.1, 0.1, 0.1], [0.9, 0.9, 0.9], step(0, sin(4 * p.x) * sin(4 * p.z))) }
camera { position: [4 * cos(time), 2, 4 * sin(time)], target: [0, 0.5, 0], fov: 50 }
light { direction: [-1, 2, 1], intensity: 2, shadow: 8 }
light { position: [0, height + 1, 0], color: [1, 0.5, 0.25], intensity: 3 }
render { max_steps: 200, background: [0.1, 0.2, 0.3] }
scene {
    cylinder(0.5, height).material(gold)
    box([4, 0.2, 4]).translate([0, -1, 0]).material(checker)
}
"#;

/// The manifest says what the scene declares: the ABI, params with their ranges, materials by id
/// and name, lights, the camera, the bounds.
#[test]
fn the_manifest_describes_the_scene() {
    let dir = scratch("host-manifest");
    let src = dir.join("scene.sdf");
    std::fs::write(&src, MANIFEST_SCENE).unwrap();
    let run = sdfc(&["compile", src.to_str().unwrap(), "--emit", "manifest", "--prefix", "lamp"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let m: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let lib = sdfc(&["compile", src.to_str().unwrap(), "--emit", "library", "--prefix", "lamp"]);
    let abi_const = |name: &str| -> u64 {
        let line =
            lib.stdout.lines().find(|l| l.starts_with(&format!("const {name}: u32 = "))).unwrap_or_else(|| panic!("{name} in the library"));
        line.rsplit(' ').next().unwrap().trim_end_matches(';').trim_end_matches('u').parse().unwrap()
    };
    assert_eq!(m["format"], "sdfc-manifest/1");
    assert_eq!(m["abi"]["version"], abi_const("LAMP_ABI_VERSION"));
    assert_eq!(m["abi"]["minor"], abi_const("LAMP_ABI_MINOR"));
    assert_eq!(m["inputs"]["struct"], "LampInputs");
    assert_eq!(m["inputs"]["fields"][1]["name"], "param_height");
    assert!(
        lib.stdout.contains("struct LampInputs {\n    time: f32,\n    param_height: f32,\n}"),
        "the inputs struct has the manifest's fields"
    );
    assert_eq!(m["params"][0]["name"], "height");
    assert_eq!(m["params"][0]["default"], 1.5);
    assert_eq!((m["params"][0]["min"].as_f64(), m["params"][0]["max"].as_f64()), (Some(0.5), Some(3.0)));
    let mats = m["materials"].as_array().unwrap();
    assert_eq!(mats.len(), 3, "the default material and two declared");
    assert_eq!((mats[0]["id"].as_u64(), mats[0]["name"].is_null()), (Some(0), true));
    assert_eq!(
        (mats[1]["name"].as_str(), mats[1]["metallic"].as_f64(), mats[1]["textured"].as_bool()),
        (Some("gold"), Some(1.0), Some(false))
    );
    assert_eq!(
        (mats[2]["name"].as_str(), mats[2]["textured"].as_bool(), mats[2]["varies"].as_bool()),
        (Some("checker"), Some(true), Some(true))
    );
    let lights = m["lights"].as_array().unwrap();
    assert_eq!(
        (lights[0]["kind"].as_str(), lights[0]["intensity"].as_f64(), lights[0]["shadow"].as_f64()),
        (Some("directional"), Some(2.0), Some(8.0))
    );
    let d: Vec<f64> = lights[0]["direction"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let l = 6f64.sqrt();
    assert!((d[0] + 1.0 / l).abs() < 1e-9 && (d[1] - 2.0 / l).abs() < 1e-9, "a unit direction: {d:?}");
    assert_eq!((lights[1]["kind"].as_str(), lights[1]["varies"].as_bool()), (Some("point"), Some(true)));
    assert_eq!(lights[1]["position"][1], 2.5, "at the params' defaults");
    assert_eq!(m["camera"]["varies"], true);
    assert_eq!(m["camera"]["position"][0], 4.0, "at time 0");
    assert_eq!(m["camera"]["fov_degrees"], 50.0);
    assert_eq!(m["render"]["max_steps"], 200);
    // The cylinder's bounds hold every height the param may take (up to 3).
    assert_eq!((m["bounds"]["min"][1].as_f64(), m["bounds"]["max"][1].as_f64()), (Some(-1.5), Some(1.5)), "{}", m["bounds"]);
    assert_eq!(m["uniforms"]["standalone"]["struct"], "LampUniforms");
    assert_eq!(sdfc(&["compile", src.to_str().unwrap(), "--emit", "manifest", "--target", "spirv"]).code, 2);
}

/// The standalone fragment shader's `frag_depth` is the depth the host's own projection matrix
/// gives the hit point, for wgpu's standard projection and for Bevy's infinite reversed-Z, so
/// that the scene composites with rasterised geometry; misses are at the far plane.
#[test]
fn frag_depth_is_the_hosts_projected_depth() {
    let dir = scratch("host-depth");
    let src = dir.join("ball.sdf");
    std::fs::write(&src, "scene { sphere(1) }\n").unwrap();
    let run = sdfc(&["compile", src.to_str().unwrap(), "--emit", "standalone"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let (w, h) = (64u32, 48u32);
    let eye = [0.3f32, 0.4, 4.0];
    let tan_half = (40f32.to_radians() / 2.0).tan();
    for (near, far) in [(0.1f32, 100.0f32), (0.5, 0.0)] {
        let u = StandaloneUniforms {
            resolution: [w as f32, h as f32],
            tan_half_fov: tan_half,
            camera_position: eye,
            camera_target: [0.0, 0.0, 0.0],
            camera_up: [0.0, 1.0, 0.0],
            depth_near: near,
            depth_far: far,
            ..Default::default()
        };
        let depth = render_depth(&run.stdout, &abi::standalone_uniform_bytes(&u, &[]), w, h);
        // The host's side, independently: the contract's camera ray, the exact sphere hit, and
        // the projection matrix (glam's perspective_rh / perspective_infinite_reverse_rh) applied
        // to the hit point in view space.
        let e = eye.map(|c| c as f64);
        let len = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let norm = |v: [f64; 3]| {
            let l = len(v);
            v.map(|c| c / l)
        };
        let cross = |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let fwd = norm(e.map(|c| -c));
        let right = norm(cross(fwd, [0.0, 1.0, 0.0]));
        let up = cross(right, fwd);
        let (mut hits, mut checked) = (0, 0);
        for j in 0..h {
            for i in 0..w {
                let x = (2.0 * (i as f64 + 0.5) / w as f64 - 1.0) * (w as f64 / h as f64) * tan_half as f64;
                let y = (1.0 - 2.0 * (j as f64 + 0.5) / h as f64) * tan_half as f64;
                let d = norm([0, 1, 2].map(|k| x * right[k] + y * up[k] + fwd[k]));
                let b = dot(e, d);
                let disc = b * b - (dot(e, e) - 1.0);
                let got = depth[(j * w + i) as usize] as f64;
                // Grazing rays stop a little off the surface along the ray: compared where the
                // ray meets the sphere at an angle.
                if disc < 0.05 {
                    if disc < -1e-2 {
                        let miss = if far == 0.0 { 0.0 } else { 1.0 };
                        assert_eq!(got, miss, "pixel ({i}, {j}) misses: depth at the far plane");
                        checked += 1;
                    }
                    continue;
                }
                let t = -b - disc.sqrt();
                let z = -(t * dot(d, fwd)); // view space looks down -Z
                let (n, f) = (near as f64, far as f64);
                let (clip_z, clip_w) = if f == 0.0 { (n, -z) } else { (f / (n - f) * z + n * f / (n - f), -z) };
                let want = clip_z / clip_w;
                assert!((got - want).abs() < 2e-4, "pixel ({i}, {j}), near {n} far {f}: depth {got}, the projection gives {want}");
                hits += 1;
                checked += 1;
            }
        }
        assert!(hits > 300 && checked > 2000, "{hits} hits of {checked} pixels checked");
    }
}

/// Draws the standalone flavour into a Depth32Float attachment and reads the depths back.
fn render_depth(wgsl: &str, uniforms: &[u8], w: u32, h: u32) -> Vec<f32> {
    use wgpu::util::DeviceExt;
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).expect("an adapter (lavapipe in CI)");
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: None, source: wgpu::ShaderSource::Wgsl(wgsl.into()) });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("sdfc_vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("sdfc_fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: wgpu::TextureFormat::Rgba8UnormSrgb,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });
    let size = wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 };
    let texture = |format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color = texture(wgpu::TextureFormat::Rgba8UnormSrgb, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let depth = texture(wgpu::TextureFormat::Depth32Float, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
    let ubuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: uniforms,
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: ubuf.as_entire_binding() }],
    });
    let row = (w * 4).div_ceil(256) * 256;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (row * h) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let (cv, dv) = (color.create_view(&Default::default()), depth.create_view(&Default::default()));
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: None,
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &cv,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &dv,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.5), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.draw(0..3, 0..1);
    }
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo { texture: &depth, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::DepthOnly },
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None },
        },
        size,
    );
    queue.submit([enc.finish()]);
    readback.slice(..).map_async(wgpu::MapMode::Read, |r| r.expect("readback"));
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let data = readback.slice(..).get_mapped_range().unwrap().to_vec();
    let mut out = Vec::with_capacity((w * h) as usize);
    for j in 0..h {
        for i in 0..w {
            let at = (j * row + i * 4) as usize;
            out.push(f32::from_le_bytes(data[at..at + 4].try_into().unwrap()));
        }
    }
    out
}

/// The Bevy recipe: a fragment shader that imports the naga-oil flavour's module by its import
/// path composes with naga_oil (the version Bevy pins) into a module naga validates.
#[test]
fn the_naga_oil_module_composes_as_bevy_imports_it() {
    use naga_oil::compose::{ComposableModuleDescriptor, Composer, NagaModuleDescriptor};
    let run = sdfc(&["compile", root().join("examples/params.sdf").to_str().unwrap(), "--emit", "naga-oil"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let mut composer = Composer::default();
    composer
        .add_composable_module(ComposableModuleDescriptor { source: &run.stdout, file_path: "sdfc_scene.wgsl", ..Default::default() })
        .unwrap_or_else(|e| panic!("naga_oil takes the module: {e:?}"));
    let material = r#"
#import sdfc::scene::{sdfc_shade, sdfc_tonemap, sdfc_camera, sdfc_ray, SdfcInputs, SdfcCamera}

struct Globals { time: f32, bulge: f32, twist: f32, _pad: f32, resolution: vec2<f32> }
@group(0) @binding(0) var<uniform> globals: Globals;

@fragment
fn fragment(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let inp = SdfcInputs(globals.time, globals.bulge, globals.twist);
    let cam: SdfcCamera = sdfc_camera(inp);
    let rd = sdfc_ray(cam, frag.xy, globals.resolution);
    return vec4<f32>(sdfc_tonemap(sdfc_shade(cam.position, rd, inp)), 1.0);
}
"#;
    let module = composer
        .make_naga_module(NagaModuleDescriptor { source: material, file_path: "material.wgsl", ..Default::default() })
        .unwrap_or_else(|e| panic!("naga_oil composes the material: {e:?}"));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all()).validate(&module);
    assert!(info.is_ok(), "the composed module validates: {info:?}");
    assert!(module.entry_points.iter().any(|e| e.name == "fragment"));
}
