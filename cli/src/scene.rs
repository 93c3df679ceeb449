//! Loading the scene a command names, with the host's role overrides (`--roles FILE`).

use std::path::Path;

use anyhow::Context;
use gait_runtime::roles::{RoleFile, RoleOverride};
use gait_runtime::Scene;

/// Loads `spec` (a path or `builtin:NAME`) and applies the role file `roles`, if given,
/// after the scene's own sidecar.
pub fn load(spec: &str, roles: Option<&Path>) -> anyhow::Result<Scene> {
    let mut scene = gait_importers::load_scene(spec).with_context(|| format!("cannot load scene {spec}"))?;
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
