//! The prepared stage of one scene: the uploaded renderer, the collision structure and the
//! judge, built once and shared by every episode, tour and shot request on the scene; and
//! optionally the camera's rig, which decides which poses the camera can take
//! (docs/architecture.md § Rigs).

use std::sync::Arc;

use crate::aesthetics::{AestheticModel, AestheticsError, CompositionModel, CompositionWeights, View};
use crate::camera::Pose5;
use crate::collide::{CollisionWorld, Invalid};
use crate::rig::RigConstraint;
use crate::domain::CameraDomain;
use crate::render::{Outputs, RenderSettings, Renderer, Views};
use crate::roles::SubjectTable;
use crate::scene::Scene;
use super::config::{EnvConfig, EnvError};

/// Joint configurations [`EnvScene::sample_start_pose`] draws for a rig before it gives up.
pub const RIG_START_TRIES: usize = 2_000;

/// Scene-wide state shared by every environment of a batch. The heavy parts are shared,
/// so [`EnvScene::with_rig`] is cheap.
pub struct EnvScene {
    pub(super) renderer: Arc<Renderer>,
    pub(super) collision: Arc<CollisionWorld>,
    aesthetics: Arc<dyn AestheticModel>,
    rig: Option<Arc<RigConstraint>>,
    pub(super) domain: CameraDomain,
    pub(super) name: String,
    /// Threads that score a batch of views: the cores (asking the OS reads cgroup files,
    /// too slow to repeat every step).
    score_threads: usize,
    /// Which instances are subjects: what each aesthetic view is of.
    subjects: Arc<SubjectTable>,
}

impl EnvScene {
    /// Uploads `scene`, builds its collision structure and sets up the aesthetic model
    /// (`None`: the built-in composition model with default weights).
    pub fn new(scene: &Scene, config: &EnvConfig, aesthetics: Option<Box<dyn AestheticModel>>) -> Result<Self, EnvError> {
        let renderer = Renderer::new(scene)?;
        let mut collision = CollisionWorld::new(scene)?;
        collision.clearance = config.clearance;
        let aesthetics: Arc<dyn AestheticModel> = match aesthetics {
            Some(model) => Arc::from(model),
            None => Arc::new(CompositionModel::for_scene(scene, CompositionWeights::default())),
        };
        let score_threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        Ok(Self { renderer: Arc::new(renderer), collision: Arc::new(collision), aesthetics, rig: None, domain: CameraDomain::Box(scene.camera_domain()), name: scene.metadata.name.clone(), score_threads, subjects: Arc::new(SubjectTable::new(&scene.roles())) })
    }

    /// The renderer.
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// The collision structure.
    pub fn collision(&self) -> &CollisionWorld {
        &self.collision
    }

    /// The camera domain: the scene's box ([`Scene::camera_domain`]) unless
    /// [`EnvScene::set_domain`] replaced it.
    pub fn domain(&self) -> CameraDomain {
        self.domain
    }

    /// Replaces the camera domain (validity and normalized units) and the least
    /// camera-to-surface distance in meters, before any episode runs on the scene.
    pub fn set_domain(&mut self, domain: CameraDomain, clearance: f32) {
        self.domain = domain;
        let collision = Arc::make_mut(&mut self.collision);
        collision.set_domain(domain);
        collision.clearance = clearance;
    }

    /// Replaces the judge (the reward's A_t) before any episode runs on the scene.
    pub fn set_aesthetics(&mut self, aesthetics: Box<dyn AestheticModel>) {
        self.aesthetics = Arc::from(aesthetics);
    }

    /// The same stage with the camera carried by `rig`: every pose the environment, the
    /// planners and the shot search take is then one the rig reaches with its links
    /// clear of the scene. Shares the renderer, the collision structure and the judge.
    pub fn with_rig(&self, rig: RigConstraint) -> EnvScene {
        EnvScene {
            renderer: self.renderer.clone(),
            collision: self.collision.clone(),
            aesthetics: self.aesthetics.clone(),
            rig: Some(Arc::new(rig)),
            domain: self.domain,
            name: self.name.clone(),
            score_threads: self.score_threads,
            subjects: self.subjects.clone(),
        }
    }

    /// The camera's rig, when it has one.
    pub fn rig(&self) -> Option<&RigConstraint> {
        self.rig.as_deref()
    }

    /// Checks a camera pose on its own (a start, a shot): valid in the scene and, with a
    /// rig, reachable with the links clear. Returns the pose the camera takes (the
    /// nearest reachable one under [`crate::rig::RigReach::Nearest`]) and the rig's
    /// joints there (empty without a rig).
    pub fn check_pose(&self, pose: Pose5) -> Result<(Pose5, Vec<f32>), Invalid> {
        let Some(rig) = &self.rig else {
            self.collision.check_point(pose.position)?;
            return Ok((pose, Vec::new()));
        };
        let (reached, q) = rig.solve(&pose, None)?;
        self.check_pitch(&reached)?;
        rig.check_joints(&self.collision, &q)?;
        Ok((reached, q))
    }

