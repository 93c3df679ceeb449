//! glTF 2.0 importer: `.gltf` (external or `data:` buffers and images) and `.glb`.
//!
//! The default scene's node hierarchy is flattened into world-space meshes, one
//! [`Mesh`] per (node, primitive) instance, instance ids 1.. in depth-first order.
//! Only TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN primitives become meshes (strips and
//! fans as triangle lists); other modes are skipped with a warning. Materials keep the
//! base-color factor (linear), the base-color texture on TEXCOORD_0 (decoded as sRGB
//! RGBA8), the emissive factor (times `KHR_materials_emissive_strength`) and
//! `doubleSided`. Perspective cameras become candidate start poses.
//!
//! Animated nodes become moving subjects ([`gait_runtime::Subject`], § Moving subjects):
//! a node of the default scene that an animation channel moves by `translation` or
//! `rotation` takes the meshes of its subtree out of [`Scene::meshes`] (the static,
//! colliding geometry) into one subject named by the node (`node_N` when unnamed), its
//! parts in the node's frame at its rest pose (the node's own scale and everything below
//! it baked in, meters), moving with a [`gait_runtime::subject::RigidTrack`] of the
//! node's world origin and rotation sampled at its channels' key times (seconds). Only
//! the top-most animated node of a chain becomes a subject; the animations of animated
//! nodes below it are ignored with a warning, as are `scale` and `weights` channels.
//! LINEAR and STEP channels are exact; CUBICSPLINE ones are read as linear between
//! their keyframe values (with a warning). Every part of a subject carries the subject's
//! instance id, above every static mesh's. The tracks of one file hold at most
//! [`gait_runtime::subject::MAX_TRACK_SAMPLES`] samples in all.
//!
//! Out: [`camera_glb`] writes a tour's camera animation; [`load_camera_paths`] reads
//! animated cameras back.
//!
//! Every index, accessor and buffer range is checked before use: malformed input gives a
//! [`GltfError`], never a panic. Loads are bounded by [`LoadOptions`]: file sizes, mesh
//! instances, triangles, decoded texture bytes and node depth are checked against its
//! limits before the memory is allocated, and buffers and images are read only from the
//! files its asset policy allows (docs/architecture.md § Hardening).

mod accessor;
mod animation;
mod camera_animation;
mod error;
mod label;
mod texture;
mod uri;

use std::collections::{HashMap, HashSet};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use gait_runtime::{Material, Mesh, Pose5, Scene, SceneMetadata, Subject, SubjectMotion};
use glam::{Mat3, Mat4, Quat, Vec2, Vec3};
use gltf::mesh::Mode;

pub use camera_animation::{camera_glb, load_camera_paths, pose_rotation, CameraPath, CAMERA_NODE};
pub use error::GltfError;
pub use label::semantic_label;

use crate::{AssetAccess, AssetError, AssetRoot, Limit, LimitError, LoadBudget, LoadLimits, LoadOptions};
use accessor::{Buffer, Buffers, Reader};
use texture::TextureSet;
use uri::{Files, ResolveError, UriSource};

/// Extensions this importer implements; any other one in `extensionsUsed` is named in a
/// warning, and any other one in `extensionsRequired` is an error.
pub const HANDLED_EXTENSIONS: &[&str] = &["KHR_materials_emissive_strength"];

/// Loads a `.gltf` or `.glb` file under the default [`LoadOptions`]: external files are
/// resolved relative to its folder and must lie inside it. The scene's name is the file
/// stem and its source the path as given.
pub fn load(path: &Path) -> Result<Scene, GltfError> {
    load_with_options(path, &LoadOptions::default())
}

/// [`load`] under explicit [`LoadOptions`]: the file and every buffer and image it names
/// must fit `options.limits`, every mesh instance, triangle and decoded texture byte is
/// charged to one [`LoadBudget`], and external files are read only where
/// `options.assets` allows (docs/architecture.md § Hardening).
pub fn load_with_options(path: &Path, options: &LoadOptions) -> Result<Scene, GltfError> {
    let mut budget = LoadBudget::new(options.limits);
    let bytes = read_scene_file(path, &budget)?;
    let root = AssetRoot::for_scene(path, options.assets, options.asset_root.as_deref())?;
    load_with(&bytes, Files { root: Some(&root) }, path.to_path_buf(), &mut budget)
}

