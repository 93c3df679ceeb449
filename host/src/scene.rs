//! A host's scene: loaded or built, prepared once, planned on many times.

use std::ops::RangeInclusive;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use gait_runtime::env::{EnvConfig, EnvScene};
use gait_runtime::plan::{self, ExclusionSession, Progress, Shot, ShotPreset, Tour, TourRequest};
use gait_runtime::policy::{Policy, SceneIdentity};
use gait_runtime::roles::RoleOverride;
use gait_runtime::scene_kind::{self, KindProbe, SceneKind};
use gait_runtime::aesthetics::{CompositionModel, CompositionWeights, ObjectFramingModel, ObjectWeights};
use gait_runtime::render::DEFAULT_VERTICAL_FOV;
use gait_runtime::{Aabb, CameraDomain, Scene};

use crate::bundled::{self, BuiltinPolicy};
use crate::error::error_chain;
use crate::{HostError, PolicyChoice, RigSpec, ShotSpec, SubjectSpec, TourSpec};

/// Sides in pixels the judge's views may have.
pub const AESTHETIC_SIZE_RANGE: RangeInclusive<u32> = 16..=4096;

/// How a scene is prepared. `SceneOptions::default()` is what every front end uses when
/// the user gives nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneOptions {
    /// Side in pixels of the views the judge scores (the reward's A_t), in
    /// [`AESTHETIC_SIZE_RANGE`]. Default 240 (GAIT).
    pub aesthetic_size: u32,
    /// Least camera-to-surface distance in meters, > 0. Default 0.15.
    pub clearance_m: f32,
    /// The box the camera may occupy (meters, world frame), replacing the one derived from
    /// the scene's kind and bounds ([`CameraDomain::for_kind`]), for any kind. Default
    /// none.
    pub camera_domain: Option<Aabb>,
    /// Role overrides, applied in order after the scene's own (a sidecar, the host's
    /// `set_role` calls). Default none.
    pub roles: Vec<RoleOverride>,
    /// The scene's kind, replacing the one detected from its geometry
    /// ([`gait_runtime::scene_kind`]): its camera domain, its judge and which built-in
    /// policy serves it. Default none.
    pub scene_kind: Option<SceneKind>,
    /// Load limits and which files the scene may read (files only; a built-in or
    /// host-built scene ignores it). Default: [`gait_importers::LoadOptions::default`],
    /// assets only under the asset root ([`gait_importers::root_folder`]).
    pub load: gait_importers::LoadOptions,
    /// Moving subjects to add (the built-in figure, instances on a path), after those the
    /// file animates. Default none.
    pub subjects: Vec<SubjectSpec>,
}

impl Default for SceneOptions {
    fn default() -> Self {
        let env = EnvConfig::default();
        Self { aesthetic_size: env.aesthetic_size, clearance_m: env.clearance, camera_domain: None, roles: Vec::new(), scene_kind: None, load: gait_importers::LoadOptions::default(), subjects: Vec::new() }
    }
}

impl SceneOptions {
    /// The environment settings of every request on the scene, once the options are
    /// checked.
    pub fn env_config(&self) -> Result<EnvConfig, HostError> {
        if !AESTHETIC_SIZE_RANGE.contains(&self.aesthetic_size) {
            return Err(HostError::argument("aesthetic_size", format!("must be {}..={} pixels, got {}", AESTHETIC_SIZE_RANGE.start(), AESTHETIC_SIZE_RANGE.end(), self.aesthetic_size)));
        }
        if !(self.clearance_m.is_finite() && self.clearance_m > 0.0) {
            return Err(HostError::argument("clearance_m", format!("must be a positive number of meters, got {}", self.clearance_m)));
        }
        if let Some(d) = self.camera_domain {
            if !(d.min.is_finite() && d.max.is_finite()) || d.min.cmpge(d.max).any() {
                return Err(HostError::argument("camera_domain", format!("expected finite corners with min < max on every axis (meters), got {} .. {}", d.min, d.max)));
            }
        }
        Ok(EnvConfig { aesthetic_size: self.aesthetic_size, clearance: self.clearance_m, ..EnvConfig::default() })
    }
}