    /// Checks a camera move from `from` (with the rig's joints `from_joints`) to `to`:
    /// the end pose and the straight segment and, with a rig, the joint-space move
    /// there ([`RigConstraint::check_move`]). Returns what [`EnvScene::check_pose`] does.
    pub fn check_move(&self, from: &Pose5, from_joints: &[f32], to: Pose5) -> Result<(Pose5, Vec<f32>), Invalid> {
        let Some(rig) = &self.rig else {
            self.collision.check_step(from.position, to.position)?;
            return Ok((to, Vec::new()));
        };
        let (reached, q) = rig.solve(&to, Some(from_joints))?;
        self.check_pitch(&reached)?;
        self.collision.check_step(from.position, reached.position)?;
        rig.check_move(&self.collision, from_joints, &q)?;
        Ok((reached, q))
    }

    /// The steepest pitch the domain allows, radians.
    fn max_pitch(&self) -> f32 {
        self.domain.tilt_limit() * std::f32::consts::FRAC_PI_2
    }

    /// A nearest reachable pose may tilt past the domain's limit: refused.
    fn check_pitch(&self, pose: &Pose5) -> Result<(), Invalid> {
        if pose.pitch.abs() > self.max_pitch() + 1e-4 {
            return Err(Invalid::Unreachable);
        }
        Ok(())
    }

    /// A random valid start pose (seeded) and the rig's joints there: the collision
    /// world's sampler, or with a rig, random joint values ([`RigConstraint::sample`]).
    pub fn sample_start_pose(&self, seed: u64) -> Option<(Pose5, Vec<f32>)> {
        match &self.rig {
            None => self.collision.sample_start_pose(seed).map(|p| (p, Vec::new())),
            Some(rig) => rig.sample(&self.collision, self.max_pitch(), seed, RIG_START_TRIES),
        }
    }

    /// Aesthetic scores of `poses` rendered at `size`.
    pub fn score_poses(&self, poses: &[Pose5], size: u32) -> Result<Vec<f32>, EnvError> {
        let views = self.renderer.render(poses, &self.aesthetic_settings(size, 0.0))?;
        self.score_views(&views, poses)
    }

    /// Scores of `poses` rendered at `size`, each with the judge's terms
    /// ([`AestheticModel::terms_json`]).
    pub fn explain_poses(&self, poses: &[Pose5], size: u32) -> Result<Vec<(f32, serde_json::Value)>, EnvError> {
        let views = self.renderer.render(poses, &self.aesthetic_settings(size, 0.0))?;
        let scores = self.score_views(&views, poses)?;
        Ok(scores.into_iter().enumerate().map(|(i, s)| (s, self.aesthetics.terms_json(&View::of(&views, i, poses[i].pitch)))).collect())
    }

    /// Render settings for aesthetic views at `size` with a level-of-detail error bound
    /// in pixels (0: full detail): the outputs the model reads, and the ids, which say
    /// what each view is of ([`EnvScene::main_subject`]).
    pub(super) fn aesthetic_settings(&self, size: u32, lod_error_px: f32) -> RenderSettings {
        let needs = self.aesthetics.needs();
        RenderSettings { lod_error_px, ..RenderSettings::square(size, Outputs { color: true, depth: needs.depth, ids: true }) }
    }

    /// The main subject of view `i` of `views` (rendered with ids):
    /// [`SubjectTable::main_subject`].
    pub fn main_subject(&self, views: &Views, i: usize) -> Option<u32> {
        views.ids_of(i).and_then(|ids| self.subjects.main_subject(ids))
    }

    pub(super) fn score_views(&self, views: &Views, poses: &[Pose5]) -> Result<Vec<f32>, EnvError> {
        let list: Vec<View<'_>> = (0..views.count)
            .map(|i| View::of(views, i, poses[i].pitch))
            .collect();
        // Scoring is CPU work independent per view: spread it over the cores.
        let threads = self.score_threads.min(list.len().max(1));
        let chunk = list.len().div_ceil(threads.max(1)).max(1);
        let model = &*self.aesthetics;
        let parts: Vec<Result<Vec<f32>, AestheticsError>> = std::thread::scope(|s| {
            let handles: Vec<_> = list.chunks(chunk).map(|c| s.spawn(move || model.score(c))).collect();
            // A panic in a scoring thread is a bug: re-raise it rather than lose scores.
            handles.into_iter().map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))).collect()
        });
        let mut scores = Vec::with_capacity(list.len());
        for p in parts {
            scores.extend(p?);
        }
        Ok(scores)
    }
}
