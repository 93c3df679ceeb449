//! The GAIT episodes: [`VecTourEnv`] steps B cameras with one batched render per step;
//! [`TourEnv`] is its single-episode face.

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Instant;

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::aesthetics::AestheticModel;
use crate::camera::{NormalizedPose, Pose5};
use crate::collide::Invalid;
use crate::render::{Outputs, RenderSettings, Views};
use crate::reward::{self, Exclusion, RewardParts};
use crate::scene::Scene;
use super::config::{EnvConfig, EnvError, ACTION_HISTORY, EXCLUSION_FEATURES, EXCLUSION_SLOTS};
use super::stage::EnvScene;

/// What a policy sees at step t.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// `size × size × 3` sRGB bytes, rows top to bottom.
    pub image: Vec<u8>,
    /// Normalized pose `[x, y, z, yaw/π, pitch/(π/2)]`.
    pub pose: NormalizedPose,
    /// t / T ∈ [0, 1].
    pub t: f32,
    /// Per slot: normalized exclusion pose (5), current distance to it, radius; all zeros
    /// for an empty slot (radius 0 means "none").
    pub exclusions: [[f32; EXCLUSION_FEATURES]; EXCLUSION_SLOTS],
    /// The last actions, most recent first; zeros before the episode has them.
    pub recent_actions: [[f32; 5]; ACTION_HISTORY],
}

/// The result of one step of one environment.
#[derive(Clone, Debug, PartialEq)]
pub struct StepResult {
    /// The observation after the step.
    pub observation: Observation,
    /// r_t.
    pub reward: f32,
    /// A_t, S_t, D_t and validity.
    pub parts: RewardParts,
    /// Why the move was refused, if it was.
    pub invalid: Option<Invalid>,
    /// The camera pose after the step (world units).
    pub pose: Pose5,
    /// What the view after the step is of, and for how many keyframes it has been.
    pub subject: SubjectRun,
    /// True after the T-th step.
    pub done: bool,
}

/// The outcome of one step without its observation ([`VecTourEnv::step_rewards`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReward {
    /// r_t.
    pub reward: f32,
    /// A_t, S_t, D_t and validity.
    pub parts: RewardParts,
    /// Why the move was refused, if it was.
    pub invalid: Option<Invalid>,
    /// The camera pose after the step (world units).
    pub pose: Pose5,
    /// What the view after the step is of, and for how many keyframes it has been.
    pub subject: SubjectRun,
    /// True after the T-th step.
    pub done: bool,
}

/// What a camera's view is of, and for how many consecutive keyframes of the episode
/// (the start included) it has been: the planners' subject-run rule
/// (`TourConstraints::max_subject_run`). Not part of the reward.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SubjectRun {
    /// The view's main subject (an instance id, [`crate::SubjectTable::main_subject`]);
    /// `None` when no subject covers enough of the frame.
    pub subject: Option<u32>,
    /// Consecutive keyframes, ending here, whose main subject it is (0 without one).
    pub length: u32,
}

impl SubjectRun {
    /// The run after a view whose main subject is `next`.
    pub fn then(self, next: Option<u32>) -> Self {
        match next {
            Some(id) if self.subject == Some(id) => Self { subject: next, length: self.length + 1 },
            Some(_) => Self { subject: next, length: 1 },
            None => Self::default(),
        }
    }
}

/// An opaque copy of one environment's episode state ([`VecTourEnv::snapshot`]).
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeSnapshot(Episode);

/// How to start an episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ResetOptions {
    /// Start pose; `None` samples a random valid one from free space.
    pub start: Option<Pose5>,
    /// Exclusions for this episode (at most 4); `None` uses the training scheme when
    /// enabled, else none.
    pub exclusions: Option<Vec<Exclusion>>,
    /// Reseeds the environment's generator; `None` continues its sequence.
    pub seed: Option<u64>,
}

