//! A [`Scene`] prepared once on the CPU ([`PreparedScene`]: all meshes merged into one
//! vertex buffer; their triangles in chunks with boxes and planes for per-view culling,
//! single-sided meshes first, then double-sided, each mesh with its levels of detail
//! (`lod`); a per-mesh table of material and instance id; the base-color texture layers)
//! and uploaded to each device that renders it ([`GpuScene`]). The index lists are built
//! per call from what each view can see.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::{Vec3, Vec4};
use wgpu::util::DeviceExt;

use super::gpu::Gpu;
use super::lod::{self, LodGroup, LodLevel};
use super::pipeline::Vertex;
use super::texture_array;
use crate::scene::{Aabb, Scene};

/// Per-mesh shading record, laid out as the shader's `MeshInfo`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct MeshInfo {
    base_color: [f32; 4],
    emissive: [f32; 3],
    layer: i32,
    instance_id: u32,
    pad: [u32; 3],
}

impl MeshInfo {
    /// The record of `mesh`'s material, drawn with `instance_id`.
    fn new(mesh: &crate::scene::Mesh, instance_id: u32) -> Self {
        let mat = &mesh.material;
        Self { base_color: mat.base_color, emissive: mat.emissive, layer: mat.base_color_texture.map_or(-1, |t| t.0 as i32), instance_id, pad: [0; 3] }
    }
}

/// A chunk of up to `CHUNK_TRIANGLES` nearby triangles of one mesh, and their box.
#[derive(Clone, Debug)]
pub(crate) struct Chunk {
    /// Range in [`SceneGeometry::triangles`].
    pub triangles: std::ops::Range<usize>,
    pub bounds: Aabb,
}

/// One triangle as per-view culling sees it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CullTriangle {
    /// Indices into the merged vertex buffer.
    pub indices: [u32; 3],
    /// World positions of the three vertices, meters.
    pub corners: [Vec3; 3],
    /// Unit normal of the counter-clockwise (front) side and offset: `n·p + d` is the
    /// signed distance of `p` from the triangle's plane, positive in front. All zero for a
    /// degenerate triangle.
    pub plane: Vec4,
}

/// The geometry per-view culling reads, shared by every device's copy of a scene.
pub(crate) struct SceneGeometry {
    /// Chunks of the four lists of [`DRAW_LISTS`], every level of every mesh.
    pub chunks: [Vec<Chunk>; 4],
    /// Per list, one group per mesh: its levels of detail as ranges of the list's chunks.
    pub groups: [Vec<LodGroup>; 4],
    /// Every triangle, chunk after chunk.
    pub triangles: Vec<CullTriangle>,
    pub bounds: Aabb,
    /// The moving subjects, posed per view on the CPU.
    pub subjects: SubjectGeometry,
}

/// The parts of a scene's moving subjects in local coordinates: one block of vertices
/// that each view poses at its time and draws with its own base vertex.
#[derive(Default)]
pub(crate) struct SubjectGeometry {
    pub scene_subjects: Vec<crate::subject::Subject>,
    /// Local vertices of every part, part after part (normals as unit vectors, posed and
    /// packed per view).
    pub vertices: Vec<(Vec3, Vec3, [f32; 2], u32)>,
    /// Per part: (subject, part index, range in `vertices`).
    pub parts: Vec<(usize, usize, std::ops::Range<usize>)>,
    /// Per draw list, triangle indices into the block.
    pub indices: [Vec<u32>; 4],
}

impl SubjectGeometry {
    /// Vertices of one posed block.
    pub fn block_len(&self) -> usize {
        self.vertices.len()
    }

    /// Appends the block posed at `t` seconds to `out`.
    pub fn pose_into(&self, t: f32, out: &mut Vec<Vertex>) {
        let states: Vec<_> = self.scene_subjects.iter().map(|s| s.state_at(t)).collect();
        for (subject, part, range) in &self.parts {
            let xf = states[*subject].parts[*part];
            for &(p, n, uv, mesh) in &self.vertices[range.clone()] {
                let n = xf.transform_vector3(n).normalize_or_zero();
                out.push(Vertex { position: xf.transform_point3(p).to_array(), normal: [snorm8(n.x), snorm8(n.y), snorm8(n.z), 0], uv, mesh });
            }
        }
    }
}

