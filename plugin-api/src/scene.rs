//! Scenes: loaded from a file or a `builtin:` name, or pushed mesh by mesh by an engine.

use std::ffi::c_char;
use std::sync::{Arc, Mutex};

use gait_host::{HostScene, SceneOptions, SubjectSpec};
use gait_runtime::roles::RoleOverride;
use gait_runtime::scene::{Material, Mesh, Scene, SceneMetadata, Texture};
use gait_runtime::{Aabb, SceneKind, SourceFrame, UpAxis};
use glam::{Mat3, Mat4, Vec2, Vec3};

use crate::abi::{read_struct, OutStruct, Versioned};
use crate::error::{guard, out_ptr, slice_arg, string_arg, FfiError, FfiResult, GaitStatus};
use crate::handle::{self, Call, Object};
use crate::runtime::{runtime, GaitRuntime, RuntimeState};

/// Opaque scene handle: geometry uploaded to the renderer plus its collision structure.
/// Free with `gait_scene_free` (or with its runtime).
pub struct GaitScene {
    _private: [u8; 0],
}

/// Opaque handle of a scene being assembled with `gait_scene_add_mesh`.
pub struct GaitSceneBuilder {
    _private: [u8; 0],
}

/// The up axis of the coordinates an engine passes in.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitUpAxis {
    /// +Y up (glTF, Unity, Godot, Maya): kept as is.
    Y = 0,
    /// +Z up (Unreal, Blender, 3ds Max): rotated −90° about X, so (x, y, z) → (x, z, −y).
    Z = 1,
}

/// What a mesh is to the judge (docs/architecture.md § Roles), for `gait_scene_set_role`.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitRole {
    /// Floor, walls, ceiling, doors and windows in walls: context, never a subject.
    Structure = 1,
    /// Furniture and props: what a shot is of.
    Subject = 2,
}

/// How `gait_scene_begin` interprets the meshes that follow.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitSceneDesc {
    /// `sizeof(GaitSceneDesc)`, at least 24 (the first version, up to `name`).
    pub struct_size: u32,
    /// Up axis of positions, normals and transforms (a `GaitUpAxis` value).
    pub up_axis: u32,
    /// Meters per unit of the caller's coordinates (Unreal: 0.01), finite and > 0; 0
    /// means 1.
    pub meters_per_unit: f32,
    /// Display name, NUL-terminated UTF-8, or NULL. Copied.
    pub name: *const c_char,
    /// Nonzero: the camera may only stand inside the box `camera_domain_min` ..
    /// `camera_domain_max` (in the caller's units and up axis, like the meshes; finite,
    /// with some extent on every axis), for an open mesh without an enclosing room; zero:
    /// the box derived from the scene's bounds.
    pub has_camera_domain: u32,
    /// Camera box, one corner (caller's coordinates).
    pub camera_domain_min: [f32; 3],
    /// Camera box, the opposite corner (caller's coordinates).
    pub camera_domain_max: [f32; 3],
    /// The scene's kind (a `GaitSceneKind`), replacing the runtime's
    /// `GaitRuntimeConfig::scene_kind`; `GAIT_SCENE_KIND_AUTO` (0): the runtime's, else
    /// detected from the geometry. (ABI 5)
    pub scene_kind: u32,
}

// SAFETY: repr(C), struct_size first, integers, floats and a raw pointer.
unsafe impl Versioned for GaitSceneDesc {
    const NAME: &'static str = "GaitSceneDesc";
    const MIN_SIZE: usize = std::mem::offset_of!(GaitSceneDesc, has_camera_domain);
}

