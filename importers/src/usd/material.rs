//! UsdShade: UsdPreviewSurface materials bound with `material:binding`, their diffuse color
//! a constant or a UsdUVTexture file (resolved relative to its layer, inside a .usdz too).

use std::collections::HashMap;
use std::path::Path;

use gait_runtime::{Material, Scene, Texture, TextureId};
use openusd::ar;
use openusd::sdf::{self, Value};
use openusd::usd::{Prim, Stage};

use super::guard::Guard;
use super::value;
use crate::{LimitError, LoadBudget};

/// UsdPreviewSurface's default `inputs:diffuseColor` (linear gray 0.18 in each channel).
const PREVIEW_SURFACE_DIFFUSE: f32 = 0.18;

/// Materials read so far, by material prim path, and textures by resolved file.
#[derive(Default)]
pub struct MaterialCache {
    materials: HashMap<String, Material>,
    textures: HashMap<String, Option<TextureId>>,
}

/// The material path bound directly to `prim` (`material:binding`), if any. Collection
/// bindings are reported in `warnings` and skipped.
pub fn direct_binding(prim: &Prim, warnings: &mut Vec<String>) -> Option<sdf::Path> {
    if let Ok(names) = prim.property_names() {
        if names.iter().any(|n| n.as_str().starts_with("material:binding:collection")) {
            warnings.push(format!("{}: collection material bindings are not supported; skipped", prim.path().as_str()));
        }
    }
    prim.relationship("material:binding").targets().ok()?.into_iter().next()
}

impl MaterialCache {
    /// The scene material for the UsdShade material at `path` (textures added to `scene`,
    /// read through `guard` and their decoded bytes charged to `budget` as read from
    /// `file`).
    pub fn material(&mut self, stage: &Stage, path: &sdf::Path, scene: &mut Scene, guard: &Guard, budget: &mut LoadBudget, file: &Path) -> Result<Material, LimitError> {
        if let Some(m) = self.materials.get(path.as_str()) {
            return Ok(m.clone());
        }
        let mut ctx = TextureContext { guard, budget, file };
        let m = self.read_material(stage, path, scene, &mut ctx)?;
        self.materials.insert(path.as_str().to_string(), m.clone());
        Ok(m)
    }

    fn read_material(&mut self, stage: &Stage, path: &sdf::Path, scene: &mut Scene, ctx: &mut TextureContext) -> Result<Material, LimitError> {
        let mut material = Material { name: path.name().unwrap_or_default().to_string(), ..Material::default() };
        let prim = stage.prim(path.clone());
        let Some(shader) = connected_prim(&prim, "outputs:surface") else {
            scene.metadata.warnings.push(format!("{}: material has no connected surface shader; default material used", path.as_str()));
            return Ok(material);
        };
        let id = value::attr(&shader, "info:id").as_ref().and_then(value::token).unwrap_or_default();
        if id != "UsdPreviewSurface" {
            scene.metadata.warnings.push(format!("{}: surface shader {id:?} is not UsdPreviewSurface; default material used", path.as_str()));
            return Ok(material);
        }
        // UsdPreviewSurface's own fallback (its Sdr default) when diffuseColor is unauthored.
        material.base_color = [PREVIEW_SURFACE_DIFFUSE, PREVIEW_SURFACE_DIFFUSE, PREVIEW_SURFACE_DIFFUSE, 1.0];
        if let Some(c) = value::attr(&shader, "inputs:diffuseColor").as_ref().and_then(value::vec3) {
            material.base_color = [c.x as f32, c.y as f32, c.z as f32, 1.0];
        }
        if let Some(o) = value::attr(&shader, "inputs:opacity").as_ref().and_then(value::scalar) {
            material.base_color[3] = o as f32;
        }
        if let Some(e) = value::attr(&shader, "inputs:emissiveColor").as_ref().and_then(value::vec3) {
            material.emissive = [e.x as f32, e.y as f32, e.z as f32];
        }
        if let Some(tex) = connected_prim(&shader, "inputs:diffuseColor") {
            if value::attr(&tex, "info:id").as_ref().and_then(value::token).as_deref() == Some("UsdUVTexture") {
                material.base_color_texture = self.texture(&tex, scene, ctx)?;
                if material.base_color_texture.is_some() {
                    // The texture carries the color; a connected input has no constant factor.
                    let fallback = value::attr(&tex, "inputs:scale").as_ref().and_then(value::vec4);
                    let s = fallback.map_or([1.0; 3], |s| [s.x as f32, s.y as f32, s.z as f32]);
                    material.base_color = [s[0], s[1], s[2], material.base_color[3]];
                }
            }
        }
        Ok(material)
    }

    fn texture(&mut self, tex: &Prim, scene: &mut Scene, ctx: &mut TextureContext) -> Result<Option<TextureId>, LimitError> {
        let attr = tex.attribute("inputs:file");
        let asset = match attr.get::<Value>() {
            Ok(Some(Value::AssetPath(a))) => a,
            _ => {
                scene.metadata.warnings.push(format!("{}: UsdUVTexture has no inputs:file", tex.path().as_str()));
                return Ok(None);
            }
        };
        let resolved = match asset.resolved_path() {
            Some(r) if !r.is_empty() => r.to_string(),
            _ => {
                // Anchor the authored path at the layer that authored it.
                let layer = attr.property_stack().ok().and_then(|s| s.into_iter().next()).map(|(l, _)| l);
                let anchor = layer.map(ar::ResolvedPath::new);
                ctx.guard.identifier(asset.asset_path(), anchor.as_ref())
            }
        };
        if let Some(t) = self.textures.get(&resolved) {
            return Ok(*t);
        }
        let id = match read_texture(ctx, &resolved)? {
            Ok(t) => Some(scene.add_texture(t)),
            Err(e) => {
                scene.metadata.warnings.push(format!("{}: texture {resolved}: {e}", tex.path().as_str()));
                None
            }
        };
        self.textures.insert(resolved, id);
        Ok(id)
    }
}

/// The prim that the attribute `name` of `prim` is connected to (first connection).
fn connected_prim(prim: &Prim, name: &str) -> Option<Prim> {
    let target = prim.attribute(name).connections().ok()?.into_iter().next()?;
    Some(prim.stage().prim(target.prim_path()))
}

/// What reading a texture needs: where it may come from and what it may cost.
struct TextureContext<'a> {
    guard: &'a Guard,
    budget: &'a mut LoadBudget,
    file: &'a Path,
}

/// Reads and decodes the texture at `resolved` ([`crate::texture::decode`]). The outer
/// `Err` is a load limit; the inner one a texture that cannot be read or decoded (a
/// warning).
fn read_texture(ctx: &mut TextureContext, resolved: &str) -> Result<Result<Texture, String>, LimitError> {
    let bytes = match ctx.guard.read_texture(resolved) {
        Ok(b) => b,
        Err(e) => return Ok(Err(e)),
    };
    let name = Path::new(resolved.trim_end_matches(']')).file_name().and_then(|n| n.to_str()).unwrap_or(resolved).to_string();
    crate::texture::decode(&bytes, name, ctx.file, ctx.budget)
}