/// A scene prepared for requests: uploaded to the renderer, with its collision structure
/// and judge ([`EnvScene`]), its fingerprint, and the exclusions successive requests keep.
/// Shared between threads: tours and shots plan concurrently, each against a snapshot
/// of the exclusions.
pub struct HostScene {
    source: String,
    scene: Scene,
    stage: Arc<EnvScene>,
    config: EnvConfig,
    identity: SceneIdentity,
    kind_probe: KindProbe,
    exclusions: Mutex<ExclusionSession>,
    builtin_policy: OnceLock<Option<BuiltinPolicy>>,
}

/// A planned tour and how it was made.
pub struct HostTour {
    /// The tour.
    pub tour: Tour,
    /// The environment settings it was planned with (a policy's training settings).
    pub config: EnvConfig,
    /// Which policy rolled it out (`built-in policy for …`, `policy PATH`), or `None`
    /// when the planner did.
    pub policy: Option<String>,
}

impl HostScene {
    /// Loads `spec` (a .gltf/.glb/.usd/.usda/.usdc/.usdz path or `builtin:NAME[?seed=N]`;
    /// a `FILE.roles.json` beside a file applies) and prepares it.
    pub fn load(spec: &str, options: &SceneOptions) -> Result<Self, HostError> {
        // Checked before the file is read, so a bad option costs no load.
        let config = options.env_config()?;
        let scene = gait_importers::load_scene_with(spec, &options.load).map_err(|e| HostError::Scene { scene: spec.to_string(), cause: format!("cannot load: {}", error_chain(&e)) })?;
        Self::prepare(spec.to_string(), scene, options, config)
    }

    /// Prepares a scene the host built (its `metadata.source` names it in messages).
    pub fn new(scene: Scene, options: &SceneOptions) -> Result<Self, HostError> {
        let config = options.env_config()?;
        Self::prepare(scene.metadata.source.clone(), scene, options, config)
    }

    fn prepare(source: String, mut scene: Scene, options: &SceneOptions, mut config: EnvConfig) -> Result<Self, HostError> {
        let fail = |cause: String| HostError::Scene { scene: source.clone(), cause };
        if scene.meshes.is_empty() {
            return Err(fail("the scene has no meshes".into()));
        }
        scene.validate().map_err(|e| fail(error_chain(&e)))?;
        if options.camera_domain.is_some() {
            scene.set_camera_domain(options.camera_domain).map_err(|e| fail(format!("camera_domain: {}", error_chain(&e))))?;
        }
        for o in &options.roles {
            scene.set_role(&o.selector, o.role);
        }
        crate::subject::add_subjects(&mut scene, &source, &options.subjects)?;
        let mut stage = EnvScene::new(&scene, &config, None).map_err(|e| fail(format!("cannot prepare: {}", error_chain(&e))))?;
        let kind_probe = scene_kind::probe(stage.collision(), scene.bounds());
        let identity = SceneIdentity { fingerprint: scene.fingerprint(), kind: options.scene_kind.unwrap_or(kind_probe.kind) };
        // Each kind has its own camera domain and judge (docs/architecture.md § Scene kinds).
        // The host's box wins for any kind; an interior keeps the importer's box (a
        // built-in floor plan's inside of the walls) or its shrunk bounds.
        let object_judge = (identity.kind == SceneKind::Object).then(|| ObjectFramingModel::for_scene(&scene, ObjectWeights::default()));
        let domain = match (options.camera_domain, identity.kind, &object_judge) {
            (Some(b), _, _) => CameraDomain::Box(b),
            (None, SceneKind::Interior, _) => CameraDomain::Box(scene.camera_domain()),
            // The shell surrounds the object, not the ground it stands on.
            (None, kind, Some(judge)) => CameraDomain::for_kind(kind, judge.object_bounds(&scene), DEFAULT_VERTICAL_FOV),
            (None, kind, None) => CameraDomain::for_kind(kind, scene.bounds(), DEFAULT_VERTICAL_FOV),
        };
        if let CameraDomain::Orbit(shell) = domain {
            config.clearance = shell.clearance(config.clearance);
        }
        stage.set_domain(domain, config.clearance);
        if let Some(judge) = object_judge {
            stage.set_aesthetics(Box::new(judge));
        } else if identity.kind == SceneKind::Open {
            stage.set_aesthetics(Box::new(CompositionModel::for_open_scene(&scene, CompositionWeights::default())));
        }
        let stage = Arc::new(stage);
        let exclusions = Mutex::new(ExclusionSession::new(stage.clone(), config.clone()));
        Ok(Self { source, scene, stage, config, identity, kind_probe, exclusions, builtin_policy: OnceLock::new() })
    }