/// One triangle mesh for `gait_scene_add_mesh`. Every array is read during the call and
/// copied; the caller keeps ownership. Colors are linear RGB(A), not sRGB.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitMeshDesc {
    /// `sizeof(GaitMeshDesc)`.
    pub struct_size: u32,
    /// Number of vertices, ≥ 1.
    pub vertex_count: u32,
    /// `3 * vertex_count` floats: x, y, z per vertex, in the scene's units and up axis.
    pub positions: *const f32,
    /// `3 * vertex_count` floats, or NULL to compute area-weighted normals.
    pub normals: *const f32,
    /// `2 * vertex_count` floats (texcoord 0, v down as in glTF), or NULL.
    pub uvs: *const f32,
    /// Number of indices, a multiple of 3, ≥ 3.
    pub index_count: u32,
    /// Triangle list, counter-clockwise front faces; each index < `vertex_count`.
    pub indices: *const u32,
    /// Column-major 4×4 local-to-world matrix (finite, invertible), or NULL for the identity.
    pub transform: *const f32,
    /// Linear RGBA base color (finite; multiplied with the texture when there is one).
    pub base_color: [f32; 4],
    /// Linear RGB emitted radiance (finite; 0 for none).
    pub emissive: [f32; 3],
    /// Nonzero: render both faces (thin geometry such as leaves or curtains).
    pub double_sided: u32,
    /// sRGB RGBA8 base-color texture, `texture_width * texture_height * 4` bytes, rows
    /// top to bottom, or NULL.
    pub texture_rgba8: *const u8,
    /// Texture width in pixels, 1..=`GAIT_MAX_TEXTURE_SIDE` (0 without a texture).
    pub texture_width: u32,
    /// Texture height in pixels, 1..=`GAIT_MAX_TEXTURE_SIDE` (0 without a texture).
    pub texture_height: u32,
    /// Semantic label ("sofa", "wall", ...), NUL-terminated UTF-8, or NULL.
    pub label: *const c_char,
}

// SAFETY: repr(C), struct_size first, integers, floats and raw pointers.
unsafe impl Versioned for GaitMeshDesc {
    const NAME: &'static str = "GaitMeshDesc";
    const MIN_SIZE: usize = std::mem::size_of::<GaitMeshDesc>();
}

/// Statistics of a scene, filled by `gait_scene_info`. World units: meters, +Y up.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitSceneInfo {
    /// Set by the caller to `sizeof(GaitSceneInfo)` (at least 129: the first version, up
    /// to `fingerprint`); on return, the bytes the library filled.
    pub struct_size: u32,
    /// Meshes.
    pub mesh_count: u32,
    /// Triangles.
    pub triangle_count: u64,
    /// World bounds, minimum corner.
    pub bounds_min: [f32; 3],
    /// World bounds, maximum corner.
    pub bounds_max: [f32; 3],
    /// The box the camera may occupy, minimum corner.
    pub domain_min: [f32; 3],
    /// The box the camera may occupy, maximum corner.
    pub domain_max: [f32; 3],
    /// Content fingerprint (64 hex digits and a NUL): what a policy manifest is checked against.
    pub fingerprint: [c_char; 65],
    /// Instances whose role is structure (floor, walls, ...; `gait_scene_set_role`).
    pub structure_count: u32,
    /// Instances whose role is subject (what shots are of).
    pub subject_count: u32,
    /// The scene's kind (a `GaitSceneKind`, never `AUTO`): detected or set. (ABI 5)
    pub scene_kind: u32,
}

// SAFETY: repr(C), struct_size first, integers, floats and chars.
unsafe impl Versioned for GaitSceneInfo {
    const NAME: &'static str = "GaitSceneInfo";
    const MIN_SIZE: usize = std::mem::offset_of!(GaitSceneInfo, fingerprint) + 65;
}

/// A scene under construction.
pub struct SceneBuilder {
    runtime: Arc<RuntimeState>,
    runtime_key: u64,
    /// The file or `builtin:` scene `gait_scene_begin_load` named, loaded by
    /// `gait_scene_end`; `None` for meshes pushed with `gait_scene_add_mesh`.
    file: Option<String>,
    scene: Scene,
    /// Caller coordinates → meters, +Y up.
    to_world: Mat4,
    /// The camera box of the desc, world frame.
    camera_domain: Option<Aabb>,
    scene_kind: Option<SceneKind>,
    /// `gait_scene_set_role` calls on a builder of a file, applied after the file's own
    /// roles, in order.
    roles: Vec<RoleOverride>,
    /// Moving subjects to add (`gait_scene_add_figure`, `gait_scene_add_path_subject`),
    /// in order.
    pub(crate) subjects: Vec<SubjectSpec>,
}