/// A scene's GPU-ready data, built once and uploaded to any number of devices.
pub(crate) struct PreparedScene {
    vertices: Vec<Vertex>,
    table: Vec<MeshInfo>,
    /// What culling reads; the index lists each call draws are built from it.
    pub geometry: Arc<SceneGeometry>,
    /// Side of the square texture layers.
    pub texture_layer_size: u32,
    /// Per layer, its mip chain (RGBA8 sRGB, largest first).
    layers: Vec<Vec<Vec<u8>>>,
}

pub(crate) struct GpuScene {
    pub vertices: wgpu::Buffer,
    pub mesh_table: wgpu::Buffer,
    pub texture_view: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
    pub geometry: Arc<SceneGeometry>,
}

/// The draw lists as (double-sided, textured): each has its own pipeline.
pub(crate) const DRAW_LISTS: [(bool, bool); 4] = [(false, false), (false, true), (true, false), (true, true)];

/// Most triangles in one culling chunk of a mesh.
const CHUNK_TRIANGLES: usize = 256;

/// 3 × 21-bit Morton code of `p` within `bounds` (0 for an empty box).
fn morton(bounds: &Aabb, p: glam::Vec3) -> u64 {
    if bounds.is_empty() || !p.is_finite() {
        return 0;
    }
    let q = ((p - bounds.min) / bounds.size().max(glam::Vec3::splat(1e-6))).clamp(glam::Vec3::ZERO, glam::Vec3::ONE) * ((1u32 << 21) - 1) as f32;
    let spread = |v: u32| (0..21).fold(0u64, |acc, b| acc | (((v as u64 >> b) & 1) << (3 * b)));
    spread(q.x as u32) | spread(q.y as u32) << 1 | spread(q.z as u32) << 2
}

fn snorm8(v: f32) -> i8 {
    (v.clamp(-1.0, 1.0) * 127.0).round() as i8
}

