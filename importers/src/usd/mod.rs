//! USD importer: `.usd`, `.usda`, `.usdc` and `.usdz` stages composed with the `openusd`
//! crate (sublayers, references, payloads loaded, inherits, specializes, variants, overs,
//! instancing) and flattened into a [`Scene`] in +Y-up meters.
//!
//! Drawn: active, loaded, defined, non-abstract prims whose purpose is default or render
//! and that are not invisible: Meshes, the implicit shapes and PointInstancer copies.
//! Values are read at the default time code. Cameras become start poses.
//!
//! Animated prims become moving subjects ([`gait_runtime::Subject`], docs/architecture.md
//! § Moving subjects): a drawn prim whose `xformOp:translate`, `rotate*`, `orient` or
//! `transform` ops hold time samples takes the geometry of its subtree out of
//! [`Scene::meshes`] into one subject named by the prim (its path when the name is
//! taken), its parts in the prim's frame (+Y-up meters, its scale and everything below
//! it baked in) at its first sample. The track is the prim's world origin and rotation
//! in +Y-up meters at the union of its ops' sample times, each time code divided by the
//! stage's `timeCodesPerSecond` (default 24) into seconds. Time-sampled scale ops are
//! held at the first sample, and animated prims below a subject move with it (their own
//! samples ignored), both with a warning. The stage's tracks hold at most
//! [`gait_runtime::subject::MAX_TRACK_SAMPLES`] samples in all.
//!
//! Out: [`camera_layer`] writes a tour as a standalone camera layer to sublayer over a
//! stage.

//!
//! Hardening (docs/architecture.md § Hardening): every asset openusd reads goes through
//! [`guard`] (asset root, `max_file_bytes`, crate bounds check, text nesting pre-scan,
//! stored-only usdz entries) before openusd sees a byte of it; the open and the walk run on
//! a thread with a known large stack, with openusd's panics caught quietly
//! ([`gait_runtime::panic::quietly`]); the walk charges every mesh to a [`LoadBudget`] and
//! refuses instancer cycles and nesting deeper than `max_nesting_depth`.

pub mod camera_layer;
mod crate_check;
mod guard;
mod material;
mod mesh;
mod package;
mod shapes;
mod stage;
mod text_check;
mod value;
mod xform;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use gait_runtime::subject::{RigidTrack, SubjectError, MAX_TRACK_SAMPLES};
use gait_runtime::{Material, Mesh, Pose5, Scene, SceneMetadata, Subject, SubjectMotion};
use glam::{DMat4, DVec3, Quat, Vec3};
use openusd::sdf;
use openusd::usd::{Prim, PrimStatus, Stage};

use crate::{Limit, LimitError, LoadBudget, LoadOptions};
use guard::Guard;
use material::MaterialCache;