/// Loads glTF JSON or GLB bytes already in memory, under the default [`LoadLimits`].
/// External URIs are resolved against `base_dir` and must lie inside it; with `None`,
/// only embedded (`data:` / GLB BIN) buffers and images are allowed. `name` stands in
/// for the file in error messages and is the scene's source; its stem is the scene's
/// name. (An asset error names `base_dir` joined with `name`'s file name.)
pub fn load_from_slice(bytes: &[u8], base_dir: Option<&Path>, name: &str) -> Result<Scene, GltfError> {
    let path = PathBuf::from(name);
    let mut budget = LoadBudget::new(LoadLimits::default());
    budget.check_file_bytes(&path, bytes.len() as u64)?;
    let root = match base_dir {
        Some(dir) => Some(AssetRoot::for_scene(&dir.join(path.file_name().unwrap_or(path.as_os_str())), AssetAccess::InsideRoot, Some(dir))?),
        None => None,
    };
    load_with(bytes, Files { root: root.as_ref() }, path, &mut budget)
}

/// Reads the glTF / GLB file itself: a regular file of at most `max_file_bytes`, read
/// through a bounded reader (a device or a growing file cannot exhaust memory).
pub(crate) fn read_scene_file(path: &Path, budget: &LoadBudget) -> Result<Vec<u8>, GltfError> {
    let max = budget.limits().max_file_bytes;
    let (handle, size) = crate::assets::open_regular(path, path).map_err(|e| match e {
        AssetError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => GltfError::MissingFile { path: path.to_path_buf() },
        AssetError::Io { source, .. } => GltfError::Io { path: path.to_path_buf(), source },
        _ => GltfError::NotRegularFile { path: path.to_path_buf() },
    })?;
    budget.check_file_bytes(path, size)?;
    match crate::assets::read_at_most(handle, size, max) {
        Ok(Some(bytes)) => Ok(bytes),
        Ok(None) => Err(LimitError { file: path.to_path_buf(), limit: Limit::FileBytes, needed: max.saturating_add(1), max }.into()),
        Err(source) => Err(GltfError::Io { path: path.to_path_buf(), source }),
    }
}

