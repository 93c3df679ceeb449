//! The scene model: triangle meshes in world space, materials, textures, the camera
//! domain and metadata. World: right-handed, +Y up, meters.
//!
//! Importers (`gait-importers`) and hosts (through the C ABI) build a [`Scene`]; the
//! renderer, the collision structure and the planners read it.

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::camera::Pose5;
use crate::subject::Subject;
use crate::roles::{infer_roles, Role, RoleOverride, RoleRules, SceneRoles};

/// Default distance in meters by which the camera domain is kept inside the scene bounds.
pub const DEFAULT_DOMAIN_MARGIN: f32 = 0.25;

/// Structural problems of a scene that was built in memory.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SceneError {
    /// A triangle index refers past the end of the vertex arrays.
    #[error("mesh {mesh} ({name}): index {index} is out of range for {vertices} vertices")]
    IndexOutOfRange { mesh: usize, name: String, index: u32, vertices: usize },
    /// Index count not a multiple of 3.
    #[error("mesh {mesh} ({name}): {count} indices is not a multiple of 3")]
    NotTriangles { mesh: usize, name: String, count: usize },
    /// Per-vertex arrays of different lengths.
    #[error("mesh {mesh} ({name}): {attribute} has {got} entries, expected {expected}")]
    AttributeLength { mesh: usize, name: String, attribute: &'static str, got: usize, expected: usize },
    /// NaN or infinite coordinates.
    #[error("mesh {mesh} ({name}): non-finite {attribute}")]
    NonFinite { mesh: usize, name: String, attribute: &'static str },
    /// A material refers to a texture the scene does not hold.
    #[error("mesh {mesh} ({name}): texture {texture} does not exist ({count} textures)")]
    MissingTexture { mesh: usize, name: String, texture: u32, count: usize },
    /// Texture byte size does not match width × height × 4.
    #[error("texture {texture} ({name}): {got} bytes, expected {expected} for {width}x{height} RGBA8")]
    TextureSize { texture: usize, name: String, got: usize, expected: usize, width: u32, height: u32 },
    /// A domain whose min exceeds its max on some axis.
    #[error("camera domain is empty: min {min:?} exceeds max {max:?}")]
    EmptyDomain { min: [f32; 3], max: [f32; 3] },
}

pub use crate::aabb::Aabb;

/// Index of a texture in [`Scene::textures`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct TextureId(pub u32);

/// An RGBA8 image, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Human-readable name (file name or generator name).
    pub name: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes, RGBA, row-major, top row first.
    pub rgba8: Vec<u8>,
    /// True when the bytes are sRGB-encoded (base-color textures are); false for linear data.
    pub srgb: bool,
}

/// Surface appearance of a mesh. Colors are linear RGB(A), not sRGB.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Material name from the source file, or empty.
    pub name: String,
    /// Linear RGBA base color factor, multiplied with the texture when there is one.
    pub base_color: [f32; 4],
    /// Optional base-color texture, sampled with the mesh's UVs (texcoord 0).
    pub base_color_texture: Option<TextureId>,
    /// Linear RGB emitted radiance (0 for none); lamps and windows glow with it.
    pub emissive: [f32; 3],
    /// When false, back faces are culled.
    pub double_sided: bool,
}

impl Default for Material {
    fn default() -> Self {
        Self { name: String::new(), base_color: [0.8, 0.8, 0.8, 1.0], base_color_texture: None, emissive: [0.0; 3], double_sided: false }
    }
}

impl Material {
    /// A plain material of linear RGB `color`.
    pub fn from_color(color: [f32; 3]) -> Self {
        Self { base_color: [color[0], color[1], color[2], 1.0], ..Self::default() }
    }
}

/// A triangle mesh already placed in world space (meters, +Y up).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Name from the source (node/mesh name), for messages.
    pub name: String,
    /// Semantic label: "sofa", "wall", "floor", ... (empty when unknown).
    pub label: String,
    /// Instance id, written into the renderer's id buffer; unique per mesh in a scene
    /// unless meshes belong to one object. 0 is reserved for "nothing".
    pub instance_id: u32,
    /// Vertex positions, world space, meters.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, world space (same length as `positions`).
    pub normals: Vec<Vec3>,
    /// Texture coordinates (texcoord 0), same length as `positions`, or empty.
    pub uvs: Vec<Vec2>,
    /// Triangle list, counter-clockwise front faces, three indices per triangle.
    pub indices: Vec<u32>,
    /// Appearance.
    pub material: Material,
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// World-space bounds of the vertices referenced by the mesh.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.positions.iter().copied())
    }

    /// Area-weighted vertex normals from the triangles (for sources that have none).
    /// Vertices on no triangle, or only on degenerate ones, get +Y.
    pub fn compute_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.positions.len()];
        for t in self.indices.chunks_exact(3) {
            let (a, b, c) = (t[0] as usize, t[1] as usize, t[2] as usize);
            if a >= acc.len() || b >= acc.len() || c >= acc.len() {
                continue;
            }
            let n = (self.positions[b] - self.positions[a]).cross(self.positions[c] - self.positions[a]);
            acc[a] += n;
            acc[b] += n;
            acc[c] += n;
        }
        self.normals = acc.into_iter().map(|n| n.try_normalize().unwrap_or(Vec3::Y)).collect();
    }
}

