//! USD importer: `.usd`, `.usda`, `.usdc` and `.usdz` stages composed with the `openusd`
//! crate (sublayers, references, payloads loaded, inherits, specializes, variants, overs,
//! instancing) and flattened into a [`Scene`] in +Y-up meters.
//!
//! Drawn: active, loaded, defined, non-abstract prims whose purpose is default or render
//! and that are not invisible: Meshes, the implicit shapes and PointInstancer copies.
//! Values are read at the default time code. Cameras become start poses.
//!
//! Out: [`camera_layer`] writes a tour as a standalone camera layer to sublayer over a
//! stage.

pub mod camera_layer;
mod crate_check;
mod material;
mod mesh;
mod shapes;
mod stage;
mod value;
mod xform;

use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use gait_runtime::{Material, Mesh, Pose5, Scene, SceneMetadata};
use glam::{DMat4, DVec3};
use openusd::sdf;
use openusd::usd::{Prim, PrimStatus, Stage};

use material::MaterialCache;

pub use stage::StageUnits;

/// Why a USD scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum UsdError {
    /// The file does not exist or cannot be read.
    #[error("{}: cannot read USD file: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        cause: String,
    },
    /// openusd could not open or compose the stage (syntax error, bad binary data, ...).
    #[error("{}: cannot open USD stage: {cause}", path.display())]
    Open {
        /// The root layer.
        path: PathBuf,
        /// openusd's message with its context chain.
        cause: String,
    },
    /// Stage metadata that USD itself rejects (e.g. a non-positive framesPerSecond).
    #[error("{}: invalid stage metadata {field}: {cause}", path.display())]
    InvalidMetadata {
        /// The root layer.
        path: PathBuf,
        /// The metadata field.
        field: &'static str,
        /// What is wrong with it.
        cause: String,
    },
    /// A binary crate layer whose array sizes do not fit the file (a corrupt count that
    /// openusd would try to allocate).
    #[error("{}: corrupt binary USD data: {cause}", path.display())]
    CorruptCrate {
        /// The root layer.
        path: PathBuf,
        /// The layer and the value that does not fit.
        cause: String,
    },
    /// openusd panicked on this input; the message is its panic payload.
    #[error("{}: the USD reader failed on this file: {cause}", path.display())]
    ReaderPanic {
        /// The root layer.
        path: PathBuf,
        /// The panic message.
        cause: String,
    },
}

/// Loads a USD stage into a scene in +Y-up meters. Composition problems that USD itself
/// tolerates (a missing sublayer, reference or payload) become warnings in
/// `scene.metadata.warnings`.
pub fn load(path: &Path) -> Result<Scene, UsdError> {
    guarded(path, || load_unguarded(path))
}

/// The `upAxis` and `metersPerUnit` of a stage, for writing layers that go over it
/// ([`camera_layer`]).
pub fn read_stage_units(path: &Path) -> Result<StageUnits, UsdError> {
    guarded(path, || stage::units(&stage::open(path)?, path))
}

/// Runs `f` on an existing `path`, turning an openusd panic into [`UsdError::ReaderPanic`].
fn guarded<T>(path: &Path, f: impl FnOnce() -> Result<T, UsdError>) -> Result<T, UsdError> {
    if let Err(e) = std::fs::metadata(path) {
        return Err(UsdError::Io { path: path.to_path_buf(), cause: e.to_string() });
    }
    let previous_hook = panic::take_hook();
    panic::set_hook(Box::new(|_| {}));
    let result = panic::catch_unwind(AssertUnwindSafe(f));
    panic::set_hook(previous_hook);
    match result {
        Ok(r) => r,
        Err(payload) => {
            let cause = gait_runtime::panic::panic_message(payload.as_ref());
            Err(UsdError::ReaderPanic { path: path.to_path_buf(), cause })
        }
    }
}