fn load_with(bytes: &[u8], files: Files, path: PathBuf, budget: &mut LoadBudget) -> Result<Scene, GltfError> {
    let (document, blob) = parse(bytes, &path)?;
    let mut warnings = Warnings::default();
    for ext in document.extensions_used() {
        if !HANDLED_EXTENSIONS.contains(&ext) {
            warnings.push(format!("extension {ext} is not supported; ignored"));
        }
    }
    let buffers = load_buffers(&document, blob, files, &path, budget)?;
    let reader = Reader { path: &path, buffers: &buffers };
    let mut textures = TextureSet::new(&path, files, document.as_json());
    let gscene = document.default_scene().or_else(|| document.scenes().next()).ok_or_else(|| GltfError::NoScene { path: path.clone() })?;

    let metadata = SceneMetadata {
        name: path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        source: path.display().to_string(),
        unit_scale: 1.0,
        warnings: Vec::new(),
    };
    let mut scene = Scene::new(metadata);

    // Pass 1 walks the hierarchy and charges every mesh instance to the budget before any
    // vertex data is copied, so a small file that instances one mesh 20,000 times fails
    // at once instead of after gigabytes (docs/architecture.md § Hardening).
    // Depth-first, children in file order; a node reached twice (a cycle or a shared
    // child, both invalid glTF) is skipped rather than recursed into.
    // A mesh under an animated node is placed in that node's subject (`owner`, an index
    // into `pending`) instead of the static scene.
    let animated = animation::animated_nodes(&document, &mut warnings);
    let mut pending: Vec<PendingSubject> = Vec::new();
    let mut visited = HashSet::new();
    let mut placed: Vec<(gltf::Node, gltf::Mesh, Mat4, Option<usize>)> = Vec::new();
    let mut stack: Vec<Visit> = gscene.nodes().map(|node| Visit { node, parent: Mat4::IDENTITY, parent_rotation: Quat::IDENTITY, owner: None, depth: 0 }).collect();
    stack.reverse();
    while let Some(Visit { node, parent, parent_rotation, mut owner, depth }) = stack.pop() {
        if !visited.insert(node.index()) {
            warnings.push(format!("node {} is reached twice in the hierarchy; the second visit is skipped", node.index()));
            continue;
        }
        budget.check_depth(&path, depth)?;
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        let rotation = parent_rotation * animation::unit_quat(node.transform().decomposed().1);
        if let Some(&channels) = animated.get(&node.index()) {
            match owner {
                Some(top) => warnings.push(format!(
                    "node {}: animated below animated node {:?}; its own animation is ignored, it moves with that subject",
                    node.index(),
                    pending[top].name
                )),
                None => {
                    let name = node.name().map_or_else(|| format!("node_{}", node.index()), str::to_string);
                    pending.push(PendingSubject { node: node.clone(), name, channels, parent, parent_rotation, has_mesh: false });
                    owner = Some(pending.len() - 1);
                }
            }
        }
        if let Some(mesh) = node.mesh() {
            if node.skin().is_some() {
                warnings.push(format!("node {}: skinning is not supported; the mesh is placed by its node transform", node.index()));
            }
            for prim in mesh.primitives() {
                if let Some(cost) = primitive_cost(&prim) {
                    budget.add_mesh(&path, cost)?;
                }
            }
            if let Some(top) = owner {
                pending[top].has_mesh = true;
            }
            placed.push((node.clone(), mesh, world, owner));
        }
        if let Some(camera) = node.camera() {
            start_pose(&document, camera.index(), node.index(), world, &mut scene, &mut warnings);
        }
        let children: Vec<_> = node.children().collect();
        for child in children.into_iter().rev() {
            stack.push(Visit { node: child, parent: world, parent_rotation: rotation, owner, depth: depth + 1 });
        }
    }

    // The tracks of the subjects that hold meshes: animations of nodes with nothing to
    // draw (an animated camera, an empty) are not read.
    let mut tracks = Vec::with_capacity(pending.len());
    let mut samples = 0;
    for p in &pending {
        tracks.push(match p.has_mesh {
            true => Some(animation::node_track(&reader, &document, &p.node, &p.name, &p.channels, p.parent, p.parent_rotation, &mut samples, &mut warnings)?),
            false => None,
        });
    }
    let mut parts: Vec<Vec<Mesh>> = vec![Vec::new(); pending.len()];

    // Pass 2 builds the charged meshes: static ones in world space, a subject's parts in
    // its rest frame.
    for (node, mesh, world, owner) in placed {
        let (world, owner) = match owner.and_then(|s| Some((s, tracks.get(s)?.as_ref()?))) {
            Some((s, track)) => (track.rest_frame.inverse() * world, Some(s)),
            None => (world, None),
        };
        let base_name = node.name().or(mesh.name()).map_or_else(|| format!("node {}", node.index()), str::to_string);
        let label = semantic_label(node.name().filter(|n| !semantic_label(n).is_empty()).or(mesh.name()).unwrap_or(""));
        let several = mesh.primitives().len() > 1;
        for prim in mesh.primitives() {
            let name = if several { format!("{base_name} (primitive {})", prim.index()) } else { base_name.clone() };
            let built = build_primitive(&reader, &mut textures, &mut warnings, &mesh, &prim, world, name, label.clone())?;
            let Some(mut m) = built else { continue };
            if let Some(s) = owner {
                parts[s].push(m);
                continue;
            }
            m.instance_id = u32::try_from(scene.meshes.len() + 1)
                .map_err(|_| GltfError::Invalid { path: path.clone(), cause: "more meshes than 32-bit instance ids can number".into() })?;
            scene.meshes.push(m);
        }
    }

    for ((p, track), parts) in pending.into_iter().zip(tracks).zip(parts) {
        let Some(track) = track else { continue };
        if parts.is_empty() {
            warnings.push(format!("animated node {:?} has no triangle meshes; it is not a subject", p.name));
            continue;
        }
        let mut name = p.name;
        if scene.subjects.iter().any(|s| s.name == name) {
            let unique = format!("{name}_{}", p.node.index());
            warnings.push(format!("two animated nodes are named {name:?}; node {} is subject {unique:?}", p.node.index()));
            name = unique;
        }
        let instance_id = scene.next_instance_id();
        let parts = parts.into_iter().map(|m| Mesh { instance_id, ..m }).collect();
        scene.subjects.push(Subject { name, instance_id, parts, motion: SubjectMotion::Rigid(track.track) });
    }

    scene.textures = textures.decode(&buffers, budget)?;
    scene.metadata.warnings = warnings.list;
    scene.validate().map_err(|source| GltfError::Scene { path: path.clone(), source })?;
    Ok(scene)
}

