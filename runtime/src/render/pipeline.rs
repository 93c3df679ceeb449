//! The render pipelines of one device, compiled on first use and shared by every
//! renderer on that device (compiling is the slow part of a first render on lavapipe).

use std::collections::HashMap;
use std::sync::{Mutex, MutexGuard};

use bytemuck::{Pod, Zeroable};

use super::shader;
use super::{Outputs, COLOR_FORMAT, DEPTH_OUT_FORMAT, ID_FORMAT, Z_FORMAT};

/// One vertex as the pipeline reads it: 28 bytes (position f32×3, normal snorm8×4, uv f32×2, mesh index u32).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct Vertex {
    pub position: [f32; 3],
    pub normal: [i8; 4],
    pub uv: [f32; 2],
    pub mesh: u32,
}

/// Vertex buffer layout matching [`Vertex`].
pub(crate) const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 4] = [
    wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 0 },
    wgpu::VertexAttribute { format: wgpu::VertexFormat::Snorm8x4, offset: 12, shader_location: 1 },
    wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x2, offset: 16, shader_location: 2 },
    wgpu::VertexAttribute { format: wgpu::VertexFormat::Uint32, offset: 24, shader_location: 3 },
];

/// Pipelines keyed by what they render, and the layouts they share.
pub(crate) struct Pipelines {
    /// Bindings of the scene shader: views, mesh table, base-color texture, sampler.
    pub layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    /// Format of the linear-depth target ([`super::gpu::Gpu::depth_format`]).
    depth_format: wgpu::TextureFormat,
    scene: Mutex<HashMap<(Outputs, bool, bool), wgpu::RenderPipeline>>,
}

/// The map behind `m`; a panic elsewhere cannot leave a half-inserted pipeline, so a
/// poisoned lock is still sound to use.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Pipelines {
    /// The layouts on `device`; pipelines come later, on first use, writing linear depth
    /// to a `depth_format` target (`R32Uint`: as the f32's bits).
    pub fn new(device: &wgpu::Device, depth_format: wgpu::TextureFormat) -> Self {
        let storage = |binding, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: true }, has_dynamic_offset: false, min_binding_size: None },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gait render"),
            entries: &[
                storage(0, wgpu::ShaderStages::VERTEX),
                storage(1, wgpu::ShaderStages::VERTEX),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture { sample_type: wgpu::TextureSampleType::Float { filterable: true }, view_dimension: wgpu::TextureViewDimension::D2Array, multisampled: false },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry { binding: 3, visibility: wgpu::ShaderStages::FRAGMENT, ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering), count: None },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("gait render"), bind_group_layouts: &[Some(&layout)], immediate_size: 0 });
        Self { layout, pipeline_layout, depth_format, scene: Mutex::new(HashMap::new()) }
    }

    /// The scene pipeline for `outputs`, faces culled unless `double_sided`, sampling the
    /// base-color texture only when `textured`.
    pub fn scene(&self, device: &wgpu::Device, outputs: Outputs, double_sided: bool, textured: bool) -> wgpu::RenderPipeline {
        lock(&self.scene)
            .entry((outputs, double_sided, textured))
            .or_insert_with(|| {
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("gait render"), source: wgpu::ShaderSource::Wgsl(shader::source(outputs, textured, self.depth_format != DEPTH_OUT_FORMAT).into()) });
                let mut targets = Vec::new();
                for (on, format) in [(outputs.color, COLOR_FORMAT), (outputs.depth, self.depth_format), (outputs.ids, ID_FORMAT)] {
                    if on {
                        targets.push(Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL }));
                    }
                }
                let buffers = [Some(wgpu::VertexBufferLayout { array_stride: std::mem::size_of::<Vertex>() as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes: &VERTEX_ATTRIBUTES })];
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("gait render"),
                    layout: Some(&self.pipeline_layout),
                    vertex: wgpu::VertexState { module: &module, entry_point: Some("vs_main"), compilation_options: Default::default(), buffers: &buffers },
                    primitive: wgpu::PrimitiveState {
                        topology: wgpu::PrimitiveTopology::TriangleList,
                        front_face: wgpu::FrontFace::Ccw,
                        cull_mode: if double_sided { None } else { Some(wgpu::Face::Back) },
                        ..Default::default()
                    },
                    depth_stencil: Some(wgpu::DepthStencilState {
                        format: Z_FORMAT,
                        depth_write_enabled: Some(true),
                        depth_compare: Some(wgpu::CompareFunction::Less),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }),
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState { module: &module, entry_point: Some("fs_main"), compilation_options: Default::default(), targets: &targets }),
                    multiview_mask: None,
                    cache: None,
                })
            })
            .clone()
    }
}