fn load_unguarded(path: &Path) -> Result<Scene, UsdError> {
    let stage = stage::open(path)?;
    let units = stage::units(&stage, path)?;
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("usd").to_string();
    let mut scene = Scene::new(SceneMetadata {
        name,
        source: path.display().to_string(),
        unit_scale: units.meters_per_unit as f32,
        warnings: units.warnings.clone(),
    });
    let mut walker = Walker {
        stage: &stage,
        conversion: units.to_y_up_meters(),
        materials: MaterialCache::default(),
        scene: &mut scene,
        next_id: 1,
        checked_layers: Vec::new(),
        corrupt: None,
    };
    walker.check_new_layers();
    let root = stage.prim(sdf::Path::abs_root());
    let children = root.children().unwrap_or_default();
    for child in children {
        walker.visit(&child, DMat4::IDENTITY, Inherited::default());
    }
    if let Some(cause) = walker.corrupt.take() {
        return Err(UsdError::CorruptCrate { path: path.to_path_buf(), cause });
    }
    for e in stage.composition_errors() {
        scene.metadata.warnings.push(format!("composition: {e}"));
    }
    Ok(scene)
}

/// What a prim inherits from its ancestors.
#[derive(Clone, Default)]
struct Inherited {
    /// The outermost authored purpose (USD: an ancestor's authored purpose wins).
    purpose: Option<String>,
    /// The nearest direct material binding.
    binding: Option<sdf::Path>,
}

struct Walker<'a> {
    stage: &'a Stage,
    /// Stage units and up axis to +Y-up meters.
    conversion: DMat4,
    materials: MaterialCache,
    scene: &'a mut Scene,
    next_id: u32,
    /// Layers already bounds-checked ([`crate_check`]); references and payloads load as
    /// their prims are composed, so new ones are checked before any of their values is read.
    checked_layers: Vec<String>,
    /// The first corrupt crate layer found; the walk stops there.
    corrupt: Option<String>,
}