    /// What the scene was loaded from (a path, `builtin:NAME`, or the host's name for it).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The scene model.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The prepared stage: renderer, collision, judge, camera domain.
    pub fn stage(&self) -> &Arc<EnvScene> {
        &self.stage
    }

    /// The environment settings of requests on this scene.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// [`Scene::fingerprint`]: what a policy bound to one scene is checked against.
    pub fn fingerprint(&self) -> &str {
        &self.identity.fingerprint
    }

    /// The scene's kind: [`SceneOptions::scene_kind`], else the detected one.
    pub fn kind(&self) -> SceneKind {
        self.identity.kind
    }

    /// What the kind detection measured (its kind may differ from [`HostScene::kind`]
    /// when the host set one).
    pub fn kind_probe(&self) -> &KindProbe {
        &self.kind_probe
    }

    /// The fingerprint and kind a policy manifest is checked against.
    pub fn identity(&self) -> &SceneIdentity {
        &self.identity
    }

    /// The scene's exclusions, locked: add, remove, list. Do not hold the guard across a
    /// request on the same scene (it would wait for the guard).
    pub fn exclusions(&self) -> MutexGuard<'_, ExclusionSession> {
        self.exclusions.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The policy `choice` resolves to on this scene, with its label, or `None` for the
    /// planner.
    pub fn resolve_policy(&self, choice: &PolicyChoice) -> Result<Option<(Arc<Policy>, String)>, HostError> {
        match choice {
            PolicyChoice::Planner => Ok(None),
            PolicyChoice::Policy(p) => Ok(Some((p.clone(), format!("policy {}", p.model_path().display())))),
            PolicyChoice::Auto => {
                if self.builtin_policy.get().is_none() {
                    let found = bundled::policy_for(&self.identity).map_err(|source| HostError::Policy { what: "the built-in policy".into(), scene: self.source.clone(), source })?;
                    let _ = self.builtin_policy.set(found);
                }
                // Only a policy trained on this very scene: elsewhere the search returns
                // more in the same time (TourSpec::for_kind).
                Ok(self.builtin_policy.get().and_then(Option::as_ref).filter(|b| self.trained_here(&b.policy)).map(|b| (b.policy.clone(), b.label.clone())))
            }
        }
    }

    /// True when `policy` was trained on this very scene (its manifest names the scene's
    /// fingerprint), not on others of its kind.
    fn trained_here(&self, policy: &Policy) -> bool {
        policy.manifest().scene_fingerprint.eq_ignore_ascii_case(&self.identity.fingerprint)
    }

    /// The tour request front ends start from on this scene: [`TourSpec::for_kind`] of
    /// its kind.
    pub fn default_tour_spec(&self) -> TourSpec {
        TourSpec::for_kind(self.identity.kind)
    }

    /// Plans a tour: [`HostScene::tour_with_progress`] without progress reports.
    pub fn tour(&self, spec: &TourSpec) -> Result<HostTour, HostError> {
        self.tour_with_progress(spec, &mut |_| std::ops::ControlFlow::Continue(()))
    }

