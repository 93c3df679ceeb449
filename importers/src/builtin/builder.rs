//! Accumulates a builtin scene: shared textures, materials, instance ids, and pieces
//! turned into world-space meshes.

use gait_runtime::{Material, Mesh, Scene, SceneMetadata, TextureId};

use super::furniture::Piece;
use super::materials::{shared_textures, Textures};
use super::shapes::{MeshData, Placement};

/// Scene under construction.
pub(crate) struct SceneBuilder {
    pub scene: Scene,
    pub tex: Textures,
    next_id: u32,
}

impl SceneBuilder {
    /// An empty scene with the shared textures already added.
    pub(crate) fn new(metadata: SceneMetadata) -> Self {
        let mut scene = Scene::new(metadata);
        let mut ids = shared_textures().iter().map(|t| scene.add_texture(t.clone()));
        let mut next = || ids.next().unwrap_or(TextureId(0));
        let (planks, wood, fabric, tiles, plaster) = (next(), next(), next(), next(), next());
        let paintings = [next(), next(), next(), next()];
        Self { scene, tex: Textures { planks, wood, fabric, tiles, plaster, paintings }, next_id: 1 }
    }

    /// A fresh instance id (0 is never returned: it means "nothing").
    pub(crate) fn object_id(&mut self) -> u32 {
        let id = self.next_id;
        self.next_id += 1;
        id
    }

    /// Adds one world-space mesh.
    pub(crate) fn push(&mut self, name: &str, label: &str, instance_id: u32, data: MeshData, material: Material) {
        if data.indices.is_empty() {
            return;
        }
        self.scene.meshes.push(Mesh {
            name: name.to_string(),
            label: label.to_string(),
            instance_id,
            positions: data.positions,
            normals: data.normals,
            uvs: data.uvs,
            indices: data.indices,
            material,
        });
    }

    /// Adds a piece of furniture at `at`: its parts merged into one mesh per material,
    /// all sharing one instance id, except parts with their own label (books on a
    /// shelf), which become objects of their own. Returns the piece's instance id.
    pub(crate) fn add_piece(&mut self, piece: &Piece, at: Placement) -> u32 {
        let id = self.object_id();
        let mut groups: Vec<(Option<&'static str>, Material, MeshData)> = Vec::new();
        for part in &piece.parts {
            let placed = part.data.placed(at);
            match groups.iter_mut().find(|(l, m, _)| *l == part.own_label && *m == part.material) {
                Some((_, _, d)) => d.append(&placed),
                None => groups.push((part.own_label, part.material.clone(), placed)),
            }
        }
        for (k, (own, material, data)) in groups.into_iter().enumerate() {
            let (label, oid) = match own {
                Some(l) => (l, self.object_id()),
                None => (piece.label, id),
            };
            self.push(&format!("{}/{}", piece.name, k), label, oid, data, material);
        }
        id
    }
}
