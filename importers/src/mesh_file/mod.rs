//! Mesh files: STL (binary and ASCII), Wavefront OBJ with its MTL, PLY and COLLADA
//! (`.dae`), as scenes and as the link meshes of URDF rigs (docs/architecture.md § Mesh
//! files).
//!
//! Each reader turns a file into [`Part`]s in the file's own coordinates; this module
//! converts them through one [`SourceFrame`], charges the load's [`LoadBudget`], decodes
//! base-colour textures under the asset root and builds the scene. COLLADA declares its
//! frame (`<unit meter>`, `<up_axis>`); STL, OBJ and PLY say nothing of units or up axis,
//! so they are read in a frame the caller gives: as scenes ([`load_with_options`]) meters,
//! OBJ and PLY +Y up (what Blender's OBJ exporter and the Stanford scans write), STL +Z up
//! (CAD tools and slicers); as URDF link meshes ([`load_in_frame`]) the link's own frame,
//! +Z up in meters, as ROS reads them.
//!
//! Every count a file declares is checked against the budget before the data it sizes is
//! built (a binary STL's triangle count against its length, an OBJ's faces by a pre-scan
//! of its lines, a PLY header's element counts, COLLADA's primitive counts).

mod dae;
mod obj;
mod ply;
mod stl;

use std::path::{Path, PathBuf};

use gait_runtime::scene::{Material, Mesh, SceneError, SceneMetadata};
use gait_runtime::{Scene, SourceFrame, UpAxis};
use glam::{Vec2, Vec3};

use crate::{AssetError, AssetRoot, LimitError, LoadBudget, LoadOptions};

/// A mesh file format this module reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Stereolithography, binary or ASCII: triangles, no colour.
    Stl,
    /// Wavefront OBJ, with the MTL files it names (diffuse colour and texture).
    Obj,
    /// Polygon File Format (Stanford), ASCII or binary: vertices, faces, vertex colours.
    Ply,
    /// COLLADA 1.4/1.5 (`.dae`): geometry, the node hierarchy's transforms, `<unit>`,
    /// `<up_axis>`, materials' diffuse colour and texture.
    Collada,
}

impl MeshFormat {
    /// The format of a file extension (any case), if it is one of these.
    pub fn from_extension(ext: &str) -> Option<Self> {
        match ext.to_ascii_lowercase().as_str() {
            "stl" => Some(Self::Stl),
            "obj" => Some(Self::Obj),
            "ply" => Some(Self::Ply),
            "dae" => Some(Self::Collada),
            _ => None,
        }
    }

    /// The format of `path`'s extension.
    pub fn of_path(path: &Path) -> Option<Self> {
        path.extension().and_then(|e| e.to_str()).and_then(Self::from_extension)
    }

    /// The format's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Stl => "STL",
            Self::Obj => "OBJ",
            Self::Ply => "PLY",
            Self::Collada => "COLLADA",
        }
    }

    /// The frame a scene file of this format is read in when it declares none (meters;
    /// OBJ and PLY +Y up, STL +Z up).
    pub fn scene_frame(self) -> SourceFrame {
        match self {
            Self::Stl => SourceFrame { up_axis: UpAxis::Z, meters_per_unit: 1.0 },
            Self::Obj | Self::Ply | Self::Collada => SourceFrame::WORLD,
        }
    }
}

/// Why a mesh file could not be loaded. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum MeshFileError {
    /// The file is not valid in its format.
    #[error("{}: not a valid {format} file: {cause}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The format's name.
        format: &'static str,
        /// What is wrong, with the line or element where the reader says.
        cause: String,
    },
    /// The file holds no triangle.
    #[error("{}: the {format} file holds no triangles", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
        /// The format's name.
        format: &'static str,
    },
    /// The extension is none of [`MeshFormat`]'s.
    #[error("{}: not a mesh file (expected .stl, .obj, .ply or .dae)", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The load would exceed one of its limits.
    #[error(transparent)]
    Limit(#[from] LimitError),
    /// The file, or an MTL file or texture it names, may not or cannot be read.
    #[error(transparent)]
    Asset(#[from] AssetError),
    /// The geometry read is not a valid scene (an index past the vertices, a NaN).
    #[error("{}: {source}", path.display())]
    Scene {
        /// The file.
        path: PathBuf,
        /// The problem.
        source: SceneError,
    },
}

/// One mesh as a reader found it, in the file's coordinates (node transforms applied).
#[derive(Clone, Debug, Default)]
struct Part {
    name: String,
    positions: Vec<Vec3>,
    /// Texture coordinates, one per position, or empty.
    uvs: Vec<Vec2>,
    /// Triangles, counter-clockwise front faces.
    indices: Vec<u32>,
    /// Linear RGBA base colour.
    color: [f32; 4],
    /// A base-colour texture, as named (relative to the file's folder), if any.
    texture: Option<String>,
}

/// What a reader found.
#[derive(Debug, Default)]
struct Parsed {
    parts: Vec<Part>,
    /// The frame the file declares (COLLADA), if any.
    frame: Option<SourceFrame>,
    warnings: Vec<String>,
}

/// What a reader works with: the file's name, its asset root (for the files it names)
/// and the load's budget.
struct Reader<'a> {
    path: &'a Path,
    format: MeshFormat,
    root: &'a AssetRoot,
    budget: &'a mut LoadBudget,
}

impl Reader<'_> {
    fn invalid(&self, cause: impl Into<String>) -> MeshFileError {
        MeshFileError::Parse { path: self.path.to_path_buf(), format: self.format.name(), cause: cause.into() }
    }

    /// Reads a file the mesh file names (an MTL file), under the asset root and
    /// `max_file_bytes`.
    fn read_named(&self, name: &str) -> Result<Vec<u8>, AssetError> {
        let file = self.root.resolve(self.root.scene_folder(), name)?;
        self.root.read(&file, self.budget.limits().max_file_bytes)
    }
}