    /// Plans a tour against a snapshot of the scene's exclusions (the lock is not held
    /// while planning), with the policy `spec.policy` resolves to or the planner, then
    /// remembers its end pose when `spec.remember`. `progress` is called after each
    /// CMA-ES generation or policy step; returning `ControlFlow::Break` cancels.
    pub fn tour_with_progress(&self, spec: &TourSpec, progress: &mut dyn FnMut(Progress) -> std::ops::ControlFlow<()>) -> Result<HostTour, HostError> {
        let request = spec.to_request()?;
        // Each keyframe step has the tour's duration over the steps of the config it runs
        // with for the rig's move.
        let step_time = |config: &EnvConfig| Some(request.duration_s / config.steps.max(1) as f32);
        let plan_error = |source| HostError::Plan { scene: self.source.clone(), source };
        if let Some(movement) = spec.camera_move {
            let stage = self.stage_for(spec.rig.as_ref(), step_time(&self.config))?;
            let exclusions = self.exclusions().snapshot(&[], spec.remember).map_err(plan_error)?;
            let tour = plan::object_move_tour(&stage, &self.config, &TourRequest { exclusions, ..request }, movement).map_err(plan_error)?;
            if spec.remember {
                self.exclusions().remember(tour.end_pose()).map_err(plan_error)?;
            }
            return Ok(HostTour { tour, config: self.config.clone(), policy: None });
        }
        let policy = self.resolve_policy(&spec.policy)?;
        // A policy runs with the episode settings it was trained with.
        let config = match &policy {
            Some((p, label)) => p.tour_config(&self.config, &self.identity).map_err(|source| HostError::Policy { what: label.clone(), scene: self.source.clone(), source })?,
            None => self.config.clone(),
        };
        let stage = self.stage_for(spec.rig.as_ref(), step_time(&config))?;
        let exclusions = self.exclusions().snapshot(&[], spec.remember).map_err(plan_error)?;
        let actor = policy.as_ref().map(|(p, _)| p.as_ref() as &dyn plan::Actor);
        // A policy on the scene it was trained on runs alone; anywhere else a search
        // refines its steps when the request asks (docs/architecture.md § Planners).
        let policy_search = if policy.as_ref().is_some_and(|(p, _)| self.trained_here(p)) { None } else { request.policy_search };
        let tour = plan::suggest_tour_with_progress(&stage, &config, &TourRequest { exclusions, policy_search, ..request }, actor, progress).map_err(plan_error)?;
        let policy = policy.map(|(p, label)| (p, if policy_search.is_some() { format!("{label}, each step refined by a search") } else { label }));
        if spec.remember {
            self.exclusions().remember(tour.end_pose()).map_err(plan_error)?;
        }
        Ok(HostTour { tour, config, policy: policy.map(|(_, label)| label) })
    }

    /// The stage a request plans on: the scene's, or with `rig`, the same stage with the
    /// camera on that rig ([`RigSpec::constraint`]).
    fn stage_for(&self, rig: Option<&RigSpec>, step_time_s: Option<f32>) -> Result<Arc<EnvScene>, HostError> {
        match rig {
            None => Ok(self.stage.clone()),
            Some(spec) => Ok(Arc::new(self.stage.with_rig(spec.constraint(step_time_s)?))),
        }
    }

    /// An object scene's preset shots (hero, front, side, top), in the order asked, each
    /// at the distance the judge prefers, scored at the scene's aesthetic size.
    pub fn preset_shots(&self, presets: &[ShotPreset]) -> Result<Vec<(ShotPreset, Shot)>, HostError> {
        plan::preset_shots(&self.stage, presets, self.config.aesthetic_size).map_err(|source| HostError::Plan { scene: self.source.clone(), source })
    }

    /// The `spec.k` best distinct views, best first, against a snapshot of the scene's
    /// exclusions; with `spec.remember` the best (at most 4) become exclusions.
    pub fn shots(&self, spec: &ShotSpec) -> Result<Vec<Shot>, HostError> {
        let options = spec.to_options(self.config.aesthetic_size)?;
        let stage = self.stage_for(spec.rig.as_ref(), None)?;
        let plan_error = |source| HostError::Plan { scene: self.source.clone(), source };
        let exclusions = self.exclusions().snapshot(&[], spec.remember).map_err(plan_error)?;
        let shots = plan::suggest_shots(&stage, spec.k, &exclusions, spec.min_separation, &options).map_err(plan_error)?;
        if spec.remember {
            self.exclusions().remember_shots(&shots).map_err(plan_error)?;
        }
        Ok(shots)
    }
}
