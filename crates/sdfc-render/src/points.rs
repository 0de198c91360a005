//! Point-evaluation shaders on the GPU: a shader from `sdfc-wgsl`'s `emit_points` built into a
//! pipeline once ([`PointShader`], with the `sdfc_cull` words at binding 3 for a scene that
//! imports a mesh), and the distances at batches of points read back (`sdfc eval --gpu`, the GPU
//! side of the tests that hold the emitted WGSL to the f64 evaluators).

use crate::{Gpu, RenderError};
use sdfc_wgsl::abi::tracer::EvalFrame;

/// A point-evaluation shader built into a pipeline ([`Gpu::point_shader`]).
pub struct PointShader {
    pipeline: wgpu::ComputePipeline,
    /// The `sdfc_cull` buffer at binding 3, for a scene that imports a mesh.
    data: Option<wgpu::Buffer>,
}

impl Gpu {
    /// The distance at `points` by a point-evaluation shader from `sdfc-wgsl`, built for this
    /// call; the fourth component of each point is the shader's to read (a shader holding
    /// several scenes reads which one a point is for).
    pub fn eval_points4(&self, wgsl: &str, params: &[f32], time: f32, points: &[[f32; 4]]) -> Result<Vec<f32>, RenderError> {
        if points.is_empty() {
            return Ok(vec![]);
        }
        let shader = self.point_shader(wgsl, None)?;
        self.eval_with(&shader, params, time, points)
    }

    /// Builds a point-evaluation shader into a pipeline, once for any number of
    /// [`Gpu::eval_with`] calls.
    pub fn point_shader(&self, wgsl: &str, data: Option<&[u32]>) -> Result<PointShader, RenderError> {
        self.check_fault()?;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("sdfc points"),
            source: wgpu::ShaderSource::Wgsl(wgsl.into()),
        });
        let pipeline = self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("sdfc points"),
            layout: None,
            module: &module,
            entry_point: Some("sdfc_eval_main"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Pipeline(format!("the point shader did not build into a pipeline: {err}")));
        }
        use wgpu::util::DeviceExt;
        let data = data.map(|words| {
            self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sdfc points data"),
                contents: bytemuck::cast_slice(words),
                usage: wgpu::BufferUsages::STORAGE,
            })
        });
        Ok(PointShader { pipeline, data })
    }

    /// The distance at `points` (with their fourth components) by a built point shader.
    pub fn eval_with(&self, shader: &PointShader, params: &[f32], time: f32, points: &[[f32; 4]]) -> Result<Vec<f32>, RenderError> {
        if points.is_empty() {
            return Ok(vec![]);
        }
        self.check_fault()?;
        let pipeline = &shader.pipeline;
        use wgpu::util::DeviceExt;
        let vec4s = params.len().div_ceil(4).max(1);
        let mut p = params.to_vec();
        p.resize(vec4s * 4, 0.0);
        let mut header = bytemuck::bytes_of(&EvalFrame { count: points.len() as u32, time, pad: [0; 2] }).to_vec();
        header.extend_from_slice(bytemuck::cast_slice(&p));
        let uniforms = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sdfc eval frame"),
            contents: &header,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let input = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sdfc points"),
            contents: bytemuck::cast_slice(points),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let size = (points.len() * 4) as u64;
        let output = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sdfc distances"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sdfc distances readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut entries = vec![
            wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: input.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: output.as_entire_binding() },
        ];
        if let Some(data) = &shader.data {
            entries.push(wgpu::BindGroupEntry { binding: 3, resource: data.as_entire_binding() });
        }
        let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sdfc points"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sdfc points") });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("sdfc points"), timestamp_writes: None });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups((points.len() as u32).div_ceil(64), 1, 1);
        }
        enc.copy_buffer_to_buffer(&output, 0, &staging, 0, size);
        self.queue.submit([enc.finish()]);
        let words = self.read_back(&staging, size)?;
        Ok(bytemuck::cast_slice(&words).to_vec())
    }
}