/// Loads the mesh file at `path` as a scene under `options`, in its format's
/// [`MeshFormat::scene_frame`] unless the file declares its own.
pub fn load_with_options(path: &Path, options: &LoadOptions) -> Result<Scene, MeshFileError> {
    let format = format_of(path)?;
    load(path, format, options, format.scene_frame())
}

/// Loads the mesh file at `path` under `options`, reading coordinates in `frame` unless
/// the file declares its own (COLLADA's `<unit>` and `<up_axis>`). The scene is in
/// world coordinates (+Y up, meters) and named after the file's stem.
pub fn load_in_frame(path: &Path, options: &LoadOptions, frame: SourceFrame) -> Result<Scene, MeshFileError> {
    load(path, format_of(path)?, options, frame)
}

fn format_of(path: &Path) -> Result<MeshFormat, MeshFileError> {
    MeshFormat::of_path(path).ok_or_else(|| MeshFileError::UnknownFormat { path: path.to_path_buf() })
}

/// [`load_in_frame`] of a file of `format`.
fn load(path: &Path, format: MeshFormat, options: &LoadOptions, frame: SourceFrame) -> Result<Scene, MeshFileError> {
    let mut budget = LoadBudget::new(options.limits);
    let max = options.limits.max_file_bytes;
    let root = AssetRoot::for_scene(path, options.assets, options.asset_root.as_deref())?;
    let (handle, size) = crate::assets::open_regular(path, path)?;
    budget.check_file_bytes(path, size)?;
    let bytes = crate::assets::read_at_most(handle, size, max)
        .map_err(|source| AssetError::Io { scene: path.to_path_buf(), asset: path.to_path_buf(), source })?
        .ok_or(LimitError { file: path.to_path_buf(), limit: crate::Limit::FileBytes, needed: max.saturating_add(1), max })?;
    let mut reader = Reader { path, format, root: &root, budget: &mut budget };
    let parsed = match format {
        MeshFormat::Stl => stl::read(&bytes, &mut reader)?,
        MeshFormat::Obj => obj::read(&bytes, &mut reader)?,
        MeshFormat::Ply => ply::read(&bytes, &mut reader)?,
        MeshFormat::Collada => dae::read(&bytes, &mut reader)?,
    };
    build(parsed, frame, &mut reader)
}

/// The scene of `parsed`: positions through the frame, normals computed, textures decoded.
fn build(parsed: Parsed, frame: SourceFrame, reader: &mut Reader<'_>) -> Result<Scene, MeshFileError> {
    let path = reader.path;
    let frame = parsed.frame.unwrap_or(frame);
    let to_world = frame.to_world_f32();
    let metadata = SceneMetadata {
        name: path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        source: path.display().to_string(),
        unit_scale: frame.meters_per_unit as f32,
        warnings: parsed.warnings,
    };
    let mut scene = Scene::new(metadata);
    let mut textures: Vec<(String, Option<gait_runtime::TextureId>)> = Vec::new();
    for part in parsed.parts {
        if part.indices.is_empty() {
            continue;
        }
        let texture = match &part.texture {
            Some(name) if !part.uvs.is_empty() => match textures.iter().find(|(n, _)| n == name) {
                Some((_, id)) => *id,
                None => {
                    let id = match read_texture(reader, name)? {
                        Ok(t) => Some(scene.add_texture(t)),
                        Err(cause) => {
                            scene.metadata.warnings.push(format!("{}: texture {name:?} not used: {cause}", part.name));
                            None
                        }
                    };
                    textures.push((name.clone(), id));
                    id
                }
            },
            _ => None,
        };
        let mut mesh = Mesh {
            name: part.name,
            label: String::new(),
            instance_id: u32::try_from(scene.meshes.len() + 1).map_err(|_| reader.invalid("more meshes than 32-bit instance ids can number"))?,
            positions: part.positions.iter().map(|&p| to_world.transform_point3(p)).collect(),
            normals: Vec::new(),
            uvs: part.uvs,
            indices: part.indices,
            material: Material { base_color: part.color, base_color_texture: texture, ..Material::default() },
        };
        mesh.compute_normals();
        scene.meshes.push(mesh);
    }
    if scene.meshes.is_empty() {
        return Err(MeshFileError::Empty { path: path.to_path_buf(), format: reader.format.name() });
    }
    scene.validate().map_err(|source| MeshFileError::Scene { path: path.to_path_buf(), source })?;
    Ok(scene)
}

/// Reads and decodes the texture `name` names under the asset root. The outer `Err` is
/// a load limit or a refused asset; the inner one a texture that cannot be read or
/// decoded (a warning).
fn read_texture(reader: &mut Reader<'_>, name: &str) -> Result<Result<gait_runtime::Texture, String>, MeshFileError> {
    let bytes = match reader.read_named(name) {
        Ok(b) => b,
        Err(e @ AssetError::OutsideRoot { .. }) => return Err(e.into()),
        Err(e) => return Ok(Err(e.to_string())),
    };
    let file_name = Path::new(name).file_name().and_then(|n| n.to_str()).unwrap_or(name).to_string();
    Ok(crate::texture::decode(&bytes, file_name, reader.path, reader.budget)?)
}

/// sRGB-encoded `c` (0..=1) in linear light.
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The fan triangulation of a polygon of `n` corners starting at `first`.
fn fan(first: u32, n: u32, out: &mut Vec<u32>) {
    for k in 1..n.saturating_sub(1) {
        out.extend([first, first + k, first + k + 1]);
    }
}
