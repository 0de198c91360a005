//! Embedding sdfc in your own wgpu program.
//!
//! Takes the `library` output of a scene, writes its own entry point around it (its own uniforms,
//! its own camera), renders headless and saves a PNG:
//!
//! ```sh
//! sdfc compile examples/snowman.sdf --emit library -o snowman.wgsl
//! cargo run -p sdfc-cli --example embed_wgpu -- snowman.wgsl snowman.png 320 180 \
//!     --camera 2.2,2.2,5.2 --target 0,1.25,0 --fov 40
//! ```
//!
//! Everything scene-specific comes from the library's documented ABI: `sdfc_shade`,
//! `sdfc_tonemap`, `sdfc_linear_to_srgb` and the `SdfcInputs` struct.
//!
//! A scene with big unions (scattered shapes) renders much faster with their cull grids, which
//! the library reads from a storage buffer at a group and binding of our choosing; the data is
//! the `.cull` file written beside the module:
//!
//! ```sh
//! sdfc compile examples/molecules.sdf --emit library --cull-binding 1:0 -o molecules.wgsl
//! cargo run -p sdfc-cli --example embed_wgpu -- molecules.wgsl molecules.png 320 180 \
//!     --camera 8.5,6,10 --target 0,0.6,0 --fov 42 --cull molecules.cull
//! ```

use std::process::ExitCode;

/// Our own entry point: our uniforms, our camera, the library's shading.
const ENTRY: &str = r#"
struct App {
    size: vec2<f32>,
    time: f32,
    tan_half_fov: f32,
    eye: vec4<f32>,
    look_at: vec4<f32>,
}
@group(0) @binding(0) var<uniform> app: App;
@group(0) @binding(1) var<storage, read_write> image: array<u32>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (f32(gid.x) >= app.size.x || f32(gid.y) >= app.size.y) {
        return;
    }
    let fwd = normalize(app.look_at.xyz - app.eye.xyz);
    let right = normalize(cross(fwd, vec3<f32>(0.0, 1.0, 0.0)));
    let up = cross(right, fwd);
    let px = vec2<f32>(f32(gid.x) + 0.5, f32(gid.y) + 0.5);
    let x = (2.0 * px.x / app.size.x - 1.0) * (app.size.x / app.size.y) * app.tan_half_fov;
    let y = (1.0 - 2.0 * px.y / app.size.y) * app.tan_half_fov;
    let rd = normalize(x * right + y * up + fwd);
    // A scene without params: SdfcInputs is just the time.
    let colour = sdfc_linear_to_srgb(sdfc_tonemap(sdfc_shade(app.eye.xyz, rd, SdfcInputs(app.time))));
    image[gid.y * u32(app.size.x) + gid.x] = pack4x8unorm(vec4<f32>(clamp(colour, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0));
}
"#;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct App {
    size: [f32; 2],
    time: f32,
    tan_half_fov: f32,
    eye: [f32; 4],
    look_at: [f32; 4],
}

fn vec3_arg(s: &str) -> Result<[f32; 3], String> {
    let v: Vec<f32> = s.split(',').map(|c| c.trim().parse::<f32>().map_err(|e| format!("`{s}`: {e}"))).collect::<Result<_, _>>()?;
    v.try_into().map_err(|_| format!("`{s}` is not x,y,z"))
}

/// A `.cull` file (the book's Embedding chapter): where the module declares the buffer, and its
/// words. A file of one word means the scene has no culled union: the module never reads it.
struct CullData {
    group: u32,
    binding: u32,
    words: Vec<u8>,
}