#[derive(Clone, Debug, PartialEq)]
struct Episode {
    rng: ChaCha8Rng,
    pose: Pose5,
    norm: NormalizedPose,
    /// The rig's joint values at `pose` (empty without a rig).
    joints: Vec<f32>,
    t: usize,
    history: VecDeque<[f32; 5]>,
    exclusions: Vec<Exclusion>,
    past_ends: VecDeque<NormalizedPose>,
    active: bool,
    /// What the current view is of.
    subject: SubjectRun,
}

/// B GAIT episodes stepped together on one scene.
pub struct VecTourEnv {
    scene: Arc<EnvScene>,
    config: EnvConfig,
    episodes: Vec<Episode>,
    obs_views: Views,
    aesthetic_views: Views,
    timings: StepTimings,
    /// Views this batch rendered ([`VecTourEnv::views_rendered`]).
    views_rendered: u64,
}

/// Where the wall time of [`VecTourEnv::step`] went, in seconds, summed over the steps
/// since the last [`VecTourEnv::take_timings`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTimings {
    /// Batched steps measured.
    pub steps: u64,
    /// Whole `step` calls.
    pub total: f64,
    /// Both batched renders (observations and aesthetic views), readback included, each
    /// timed on its own: with several render devices the observation render runs beside
    /// the aesthetic render and score, so the parts can add up to more than `total`.
    pub render: f64,
    /// Scoring the aesthetic views.
    pub aesthetics: f64,
    /// Validity checks of the moves (domain, geometry, clearance, segment).
    pub collision: f64,
}

impl StepTimings {
    /// Everything else: actions, reward terms, observation assembly.
    pub fn rest(&self) -> f64 {
        (self.total - self.render - self.aesthetics - self.collision).max(0.0)
    }
}

fn clamp_action(a: [f32; 5]) -> [f32; 5] {
    a.map(|v| v.clamp(-1.0, 1.0))
}

/// S_t and D_t of the (clamped) action `a` that moved a camera with action `history`
/// and `exclusions` from `before` to `after`. The kernel judges the commanded action
/// (GAIT's S), the motion term the move made (reward version 3).
fn smoothness_and_diversity(config: &EnvConfig, history: &VecDeque<[f32; 5]>, exclusions: &[Exclusion], before: &NormalizedPose, after: &NormalizedPose, a: &[f32; 5]) -> (f32, f32) {
    let previous: Vec<[f32; 5]> = history.iter().copied().collect();
    let made = reward::realized_action(before, after, &config.action_scale);
    (reward::smoothness(a, &previous) * reward::motion(&made, config.min_motion), reward::diversity(after, exclusions))
}

impl VecTourEnv {
    /// `count` environments on `scene` (see [`EnvScene::new`]). Environment i starts with
    /// seed i until reset with another.
    pub fn new(scene: &Scene, count: usize, config: EnvConfig, aesthetics: Option<Box<dyn AestheticModel>>) -> Result<Self, EnvError> {
        let shared = Arc::new(EnvScene::new(scene, &config, aesthetics)?);
        Self::with_scene(shared, count, config)
    }

