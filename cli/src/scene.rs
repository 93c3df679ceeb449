//! Loading the scene a command names: its load limits and asset access (`--max-*`,
//! `--asset-root`, `--allow-outside-assets`), its kind (`--scene-kind`) and the host's role overrides
//! (`--roles FILE`).

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use gait_importers::{AssetAccess, LoadLimits, LoadOptions};
use gait_runtime::roles::{RoleFile, RoleOverride};
use gait_runtime::{Scene, SceneKind};

fn parse_kind(s: &str) -> Result<SceneKind, String> {
    SceneKind::from_name(s).ok_or_else(|| format!("unknown scene kind {s:?} (interior, object or open)"))
}

/// How a scene file is read (docs/architecture.md § Hardening); every default is
/// [`LoadLimits::default`] and assets only under the asset root
/// ([`gait_importers::root_folder`]).
#[derive(Args, Clone, Debug)]
pub struct LoadArgs {
    /// The folder the scene's assets must lie in (an asset library's root; it must hold
    /// the scene). Default: the working directory when the scene lies under it (not `/`
    /// or the home directory), else the scene's folder.
    #[arg(long, value_name = "DIR")]
    asset_root: Option<PathBuf>,
    /// Let the scene read files outside the asset root (absolute paths, `file://`, `..`).
    #[arg(long)]
    allow_outside_assets: bool,
    /// Most bytes of the scene file or of any file it references.
    #[arg(long, default_value_t = LoadLimits::default().max_file_bytes)]
    max_file_bytes: u64,
    /// Most triangles in the scene, after instancing.
    #[arg(long, default_value_t = LoadLimits::default().max_triangles)]
    max_triangles: u64,
    /// Most meshes in the scene, instances included.
    #[arg(long, default_value_t = LoadLimits::default().max_instances)]
    max_instances: u64,
    /// Most bytes of decoded textures (RGBA8) in the scene, at their kept size.
    #[arg(long, default_value_t = LoadLimits::default().max_texture_bytes)]
    max_texture_bytes: u64,
    /// Longest side in pixels a texture is kept at (larger ones are filtered down).
    #[arg(long, default_value_t = LoadLimits::default().max_texture_side)]
    max_texture_side: u32,
    /// Deepest nesting followed (hierarchies, instancers, references, text).
    #[arg(long, default_value_t = LoadLimits::default().max_nesting_depth)]
    max_nesting_depth: u32,
    /// The scene's kind, instead of the one detected from its geometry: interior (the
    /// camera inside a room), object (on a shell around it) or open (above a ground).
    #[arg(long, value_parser = parse_kind)]
    pub scene_kind: Option<SceneKind>,
}

impl LoadArgs {
    /// The importers' options these flags give.
    pub fn options(&self) -> LoadOptions {
        LoadOptions {
            limits: LoadLimits {
                max_file_bytes: self.max_file_bytes,
                max_triangles: self.max_triangles,
                max_instances: self.max_instances,
                max_texture_bytes: self.max_texture_bytes,
                max_texture_side: self.max_texture_side,
                max_nesting_depth: self.max_nesting_depth,
            },
            assets: if self.allow_outside_assets { AssetAccess::Anywhere } else { AssetAccess::InsideRoot },
            asset_root: self.asset_root.clone(),
        }
    }
}

impl LoadArgs {
    /// The host's scene options these flags and the role file `roles` give (everything
    /// else at its default).
    pub fn scene_options(&self, roles: Option<&Path>) -> anyhow::Result<gait_host::SceneOptions> {
        Ok(gait_host::SceneOptions { roles: role_overrides(roles)?, load: self.options(), scene_kind: self.scene_kind, ..gait_host::SceneOptions::default() })
    }
}

/// Loads `spec` (a path or `builtin:NAME`) under `load` and applies the role file
/// `roles`, if given, after the scene's own sidecar.
pub fn load(spec: &str, load: &LoadArgs, roles: Option<&Path>) -> anyhow::Result<Scene> {
    let mut scene = gait_importers::load_scene_with(spec, &load.options()).with_context(|| format!("cannot load scene {spec}"))?;
    if let Some(path) = roles {
        let file = RoleFile::load(path).context("--roles")?;
        scene.apply_role_file(&file);
    }
    Ok(scene)
}

/// The overrides of the role file `roles`, if given, for [`gait_host::SceneOptions::roles`].
pub fn role_overrides(roles: Option<&Path>) -> anyhow::Result<Vec<RoleOverride>> {
    Ok(match roles {
        Some(path) => RoleFile::load(path).context("--roles")?.overrides(),
        None => Vec::new(),
    })
}