/// Loads a glTF (.gltf, .glb) or USD (.usd, .usda, .usdc, .usdz) file, or a built-in
/// scene (`builtin:room`, `builtin:apartment?seed=7`, `builtin:office`), uploads it and
/// builds its collision structure. On success `*out` owns the new scene.
///
/// # Safety
/// `path` is a NUL-terminated string; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_scene_load(runtime_handle: *mut GaitRuntime, path: *const c_char, out: *mut *mut GaitScene) -> GaitStatus {
    guard("gait_scene_load", || {
        // SAFETY: writable or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        let mut call = Call::new();
        let (rt, rt_key) = runtime(&mut call, runtime_handle)?;
        // SAFETY: NUL-terminated by contract.
        let spec = unsafe { string_arg(path, "path") }?;
        let state = HostScene::load(&spec, &rt.scene_options)?;
        let key = call.insert(rt_key, Object::Scene(Arc::new(state)))?;
        // SAFETY: checked non-null above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

/// Starts a scene that the caller fills with `gait_scene_add_mesh` and finishes with
/// `gait_scene_end` (or abandons with `gait_scene_builder_free`).
///
/// # Safety
/// `desc` points to a `GaitSceneDesc`; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_scene_begin(runtime_handle: *mut GaitRuntime, desc: *const GaitSceneDesc, out: *mut *mut GaitSceneBuilder) -> GaitStatus {
    guard("gait_scene_begin", || {
        // SAFETY: writable or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        let mut call = Call::new();
        let (rt, rt_key) = runtime(&mut call, runtime_handle)?;
        // SAFETY: valid by contract when non-null.
        let desc = unsafe { read_struct(desc, "desc") }?;
        let meters_per_unit = if desc.meters_per_unit == 0.0 { 1.0 } else { desc.meters_per_unit };
        let up_axis = match desc.up_axis {
            x if x == GaitUpAxis::Y as u32 => UpAxis::Y,
            x if x == GaitUpAxis::Z as u32 => UpAxis::Z,
            other => return Err(FfiError::new(GaitStatus::InvalidArgument, format!("up_axis {other} is not GAIT_UP_AXIS_Y (0) or GAIT_UP_AXIS_Z (1)"))),
        };
        let frame = SourceFrame::new(up_axis, meters_per_unit as f64).map_err(|e| FfiError::new(GaitStatus::InvalidArgument, format!("meters_per_unit: {e}")))?;
        let to_world = frame.to_world_f32();
        let camera_domain = if desc.has_camera_domain == 0 {
            None
        } else {
            let (a, b) = (Vec3::from(desc.camera_domain_min), Vec3::from(desc.camera_domain_max));
            finite(&[a.to_array(), b.to_array()].concat(), "camera_domain")?;
            let (a, b) = (to_world.transform_point3(a), to_world.transform_point3(b));
            Some(Aabb::from_corners(a.min(b), a.max(b)))
        };
        let name = if desc.name.is_null() { "host scene".to_string() } else { unsafe { string_arg(desc.name, "desc.name") }? };
        let scene = Scene::new(SceneMetadata { name, source: "host".into(), unit_scale: meters_per_unit, warnings: Vec::new() });
        let scene_kind = crate::runtime::scene_kind_arg(desc.scene_kind, "desc->scene_kind")?;
        let builder = SceneBuilder { runtime: rt, runtime_key: rt_key, file: None, scene, to_world, camera_domain, scene_kind, roles: Vec::new(), subjects: Vec::new() };
        let key = call.insert(rt_key, Object::SceneBuilder(Arc::new(Mutex::new(builder))))?;
        // SAFETY: checked non-null above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

/// Starts a scene from a glTF or USD file or a built-in scene (`path` as in
/// `gait_scene_load`) that the caller completes before it is prepared: moving subjects
/// (`gait_scene_add_figure`, `gait_scene_add_path_subject`) and roles
/// (`gait_scene_set_role`, applied after the file's own). `gait_scene_end` then loads and
/// prepares it as `gait_scene_load` would (a file that cannot be read is
/// `GAIT_STATUS_SCENE` there), or `gait_scene_builder_free` abandons it. Meshes cannot
/// be added to it (`gait_scene_add_mesh` is `GAIT_STATUS_INVALID_ARGUMENT`). On success
/// `*out` owns the new builder. (ABI 7)
///
/// # Safety
/// `path` is a NUL-terminated string; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_scene_begin_load(runtime_handle: *mut GaitRuntime, path: *const c_char, out: *mut *mut GaitSceneBuilder) -> GaitStatus {
    guard("gait_scene_begin_load", || {
        // SAFETY: writable or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        let mut call = Call::new();
        let (rt, rt_key) = runtime(&mut call, runtime_handle)?;
        // SAFETY: NUL-terminated by contract.
        let spec = unsafe { string_arg(path, "path") }?;
        if spec.is_empty() {
            return Err(FfiError::new(GaitStatus::InvalidArgument, "`path` is empty (a scene file or builtin:NAME)"));
        }
        let scene = Scene::new(SceneMetadata::default());
        let builder = SceneBuilder { runtime: rt, runtime_key: rt_key, file: Some(spec), scene, to_world: Mat4::IDENTITY, camera_domain: None, scene_kind: None, roles: Vec::new(), subjects: Vec::new() };
        let key = call.insert(rt_key, Object::SceneBuilder(Arc::new(Mutex::new(builder))))?;
        // SAFETY: checked non-null above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

pub(crate) fn builder(call: &mut Call, ptr: *const GaitSceneBuilder) -> FfiResult<Arc<Mutex<SceneBuilder>>> {
    call.get(handle::key(ptr), "scene builder", |o| match o {
        Object::SceneBuilder(b) => Some(b.clone()),
        _ => None,
    })
    .map(|(b, _)| b)
}

fn finite(v: &[f32], name: &str) -> FfiResult {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(FfiError::new(GaitStatus::InvalidArgument, format!("{name}[{i}] is not finite"))),
        None => Ok(()),
    }
}

/// Reads one mesh description into a world-space mesh.
///
/// # Safety
/// Every non-null pointer in `m` points to the number of elements its field documents.
unsafe fn read_mesh(b: &mut SceneBuilder, m: &GaitMeshDesc) -> FfiResult<Mesh> {
    let n = m.vertex_count as usize;
    if n == 0 || m.index_count == 0 || !m.index_count.is_multiple_of(3) {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("a mesh needs vertices and a multiple of 3 indices, got {n} vertices and {} indices", m.index_count)));
    }
    // SAFETY (all four): lengths as documented on GaitMeshDesc.
    let positions = unsafe { slice_arg(m.positions, 3 * n, "positions") }?;
    let normals = if m.normals.is_null() { None } else { Some(unsafe { slice_arg(m.normals, 3 * n, "normals") }?) };
    let uvs = if m.uvs.is_null() { None } else { Some(unsafe { slice_arg(m.uvs, 2 * n, "uvs") }?) };
    let indices = unsafe { slice_arg(m.indices, m.index_count as usize, "indices") }?.to_vec();
    if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("index {bad} is out of range for {n} vertices")));
    }
    let local = if m.transform.is_null() {
        Mat4::IDENTITY
    } else {
        let t = unsafe { slice_arg(m.transform, 16, "transform") }?;
        finite(t, "transform")?;
        Mat4::from_cols_slice(t)
    };
    finite(positions, "positions")?;
    let world = b.to_world * local;
    let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
    if !normal_matrix.is_finite() {
        return Err(FfiError::new(GaitStatus::InvalidArgument, "transform is singular"));
    }
    let positions: Vec<Vec3> = positions.chunks_exact(3).map(|p| world.transform_point3(Vec3::from_slice(p))).collect();
    let label = if m.label.is_null() { String::new() } else { unsafe { string_arg(m.label, "label") }? };
    let mut material = Material { name: String::new(), base_color: m.base_color, base_color_texture: None, emissive: m.emissive, double_sided: m.double_sided != 0 };
    finite(&material.base_color, "base_color")?;
    finite(&material.emissive, "emissive")?;
    if !m.texture_rgba8.is_null() {
        let (w, h) = (m.texture_width, m.texture_height);
        let max = crate::GAIT_MAX_TEXTURE_SIDE;
        if w == 0 || h == 0 || w > max || h > max {
            return Err(FfiError::new(GaitStatus::InvalidArgument, format!("texture size {w}×{h} is out of range (allowed: 1..={max} pixels a side)")));
        }
        let bytes = unsafe { slice_arg(m.texture_rgba8, w as usize * h as usize * 4, "texture_rgba8") }?;
        material.base_color_texture = Some(b.scene.add_texture(Texture { name: format!("{label} texture"), width: w, height: h, rgba8: bytes.to_vec(), srgb: true }));
    }
    let index = b.scene.meshes.len();
    let mut mesh = Mesh { name: format!("mesh {index}"), label, instance_id: index as u32 + 1, positions, normals: Vec::new(), uvs: Vec::new(), indices, material };
    match normals {
        Some(v) => {
            finite(v, "normals")?;
            mesh.normals = v.chunks_exact(3).map(|p| (normal_matrix * Vec3::from_slice(p)).normalize_or(Vec3::Y)).collect();
        }
        None => mesh.compute_normals(),
    }
    if let Some(v) = uvs {
        finite(v, "uvs")?;
        mesh.uvs = v.chunks_exact(2).map(Vec2::from_slice).collect();
    }
    Ok(mesh)
}

