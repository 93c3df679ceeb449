//! The materials and shared textures of the built-in scenes: what the furniture is made
//! of, apart from how a scene is assembled (`builder`) and what the pieces are
//! (`furniture`).

use std::sync::OnceLock;

use gait_runtime::{Material, Texture, TextureId};

use super::texture;

/// The textures every builtin scene shares (generated once per scene).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Textures {
    pub planks: TextureId,
    pub wood: TextureId,
    pub fabric: TextureId,
    pub tiles: TextureId,
    pub plaster: TextureId,
    pub paintings: [TextureId; 4],
}

/// The shared textures in [`Textures`] field order: planks, wood, fabric, tiles,
/// plaster, four paintings. They do not depend on the seed, so they are generated once
/// per process (in parallel) and cloned into each scene.
pub(crate) fn shared_textures() -> &'static [Texture] {
    static TEXTURES: OnceLock<Vec<Texture>> = OnceLock::new();
    TEXTURES.get_or_init(|| {
        let makers: [fn() -> Texture; 9] = [texture::planks, texture::wood, texture::fabric, texture::tiles, texture::plaster, || texture::painting(0), || texture::painting(1), || texture::painting(2), || texture::painting(3)];
        std::thread::scope(|s| {
            let jobs: Vec<_> = makers.iter().map(|&make| s.spawn(make)).collect();
            // A generator that panicked (it cannot on these fixed inputs) is regenerated here.
            jobs.into_iter().zip(makers).map(|(j, make)| j.join().unwrap_or_else(|_| make())).collect()
        })
    })
}

/// A plain material of linear RGB `color`.
pub(crate) fn plain(color: [f32; 3]) -> Material {
    Material::from_color(color)
}

/// A material tinting `tex` by linear RGB `color`.
pub(crate) fn textured(tex: TextureId, color: [f32; 3]) -> Material {
    Material { base_color_texture: Some(tex), ..Material::from_color(color) }
}

/// A light source surface: base `color` and emitted linear radiance `glow`.
pub(crate) fn glowing(color: [f32; 3], glow: [f32; 3]) -> Material {
    Material { emissive: glow, double_sided: true, ..Material::from_color(color) }
}

/// The same material, visible from both sides (thin panels, architecture).
pub(crate) fn two_sided(m: Material) -> Material {
    Material { double_sided: true, ..m }
}