    /// `count` environments on an already prepared scene.
    pub fn with_scene(scene: Arc<EnvScene>, count: usize, config: EnvConfig) -> Result<Self, EnvError> {
        if count == 0 {
            return Err(EnvError::Config("need at least one environment".into()));
        }
        if config.steps == 0 || config.observation_size == 0 || config.aesthetic_size == 0 {
            return Err(EnvError::Config(format!("steps, observation_size and aesthetic_size must be positive: {config:?}")));
        }
        let [lo, hi] = config.exclusion_radius;
        if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
            return Err(EnvError::Config(format!("exclusion_radius must satisfy 0 < min <= max, got {:?}", config.exclusion_radius)));
        }
        if !(config.min_motion.is_finite() && config.min_motion >= 0.0) {
            return Err(EnvError::Config(format!("min_motion must be finite and >= 0 (action units), got {}", config.min_motion)));
        }
        let observation = RenderSettings { lod_error_px: config.observation_lod_error_px, ..RenderSettings::square(1, Outputs::COLOR) };
        observation.check_lod_error_px().map_err(|e| EnvError::Config(format!("observation_{e}")))?;
        let episodes = (0..count)
            .map(|i| Episode { rng: ChaCha8Rng::seed_from_u64(i as u64), pose: Pose5::new(glam::Vec3::ZERO, 0.0, 0.0), norm: [0.0; 5], joints: Vec::new(), t: 0, history: VecDeque::new(), exclusions: Vec::new(), past_ends: VecDeque::new(), active: false, subject: SubjectRun::default() })
            .collect();
        Ok(Self { scene, config, episodes, obs_views: Views::default(), aesthetic_views: Views::default(), timings: StepTimings::default(), views_rendered: 0 })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.episodes.len()
    }

    /// Always false (a batch has at least one environment).
    pub fn is_empty(&self) -> bool {
        self.episodes.is_empty()
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The shared scene state.
    pub fn scene(&self) -> &Arc<EnvScene> {
        &self.scene
    }

    /// The step timings accumulated since the last call, and resets them.
    pub fn take_timings(&mut self) -> StepTimings {
        std::mem::take(&mut self.timings)
    }

    /// Current world pose of environment `i`.
    pub fn pose(&self, i: usize) -> Option<Pose5> {
        self.episodes.get(i).map(|e| e.pose)
    }

    /// The rig's joint values of environment `i` (empty without a rig; see
    /// [`EnvScene::with_rig`]).
    pub fn joints(&self, i: usize) -> Option<&[f32]> {
        self.episodes.get(i).map(|e| e.joints.as_slice())
    }

    /// Views this batch has rendered since it was made: aesthetic views (one per valid
    /// move, one per reset for what the start is of) and observations.
    pub fn views_rendered(&self) -> u64 {
        self.views_rendered
    }

    /// Resets the environments listed in `which` (pairs of index and options) and returns
    /// their first observations, in the same order.
    pub fn reset_some(&mut self, which: &[(usize, ResetOptions)]) -> Result<Vec<Observation>, EnvError> {
        for (i, opts) in which {
            let n = self.episodes.len();
            let ep = self.episodes.get_mut(*i).ok_or_else(|| EnvError::Config(format!("environment {i} does not exist ({n} environments)")))?;
            if let Some(seed) = opts.seed {
                ep.rng = ChaCha8Rng::seed_from_u64(seed);
            }
            let (pose, joints) = match opts.start {
                Some(p) => self.scene.check_pose(p).map_err(|reason| EnvError::InvalidStart { pose: p.to_array(), reason })?,
                None => self.scene.sample_start_pose(ep.rng.next_u64()).ok_or_else(|| EnvError::NoFreeSpace(self.scene.name.clone()))?,
            };
            let exclusions = match &opts.exclusions {
                Some(list) => {
                    if list.len() > EXCLUSION_SLOTS {
                        return Err(EnvError::BadExclusions(format!("{} given, at most {EXCLUSION_SLOTS}", list.len())));
                    }
                    if let Some(e) = list.iter().find(|e| e.radius <= 0.0 || !e.radius.is_finite() || !e.pose.iter().all(|v| v.is_finite())) {
                        return Err(EnvError::BadExclusions(format!("radius must be positive and values finite, got {e:?}")));
                    }
                    list.clone()
                }
                None if self.config.training_exclusions => {
                    let [lo, hi] = self.config.exclusion_radius;
                    let ends: Vec<NormalizedPose> = ep.past_ends.iter().copied().collect();
                    ends.into_iter().map(|pose| Exclusion { pose, radius: ep.rng.random_range(lo..=hi) }).collect()
                }
                None => Vec::new(),
            };
            ep.pose = pose;
            ep.norm = self.scene.domain.normalize(pose);
            ep.joints = joints;
            ep.t = 0;
            ep.history.clear();
            ep.exclusions = exclusions;
            ep.active = true;
        }
        let idx: Vec<usize> = which.iter().map(|(i, _)| *i).collect();
        // What the start views are of, seen as the steps' views are.
        let poses: Vec<Pose5> = idx.iter().map(|&i| self.episodes[i].pose).collect();
        self.scene.renderer.render_into(&poses, &self.scene.aesthetic_settings(self.config.aesthetic_size, self.config.aesthetic_lod_error_px), &mut self.aesthetic_views)?;
        self.views_rendered += poses.len() as u64;
        for (k, &i) in idx.iter().enumerate() {
            self.episodes[i].subject = SubjectRun::default().then(self.scene.main_subject(&self.aesthetic_views, k));
        }
        self.observe(&idx)
    }

    /// Resets every environment with the same options, except that seeds, when given,
    /// become `seed + i` so the episodes differ.
    pub fn reset_all(&mut self, options: &ResetOptions) -> Result<Vec<Observation>, EnvError> {
        let which: Vec<(usize, ResetOptions)> = (0..self.len())
            .map(|i| (i, ResetOptions { seed: options.seed.map(|s| s.wrapping_add(i as u64)), ..options.clone() }))
            .collect();
        self.reset_some(&which)
    }

    /// Steps every environment with its action (each component in [−1, 1]; values outside
    /// are clipped). All environments must be in an active episode.
    pub fn step(&mut self, actions: &[[f32; 5]]) -> Result<Vec<StepResult>, EnvError> {
        let outcomes = self.advance(actions, true)?;
        let all: Vec<usize> = (0..actions.len()).collect();
        let observations = self.assemble_observations(&all);
        Ok(observations
            .into_iter()
            .zip(outcomes)
            .map(|(observation, o)| StepResult { observation, reward: o.reward, parts: o.parts, invalid: o.invalid, pose: o.pose, subject: o.subject, done: o.done })
            .collect())
    }

    /// [`VecTourEnv::step`] without the observation render: the same moves, validity and
    /// rewards (bit for bit), for planners that only need the return.
    pub fn step_rewards(&mut self, actions: &[[f32; 5]]) -> Result<Vec<StepReward>, EnvError> {
        self.advance(actions, false)
    }

    /// A copy of environment `i`'s episode state (pose, step, action history,
    /// exclusions, generator), to [`VecTourEnv::restore`] later into any environment of a
    /// batch on the same scene and config.
    pub fn snapshot(&self, i: usize) -> Option<EpisodeSnapshot> {
        self.episodes.get(i).map(|e| EpisodeSnapshot(e.clone()))
    }

    /// Puts a [`VecTourEnv::snapshot`] into environment `i`, so that it continues that
    /// episode from there.
    pub fn restore(&mut self, i: usize, snapshot: &EpisodeSnapshot) -> Result<(), EnvError> {
        let n = self.episodes.len();
        let ep = self.episodes.get_mut(i).ok_or_else(|| EnvError::Config(format!("environment {i} does not exist ({n} environments)")))?;
        *ep = snapshot.0.clone();
        Ok(())
    }

    /// Where `action` takes the camera of `ep`: its normalized pose, pose and rig joints,
    /// or why the move is refused.
    fn move_of(&self, ep: &Episode, action: &[f32; 5]) -> Result<(NormalizedPose, Pose5, Vec<f32>), Invalid> {
        let a = clamp_action(*action);
        let mut n = ep.norm;
        for k in 0..5 {
            n[k] += a[k] * self.config.action_scale[k];
        }
        self.scene.domain.clamp(&mut n);
        let next = self.scene.domain.pose(n);
        let (reached, joints) = self.scene.check_move(&ep.pose, &ep.joints, next)?;
        // A rig that moved to the nearest reachable pose sets the state.
        let norm = if reached == next { n } else { self.scene.domain.normalize(reached) };
        Ok((norm, reached, joints))
    }

    /// The factors of the reward of `action` from `state` that need no render: S_t and
    /// D_t of a valid move (r_t = A_t · S_t · D_t), `None` for a refused one (r_t = B).
    /// Exactly what [`VecTourEnv::step_rewards`] would compute; a search ranks
    /// candidates by them before it renders any (docs/architecture.md § Planners).
    pub fn preview(&self, state: &EpisodeSnapshot, action: &[f32; 5]) -> Option<(f32, f32)> {
        let ep = &state.0;
        let (norm, ..) = self.move_of(ep, action).ok()?;
        Some(smoothness_and_diversity(&self.config, &ep.history, &ep.exclusions, &ep.norm, &norm, &clamp_action(*action)))
    }

    /// Moves every camera, scores the valid views and updates the episodes; with
    /// `observe`, also renders the observations of the new poses into `obs_views`,
    /// beside the aesthetic render and score (a renderer with several devices runs them
    /// on different ones).
    fn advance(&mut self, actions: &[[f32; 5]], observe: bool) -> Result<Vec<StepReward>, EnvError> {
        if actions.len() != self.episodes.len() {
            return Err(EnvError::ActionCount { expected: self.episodes.len(), got: actions.len() });
        }
        for (env, (a, ep)) in actions.iter().zip(&self.episodes).enumerate() {
            if !a.iter().all(|v| v.is_finite()) {
                return Err(EnvError::NonFiniteAction { env, action: *a });
            }
            if !ep.active {
                return Err(EnvError::NeedsReset { env });
            }
        }
        let started = Instant::now();
        let mut collision_s = 0.0;
        let mut invalid = Vec::with_capacity(actions.len());
        let before: Vec<NormalizedPose> = self.episodes.iter().map(|ep| ep.norm).collect();
        for i in 0..actions.len() {
            let t0 = Instant::now();
            let moved = self.move_of(&self.episodes[i], &actions[i]);
            collision_s += t0.elapsed().as_secs_f64();
            match moved {
                Ok((norm, pose, joints)) => {
                    let ep = &mut self.episodes[i];
                    (ep.norm, ep.pose, ep.joints) = (norm, pose, joints);
                    invalid.push(None);
                }
                Err(reason) => invalid.push(Some(reason)),
            }
        }
        // One batched aesthetic render for the valid moves.
        let valid_idx: Vec<usize> = (0..actions.len()).filter(|&i| invalid[i].is_none()).collect();
        let valid_poses: Vec<Pose5> = valid_idx.iter().map(|&i| self.episodes[i].pose).collect();
        let mut aesthetic = vec![0.0f32; actions.len()];
        let (mut render_s, mut aesthetics_s) = (0.0, 0.0);
        let obs_poses: Vec<Pose5> = if observe { self.episodes.iter().map(|e| e.pose).collect() } else { Vec::new() };
        let obs_settings = self.observation_settings();
        let (scene, aesthetic_views, obs_views) = (&*self.scene, &mut self.aesthetic_views, &mut self.obs_views);
        let (aesthetic_size, aesthetic_lod) = (self.config.aesthetic_size, self.config.aesthetic_lod_error_px);
        let score = |aesthetic_views: &mut Views| -> Result<(Vec<f32>, f64, f64), EnvError> {
            if valid_poses.is_empty() {
                return Ok((Vec::new(), 0.0, 0.0));
            }
            let t0 = Instant::now();
            scene.renderer.render_into(&valid_poses, &scene.aesthetic_settings(aesthetic_size, aesthetic_lod), aesthetic_views)?;
            let t1 = Instant::now();
            let scores = scene.score_views(aesthetic_views, &valid_poses)?;
            Ok((scores, (t1 - t0).as_secs_f64(), t1.elapsed().as_secs_f64()))
        };
        let render_observations = |obs_views: &mut Views| -> Result<f64, EnvError> {
            let t0 = Instant::now();
            scene.renderer.render_into(&obs_poses, &obs_settings, obs_views)?;
            Ok(t0.elapsed().as_secs_f64())
        };
        let (scored, observed) = if !observe {
            (score(aesthetic_views), Ok(0.0))
        } else if scene.renderer.device_count() > 1 && !valid_poses.is_empty() {
            std::thread::scope(|s| {
                let obs = s.spawn(|| render_observations(obs_views));
                let scored = score(aesthetic_views);
                (scored, obs.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            })
        } else {
            (score(aesthetic_views), render_observations(obs_views))
        };
        let (scores, aesthetic_render_s, score_s) = scored?;
        render_s += aesthetic_render_s + observed?;
        self.views_rendered += (valid_poses.len() + obs_poses.len()) as u64;
        aesthetics_s += score_s;
        let mut subjects: Vec<Option<u32>> = vec![None; actions.len()];
        for (k, (&i, s)) in valid_idx.iter().zip(scores).enumerate() {
            aesthetic[i] = s;
            subjects[i] = self.scene.main_subject(&self.aesthetic_views, k);
        }
        let mut parts = Vec::with_capacity(actions.len());
        for (i, (ep, a)) in self.episodes.iter_mut().zip(actions).enumerate() {
            let a = clamp_action(*a);
            let (smoothness, diversity) = smoothness_and_diversity(&self.config, &ep.history, &ep.exclusions, &before[i], &ep.norm, &a);
            let p = RewardParts { aesthetic: aesthetic[i], smoothness, diversity, valid: invalid[i].is_none() };
            parts.push(p);
            // A refused move leaves the camera, and so its subject, where it was.
            if invalid[i].is_none() {
                ep.subject = ep.subject.then(subjects[i]);
            }
            ep.history.push_front(a);
            ep.history.truncate(ACTION_HISTORY);
            ep.t += 1;
            if ep.t >= self.config.steps {
                ep.active = false;
                ep.past_ends.push_front(ep.norm);
                ep.past_ends.truncate(EXCLUSION_SLOTS);
            }
        }
        let t = &mut self.timings;
        t.steps += 1;
        t.total += started.elapsed().as_secs_f64();
        t.render += render_s;
        t.aesthetics += aesthetics_s;
        t.collision += collision_s;
        Ok(parts
            .into_iter()
            .zip(invalid)
            .zip(&self.episodes)
            .map(|((parts, invalid), ep)| StepReward { reward: parts.reward(), parts, invalid, pose: ep.pose, subject: ep.subject, done: !ep.active })
            .collect())
    }

    fn observation_settings(&self) -> RenderSettings {
        RenderSettings { lod_error_px: self.config.observation_lod_error_px, ..RenderSettings::square(self.config.observation_size, Outputs::COLOR) }
    }

    /// Renders and assembles the observations of environments `idx`.
    fn observe(&mut self, idx: &[usize]) -> Result<Vec<Observation>, EnvError> {
        let poses: Vec<Pose5> = idx.iter().map(|&i| self.episodes[i].pose).collect();
        let settings = self.observation_settings();
        self.scene.renderer.render_into(&poses, &settings, &mut self.obs_views)?;
        self.views_rendered += poses.len() as u64;
        Ok(self.assemble_observations(idx))
    }

    /// The observations of environments `idx` from `obs_views`, view `k` for `idx[k]`.
    fn assemble_observations(&self, idx: &[usize]) -> Vec<Observation> {
        idx.iter()
            .enumerate()
            .map(|(k, &i)| {
                let ep = &self.episodes[i];
                let mut exclusions = [[0.0; EXCLUSION_FEATURES]; EXCLUSION_SLOTS];
                for (slot, e) in exclusions.iter_mut().zip(&ep.exclusions) {
                    slot[..5].copy_from_slice(&e.pose);
                    slot[5] = reward::pose_distance(&ep.norm, &e.pose);
                    slot[6] = e.radius;
                }
                let mut recent_actions = [[0.0; 5]; ACTION_HISTORY];
                for (slot, a) in recent_actions.iter_mut().zip(&ep.history) {
                    *slot = *a;
                }
                Observation { image: self.obs_views.rgb_of(k).unwrap_or(&[]).to_vec(), pose: ep.norm, t: ep.t as f32 / self.config.steps as f32, exclusions, recent_actions }
            })
            .collect()
    }
}

/// One GAIT episode at a time: [`VecTourEnv`] with a single environment.
pub struct TourEnv {
    inner: VecTourEnv,
}

impl TourEnv {
    /// An environment on `scene` (see [`EnvScene::new`]).
    pub fn new(scene: &Scene, config: EnvConfig, aesthetics: Option<Box<dyn AestheticModel>>) -> Result<Self, EnvError> {
        Ok(Self { inner: VecTourEnv::new(scene, 1, config, aesthetics)? })
    }

    /// An environment on an already prepared scene.
    pub fn with_scene(scene: Arc<EnvScene>, config: EnvConfig) -> Result<Self, EnvError> {
        Ok(Self { inner: VecTourEnv::with_scene(scene, 1, config)? })
    }

    /// Starts an episode and returns its first observation.
    pub fn reset(&mut self, options: ResetOptions) -> Result<Observation, EnvError> {
        let mut obs = self.inner.reset_some(&[(0, options)])?;
        obs.pop().ok_or(EnvError::NeedsReset { env: 0 })
    }

    /// Applies one action.
    pub fn step(&mut self, action: [f32; 5]) -> Result<StepResult, EnvError> {
        let mut r = self.inner.step(&[action])?;
        r.pop().ok_or(EnvError::NeedsReset { env: 0 })
    }

    /// Current world pose.
    pub fn pose(&self) -> Pose5 {
        self.inner.episodes[0].pose
    }

    /// The rig's joint values (empty without a rig).
    pub fn joints(&self) -> &[f32] {
        &self.inner.episodes[0].joints
    }

    /// What the current view is of, and for how many keyframes.
    pub fn subject(&self) -> SubjectRun {
        self.inner.episodes[0].subject
    }

    /// Views rendered since the environment was made ([`VecTourEnv::views_rendered`]).
    pub fn views_rendered(&self) -> u64 {
        self.inner.views_rendered
    }

    /// A copy of the episode state ([`VecTourEnv::snapshot`]).
    pub fn snapshot(&self) -> EpisodeSnapshot {
        EpisodeSnapshot(self.inner.episodes[0].clone())
    }

    /// Continues from a [`TourEnv::snapshot`] (or one of a [`VecTourEnv`] on the same
    /// scene and config).
    pub fn restore(&mut self, snapshot: &EpisodeSnapshot) {
        self.inner.episodes[0] = snapshot.0.clone();
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        self.inner.config()
    }

    /// The shared scene state.
    pub fn scene(&self) -> &Arc<EnvScene> {
        self.inner.scene()
    }

    /// The step timings accumulated since the last call ([`VecTourEnv::take_timings`]).
    pub fn take_timings(&mut self) -> StepTimings {
        self.inner.take_timings()
    }
}

#[cfg(test)]
mod tests {
    use super::SubjectRun;

    #[test]
    fn a_subject_run_counts_consecutive_views_of_one_subject() {
        let run = SubjectRun::default().then(Some(4)).then(Some(4)).then(Some(4));
        assert_eq!(run, SubjectRun { subject: Some(4), length: 3 });
        assert_eq!(run.then(Some(5)), SubjectRun { subject: Some(5), length: 1 });
        assert_eq!(run.then(None), SubjectRun::default());
        assert_eq!(run.then(None).then(Some(4)).length, 1, "a view of no subject ends the run");
    }
}