impl Walker<'_> {
    /// Visits `prim` whose parent's local-to-world matrix (stage units) is `parent`.
    fn visit(&mut self, prim: &Prim, parent: DMat4, inherited: Inherited) {
        let needed = PrimStatus::ACTIVE | PrimStatus::LOADED | PrimStatus::DEFINED;
        match self.stage.prim_status(prim.path().clone()) {
            Ok(s) if s.contains(needed) && !s.contains(PrimStatus::ABSTRACT) => {}
            Ok(_) => return,
            Err(e) => {
                self.warn(format!("{}: prim status unreadable: {e}", prim.path().as_str()));
                return;
            }
        }
        self.check_new_layers();
        if self.corrupt.is_some() {
            return;
        }
        let mut inherited = inherited;
        if inherited.purpose.is_none() {
            inherited.purpose = value::attr(prim, "purpose").as_ref().and_then(value::token);
        }
        // Only default and render geometry is drawn (proxy, guide and unknown purposes are not).
        if !matches!(inherited.purpose.as_deref(), None | Some("default" | "render")) {
            return;
        }
        if value::attr(prim, "visibility").as_ref().and_then(value::token).as_deref() == Some("invisible") {
            return;
        }
        let mut warnings = Vec::new();
        if let Some(b) = material::direct_binding(prim, &mut warnings) {
            inherited.binding = Some(b);
        }
        let local = xform::local_xform(prim, &mut warnings);
        self.scene.metadata.warnings.append(&mut warnings);
        let world = if local.resets_stack { local.matrix } else { parent * local.matrix };
        let type_name = prim.type_name().ok().flatten().map(|t| t.as_str().to_string()).unwrap_or_default();
        match type_name.as_str() {
            "Mesh" => self.add_mesh(prim, world, &inherited),
            "Camera" => self.add_camera(world),
            "PointInstancer" => {
                self.add_instancer(prim, world, &inherited);
                return;
            }
            t => {
                if let Some(local_mesh) = shapes::tessellate(prim, t) {
                    self.add_shape(prim, world, local_mesh, &inherited);
                }
            }
        }
        for child in prim.children().unwrap_or_default() {
            self.visit(&child, world, inherited.clone());
        }
    }

    /// Bounds-checks the stage's layers not checked yet; records the first corrupt one.
    fn check_new_layers(&mut self) {
        if self.corrupt.is_some() || self.stage.layer_count() == self.checked_layers.len() {
            return;
        }
        for id in self.stage.layer_identifiers() {
            if self.checked_layers.contains(&id) {
                continue;
            }
            if let Err(e) = crate_check::check_layer(&id) {
                self.corrupt = Some(e);
                return;
            }
            self.checked_layers.push(id);
        }
    }

    fn warn(&mut self, w: String) {
        self.scene.metadata.warnings.push(w);
    }

    fn material_for(&mut self, prim: &Prim, inherited: &Inherited) -> Material {
        let mut m = match &inherited.binding {
            Some(path) => self.materials.material(self.stage, path, self.scene),
            None => match mesh::display_color(prim) {
                Some(c) => Material { base_color: c, ..Material::default() },
                None => Material::default(),
            },
        };
        if value::attr(prim, "doubleSided").as_ref().and_then(value::boolean) == Some(true) {
            m.double_sided = true;
        }
        m
    }

    fn push_mesh(&mut self, name: String, tris: mesh::Triangles, material: Material) {
        let mut m = Mesh {
            name,
            label: String::new(),
            instance_id: self.next_id,
            positions: tris.positions,
            normals: tris.normals,
            uvs: tris.uvs,
            indices: tris.indices,
            material,
        };
        self.next_id += 1;
        if m.normals.len() != m.positions.len() {
            m.compute_normals();
        }
        self.scene.meshes.push(m);
    }

    fn add_mesh(&mut self, prim: &Prim, world: DMat4, inherited: &Inherited) {
        match mesh::triangulate(prim, self.conversion * world) {
            Ok(tris) => {
                let material = self.material_for(prim, inherited);
                self.push_mesh(prim.path().as_str().to_string(), tris, material);
            }
            Err(e) => self.warn(format!("{}: mesh skipped: {e}", prim.path().as_str())),
        }
    }

    fn add_shape(&mut self, prim: &Prim, world: DMat4, local: shapes::LocalMesh, inherited: &Inherited) {
        let m = self.conversion * world;
        let flip = m.determinant() < 0.0;
        let mut indices = local.indices;
        if flip {
            for t in indices.chunks_exact_mut(3) {
                t.swap(1, 2);
            }
        }
        let tris = mesh::Triangles {
            positions: local.positions.iter().map(|&p| m.project_point3(p).as_vec3()).collect(),
            normals: Vec::new(),
            uvs: Vec::new(),
            indices,
        };
        let material = self.material_for(prim, inherited);
        self.push_mesh(prim.path().as_str().to_string(), tris, material);
    }

    fn add_camera(&mut self, world: DMat4) {
        let m = self.conversion * world;
        let position = m.transform_point3(DVec3::ZERO).as_vec3();
        let forward = m.transform_vector3(DVec3::NEG_Z).as_vec3();
        if let Some(pose) = Pose5::looking_along(position, forward) {
            self.scene.start_poses.push(pose);
        }
    }

    /// Expands a PointInstancer: each instance draws its prototype subtree (the prototype
    /// root's own transform included) under the instance's scale-orient-translate.
    fn add_instancer(&mut self, prim: &Prim, world: DMat4, inherited: &Inherited) {
        let path = prim.path().as_str().to_string();
        let protos = prim.relationship("prototypes").targets().unwrap_or_default();
        let indices = value::attr(prim, "protoIndices").as_ref().and_then(value::int_array).unwrap_or_default();
        let positions = value::attr(prim, "positions").as_ref().and_then(value::vec3_array).unwrap_or_default();
        let orientations = value::attr(prim, "orientations")
            .as_ref()
            .and_then(value::quat_array)
            .or_else(|| value::attr(prim, "orientationsf").as_ref().and_then(value::quat_array))
            .unwrap_or_default();
        let scales = value::attr(prim, "scales").as_ref().and_then(value::vec3_array).unwrap_or_default();
        if positions.len() != indices.len() {
            self.warn(format!("{path}: PointInstancer has {} positions for {} protoIndices; skipped", positions.len(), indices.len()));
            return;
        }
        for (i, &proto_index) in indices.iter().enumerate() {
            let Some(proto) = usize::try_from(proto_index).ok().and_then(|p| protos.get(p)) else {
                self.warn(format!("{path}: instance {i} has protoIndex {proto_index} but there are {} prototypes; skipped", protos.len()));
                continue;
            };
            let orient = orientations.get(i).copied().unwrap_or(glam::DQuat::IDENTITY);
            let scale = scales.get(i).copied().unwrap_or(DVec3::ONE);
            let instance = xform::instance_matrix(positions[i], orient, scale);
            let proto_prim = self.stage.prim(proto.clone());
            self.visit(&proto_prim, world * instance, Inherited { purpose: None, binding: inherited.binding.clone() });
        }
    }
}