/// Adds one mesh to a scene under construction (see `GaitMeshDesc`). A bad mesh is
/// refused and the builder stays usable.
///
/// # Safety
/// `mesh` points to a `GaitMeshDesc` whose arrays hold the documented number of elements.
#[no_mangle]
pub unsafe extern "C" fn gait_scene_add_mesh(scene_builder: *mut GaitSceneBuilder, mesh: *const GaitMeshDesc) -> GaitStatus {
    guard("gait_scene_add_mesh", || {
        let mut call = Call::new();
        let b = builder(&mut call, scene_builder)?;
        // SAFETY: valid by contract when non-null.
        let m = unsafe { read_struct(mesh, "mesh") }?;
        let mut b = b.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(file) = &b.file {
            return Err(FfiError::new(GaitStatus::InvalidArgument, format!("the builder loads {file:?} (gait_scene_begin_load); meshes go to a builder from gait_scene_begin")));
        }
        // SAFETY: the arrays of `m` are valid by contract.
        let mesh = unsafe { read_mesh(&mut b, &m) }?;
        b.scene.meshes.push(mesh);
        Ok(())
    })
}

/// Sets the role of every mesh, added before or after this call, whose label equals
/// `selector`, whose name is `mesh N` (the N-th mesh added, from 0), or `id:N` (instance
/// id N = mesh index + 1); case-insensitive, later calls win. Without a call, roles are
/// inferred from labels and geometry. `role` is a `GaitRole` value. On a builder from
/// `gait_scene_begin_load` (ABI 7) it applies to the file's meshes whose name, label or
/// `id:N` is `selector`, after the file's own roles (its `.roles.json`).
///
/// # Safety
/// `selector` is a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn gait_scene_set_role(scene_builder: *mut GaitSceneBuilder, selector: *const c_char, role: u32) -> GaitStatus {
    guard("gait_scene_set_role", || {
        let mut call = Call::new();
        let b = builder(&mut call, scene_builder)?;
        // SAFETY: valid by contract when non-null.
        let selector = unsafe { string_arg(selector, "selector") }?;
        if selector.trim().is_empty() {
            return Err(FfiError::new(GaitStatus::InvalidArgument, "selector is empty"));
        }
        let role = match role {
            x if x == GaitRole::Structure as u32 => gait_runtime::Role::Structure,
            x if x == GaitRole::Subject as u32 => gait_runtime::Role::Subject,
            other => return Err(FfiError::new(GaitStatus::InvalidArgument, format!("role {other} is not a GaitRole (1 structure, 2 subject)"))),
        };
        let mut b = b.lock().unwrap_or_else(|e| e.into_inner());
        match b.file {
            Some(_) => b.roles.push(RoleOverride { selector, role }),
            None => {
                b.scene.set_role(&selector, role);
            }
        }
        Ok(())
    })
}