impl PreparedScene {
    /// Merges the meshes of `scene` (already validated) and resamples its textures to
    /// one square layer size of at most `max_texture_size` pixels.
    pub fn new(scene: &Scene, max_texture_size: u32) -> Self {
        let mut vertices: Vec<Vertex> = Vec::with_capacity(scene.vertex_count());
        let mut cull: Vec<CullTriangle> = Vec::with_capacity(scene.triangle_count());
        let mut table = Vec::with_capacity(scene.meshes.len().max(1));
        let mut chunks: [Vec<Chunk>; 4] = Default::default();
        let mut groups: [Vec<LodGroup>; 4] = Default::default();
        // Single-sided first, then double-sided; within each, meshes in Morton order of
        // their box centers so that the meshes one view sees lie close together in the
        // triangle list.
        let bounds = scene.bounds();
        let list_of = |m: &crate::scene::Mesh| DRAW_LISTS.iter().position(|&l| l == (m.material.double_sided, m.material.base_color_texture.is_some())).unwrap_or(0);
        let mut order: Vec<(usize, u64, usize)> = scene.meshes.iter().enumerate().map(|(i, m)| (list_of(m), morton(&bounds, m.bounds().center()), i)).collect();
        order.sort_unstable();
        for (list, mesh) in order.iter().filter_map(|&(l, _, i)| Some((l, scene.meshes.get(i)?))) {
            table.push(MeshInfo::new(mesh, mesh.instance_id));
            let table_index = table.len() as u32 - 1;
            let base = vertices.len() as u32;
            for (i, p) in mesh.positions.iter().enumerate() {
                let n = mesh.normals.get(i).copied().unwrap_or(glam::Vec3::Y);
                let uv = mesh.uvs.get(i).copied().unwrap_or(glam::Vec2::ZERO);
                vertices.push(Vertex { position: p.to_array(), normal: [snorm8(n.x), snorm8(n.y), snorm8(n.z), 0], uv: uv.to_array(), mesh: table_index });
            }
            // Large meshes go in chunks of nearby triangles (Morton order of their
            // centroids), each with its own box, so that culling drops what a view
            // misses; so does each simplified level.
            let mesh_bounds = mesh.bounds();
            let corner = |i: u32| mesh.positions.get(i as usize).copied().unwrap_or(glam::Vec3::ZERO);
            let list_chunks = &mut chunks[list];
            let mut push_level = |indices: &[u32], error_m: f32| {
                let mut triangles: Vec<(u64, [u32; 3])> = indices
                    .chunks_exact(3)
                    .map(|t| {
                        let c = (corner(t[0]) + corner(t[1]) + corner(t[2])) / 3.0;
                        (morton(&mesh_bounds, c), [t[0], t[1], t[2]])
                    })
                    .collect();
                if triangles.len() > CHUNK_TRIANGLES {
                    // Stable: ties keep the mesh's own triangle order.
                    triangles.sort_by_key(|t| t.0);
                }
                let first_chunk = list_chunks.len();
                for chunk in triangles.chunks(CHUNK_TRIANGLES) {
                    let first = cull.len();
                    let mut bounds = Aabb::EMPTY;
                    for &(_, t) in chunk {
                        let corners = t.map(corner);
                        corners.iter().for_each(|&c| bounds = bounds.including(c));
                        let n = (corners[1] - corners[0]).cross(corners[2] - corners[0]).normalize_or_zero();
                        cull.push(CullTriangle { indices: t.map(|i| base + i), corners, plane: n.extend(-n.dot(corners[0])) });
                    }
                    list_chunks.push(Chunk { triangles: first..cull.len(), bounds });
                }
                LodLevel { error_m, chunks: first_chunk..list_chunks.len() }
            };
            let mut levels = vec![push_level(&mesh.indices, 0.0)];
            for (error_m, indices) in lod::simplified_levels(&mesh.positions, &mesh.indices) {
                levels.push(push_level(&indices, error_m));
            }
            groups[list].push(LodGroup { bounds: mesh_bounds, levels });
        }
        let mut subjects = SubjectGeometry { scene_subjects: scene.subjects.clone(), ..Default::default() };
        for (si, subject) in scene.subjects.iter().enumerate() {
            for (pi, mesh) in subject.parts.iter().enumerate() {
                table.push(MeshInfo::new(mesh, subject.instance_id));
                let table_index = table.len() as u32 - 1;
                let base = subjects.vertices.len();
                for (i, p) in mesh.positions.iter().enumerate() {
                    let n = mesh.normals.get(i).copied().unwrap_or(Vec3::Y);
                    let uv = mesh.uvs.get(i).copied().unwrap_or(glam::Vec2::ZERO);
                    subjects.vertices.push((*p, n, uv.to_array(), table_index));
                }
                subjects.parts.push((si, pi, base..subjects.vertices.len()));
                subjects.indices[list_of(mesh)].extend(mesh.indices.iter().map(|&i| base as u32 + i));
            }
        }
        if table.is_empty() {
            table.push(MeshInfo::zeroed());
        }
        // wgpu rejects zero-sized vertex/index buffers in bindings; keep one dummy element.
        if vertices.is_empty() {
            vertices.push(Vertex::zeroed());
        }
        let size = texture_array::layer_size(&scene.textures, max_texture_size);
        let layers = texture_array::build_layers(&scene.textures, size);
        Self { vertices, table, geometry: Arc::new(SceneGeometry { chunks, groups, triangles: cull, bounds, subjects }), texture_layer_size: size, layers }
    }
}

impl GpuScene {
    /// Uploads `scene` to `gpu`.
    pub fn upload(gpu: &Gpu, scene: &PreparedScene) -> Self {
        let device = &gpu.device;
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("gait vertices"), contents: bytemuck::cast_slice(&scene.vertices), usage: wgpu::BufferUsages::VERTEX });
        let mesh_table = device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("gait meshes"), contents: bytemuck::cast_slice(&scene.table), usage: wgpu::BufferUsages::STORAGE });

        let (size, layers) = (scene.texture_layer_size, &scene.layers);
        let mip_count = layers.first().map_or(1, |l| l.len() as u32);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("gait base color"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers.len() as u32 },
            mip_level_count: mip_count,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (layer, chain) in layers.iter().enumerate() {
            for (mip, pixels) in chain.iter().enumerate() {
                let side = (size >> mip).max(1);
                gpu.queue.write_texture(
                    wgpu::TexelCopyTextureInfo { texture: &texture, mip_level: mip as u32, origin: wgpu::Origin3d { x: 0, y: 0, z: layer as u32 }, aspect: wgpu::TextureAspect::All },
                    pixels,
                    wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(side * 4), rows_per_image: Some(side) },
                    wgpu::Extent3d { width: side, height: side, depth_or_array_layers: 1 },
                );
            }
        }
        let texture_view = texture.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2Array), ..Default::default() });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("gait base color"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Nearest,
            ..Default::default()
        });
        Self { vertices, mesh_table, texture_view, sampler, geometry: scene.geometry.clone() }
    }
}