/// What one instance of `prim` is charged to the budget, in triangles; `None` for the
/// primitives [`build_primitive`] skips. Read from the accessor counts, before any data.
/// At least a third of the vertex count is charged, so vertices that no triangle uses
/// (a huge POSITION accessor with three indices) cannot be instanced for free.
fn primitive_cost(prim: &gltf::Primitive) -> Option<u64> {
    let mode = prim.mode();
    if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
        return None;
    }
    let vertices = prim.get(&gltf::Semantic::Positions)?.count() as u64;
    let corners = prim.indices().map_or(vertices, |acc| acc.count() as u64);
    let triangles = if mode == Mode::Triangles { corners / 3 } else { corners.saturating_sub(2) };
    Some(triangles.max(vertices.div_ceil(3)))
}

/// Parses JSON or GLB, rejects unsupported required extensions by name, then validates.
fn parse(bytes: &[u8], path: &Path) -> Result<(gltf::Document, Option<Vec<u8>>), GltfError> {
    let is_glb = bytes.starts_with(b"glTF");
    if is_glb {
        // The gltf crate subtracts the 12-byte header from the declared length unchecked.
        let declared = bytes.get(8..12).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        match declared {
            None => return Err(GltfError::BadGlb { path: path.to_path_buf(), cause: format!("{} bytes is shorter than the 12-byte header", bytes.len()) }),
            Some(n) if n < 12 => return Err(GltfError::BadGlb { path: path.to_path_buf(), cause: format!("declared length {n} is shorter than the header") }),
            Some(_) => {}
        }
    }
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| match e {
        gltf::Error::Deserialize(e) => GltfError::BadJson { path: path.to_path_buf(), cause: e.to_string() },
        other if is_glb => GltfError::BadGlb { path: path.to_path_buf(), cause: other.to_string() },
        other => GltfError::BadJson { path: path.to_path_buf(), cause: other.to_string() },
    })?;
    let gltf::Gltf { document, blob } = gltf;
    let root = document.into_json();
    if let Some(ext) = root.extensions_required.iter().find(|e| !HANDLED_EXTENSIONS.contains(&e.as_str())) {
        return Err(GltfError::UnsupportedExtension { path: path.to_path_buf(), extension: ext.clone() });
    }
    // gltf-json's validation indexes the accessors with each POSITION attribute before it
    // checks that index, so a dangling one must be caught first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let position = prim.attributes.get(&gltf::json::validation::Checked::Valid(gltf::Semantic::Positions));
            if let Some(index) = position.filter(|i| i.value() >= root.accessors.len()) {
                return Err(GltfError::Invalid {
                    path: path.to_path_buf(),
                    cause: format!("mesh {m} primitive {p}: POSITION accessor {} does not exist ({} accessors)", index.value(), root.accessors.len()),
                });
            }
        }
    }
    // The glTF crate validates no animation channel's target node and indexes it unchecked.
    for (a, animation) in root.animations.iter().enumerate() {
        for (c, channel) in animation.channels.iter().enumerate() {
            if channel.target.node.value() >= root.nodes.len() {
                return Err(GltfError::Invalid {
                    path: path.to_path_buf(),
                    cause: format!("animation {a} channel {c}: target node {} does not exist ({} nodes)", channel.target.node.value(), root.nodes.len()),
                });
            }
        }
    }
    let document = gltf::Document::from_json(root).map_err(|e| GltfError::Invalid { path: path.to_path_buf(), cause: e.to_string() })?;
    Ok((document, blob))
}