/// Finishes a scene: loads it (a builder from `gait_scene_begin_load`), adds its moving
/// subjects, uploads it and builds its collision structure. The builder handle is
/// consumed whatever the outcome; on success `*out` owns the new scene. A subject the
/// scene cannot take (a path selector that picks no mesh, a figure path too short, a
/// seeded walk on a scene without floor, two subjects of one name) is
/// `GAIT_STATUS_INVALID_ARGUMENT` or `GAIT_STATUS_SCENE` naming it.
///
/// # Safety
/// `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_scene_end(scene_builder: *mut GaitSceneBuilder, out: *mut *mut GaitScene) -> GaitStatus {
    guard("gait_scene_end", || {
        // SAFETY: writable or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        let mut call = Call::new();
        let b = builder(&mut call, scene_builder)?;
        // Consumed now; the call stays in flight on the runtime while the scene is prepared.
        call.take(handle::key(scene_builder), "scene builder")?;
        let mut b = b.lock().unwrap_or_else(|e| e.into_inner());
        let subjects = std::mem::take(&mut b.subjects);
        let state = match b.file.clone() {
            Some(spec) => {
                let mut options = SceneOptions { subjects, ..b.runtime.scene_options.clone() };
                options.roles.append(&mut b.roles);
                HostScene::load(&spec, &options)?
            }
            None => {
                if b.scene.meshes.is_empty() {
                    return Err(FfiError::new(GaitStatus::Scene, "the scene has no meshes (call gait_scene_add_mesh first)"));
                }
                let scene = std::mem::replace(&mut b.scene, Scene::new(SceneMetadata::default()));
                let options = SceneOptions { camera_domain: b.camera_domain, scene_kind: b.scene_kind.or(b.runtime.scene_options.scene_kind), subjects, ..b.runtime.scene_options.clone() };
                HostScene::new(scene, &options)?
            }
        };
        let key = call.insert(b.runtime_key, Object::Scene(Arc::new(state)))?;
        // SAFETY: checked non-null above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

/// Abandons a scene under construction (waits for calls in flight on it).
#[no_mangle]
pub extern "C" fn gait_scene_builder_free(scene_builder: *mut GaitSceneBuilder) -> GaitStatus {
    guard("gait_scene_builder_free", || handle::free(handle::key(scene_builder), "scene builder", |o| matches!(o, Object::SceneBuilder(_))).map(drop))
}

/// Frees a scene. Tours, shot lists and moving-subject shots made from it before stay
/// valid (they belong to the runtime; a moving-subject shot keeps what its export needs
/// of the scene until it is freed). Calls in flight on the scene on other threads: this call waits until
/// they return; they return `GAIT_STATUS_DESTROYED` and create nothing.
#[no_mangle]
pub extern "C" fn gait_scene_free(scene: *mut GaitScene) -> GaitStatus {
    guard("gait_scene_free", || handle::free(handle::key(scene), "scene", |o| matches!(o, Object::Scene(_))).map(drop))
}

/// The scene behind a handle and the key of the runtime that owns it, looked up for `call`.
pub fn scene(call: &mut Call, ptr: *const GaitScene) -> FfiResult<(Arc<HostScene>, u64)> {
    call.get(handle::key(ptr), "scene", |o| match o {
        Object::Scene(s) => Some(s.clone()),
        _ => None,
    })
}

/// Fills `*info` with the scene's statistics: the caller sets `struct_size`, the library
/// writes `min(struct_size, sizeof(GaitSceneInfo))` bytes and sets `struct_size` to that.
///
/// # Safety
/// `info` points to `info->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_scene_info(scene_handle: *mut GaitScene, info: *mut GaitSceneInfo) -> GaitStatus {
    guard("gait_scene_info", || {
        let mut call = Call::new();
        let (s, _) = scene(&mut call, scene_handle)?;
        // SAFETY: valid and writable by contract when non-null.
        let out = unsafe { OutStruct::new(info, "info") }?;
        let (bounds, domain) = (s.scene().bounds(), s.stage().domain().bounds());
        let mut fingerprint = [0 as c_char; 65];
        for (dst, b) in fingerprint.iter_mut().zip(s.fingerprint().bytes().take(64)) {
            *dst = b as c_char;
        }
        let roles = s.scene().roles();
        out.write(GaitSceneInfo {
            struct_size: 0,
            mesh_count: s.scene().meshes.len() as u32,
            triangle_count: s.scene().triangle_count() as u64,
            bounds_min: bounds.min.into(),
            bounds_max: bounds.max.into(),
            domain_min: domain.min.into(),
            domain_max: domain.max.into(),
            fingerprint,
            structure_count: roles.count(gait_runtime::Role::Structure) as u32,
            subject_count: roles.count(gait_runtime::Role::Subject) as u32,
            scene_kind: crate::runtime::GaitSceneKind::of(s.kind()),
        });
        Ok(())
    })
}