/// Where a scene came from and how it was converted.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneMetadata {
    /// Display name (file stem or builtin name).
    pub name: String,
    /// Source: a path, or `builtin:NAME?seed=N`, or "host" for meshes pushed by an engine.
    pub source: String,
    /// Scale applied to the source units to reach meters (1 for glTF).
    pub unit_scale: f32,
    /// Non-fatal importer findings (unsupported extensions, skipped primitives, ...).
    pub warnings: Vec<String>,
}

/// A scene ready to render: world-space meshes, shared textures, candidate start poses.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Name, source, unit scale and warnings.
    pub metadata: SceneMetadata,
    /// Triangle meshes in world space.
    pub meshes: Vec<Mesh>,
    /// Textures referenced by materials through [`TextureId`].
    pub textures: Vec<Texture>,
    /// Camera poses suggested by the source (glTF / USD cameras, builtin viewpoints).
    pub start_poses: Vec<Pose5>,
    /// Moving subjects (animated nodes, the built-in figure, host paths): drawn at each
    /// view's time, not part of [`Scene::meshes`] nor of the collision world.
    pub subjects: Vec<Subject>,
    domain_override: Option<Aabb>,
    role_overrides: Vec<RoleOverride>,
}


/// Grid of positions in [`Scene::fingerprint`], meters (0.1 mm): far below anything a
/// camera sees, far above the rounding of a unit or up-axis conversion.
pub const FINGERPRINT_POSITION_STEP_M: f32 = 1e-4;
/// Grid of normal components in [`Scene::fingerprint`] (unit vectors).
pub const FINGERPRINT_NORMAL_STEP: f32 = 1e-3;

impl Scene {
    /// An empty scene with the given metadata.
    pub fn new(metadata: SceneMetadata) -> Self {
        Self { metadata, meshes: Vec::new(), textures: Vec::new(), start_poses: Vec::new(), subjects: Vec::new(), domain_override: None, role_overrides: Vec::new() }
    }

    /// Adds a texture and returns its id.
    pub fn add_texture(&mut self, texture: Texture) -> TextureId {
        self.textures.push(texture);
        TextureId(self.textures.len() as u32 - 1)
    }

    /// World-space bounds of all meshes.
    pub fn bounds(&self) -> Aabb {
        self.meshes.iter().fold(Aabb::EMPTY, |b, m| b.union(m.bounds()))
    }

