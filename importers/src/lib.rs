//! # gait-importers
//!
//! Every scene file format, in and out, and the built-in procedural scenes. Everything
//! here produces a [`gait_runtime::Scene`] in +Y-up meters.
//!
//! [`load_scene`] is the one entry point most hosts need: it takes a path (`.gltf`,
//! `.glb`, `.usd`, `.usda`, `.usdc`, `.usdz`, `.obj`, `.stl`, `.ply`, `.dae`) or a built-in name (`builtin:apartment`,
//! `builtin:room?seed=7`).

use std::path::{Path, PathBuf};

use gait_runtime::Scene;

pub mod assets;
pub mod builtin;
pub mod gltf;
pub mod limits;
pub mod mesh_file;
mod texture;
pub mod urdf;
pub mod usd;

pub use assets::{root_folder, AssetAccess, AssetError, AssetRoot};
pub use limits::{Limit, LimitError, LoadBudget, LoadLimits};
pub use mesh_file::{MeshFileError, MeshFormat};

/// How one scene load may read and how much it may build: the one options object every
/// host (CLI, C ABI, Python) fills in (docs/architecture.md § Hardening).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Size budgets, checked as the scene grows.
    pub limits: LoadLimits,
    /// Which files besides the scene file it may read.
    pub assets: AssetAccess,
    /// The folder its assets must lie in (an asset library's root), which must hold the
    /// scene file. Default none: the working directory when the scene lies under it,
    /// else the scene file's folder ([`root_folder`]).
    pub asset_root: Option<PathBuf>,
}

/// Why a scene could not be loaded. Every variant names the file (or builtin name) and
/// the cause.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// A glTF / GLB file failed to load.
    #[error(transparent)]
    Gltf(#[from] gltf::GltfError),
    /// A USD layer or package failed to load.
    #[error(transparent)]
    Usd(#[from] usd::UsdError),
    /// An STL, OBJ, PLY or COLLADA file failed to load.
    #[error(transparent)]
    MeshFile(#[from] mesh_file::MeshFileError),
    /// A `builtin:` name was not understood.
    #[error(transparent)]
    Builtin(#[from] builtin::BuiltinError),
    /// The extension is none we read.
    #[error("{}: unknown scene format (expected .gltf, .glb, .usd, .usda, .usdc, .usdz, .obj, .stl, .ply, .dae or builtin:NAME)", path.display())]
    UnknownFormat {
        /// The path as given.
        path: PathBuf,
    },
    /// The load would exceed one of its [`LoadLimits`].
    #[error(transparent)]
    Limit(#[from] LimitError),
    /// The scene names an asset it may not read.
    #[error(transparent)]
    Asset(#[from] AssetError),
    /// The role sidecar beside the scene could not be read.
    #[error(transparent)]
    Roles(#[from] gait_runtime::roles::RoleFileError),
}

/// The role sidecar of a scene file: `room.gltf` → `room.gltf.roles.json`
/// (docs/architecture.md § Roles).
pub fn role_sidecar(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".roles.json");
    PathBuf::from(name)
}

/// Loads a scene from a file path or a `builtin:NAME[?seed=N]` name with the default
/// [`LoadOptions`]. A file's role sidecar ([`role_sidecar`]), when it exists, sets the
/// roles it names.
pub fn load_scene(spec: &str) -> Result<Scene, ImportError> {
    load_scene_with(spec, &LoadOptions::default())
}

/// [`load_scene`] under explicit [`LoadOptions`].
pub fn load_scene_with(spec: &str, options: &LoadOptions) -> Result<Scene, ImportError> {
    if let Some(rest) = spec.strip_prefix("builtin:") {
        return Ok(builtin::load(rest)?);
    }
    let path = Path::new(spec);
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let mut scene = match ext.as_deref() {
        Some("gltf" | "glb") => gltf::load_with_options(path, options)?,
        Some("usd" | "usda" | "usdc" | "usdz") => usd::load_with_options(path, options)?,
        Some(e) if MeshFormat::from_extension(e).is_some() => mesh_file::load_with_options(path, options)?,
        _ => return Err(ImportError::UnknownFormat { path: path.to_path_buf() }),
    };
    // Roles the asset's author wrote down beat what the runtime infers.
    let sidecar = role_sidecar(path);
    if sidecar.is_file() {
        scene.apply_role_file(&gait_runtime::roles::RoleFile::load(&sidecar)?);
    }
    Ok(scene)
}