/// The stack of the thread a USD load runs on. openusd's parser and composition recurse
/// per nesting level; with nesting capped at `max_nesting_depth` (default 256) this leaves
/// a wide margin where the default 2 MiB of a spawned thread (or 8 MiB of a main thread)
/// does not.
pub const READER_STACK_BYTES: usize = 64 << 20;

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
    /// A .usdz package that is not a valid USDZ zip (a compressed entry, a damaged
    /// directory...).
    #[error("{}: invalid USDZ package: {cause}", path.display())]
    Package {
        /// The package file.
        path: PathBuf,
        /// What is wrong with it.
        cause: String,
    },
    /// A PointInstancer whose prototype contains the instancer (or another prim being
    /// expanded), which would instance itself forever.
    #[error("{}: PointInstancer {instancer} has prototype {prototype}, which contains the instancer (an instancing cycle)", path.display())]
    InstancerCycle {
        /// The root layer.
        path: PathBuf,
        /// The instancer's prim path.
        instancer: String,
        /// The prototype's prim path.
        prototype: String,
    },
    /// A prim's time-sampled transform cannot become a subject's track: too many
    /// samples, a non-finite time code, a non-positive `timeCodesPerSecond`, or a
    /// transform with no rotation (zero scale).
    #[error("{}: animated prim {prim}: {cause}", path.display())]
    Animation {
        /// The root layer.
        path: PathBuf,
        /// The prim's path.
        prim: String,
        /// What is wrong.
        cause: String,
    },
    /// The sampled track of an animated prim was refused (a non-finite sample).
    #[error("{}: animated prim {prim}: {source}", path.display())]
    Subject {
        /// The root layer.
        path: PathBuf,
        /// The prim's path.
        prim: String,
        /// Why the track was refused.
        #[source]
        source: SubjectError,
    },
    /// The load would exceed one of its [`LoadLimits`](crate::LoadLimits).
    #[error(transparent)]
    Limit(#[from] LimitError),
    /// A layer names an asset the load may not read.
    #[error(transparent)]
    Asset(#[from] crate::AssetError),
}

/// Loads a USD stage into a scene in +Y-up meters with the default [`LoadOptions`].
/// Composition problems that USD itself tolerates (a missing sublayer, reference or
/// payload) become warnings in `scene.metadata.warnings`.
pub fn load(path: &Path) -> Result<Scene, UsdError> {
    load_with_options(path, &LoadOptions::default())
}

/// [`load`] under explicit [`LoadOptions`]: `max_file_bytes` for the root layer and every
/// layer, package and entry it reads, `max_nesting_depth` for text, prim and instancer
/// nesting, `max_instances` and `max_triangles` for what instancing builds, and the asset
/// root (docs/architecture.md § Hardening).
pub fn load_with_options(path: &Path, options: &LoadOptions) -> Result<Scene, UsdError> {
    sandboxed(path, move || load_unguarded(path, options))
}

/// The `upAxis` and `metersPerUnit` of a stage, for writing layers that go over it
/// ([`camera_layer`]).
pub fn read_stage_units(path: &Path) -> Result<StageUnits, UsdError> {
    sandboxed(path, || {
        let guard = Guard::new(path, &LoadOptions::default())?;
        let stage = stage::open(path, &guard);
        if let Some(e) = guard.take_error() {
            return Err(e);
        }
        stage::units(&stage?, path)
    })
}

/// Runs `f` for an existing `path` on a thread with [`READER_STACK_BYTES`] of stack,
/// turning an openusd panic into [`UsdError::ReaderPanic`] without printing it (the
/// panic hook stays the host's: [`gait_runtime::panic::quietly`]).
fn sandboxed<T: Send>(path: &Path, f: impl FnOnce() -> Result<T, UsdError> + Send) -> Result<T, UsdError> {
    if let Err(e) = std::fs::metadata(path) {
        return Err(UsdError::Io { path: path.to_path_buf(), cause: e.to_string() });
    }
    let panicked = |payload: Box<dyn std::any::Any + Send>| UsdError::ReaderPanic { path: path.to_path_buf(), cause: gait_runtime::panic::panic_message(payload.as_ref()) };
    std::thread::scope(|s| {
        let spawned = std::thread::Builder::new().name("gait-usd-reader".into()).stack_size(READER_STACK_BYTES).spawn_scoped(s, || gait_runtime::panic::quietly(f));
        match spawned {
            Err(e) => Err(UsdError::Io { path: path.to_path_buf(), cause: format!("cannot start the USD reader thread: {e}") }),
            Ok(handle) => match handle.join() {
                Ok(Ok(result)) => result,
                Ok(Err(payload)) | Err(payload) => Err(panicked(payload)),
            },
        }
    })
}

fn load_unguarded(path: &Path, options: &LoadOptions) -> Result<Scene, UsdError> {
    let guard = Guard::new(path, options)?;
    let stage = stage::open(path, &guard);
    // A refused asset is a missing one to openusd; the refusal is the load's error.
    if let Some(e) = guard.take_error() {
        return Err(e);
    }
    let stage = stage?;
    if let Some(what) = stage::malformed_path(&stage) {
        return Err(UsdError::Open { path: path.to_path_buf(), cause: format!("{what} is not made of USD identifiers") });
    }
    if let Some(cycle) = stage::inherit_cycle(&stage) {
        return Err(UsdError::Open { path: path.to_path_buf(), cause: format!("inherit/specialize arcs form a cycle ({cycle}), which the USD reader cannot compose") });
    }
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
        file: path,
        guard: guard.clone(),
        conversion: units.to_y_up_meters(),
        materials: MaterialCache::default(),
        scene: &mut scene,
        next_id: 1,
        budget: LoadBudget::new(options.limits),
        stack: Vec::new(),
        expansions: 0,
        error: None,
        time_codes_per_second: stage.time_codes_per_second(),
        subject: None,
        track_samples: 0,
    };
    let root = stage.prim(sdf::Path::abs_root());
    let children = root.children().unwrap_or_default();
    for child in children {
        walker.visit(&child, DMat4::IDENTITY, Inherited::default());
    }
    if let Some(e) = walker.error.take().or_else(|| guard.take_error()) {
        return Err(e);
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
    /// The root layer (limit errors name it).
    file: &'a Path,
    /// What the load may read; references and payloads load as their prims are composed,
    /// so refusals can appear during the walk.
    guard: Arc<Guard>,
    /// Stage units and up axis to +Y-up meters.
    conversion: DMat4,
    materials: MaterialCache,
    scene: &'a mut Scene,
    next_id: u32,
    budget: LoadBudget,
    /// Prim paths being visited, outermost first (instancing cycles, nesting depth).
    stack: Vec<String>,
    /// Prototype expansions so far (capped by `max_instances`, so instancers of empty
    /// prototypes cannot multiply unbounded work).
    expansions: u64,
    /// The first error; the walk stops there.
    error: Option<UsdError>,
    /// The stage's `timeCodesPerSecond`: seconds are time codes divided by it.
    time_codes_per_second: f64,
    /// The subject whose subtree is being walked (the top-most animated prim's).
    subject: Option<SubjectBuild>,
    /// Samples of the stage's subject tracks so far.
    track_samples: usize,
}

/// A subject being built while its prim's subtree is walked.
struct SubjectBuild {
    /// The subject's name.
    name: String,
    /// The animated prim's path.
    prim: String,
    /// +Y-up meters to part-local coordinates: the inverse of the prim's rigid frame at
    /// its first sample.
    to_local: DMat4,
    /// The frame's motion.
    track: RigidTrack,
    /// Parts so far, in part-local coordinates.
    parts: Vec<Mesh>,
}

/// The rigid part of `m` (+Y-up meters): its translation and the rotation of its
/// scaled axes; `None` when an axis has no length or the result is not finite.
fn rigid_part(m: DMat4) -> Option<(Vec3, Quat)> {
    let (scale, rotation, translation) = m.to_scale_rotation_translation();
    let ok = scale.is_finite() && scale.abs().min_element() > 1e-12 && rotation.is_finite() && translation.is_finite();
    ok.then(|| (translation.as_vec3(), rotation.normalize().as_quat()))
}

impl Walker<'_> {
    /// Visits `prim` whose parent's local-to-world matrix (stage units) is `parent`.
    fn visit(&mut self, prim: &Prim, parent: DMat4, inherited: Inherited) {
        if self.error.is_some() {
            return;
        }
        if let Some(e) = self.guard.take_error() {
            self.error = Some(e);
            return;
        }
        if let Err(e) = self.budget.check_depth(self.file, self.stack.len()) {
            self.error = Some(e.into());
            return;
        }
        self.stack.push(prim.path().as_str().to_string());
        self.visit_here(prim, parent, inherited);
        self.stack.pop();
    }

    fn visit_here(&mut self, prim: &Prim, parent: DMat4, inherited: Inherited) {
        let needed = PrimStatus::ACTIVE | PrimStatus::LOADED | PrimStatus::DEFINED;
        match self.stage.prim_status(prim.path().clone()) {
            Ok(s) if s.contains(needed) && !s.contains(PrimStatus::ABSTRACT) => {}
            Ok(_) => return,
            Err(e) => {
                self.warn(format!("{}: prim status unreadable: {e}", prim.path().as_str()));
                return;
            }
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
        let started = match self.start_subject(prim, parent, &mut warnings) {
            Ok(rest) => rest,
            Err(e) => {
                self.error = Some(e);
                return;
            }
        };
        let local = match started {
            Some(rest) => rest,
            None => xform::local_xform(prim, &mut warnings),
        };
        self.scene.metadata.warnings.append(&mut warnings);
        let world = if local.resets_stack { local.matrix } else { parent * local.matrix };
        self.visit_contents(prim, world, inherited);
        if started.is_some() {
            self.finish_subject();
        }
    }

    /// When `prim` is animated and no ancestor is, starts its subject and returns its
    /// local transform at its first sample (its rest pose); `None` otherwise. An
    /// animated prim inside a subject is named in `warnings`.
    fn start_subject(&mut self, prim: &Prim, parent: DMat4, warnings: &mut Vec<String>) -> Result<Option<xform::LocalXform>, UsdError> {
        let path = prim.path().as_str().to_string();
        let bad = |cause: String| UsdError::Animation { path: self.file.to_path_buf(), prim: path.clone(), cause };
        if let Some(outer) = &self.subject {
            let mut ignored = Vec::new();
            if xform::sampled_times(prim, MAX_TRACK_SAMPLES, &mut ignored).ok().flatten().is_some() {
                warnings.push(format!("{path}: animated inside subject {:?} ({}); its own time samples are ignored, it moves with that subject", outer.name, outer.prim));
            }
            return Ok(None);
        }
        let Some(codes) = xform::sampled_times(prim, MAX_TRACK_SAMPLES, warnings).map_err(bad)? else {
            return Ok(None);
        };
        self.track_samples += codes.len();
        if self.track_samples > MAX_TRACK_SAMPLES {
            return Err(bad(format!("the stage's animated prims need {} samples up to this one, more than the limit of {MAX_TRACK_SAMPLES} in all", self.track_samples)));
        }
        let rate = self.time_codes_per_second;
        if !(rate.is_finite() && rate > 0.0) {
            return Err(bad(format!("timeCodesPerSecond {rate} is not a positive rate")));
        }
        let ops = xform::SampledXform::new(prim);
        let first = codes[0];
        let mut rest = None;
        let (mut times, mut translations, mut rotations) = (Vec::with_capacity(codes.len()), Vec::with_capacity(codes.len()), Vec::with_capacity(codes.len()));
        for &code in &codes {
            let mut op_warnings = Vec::new();
            let local = ops.at(&path, code, first, &mut op_warnings);
            // One sample's warnings stand for all (the same op fails at every time).
            if rest.is_none() {
                warnings.append(&mut op_warnings);
                rest = Some(local);
            }
            let world = self.conversion * if local.resets_stack { local.matrix } else { parent * local.matrix };
            let (p, q) = rigid_part(world).ok_or_else(|| bad(format!("its transform at time code {code} has no rotation (a zero or non-finite scale)")))?;
            times.push((code / rate) as f32);
            translations.push(p);
            rotations.push(q);
        }
        let name = prim.path().name().map(str::to_string).unwrap_or_else(|| path.clone());
        let taken = |n: &str| self.scene.subjects.iter().any(|s| s.name == n);
        let name = if taken(&name) {
            // Its path, or (a prototype instanced several times) its path and a number.
            let unique = (1..).map(|k| if k == 1 { path.clone() } else { format!("{path}_{k}") }).find(|n| !taken(n)).unwrap_or_else(|| path.clone());
            warnings.push(format!("{path}: a subject is already named {name:?}; this one is {unique:?}"));
            unique
        } else {
            name
        };
        // Distinct time codes can round to one f32 second; RigidTrack refuses them.
        let track = RigidTrack::new(&name, times, translations, rotations).map_err(|source| UsdError::Subject { path: self.file.to_path_buf(), prim: path.clone(), source })?;
        let Some(rest) = rest else { return Ok(None) };
        let rest_world = self.conversion * if rest.resets_stack { rest.matrix } else { parent * rest.matrix };
        let (p, q) = rigid_part(rest_world).ok_or_else(|| bad("its first sample has no rotation".into()))?;
        let to_local = DMat4::from_rotation_translation(q.as_dquat(), p.as_dvec3()).inverse();
        self.subject = Some(SubjectBuild { name, prim: path, to_local, track, parts: Vec::new() });
        Ok(Some(rest))
    }

    /// Ends the subject started at the prim whose subtree was just walked: it joins the
    /// scene with the next instance id, or is dropped (with a warning) when its subtree
    /// drew nothing.
    fn finish_subject(&mut self) {
        let Some(b) = self.subject.take() else { return };
        if self.error.is_some() {
            return;
        }
        if b.parts.is_empty() {
            self.warn(format!("{}: animated but draws no geometry; not a subject", b.prim));
            return;
        }
        let instance_id = self.next_id;
        self.next_id += 1;
        let parts = b.parts.into_iter().map(|m| Mesh { instance_id, ..m }).collect();
        self.scene.subjects.push(Subject { name: b.name, instance_id, parts, motion: SubjectMotion::Rigid(b.track) });
    }

    /// Draws `prim` (world matrix `world`, stage units) and walks its children.
    fn visit_contents(&mut self, prim: &Prim, world: DMat4, inherited: Inherited) {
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

    fn warn(&mut self, w: String) {
        self.scene.metadata.warnings.push(w);
    }

    fn material_for(&mut self, prim: &Prim, inherited: &Inherited) -> Material {
        let mut m = match &inherited.binding {
            Some(path) => match self.materials.material(self.stage, path, self.scene, &self.guard, &mut self.budget, self.file) {
                Ok(m) => m,
                Err(e) => {
                    self.error = Some(e.into());
                    Material::default()
                }
            },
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

    /// Charges a mesh of `triangles` to the budget; false (and the error recorded) when
    /// it does not fit.
    fn charge(&mut self, triangles: u64) -> bool {
        if self.error.is_some() {
            return false;
        }
        match self.budget.add_mesh(self.file, triangles) {
            Ok(()) => true,
            Err(e) => {
                self.error = Some(e.into());
                false
            }
        }
    }

    fn push_mesh(&mut self, name: String, tris: mesh::Triangles, material: Material) {
        if self.error.is_some() {
            return;
        }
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
        if m.normals.len() != m.positions.len() {
            m.compute_normals();
        }
        // Inside a subject: re-expressed in its rigid frame (normals rotate with it).
        if let Some(subject) = &mut self.subject {
            let to_local = subject.to_local;
            m.positions.iter_mut().for_each(|p| *p = to_local.transform_point3(p.as_dvec3()).as_vec3());
            m.normals.iter_mut().for_each(|n| *n = to_local.transform_vector3(n.as_dvec3()).as_vec3().normalize_or_zero());
            subject.parts.push(m);
            return;
        }
        self.next_id += 1;
        self.scene.meshes.push(m);
    }

    fn add_mesh(&mut self, prim: &Prim, world: DMat4, inherited: &Inherited) {
        // The triangle count is known (and charged) before any triangle is built.
        let budget = &mut self.budget;
        let file = self.file;
        let mut refused = None;
        let result = mesh::triangulate(prim, self.conversion * world, |n| {
            budget.add_mesh(file, n).map_err(|e| refused = Some(e))
        });
        if let Some(e) = refused {
            self.error = Some(e.into());
            return;
        }
        match result {
            Ok(tris) => {
                let material = self.material_for(prim, inherited);
                self.push_mesh(prim.path().as_str().to_string(), tris, material);
            }
            Err(e) => self.warn(format!("{}: mesh skipped: {e}", prim.path().as_str())),
        }
    }

    fn add_shape(&mut self, prim: &Prim, world: DMat4, local: shapes::LocalMesh, inherited: &Inherited) {
        if !self.charge(local.indices.len() as u64 / 3) {
            return;
        }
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
        // A prototype that contains a prim being visited (the instancer itself, an ancestor,
        // or an outer instancer) would expand forever.
        for proto in &protos {
            let p = proto.as_str();
            if self.stack.iter().any(|s| s == p || s.strip_prefix(p).is_some_and(|rest| rest.starts_with('/') || p == "/")) {
                self.error = Some(UsdError::InstancerCycle { path: self.file.to_path_buf(), instancer: path.clone(), prototype: p.to_string() });
                return;
            }
        }
        for (i, &proto_index) in indices.iter().enumerate() {
            if self.error.is_some() {
                return;
            }
            let Some(proto) = usize::try_from(proto_index).ok().and_then(|p| protos.get(p)) else {
                self.warn(format!("{path}: instance {i} has protoIndex {proto_index} but there are {} prototypes; skipped", protos.len()));
                continue;
            };
            self.expansions += 1;
            let max = self.budget.limits().max_instances;
            if self.expansions > max {
                self.error = Some(LimitError { file: self.file.to_path_buf(), limit: Limit::Instances, needed: self.expansions, max }.into());
                return;
            }
            let orient = orientations.get(i).copied().unwrap_or(glam::DQuat::IDENTITY);
            let scale = scales.get(i).copied().unwrap_or(DVec3::ONE);
            let instance = xform::instance_matrix(positions[i], orient, scale);
            let proto_prim = self.stage.prim(proto.clone());
            self.visit(&proto_prim, world * instance, Inherited { purpose: None, binding: inherited.binding.clone() });
        }
    }
}

#[cfg(test)]
mod subject_tests {
    use glam::Vec3;

    /// A Z-up centimeter stage at 12 time codes per second: a static floor and a "Cart"
    /// that drives 4 m along +X while it turns 90° about the up axis over time codes
    /// 0..24 (2 s), with a 0.5 m body and a 0.1 m tip on an arm 1 m along its +X. Its
    /// scale samples are held; the arm's own samples are ignored.
    const STAGE: &str = r#"#usda 1.0
(
    upAxis = "Z"
    metersPerUnit = 0.01
    timeCodesPerSecond = 12
)
def Xform "World"
{
    def Mesh "Floor"
    {
        point3f[] points = [(-500,-500,0), (500,-500,0), (500,500,0), (-500,500,0)]
        int[] faceVertexCounts = [4]
        int[] faceVertexIndices = [0, 1, 2, 3]
    }
    def Xform "Cart"
    {
        double3 xformOp:translate.timeSamples = { 0: (0, 0, 0), 24: (400, 0, 0) }
        float xformOp:rotateZ.timeSamples = { 0: 0, 24: 90 }
        float3 xformOp:scale.timeSamples = { 0: (1, 1, 1), 24: (3, 3, 3) }
        uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateZ", "xformOp:scale"]
        def Cube "Body"
        {
            double size = 50
        }
        def Xform "Arm"
        {
            double3 xformOp:translate = (100, 0, 0)
            double3 xformOp:translate.timeSamples = { 0: (100, 0, 0), 24: (100, 0, 900) }
            uniform token[] xformOpOrder = ["xformOp:translate"]
            def Cube "Tip"
            {
                double size = 10
            }
        }
    }
}
"#;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("gait-usd-subject-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{name}.usda"));
        std::fs::write(&path, text).unwrap();
        path
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-3
    }

    #[test]
    fn time_sampled_xforms_become_subjects_in_seconds_and_meters() {
        let path = write("cart", STAGE);
        let scene = super::load(&path).unwrap();
        let statics: Vec<&str> = scene.meshes.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(statics, ["/World/Floor"]);
        assert_eq!(scene.subjects.len(), 1);
        let cart = &scene.subjects[0];
        assert_eq!(cart.name, "Cart");
        assert_eq!(cart.parts.len(), 2);
        // 24 time codes at 12 per second.
        assert!((cart.duration_s() - 2.0).abs() < 1e-6, "{}", cart.duration_s());
        let w = scene.metadata.warnings.join("\n");
        assert!(w.contains("/World/Cart: time-sampled xformOp:scale"), "{w}");
        assert!(w.contains("/World/Cart/Arm: animated inside subject \"Cart\""), "{w}");

        let center = |m: &gait_runtime::Mesh| m.bounds().center();
        let size = |m: &gait_runtime::Mesh| m.bounds().max - m.bounds().min;
        let rest = cart.posed_meshes(0.0);
        assert!(close(center(&rest[0]), Vec3::ZERO) && close(size(&rest[0]), Vec3::splat(0.5)), "{:?}", rest[0].bounds());
        assert!(close(center(&rest[1]), Vec3::new(1.0, 0.0, 0.0)) && close(size(&rest[1]), Vec3::splat(0.1)), "{:?}", rest[1].bounds());
        // Half way (1 s): 2 m along +X, turned 45° about +Y (Z up in the file), the tip
        // 1 m out along the turned +X axis: (cos 45°, 0, −sin 45°).
        let half = cart.posed_meshes(1.0);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert!(close(center(&half[0]), Vec3::new(2.0, 0.0, 0.0)), "{:?}", center(&half[0]));
        assert!(close(center(&half[1]), Vec3::new(2.0 + s, 0.0, -s)), "{:?}", center(&half[1]));
        let end = cart.posed_meshes(2.0);
        assert!(close(center(&end[1]), Vec3::new(4.0, 0.0, -1.0)), "{:?}", center(&end[1]));
        // The held scale: the body keeps its 0.5 m.
        assert!(close(size(&end[0]), Vec3::splat(0.5)), "{:?}", end[0].bounds());
        assert!(cart.instance_id > scene.meshes[0].instance_id && cart.parts.iter().all(|m| m.instance_id == cart.instance_id));
        let _ = std::fs::remove_dir_all(path.parent().unwrap());
    }

    #[test]
    fn default_rate_is_24_and_a_zero_scale_is_an_error_naming_the_prim() {
        let stage = |scale: &str| {
            format!(
                "#usda 1.0\n(\n    metersPerUnit = 1\n)\ndef Xform \"Box\"\n{{\n    double3 xformOp:translate.timeSamples = {{ 0: (0, 0, 0), 48: (1, 0, 0) }}\n    float3 xformOp:scale = {scale}\n    uniform token[] xformOpOrder = [\"xformOp:translate\", \"xformOp:scale\"]\n    def Cube \"C\"\n    {{\n    }}\n}}\n"
            )
        };
        let path = write("rate", &stage("(1, 1, 1)"));
        let scene = super::load(&path).unwrap();
        assert!((scene.subjects[0].duration_s() - 2.0).abs() < 1e-6);
        let path = write("flat", &stage("(0, 0, 0)"));
        let err = super::load(&path).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, super::UsdError::Animation { .. }) && msg.contains("flat.usda") && msg.contains("/Box"), "{msg}");
    }
}
