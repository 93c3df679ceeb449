//! One device's share of a renderer: the scene uploaded to that device, its render
//! targets, and the encoding, submission and readback of a part of a batch.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::cull::{self, Frustum};
use super::gpu::Gpu;
use super::gpu_scene::{self, GpuScene, PreparedScene};
use super::pipeline::Vertex;
use super::lod::LodChoice;
use super::{Outputs, RenderError, RenderSettings, RenderTimings, COLOR_FORMAT, ID_FORMAT, NEAR_PLANE, Z_FORMAT};
use crate::camera::Pose5;

/// The output slices of the views one shard renders, view-major (empty when that output
/// is not rendered).
pub(crate) struct ViewSlices<'a> {
    pub rgb: &'a mut [u8],
    pub depth: &'a mut [f32],
    pub ids: &'a mut [u32],
}

/// Per-view data as the shader's `View`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ViewUniform {
    view_proj: [[f32; 4]; 4],
    view_z: [f32; 4],
}

/// One output's texture array, its per-layer views and its readback buffer.
type Target = (wgpu::Texture, Vec<wgpu::TextureView>, wgpu::Buffer);

/// Receives one unpacked row: (view in the chunk, row, the row's texels as bytes).
type RowSink<'a> = Box<dyn FnMut(usize, usize, &[u8]) + 'a>;

/// Render targets and readback buffers of one (width, height, outputs) combination: one
/// texture layer per view, so each view is rasterized at the same pixel offset whatever
/// batch it is in (a CPU rasterizer rounds differently at other offsets).
struct Targets {
    key: (u32, u32, Outputs),
    /// Views (texture layers and readback slots) allocated.
    views: u32,
    color: Option<Target>,
    depth: Option<Target>,
    ids: Option<Target>,
    z_view: wgpu::TextureView,
    padded_row: u32,
}

/// What a shard keeps between calls: render targets, the per-view buffer and its bind
/// group, the index buffer, and the allocations of the uniforms and indices.
#[derive(Default)]
struct State {
    /// Most recently used first, at most `KEPT_TARGETS`: an environment step alternates
    /// observation and aesthetic renders, which should not reallocate each other's.
    targets: Vec<Targets>,
    view_buffer: Option<(wgpu::Buffer, wgpu::BindGroup, usize)>,
    uniforms: Vec<ViewUniform>,
    /// The indices of the last call's views, and the buffer they go to (its capacity in
    /// indices).
    indices: Vec<u32>,
    index_buffer: Option<(wgpu::Buffer, usize)>,
    /// The moving subjects posed for each view of the last call, and their vertex buffer
    /// (its capacity in vertices).
    subject_vertices: Vec<Vertex>,
    subject_buffer: Option<(wgpu::Buffer, usize)>,
}

/// Render target sets a shard keeps (distinct sizes and output sets).
const KEPT_TARGETS: usize = 3;

fn align_to(v: u32, a: u32) -> u32 {
    v.div_ceil(a) * a
}

/// A scene on one device, ready to render parts of batches.
pub(crate) struct Shard {
    pub gpu: Arc<Gpu>,
    scene: GpuScene,
    state: Mutex<State>,
}

impl Shard {
    /// Uploads `scene` to `gpu`; a wgpu error on the way (e.g. out of memory) is an
    /// error, not a panic.
    pub fn new(gpu: Arc<Gpu>, scene: &PreparedScene) -> Result<Self, RenderError> {
        let scene = gpu.checked(|| Ok(GpuScene::upload(&gpu, scene)))?;
        Ok(Self { gpu, scene, state: Mutex::new(State::default()) })
    }

    /// True while another call renders on this shard.
    pub fn is_busy(&self) -> bool {
        self.state.try_lock().is_err()
    }

    /// Waits until the device has finished everything submitted (the upload included).
    pub fn wait_idle(&self) {
        self.gpu.queue.submit([]);
        let _ = self.gpu.device.poll(wgpu::PollType::wait_indefinitely());
    }

    /// Renders `poses` (validated by the caller) into `out`, the moving subjects of view `i`
    /// at `times[i]` seconds (at 0 when `times` is empty), in chunks of at most as many
    /// views as a texture holds layers; adds the time split to `timings`.
    pub fn render(&self, poses: &[Pose5], times: &[f32], settings: &RenderSettings, out: &mut ViewSlices<'_>, timings: &mut RenderTimings) -> Result<(), RenderError> {
        let mut state = self.state.lock().map_err(|_| RenderError::Readback("renderer state was poisoned by an earlier panic".into()))?;
        let chunk = (self.gpu.limits.max_texture_array_layers.max(1) as usize).min(poses.len().max(1));
        for (c, group) in poses.chunks(chunk).enumerate() {
            // Validation errors (a format or limit this adapter lacks) come back as
            // errors of this call, where wgpu's default would panic.
            let group_times = times.get(c * chunk..c * chunk + group.len()).unwrap_or(&[]);
            self.gpu.checked(|| self.render_chunk(&mut state, group, group_times, c * chunk, settings, out, timings))?;
        }
        Ok(())
    }