/// Reads every buffer (GLB BIN chunk, `data:` URI or file) as exactly its declared
/// `byteLength`, which all later range checks use. A buffer file is read only as far as
/// its `byteLength` (a longer file is fine: the rest is never read) and must hold at
/// least that many bytes; a file several buffers name is read once.
pub(crate) fn load_buffers(document: &gltf::Document, mut blob: Option<Vec<u8>>, files: Files, path: &Path, budget: &LoadBudget) -> Result<Buffers, GltfError> {
    enum Source {
        Bytes(Arc<Vec<u8>>),
        File(PathBuf),
    }
    let mut sources = Vec::new();
    // The longest byteLength that names each file: that much of it is read.
    let mut wanted: HashMap<PathBuf, usize> = HashMap::new();
    for buffer in document.buffers() {
        let index = buffer.index();
        let bad = |cause: String| GltfError::BadBuffer { path: path.to_path_buf(), buffer: index, cause };
        let len = buffer.length();
        let source = match buffer.source() {
            gltf::buffer::Source::Bin => Source::Bytes(Arc::new(blob.take().ok_or_else(|| bad("refers to the GLB BIN chunk, which is absent".into()))?)),
            gltf::buffer::Source::Uri(u) => match uri::parse(u).map_err(bad)? {
                UriSource::Data(bytes) => Source::Bytes(Arc::new(bytes)),
                UriSource::File(named) => {
                    let file = files.resolve(&named).map_err(|e| match e {
                        ResolveError::FromMemory => bad(format!("external reference {u:?} in a glTF loaded from memory")),
                        ResolveError::NotFound(file) => GltfError::MissingBuffer { path: path.to_path_buf(), buffer: index, file },
                        ResolveError::Asset(e) => GltfError::Asset(e),
                    })?;
                    budget.check_file_bytes(path, len as u64)?;
                    let longest = wanted.entry(file.clone()).or_insert(0);
                    *longest = (*longest).max(len);
                    Source::File(file)
                }
            },
        };
        sources.push((source, len));
    }
    let mut read: HashMap<PathBuf, Arc<Vec<u8>>> = HashMap::new();
    let mut data = Vec::with_capacity(sources.len());
    for (index, (source, len)) in sources.into_iter().enumerate() {
        let bad = |cause: String| GltfError::BadBuffer { path: path.to_path_buf(), buffer: index, cause };
        let bytes = match source {
            Source::Bytes(bytes) => bytes,
            Source::File(file) => match read.get(&file) {
                Some(bytes) => bytes.clone(),
                None => {
                    let want = wanted.get(&file).copied().unwrap_or(len);
                    let bytes = Arc::new(read_prefix(path, &file, want).map_err(|e| match e {
                        PrefixError::Asset(e) => GltfError::Asset(e),
                        PrefixError::Short(held) => bad(format!("file {} holds {held} bytes but its byteLength is {want}", file.display())),
                    })?);
                    read.insert(file, bytes.clone());
                    bytes
                }
            },
        };
        if bytes.len() < len {
            return Err(bad(format!("holds {} bytes but its byteLength is {len}", bytes.len())));
        }
        data.push(Buffer { bytes, len });
    }
    Ok(Buffers { data })
}

/// Why [`read_prefix`] failed.
enum PrefixError {
    Asset(AssetError),
    /// The file holds only this many bytes.
    Short(u64),
}

/// The first `len` bytes of regular file `file`; never reads more.
fn read_prefix(scene: &Path, file: &Path, len: usize) -> Result<Vec<u8>, PrefixError> {
    let (handle, size) = crate::assets::open_regular(scene, file).map_err(PrefixError::Asset)?;
    if size < len as u64 {
        return Err(PrefixError::Short(size));
    }
    let mut bytes = Vec::with_capacity(len);
    handle
        .take(len as u64)
        .read_to_end(&mut bytes)
        .map_err(|source| PrefixError::Asset(AssetError::Io { scene: scene.to_path_buf(), asset: file.to_path_buf(), source }))?;
    if bytes.len() < len {
        return Err(PrefixError::Short(bytes.len() as u64));
    }
    Ok(bytes)
}

/// A node waiting in the pass-1 walk of the hierarchy.
struct Visit<'a> {
    node: gltf::Node<'a>,
    /// World matrix of its parent at rest.
    parent: Mat4,
    /// Product of its ancestors' rotations.
    parent_rotation: Quat,
    /// The subject (index into the pending list) an animated ancestor put it in.
    owner: Option<usize>,
    depth: usize,
}

