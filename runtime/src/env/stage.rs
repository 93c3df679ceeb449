//! The prepared stage of one scene: the uploaded renderer, the collision structure and the
//! judge, built once and shared by every episode, tour and shot request on the scene.

use crate::aesthetics::{AestheticModel, AestheticsError, CompositionModel, CompositionWeights, View};
use crate::camera::Pose5;
use crate::collide::CollisionWorld;
use crate::domain::CameraDomain;
use crate::render::{Outputs, RenderSettings, Renderer, Views};
use crate::scene::Scene;
use super::config::{EnvConfig, EnvError};

/// Scene-wide state shared by every environment of a batch.
pub struct EnvScene {
    pub(super) renderer: Renderer,
    pub(super) collision: CollisionWorld,
    aesthetics: Box<dyn AestheticModel>,
    pub(super) domain: CameraDomain,
    pub(super) name: String,
    /// Threads that score a batch of views: the cores (asking the OS reads cgroup files,
    /// too slow to repeat every step).
    score_threads: usize,
}

impl EnvScene {
    /// Uploads `scene`, builds its collision structure and sets up the aesthetic model
    /// (`None`: the built-in composition model with default weights).
    pub fn new(scene: &Scene, config: &EnvConfig, aesthetics: Option<Box<dyn AestheticModel>>) -> Result<Self, EnvError> {
        let renderer = Renderer::new(scene)?;
        let mut collision = CollisionWorld::new(scene)?;
        collision.clearance = config.clearance;
        let aesthetics = aesthetics.unwrap_or_else(|| Box::new(CompositionModel::for_scene(scene, CompositionWeights::default())));
        let score_threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        Ok(Self { renderer, collision, aesthetics, domain: CameraDomain::Box(scene.camera_domain()), name: scene.metadata.name.clone(), score_threads })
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
        self.collision.set_domain(domain);
        self.collision.clearance = clearance;
    }

    /// Replaces the judge (the reward's A_t) before any episode runs on the scene.
    pub fn set_aesthetics(&mut self, aesthetics: Box<dyn AestheticModel>) {
        self.aesthetics = aesthetics;
    }

    /// Aesthetic scores of `poses` rendered at `size`.
    pub fn score_poses(&self, poses: &[Pose5], size: u32) -> Result<Vec<f32>, EnvError> {
        let views = self.renderer.render(poses, &self.aesthetic_settings(size))?;
        self.score_views(&views, poses)
    }

    /// Scores of `poses` rendered at `size`, each with the judge's terms
    /// ([`AestheticModel::terms_json`]).
    pub fn explain_poses(&self, poses: &[Pose5], size: u32) -> Result<Vec<(f32, serde_json::Value)>, EnvError> {
        let views = self.renderer.render(poses, &self.aesthetic_settings(size))?;
        let scores = self.score_views(&views, poses)?;
        Ok(scores.into_iter().enumerate().map(|(i, s)| (s, self.aesthetics.terms_json(&View::of(&views, i, poses[i].pitch)))).collect())
    }

    /// Render settings for aesthetic views at `size`: the outputs the model reads.
    pub(super) fn aesthetic_settings(&self, size: u32) -> RenderSettings {
        let needs = self.aesthetics.needs();
        RenderSettings::square(size, Outputs { color: true, depth: needs.depth, ids: needs.ids })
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