fn read_cull(path: &str) -> Result<CullData, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    let u = |at: usize| bytes.get(at..at + 4).map(|b| u32::from_le_bytes(b.try_into().unwrap()));
    if bytes.get(..8) != Some(b"SDFCCULL".as_slice()) || u(8) != Some(1) {
        return Err(format!("{path}: not a version 1 .cull file"));
    }
    let (group, binding, count) = (u(24).unwrap_or(0), u(28).unwrap_or(0), u(32).unwrap_or(0) as usize);
    if bytes.len() != 40 + 4 * count {
        return Err(format!("{path}: truncated"));
    }
    Ok(CullData { group, binding, words: bytes[40..].to_vec() })
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        return Err(
            "usage: embed_wgpu LIBRARY.wgsl OUT.png WIDTH HEIGHT [--camera x,y,z] [--target x,y,z] [--fov degrees] [--cull SCENE.cull]"
                .into(),
        );
    }
    let library = std::fs::read_to_string(&args[0]).map_err(|e| format!("{}: {e}", args[0]))?;
    let (w, h): (u32, u32) = (args[2].parse().map_err(|_| "bad width")?, args[3].parse().map_err(|_| "bad height")?);
    let (mut eye, mut look_at, mut fov) = ([0.0, 2.0, 6.0], [0.0, 0.0, 0.0], 45.0f32);
    let mut cull = None;
    let mut rest = args[4..].iter();
    while let Some(flag) = rest.next() {
        let value = rest.next().ok_or(format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--camera" => eye = vec3_arg(value)?,
            "--target" => look_at = vec3_arg(value)?,
            "--fov" => fov = value.parse().map_err(|_| "bad fov")?,
            "--cull" => cull = Some(read_cull(value)?),
            other => return Err(format!("unknown flag {other}")),
        }
    }
    if cull.is_none() && library.contains("var<storage, read> sdfc_cull") {
        return Err(format!("{} reads culled unions' grids (compiled with --cull-binding): pass --cull with its .cull file", args[0]));
    }

    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).map_err(|e| format!("no adapter: {e}"))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).map_err(|e| e.to_string())?;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("scene + our entry point"),
        source: wgpu::ShaderSource::Wgsl(format!("{library}\n{ENTRY}").into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    use wgpu::util::DeviceExt;
    let app = App {
        size: [w as f32, h as f32],
        time: 0.0,
        tan_half_fov: (fov.to_radians() / 2.0).tan(),
        eye: [eye[0], eye[1], eye[2], 0.0],
        look_at: [look_at[0], look_at[1], look_at[2], 0.0],
    };
    let uniforms = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::bytes_of(&app),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let size = (w * h * 4) as u64;
    let pixels = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    // The cull grids' words, as they are, in a read-only storage buffer where the module says.
    let cull = cull.filter(|c| c.words.len() > 4);
    let cull_buffer = cull.as_ref().map(|c| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sdfc_cull"),
            contents: &c.words,
            usage: wgpu::BufferUsages::STORAGE,
        })
    });
    let mut entries = vec![
        wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
        wgpu::BindGroupEntry { binding: 1, resource: pixels.as_entire_binding() },
    ];
    let mut cull_group = None;
    if let (Some(c), Some(buffer)) = (&cull, &cull_buffer) {
        let entry = wgpu::BindGroupEntry { binding: c.binding, resource: buffer.as_entire_binding() };
        if c.group == 0 {
            entries.push(entry);
        } else {
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &pipeline.get_bind_group_layout(c.group),
                entries: &[entry],
            });
            cull_group = Some((c.group, group));
        }
    }
    let bind =
        device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &pipeline.get_bind_group_layout(0), entries: &entries });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        if let Some((index, group)) = &cull_group {
            pass.set_bind_group(*index, group, &[]);
        }
        pass.dispatch_workgroups(w.div_ceil(8), h.div_ceil(8), 1);
    }
    enc.copy_buffer_to_buffer(&pixels, 0, &readback, 0, size);
    queue.submit([enc.finish()]);
    readback.slice(..).map_async(wgpu::MapMode::Read, |r| r.expect("readback"));
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| e.to_string())?;
    let data = readback.slice(..).get_mapped_range().map_err(|e| e.to_string())?;
    let rgba: Vec<u8> = data.to_vec();
    let img = image::RgbaImage::from_raw(w, h, rgba).ok_or("image size")?;
    image::DynamicImage::ImageRgba8(img).to_rgb8().save(&args[1]).map_err(|e| e.to_string())?;
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("embed_wgpu: {e}");
            ExitCode::FAILURE
        }
    }
}