/// A top-most animated node found by the pass-1 walk.
struct PendingSubject<'a> {
    node: gltf::Node<'a>,
    /// The subject's name: the node's, or `node_N`.
    name: String,
    channels: animation::NodeChannels,
    /// Rest world matrix of its parent and product of its ancestors' rotations.
    parent: Mat4,
    parent_rotation: Quat,
    /// A mesh lies in its subtree.
    has_mesh: bool,
}

/// Importer warnings in first-seen order, without repeats.
#[derive(Default)]
struct Warnings {
    list: Vec<String>,
    seen: HashSet<String>,
}

impl Warnings {
    fn push(&mut self, w: String) {
        if self.seen.insert(w.clone()) {
            self.list.push(w);
        }
    }
}

/// Builds the world-space mesh of one primitive instance; `None` (with a warning) for
/// primitives that are not triangles or have no positions.
#[allow(clippy::too_many_arguments)]
fn build_primitive(
    reader: &Reader,
    textures: &mut TextureSet,
    warnings: &mut Warnings,
    mesh: &gltf::Mesh,
    prim: &gltf::Primitive,
    world: Mat4,
    name: String,
    label: String,
) -> Result<Option<Mesh>, GltfError> {
    let where_ = || format!("mesh {} primitive {}", mesh.index(), prim.index());
    let mode = prim.mode();
    if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
        warnings.push(format!("{}: mode {mode:?} is not triangles; skipped", where_()));
        return Ok(None);
    }
    let Some(pos_acc) = prim.get(&gltf::Semantic::Positions) else {
        warnings.push(format!("{}: no POSITION attribute; skipped", where_()));
        return Ok(None);
    };
    let local_positions = reader.read_vectors::<3>(&pos_acc, "POSITION")?;
    let n = local_positions.len();
    let same_count = |acc: &gltf::Accessor, semantic: &str| -> Result<(), GltfError> {
        if acc.count() != n {
            return Err(GltfError::BadAccessor {
                path: reader.path.to_path_buf(),
                accessor: acc.index(),
                cause: format!("{semantic} has {} elements but POSITION has {n}", acc.count()),
            });
        }
        Ok(())
    };
    let local_normals = match prim.get(&gltf::Semantic::Normals) {
        Some(acc) => {
            same_count(&acc, "NORMAL")?;
            Some(reader.read_vectors::<3>(&acc, "NORMAL")?)
        }
        None => None,
    };
    let uvs: Vec<Vec2> = match prim.get(&gltf::Semantic::TexCoords(0)) {
        Some(acc) => {
            same_count(&acc, "TEXCOORD_0")?;
            reader.read_vectors::<2>(&acc, "TEXCOORD_0")?.into_iter().map(Vec2::from_array).collect()
        }
        None => Vec::new(),
    };

    let raw_indices = match prim.indices() {
        Some(acc) => {
            let ix = reader.read_indices(&acc)?;
            if let Some(&bad) = ix.iter().find(|&&i| i as usize >= n) {
                return Err(GltfError::IndexOutOfRange { path: reader.path.to_path_buf(), mesh: mesh.index(), primitive: prim.index(), index: bad, vertices: n });
            }
            ix
        }
        None => {
            let n32 = u32::try_from(n).map_err(|_| GltfError::BadAccessor {
                path: reader.path.to_path_buf(),
                accessor: pos_acc.index(),
                cause: format!("{n} vertices exceed the 32-bit index range"),
            })?;
            (0..n32).collect()
        }
    };
    let mut indices = triangle_list(mode, &raw_indices);
    if mode == Mode::Triangles && raw_indices.len() % 3 != 0 {
        warnings.push(format!("{}: {} indices is not a multiple of 3; the last {} dropped", where_(), raw_indices.len(), raw_indices.len() % 3));
    }

    let linear = Mat3::from_mat4(world);
    let det = linear.determinant();
    if det < 0.0 {
        // A mirroring transform turns counter-clockwise triangles clockwise.
        for t in indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
    let positions: Vec<Vec3> = local_positions.iter().map(|p| world.transform_point3(Vec3::from_array(*p))).collect();
    let normal_matrix = linear.inverse().transpose();
    let invertible = det.is_finite() && det.abs() > f32::MIN_POSITIVE && normal_matrix.is_finite();

    let material = build_material(textures, warnings, prim, !uvs.is_empty(), &where_)?;
    let mut out = Mesh { name, label, instance_id: 0, positions, normals: Vec::new(), uvs, indices, material };
    match local_normals {
        Some(normals) if invertible => {
            out.normals = normals.iter().map(|nrm| (normal_matrix * Vec3::from_array(*nrm)).try_normalize().unwrap_or(Vec3::Y)).collect();
        }
        _ => out.compute_normals(),
    }
    Ok(Some(out))
}