    /// Total triangle count.
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(Mesh::triangle_count).sum()
    }

    /// Total vertex count.
    pub fn vertex_count(&self) -> usize {
        self.meshes.iter().map(|m| m.positions.len()).sum()
    }

    /// Number of distinct materials (by value).
    pub fn material_count(&self) -> usize {
        let mut seen: Vec<&Material> = Vec::new();
        for m in &self.meshes {
            if !seen.contains(&&m.material) {
                seen.push(&m.material);
            }
        }
        seen.len()
    }

    /// The box the camera may occupy: the override if one was set, else the scene bounds
    /// shrunk by [`DEFAULT_DOMAIN_MARGIN`] (a room's interior, away from walls, floor and
    /// ceiling).
    pub fn camera_domain(&self) -> Aabb {
        self.domain_override.unwrap_or_else(|| self.bounds().shrunk(DEFAULT_DOMAIN_MARGIN))
    }

    /// Replaces the camera domain (meters, world space); `None` restores the default.
    pub fn set_camera_domain(&mut self, domain: Option<Aabb>) -> Result<(), SceneError> {
        if let Some(d) = domain {
            if d.is_empty() {
                return Err(SceneError::EmptyDomain { min: d.min.into(), max: d.max.into() });
            }
        }
        self.domain_override = domain;
        Ok(())
    }

    /// Gives every mesh whose name, label or `id:N` matches `selector` the role `role`
    /// (docs/architecture.md § Roles); later calls win. Returns how many meshes it
    /// selects now (0 is not an error: meshes may be added later).
    pub fn set_role(&mut self, selector: &str, role: Role) -> usize {
        let o = RoleOverride { selector: selector.to_string(), role };
        let n = self.meshes.iter().filter(|m| o.selects(m)).count();
        self.role_overrides.push(o);
        n
    }

    /// Applies a role file's assignments ([`crate::roles::RoleFile`]), after any given
    /// before; returns how many meshes they select now.
    pub fn apply_role_file(&mut self, file: &crate::roles::RoleFile) -> usize {
        file.overrides().into_iter().map(|o| self.set_role(&o.selector, o.role)).sum()
    }

    /// The host's role overrides, in the order given.
    pub fn role_overrides(&self) -> &[RoleOverride] {
        &self.role_overrides
    }

    /// The role of every instance: host overrides over names over geometry
    /// ([`crate::roles::infer_roles`] with default rules).
    pub fn roles(&self) -> SceneRoles {
        infer_roles(self, &RoleRules::default(), &self.role_overrides)
    }

    /// Checks indices, attribute lengths, finiteness and texture references.
    pub fn validate(&self) -> Result<(), SceneError> {
        for (i, t) in self.textures.iter().enumerate() {
            let expected = t.width as usize * t.height as usize * 4;
            if t.rgba8.len() != expected {
                return Err(SceneError::TextureSize { texture: i, name: t.name.clone(), got: t.rgba8.len(), expected, width: t.width, height: t.height });
            }
        }
        for (i, m) in self.meshes.iter().enumerate() {
            self.validate_mesh(i, m)?;
        }
        for (s, subject) in self.subjects.iter().enumerate() {
            for m in &subject.parts {
                self.validate_mesh(self.meshes.len() + s, m)?;
            }
        }
        Ok(())
    }

    /// The checks of [`Scene::validate`] for one mesh (`i` names it in errors).
    fn validate_mesh(&self, i: usize, m: &Mesh) -> Result<(), SceneError> {
        let name = || m.name.clone();
        let n = m.positions.len();
        if m.indices.len() % 3 != 0 {
            return Err(SceneError::NotTriangles { mesh: i, name: name(), count: m.indices.len() });
        }
        if let Some(&index) = m.indices.iter().find(|&&ix| ix as usize >= n) {
            return Err(SceneError::IndexOutOfRange { mesh: i, name: name(), index, vertices: n });
        }
        if m.normals.len() != n {
            return Err(SceneError::AttributeLength { mesh: i, name: name(), attribute: "normals", got: m.normals.len(), expected: n });
        }
        if !m.uvs.is_empty() && m.uvs.len() != n {
            return Err(SceneError::AttributeLength { mesh: i, name: name(), attribute: "uvs", got: m.uvs.len(), expected: n });
        }
        if !m.positions.iter().all(|p| p.is_finite()) {
            return Err(SceneError::NonFinite { mesh: i, name: name(), attribute: "positions" });
        }
        if !m.normals.iter().all(|p| p.is_finite()) {
            return Err(SceneError::NonFinite { mesh: i, name: name(), attribute: "normals" });
        }
        if let Some(TextureId(t)) = m.material.base_color_texture {
            if t as usize >= self.textures.len() {
                return Err(SceneError::MissingTexture { mesh: i, name: name(), texture: t, count: self.textures.len() });
            }
        }
        Ok(())
    }

    /// The next free instance id: one above every mesh's and subject's.
    pub fn next_instance_id(&self) -> u32 {
        self.meshes.iter().map(|m| m.instance_id).chain(self.subjects.iter().map(|s| s.instance_id)).max().unwrap_or(0).saturating_add(1)
    }

    /// Stable content hash (BLAKE3, hex) of geometry, labels, instance ids, materials and
    /// texture pixels, in mesh order. Names, source, warnings and moving subjects are not
    /// part of it, so a renamed or moved file keeps its fingerprint, and a policy trained on
    /// a room still fits it whoever walks through. Positions are hashed on a grid of
    /// [`FINGERPRINT_POSITION_STEP_M`] and normals on one of [`FINGERPRINT_NORMAL_STEP`],
    /// so the same scene authored Z-up in centimeters and Y-up in meters, whose world
    /// coordinates differ in the last bits after conversion, has one fingerprint
    /// (docs/architecture.md § Conventions); every other number is hashed as its
    /// little-endian bit pattern, so it is identical across runs and machines.
    pub fn fingerprint(&self) -> String {
        let mut h = blake3::Hasher::new();
        let f32s = |h: &mut blake3::Hasher, v: &[f32]| {
            for x in v {
                h.update(&x.to_le_bytes());
            }
        };
        let grid = |h: &mut blake3::Hasher, v: &[Vec3], step: f32| {
            for x in v.iter().flat_map(|p| p.to_array()) {
                // `+ 0.0` folds −0 into 0, which the grid cannot tell apart.
                h.update(&(((x / step).round() + 0.0) as i64).to_le_bytes());
            }
        };
        h.update(b"gait-scene-v2");
        h.update(&(self.meshes.len() as u64).to_le_bytes());
        for m in &self.meshes {
            h.update(&(m.label.len() as u64).to_le_bytes());
            h.update(m.label.as_bytes());
            h.update(&m.instance_id.to_le_bytes());
            for (tag, arr, step) in [(b'p', &m.positions, FINGERPRINT_POSITION_STEP_M), (b'n', &m.normals, FINGERPRINT_NORMAL_STEP)] {
                h.update(&[tag]);
                h.update(&(arr.len() as u64).to_le_bytes());
                grid(&mut h, arr, step);
            }
            h.update(b"u");
            h.update(&(m.uvs.len() as u64).to_le_bytes());
            for uv in &m.uvs {
                f32s(&mut h, &uv.to_array());
            }
            h.update(b"i");
            h.update(&(m.indices.len() as u64).to_le_bytes());
            for ix in &m.indices {
                h.update(&ix.to_le_bytes());
            }
            let mat = &m.material;
            f32s(&mut h, &mat.base_color);
            f32s(&mut h, &mat.emissive);
            h.update(&[mat.double_sided as u8]);
            h.update(&mat.base_color_texture.map_or(u32::MAX, |t| t.0).to_le_bytes());
        }
        h.update(&(self.textures.len() as u64).to_le_bytes());
        for t in &self.textures {
            h.update(&t.width.to_le_bytes());
            h.update(&t.height.to_le_bytes());
            h.update(&[t.srgb as u8]);
            h.update(&t.rgba8);
        }
        h.finalize().to_hex().to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle_scene() -> Scene {
        let mut s = Scene::new(SceneMetadata { name: "t".into(), source: "test".into(), unit_scale: 1.0, warnings: vec![] });
        let mut m = Mesh {
            name: "tri".into(),
            label: "floor".into(),
            instance_id: 1,
            positions: vec![Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, -2.0)],
            normals: vec![],
            uvs: vec![],
            indices: vec![0, 1, 2],
            material: Material::from_color([0.5, 0.4, 0.3]),
        };
        m.compute_normals();
        s.meshes.push(m);
        s
    }

    #[test]
    fn computed_normals_follow_counter_clockwise_winding() {
        let s = triangle_scene();
        for n in &s.meshes[0].normals {
            assert!((*n - Vec3::Y).length() < 1e-6, "{n:?}");
        }
    }

    #[test]
    fn fingerprint_is_stable_and_sensitive() {
        let a = triangle_scene();
        let mut b = triangle_scene();
        b.metadata.name = "renamed".into();
        assert_eq!(a.fingerprint(), b.fingerprint());
        assert_eq!(a.fingerprint().len(), 64);
        b.meshes[0].positions[1].x += 1e-3;
        assert_ne!(a.fingerprint(), b.fingerprint());
        let mut c = triangle_scene();
        c.meshes[0].material.base_color[0] = 0.6;
        assert_ne!(a.fingerprint(), c.fingerprint());
    }

    #[test]
    fn validate_reports_bad_indices_and_textures() {
        let mut s = triangle_scene();
        assert_eq!(s.validate(), Ok(()));
        s.meshes[0].indices[2] = 7;
        assert!(matches!(s.validate(), Err(SceneError::IndexOutOfRange { index: 7, .. })));
        let mut s = triangle_scene();
        s.meshes[0].material.base_color_texture = Some(TextureId(0));
        assert!(matches!(s.validate(), Err(SceneError::MissingTexture { .. })));
        s.add_texture(Texture { name: "x".into(), width: 2, height: 2, rgba8: vec![0; 15], srgb: true });
        assert!(matches!(s.validate(), Err(SceneError::TextureSize { .. })));
    }

    #[test]
    fn domain_defaults_to_shrunk_bounds_and_can_be_overridden() {
        let mut s = triangle_scene();
        let b = s.bounds();
        assert_eq!(b.min, Vec3::new(0.0, 0.0, -2.0));
        let d = s.camera_domain();
        assert!((d.min.x - 0.25).abs() < 1e-6 && (d.max.x - 1.75).abs() < 1e-6);
        assert_eq!(d.min.y, 0.0); // flat axis collapses to its center
        let o = Aabb::from_corners(Vec3::splat(-1.0), Vec3::splat(1.0));
        s.set_camera_domain(Some(o)).unwrap();
        assert_eq!(s.camera_domain(), o);
        assert!(s.set_camera_domain(Some(Aabb::EMPTY)).is_err());
    }
}