    /// Targets for `views` views of `w × h` pixels, reused while large enough.
    fn targets<'c>(&self, cache: &'c mut State, w: u32, h: u32, views: u32, outputs: Outputs) -> &'c Targets {
        let key = (w, h, outputs);
        let found = cache.targets.iter().position(|t| t.key == key && t.views >= views);
        if let Some(i) = found {
            let hit = cache.targets.remove(i);
            cache.targets.insert(0, hit);
        } else {
            cache.targets.retain(|t| t.key != key);
            cache.targets.truncate(KEPT_TARGETS - 1);
            let device = &self.gpu.device;
            let padded_row = align_to(w * 4, wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
            let make = |on: bool, format, label| {
                on.then(|| {
                    let tex = device.create_texture(&wgpu::TextureDescriptor {
                        label: Some(label),
                        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: views },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format,
                        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                        view_formats: &[],
                    });
                    let layer_views = (0..views)
                        .map(|l| tex.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2), base_array_layer: l, array_layer_count: Some(1), ..Default::default() }))
                        .collect();
                    let buf = device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some(label),
                        size: padded_row as u64 * h as u64 * views as u64,
                        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                        mapped_at_creation: false,
                    });
                    (tex, layer_views, buf)
                })
            };
            let z = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("gait z"),
                size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: Z_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            cache.targets.insert(0, Targets {
                key,
                views,
                color: make(outputs.color, COLOR_FORMAT, "gait color"),
                depth: make(outputs.depth, self.gpu.depth_format, "gait depth"),
                ids: make(outputs.ids, ID_FORMAT, "gait ids"),
                z_view: z.create_view(&Default::default()),
                padded_row,
            });
        }
        &cache.targets[0]
    }

    /// The index buffer, holding at least `count` indices (never empty: wgpu refuses
    /// zero-sized bindings).
    fn index_buffer(&self, cache: &mut State, count: usize) -> wgpu::Buffer {
        if cache.index_buffer.as_ref().is_none_or(|(_, cap)| *cap < count) {
            let cap = count.max(1).next_power_of_two();
            let buffer = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("gait indices"),
                size: (cap * std::mem::size_of::<u32>()) as u64,
                usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            cache.index_buffer = Some((buffer, cap));
        }
        cache.index_buffer.as_ref().map(|(b, _)| b.clone()).expect("index buffer was just created")
    }

    fn bind_group(&self, cache: &mut State, views: usize) -> wgpu::BindGroup {
        if cache.view_buffer.as_ref().is_none_or(|(_, _, cap)| *cap < views) {
            let cap = views.next_power_of_two();
            let buffer = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("gait views"),
                size: (cap * std::mem::size_of::<ViewUniform>()) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let group = self.gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("gait render"),
                layout: &self.gpu.pipelines.layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: self.scene.mesh_table.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&self.scene.texture_view) },
                    wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::Sampler(&self.scene.sampler) },
                ],
            });
            cache.view_buffer = Some((buffer, group, cap));
        }
        cache.view_buffer.as_ref().map(|(_, g, _)| g.clone()).expect("view buffer was just created")
    }

    /// The far plane for a camera at `eye`: just beyond the farthest scene-box corner.
    fn far_plane(&self, eye: Vec3) -> f32 {
        let b = self.scene.geometry.bounds;
        if b.is_empty() {
            return 100.0;
        }
        let mut far: f32 = 0.0;
        for i in 0..8 {
            let c = Vec3::new(if i & 1 == 0 { b.min.x } else { b.max.x }, if i & 2 == 0 { b.min.y } else { b.max.y }, if i & 4 == 0 { b.min.z } else { b.max.z });
            far = far.max((c - eye).length());
        }
        (far * 1.01 + 1.0).max(self.near_plane() * 2.0)
    }

    /// The near plane of this scene ([`super::near_plane_for`] its bounds' diagonal).
    fn near_plane(&self) -> f32 {
        let b = self.scene.geometry.bounds;
        if b.is_empty() { NEAR_PLANE } else { super::near_plane_for(b.size().length()) }
    }

    /// The subjects' vertex buffer, holding at least `count` vertices.
    fn subject_buffer(&self, cache: &mut State, count: usize) -> wgpu::Buffer {
        if cache.subject_buffer.as_ref().is_none_or(|(_, cap)| *cap < count) {
            let cap = count.max(1).next_power_of_two();
            let buffer = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("gait subjects"),
                size: (cap * std::mem::size_of::<Vertex>()) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            cache.subject_buffer = Some((buffer, cap));
        }
        cache.subject_buffer.as_ref().map(|(b, _)| b.clone()).expect("subject buffer was just created")
    }

    #[allow(clippy::too_many_arguments)]
    fn render_chunk(&self, cache: &mut State, poses: &[Pose5], times: &[f32], first: usize, settings: &RenderSettings, out: &mut ViewSlices<'_>, timings: &mut RenderTimings) -> Result<(), RenderError> {
        let t0 = Instant::now();
        let (w, h, outputs) = (settings.width, settings.height, settings.outputs);
        let aspect = w as f32 / h as f32;
        // Per-view uniforms and index lists (per draw list, what `cull` keeps).
        let mut uniforms = std::mem::take(&mut cache.uniforms);
        uniforms.clear();
        let mut indices = std::mem::take(&mut cache.indices);
        indices.clear();
        let geometry = &*self.scene.geometry;
        let mut ranges: Vec<[(u32, u32); 4]> = Vec::with_capacity(poses.len());
        let mut seen = Vec::new();
        let lod = LodChoice::new(h, settings.camera.vertical_fov, aspect, settings.lod_error_px);
        for pose in poses {
            let view = pose.view_matrix();
            let view_proj = settings.camera.projection(aspect, self.near_plane(), self.far_plane(pose.position)) * view;
            uniforms.push(ViewUniform { view_proj: view_proj.to_cols_array_2d(), view_z: view.row(2).to_array() });
            let frustum = Frustum::new(view_proj, w, h);
            let mut view_ranges = [(0u32, 0u32); 4];
            for (list, (&(double_sided, _), range)) in gpu_scene::DRAW_LISTS.iter().zip(&mut view_ranges).enumerate() {
                let start = indices.len();
                cull::append_visible(geometry, list, double_sided, &frustum, pose.position, lod.as_ref(), &mut seen, &mut indices);
                *range = (start as u32, (indices.len() - start) as u32);
            }
            ranges.push(view_ranges);
        }
        // Moving subjects: one posed block per view, drawn with the view's base vertex;
        // their indices once per call, after the static lists.
        let subjects = &geometry.subjects;
        let block = subjects.block_len();
        let mut subject_ranges = [(0u32, 0u32); 4];
        let mut subject_buffer = None;
        if block > 0 {
            for (range, list) in subject_ranges.iter_mut().zip(&subjects.indices) {
                *range = (indices.len() as u32, list.len() as u32);
                indices.extend_from_slice(list);
            }
            let mut posed = std::mem::take(&mut cache.subject_vertices);
            posed.clear();
            for v in 0..poses.len() {
                subjects.pose_into(times.get(v).copied().unwrap_or(0.0), &mut posed);
            }
            timings.triangles += poses.len() * subjects.indices.iter().map(Vec::len).sum::<usize>() / 3;
            let buffer = self.subject_buffer(cache, posed.len());
            self.gpu.queue.write_buffer(&buffer, 0, bytemuck::cast_slice(&posed));
            cache.subject_vertices = posed;
            subject_buffer = Some(buffer);
        }
        timings.triangles += indices.len() / 3 - subject_ranges.iter().map(|r| r.1 as usize).sum::<usize>() / 3;
        let index_buffer = self.index_buffer(cache, indices.len());
        if !indices.is_empty() {
            self.gpu.queue.write_buffer(&index_buffer, 0, bytemuck::cast_slice(&indices));
        }
        cache.indices = indices;
        let group = self.bind_group(cache, poses.len());
        if let Some((buffer, _, _)) = &cache.view_buffer {
            self.gpu.queue.write_buffer(buffer, 0, bytemuck::cast_slice(&uniforms));
        }
        cache.uniforms = uniforms;
        let pipelines = gpu_scene::DRAW_LISTS.map(|(double_sided, textured)| self.gpu.pipelines.scene(&self.gpu.device, outputs, double_sided, textured));
        let targets = self.targets(cache, w, h, poses.len() as u32, outputs);

        let device = &self.gpu.device;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("gait render") });
        // Background: black, infinite depth, id 0. An R32Uint depth target holds the
        // f32's bits, so it is cleared to the bits of infinity.
        let infinity = if self.gpu.depth_as_bits() { f64::from(f32::INFINITY.to_bits()) } else { f64::INFINITY };
        let clear_values = [wgpu::Color::BLACK, wgpu::Color { r: infinity, g: 0.0, b: 0.0, a: 0.0 }, wgpu::Color::TRANSPARENT];
        let outputs_on = [&targets.color, &targets.depth, &targets.ids];
        for (v, view_ranges) in ranges.iter().enumerate() {
            let color_attachments: Vec<_> = outputs_on
                .iter()
                .zip(clear_values)
                .filter_map(|(t, clear)| {
                    let view = t.as_ref()?.1.get(v)?;
                    Some(Some(wgpu::RenderPassColorAttachment { view, depth_slice: None, resolve_target: None, ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store } }))
                })
                .collect();
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("gait view"),
                color_attachments: &color_attachments,
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &targets.z_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_vertex_buffer(0, self.scene.vertices.slice(..));
            pass.set_index_buffer(index_buffer.slice(..), wgpu::IndexFormat::Uint32);
            pass.set_bind_group(0, &group, &[]);
            for (pipeline, &(start, count)) in pipelines.iter().zip(view_ranges) {
                if count > 0 {
                    pass.set_pipeline(pipeline);
                    pass.draw_indexed(start..start + count, 0, v as u32..v as u32 + 1);
                }
            }
            if let Some(buffer) = &subject_buffer {
                pass.set_vertex_buffer(0, buffer.slice(..));
                for (pipeline, &(start, count)) in pipelines.iter().zip(&subject_ranges) {
                    if count > 0 {
                        pass.set_pipeline(pipeline);
                        pass.draw_indexed(start..start + count, (v * block) as i32, v as u32..v as u32 + 1);
                    }
                }
            }
        }
        let buffers: Vec<&wgpu::Buffer> = outputs_on.into_iter().flatten().map(|(_, _, b)| b).collect();
        let view_bytes = targets.padded_row as u64 * h as u64;
        for (tex, _, buf) in outputs_on.into_iter().flatten() {
            for v in 0..poses.len() {
                encoder.copy_texture_to_buffer(
                    wgpu::TexelCopyTextureInfo { texture: tex, mip_level: 0, origin: wgpu::Origin3d { x: 0, y: 0, z: v as u32 }, aspect: wgpu::TextureAspect::All },
                    wgpu::TexelCopyBufferInfo { buffer: buf, layout: wgpu::TexelCopyBufferLayout { offset: v as u64 * view_bytes, bytes_per_row: Some(targets.padded_row), rows_per_image: Some(h) } },
                    wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                );
            }
        }
        let commands = encoder.finish();
        let t1 = Instant::now();
        timings.upload += (t1 - t0).as_secs_f64();

        self.gpu.queue.submit([commands]);
        let (sender, receiver) = std::sync::mpsc::channel();
        for (i, buf) in buffers.iter().enumerate() {
            let sender = sender.clone();
            buf.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                let _ = sender.send((i, r));
            });
        }
        drop(sender);
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| RenderError::Readback(e.to_string()))?;
        for (_, result) in receiver.iter() {
            result.map_err(|e| RenderError::Readback(e.to_string()))?;
        }
        let t2 = Instant::now();
        timings.draw += (t2 - t1).as_secs_f64();

        let pixels = w as usize * h as usize;
        let row = targets.padded_row as usize;
        let unpack = |buf: &wgpu::Buffer, mut put: RowSink<'_>| -> Result<(), RenderError> {
            let data = buf.slice(..).get_mapped_range().map_err(|e| RenderError::Readback(e.to_string()))?;
            for view in 0..poses.len() {
                for y in 0..h as usize {
                    let start = (view * h as usize + y) * row;
                    let src = data.get(start..start + w as usize * 4).ok_or_else(|| RenderError::Readback("readback buffer too small".into()))?;
                    put(view, y, src);
                }
            }
            drop(data);
            buf.unmap();
            Ok(())
        };
        let wu = w as usize;
        if let Some((_, _, buf)) = &targets.color {
            let rgb = &mut *out.rgb;
            unpack(buf, Box::new(|layer, y, src| {
                let base = ((first + layer) * pixels + y * wu) * 3;
                for (dst, px) in rgb[base..base + wu * 3].chunks_exact_mut(3).zip(src.chunks_exact(4)) {
                    dst.copy_from_slice(&px[..3]);
                }
            }))?;
        }
        // Depth and ids are 4-byte texels in the device's byte order: rows copy as they are.
        for (target, dst) in [(&targets.depth, bytemuck::cast_slice_mut::<f32, u8>(&mut *out.depth)), (&targets.ids, bytemuck::cast_slice_mut::<u32, u8>(&mut *out.ids))] {
            if let Some((_, _, buf)) = target {
                unpack(buf, Box::new(|layer, y, src| {
                    let base = ((first + layer) * pixels + y * wu) * 4;
                    dst[base..base + wu * 4].copy_from_slice(src);
                }))?;
            }
        }
        timings.readback += t2.elapsed().as_secs_f64();
        Ok(())
    }
}