/// Converts a strip or fan to a list (glTF 2.0 §3.7.2.1 orderings, which keep the
/// winding) and drops a list's incomplete last triangle. Strip and fan triangles that
/// repeat a vertex (restart padding) are dropped.
fn triangle_list(mode: Mode, ix: &[u32]) -> Vec<u32> {
    match mode {
        Mode::TriangleStrip => {
            let mut out = Vec::with_capacity(ix.len().saturating_sub(2) * 3);
            for (i, w) in ix.windows(3).enumerate() {
                let t = if i % 2 == 0 { [w[0], w[1], w[2]] } else { [w[0], w[2], w[1]] };
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    out.extend_from_slice(&t);
                }
            }
            out
        }
        Mode::TriangleFan => {
            let Some((&first, rest)) = ix.split_first() else { return Vec::new() };
            let mut out = Vec::with_capacity(rest.len().saturating_sub(1) * 3);
            for w in rest.windows(2) {
                let t = [w[0], w[1], first];
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    out.extend_from_slice(&t);
                }
            }
            out
        }
        _ => ix[..ix.len() / 3 * 3].to_vec(),
    }
}

fn build_material(
    textures: &mut TextureSet,
    warnings: &mut Warnings,
    prim: &gltf::Primitive,
    has_uvs: bool,
    where_: &dyn Fn() -> String,
) -> Result<Material, GltfError> {
    let m = prim.material();
    let pbr = m.pbr_metallic_roughness();
    let strength = m.emissive_strength().unwrap_or(1.0);
    let emissive = m.emissive_factor().map(|c| c * strength);
    let mut base_color_texture = None;
    if let Some(info) = pbr.base_color_texture() {
        let label = m.name().map_or_else(|| "default material".to_string(), |n| format!("material {n:?}"));
        if info.tex_coord() != 0 {
            warnings.push(format!("{label}: base-color texture uses TEXCOORD_{}; only TEXCOORD_0 is read, texture ignored", info.tex_coord()));
        } else if !has_uvs {
            warnings.push(format!("{}: {label} has a base-color texture but the primitive has no TEXCOORD_0; texture ignored", where_()));
        } else {
            base_color_texture = Some(textures.request(info.texture().source().index())?);
        }
    }
    Ok(Material {
        name: m.name().unwrap_or_default().to_string(),
        base_color: pbr.base_color_factor(),
        base_color_texture,
        emissive,
        double_sided: m.double_sided(),
    })
}

/// Adds the start pose of a perspective camera at a node: its world position and the
/// yaw / pitch of its world −Z axis (roll dropped).
fn start_pose(document: &gltf::Document, camera: usize, node: usize, world: Mat4, scene: &mut Scene, warnings: &mut Warnings) {
    let perspective = document.as_json().cameras.get(camera).is_some_and(|c| {
        matches!(c.type_, gltf::json::validation::Checked::Valid(gltf::json::camera::Type::Perspective)) && c.perspective.is_some()
    });
    if !perspective {
        warnings.push(format!("node {node}: camera {camera} is not a perspective camera; not used as a start pose"));
        return;
    }
    let position = world.transform_point3(Vec3::ZERO);
    let dir = world.transform_vector3(Vec3::NEG_Z);
    match Pose5::looking_along(position, dir).filter(|p| p.position.is_finite() && p.yaw.is_finite() && p.pitch.is_finite()) {
        Some(pose) => scene.start_poses.push(pose),
        None => warnings.push(format!("node {node}: camera {camera} has a degenerate transform; not used as a start pose")),
    }
}
