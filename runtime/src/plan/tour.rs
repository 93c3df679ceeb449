//! Tours: [`suggest_tour`] turns a scene, a start (given or sampled), exclusions and a
//! policy or the CMA-ES planner into a [`Tour`]: 16 keyframes (T = 15 steps) with their
//! scores and rewards, and the dense collision-checked path between them.
//!
//! Every keyframe comes from stepping a [`TourEnv`] with the configured [`EnvConfig`], so
//! its reward parts are exactly the environment's: with a policy the environment is rolled
//! out with it (one render per step); without, the planner's best action sequence is
//! replayed at the configured aesthetic size.

use std::ops::ControlFlow;
use std::sync::Arc;

use crate::camera::{NormalizedPose, Pose5};
use crate::collide::Invalid;
use crate::env::{EnvConfig, EnvScene, EpisodeSnapshot, Observation, ResetOptions, StepResult, SubjectRun, TourEnv, VecTourEnv};
use crate::plan::interp::{self, Interpolation, SegmentRepair};
use crate::plan::rig_path::{self, RigTrack};
use crate::plan::planner::{self, PlanOutcome, PlannerMode, PlannerOptions, StepSearchOptions};
use crate::plan::{check_exclusions, mix_seed, Actor, PlanError, Progress, TourConstraints};
use crate::reward::{self, Exclusion, RewardParts};

/// GAIT's discount factor, for [`Tour::discounted_return`].
pub const DISCOUNT: f32 = 0.99;

/// Largest accepted [`TourRequest::frames_between`].
pub const MAX_FRAMES_BETWEEN: usize = 1_000;
/// Largest accepted [`TourRequest::start_candidates`].
pub const MAX_START_CANDIDATES: usize = 10_000;

/// What to plan.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TourRequest {
    /// Start pose (meters, radians); must be a valid camera pose. `None`: the best of
    /// `start_candidates` sampled valid poses.
    pub start: Option<Pose5>,
    /// How many valid start poses to sample when `start` is `None`; the one with the
    /// highest aesthetic score (at the configured aesthetic size) times its diversity
    /// D with respect to the exclusions wins. Default 32.
    pub start_candidates: usize,
    /// Exclusion poses (normalized units) with radii; at most 4.
    pub exclusions: Vec<Exclusion>,
    /// Seed of the start sampling and of the environment.
    pub seed: u64,
    /// CMA-ES options, used when no policy is given.
    pub planner: PlannerOptions,
    /// How poses between keyframes are made. Default [`Interpolation::Linear`].
    pub interpolation: Interpolation,
    /// Dense poses between consecutive keyframes. Default 9 (GAIT: 16 keyframes → 151
    /// frames, 5 s at 30 fps).
    pub frames_between: usize,
    /// Duration of the whole tour in seconds, for [`Tour::sample`] and the frame rate.
    /// Default 5.
    pub duration_s: f32,
    /// What every keyframe must satisfy while an alternative exists: the score floor and
    /// staying out of exclusions. Default [`TourConstraints::default`].
    #[serde(default)]
    pub constraints: TourConstraints,
    /// With a policy: the local search that refines each action it proposes
    /// ([`PolicySearch`]). `None`: the policy's actions as they are. Default `None`
    /// (hosts ask for it through `TourSpec::policy_search`).
    #[serde(default)]
    pub policy_search: Option<PolicySearch>,
}

impl Default for TourRequest {
    fn default() -> Self {
        Self { start: None, start_candidates: 32, exclusions: Vec::new(), seed: 0, planner: PlannerOptions::default(), interpolation: Interpolation::Linear, frames_between: 9, duration_s: 5.0, constraints: TourConstraints::default(), policy_search: None }
    }
}

/// Policy plus search (docs/architecture.md § Planners): at every step the policy
/// proposes an action, a CMA-ES of `popsize` × `generations` views at `aesthetic_size`
/// pixels starts at that proposal with step size `sigma` (action units) and ranks its
/// samples by the step's reward, and its best is kept when, replayed at the configured
/// size, it ranks above the proposal: the policy says where to look, the search makes
/// the step good on a scene the policy never saw. Deterministic: a fixed number of views
/// (`popsize · generations` candidates a step; [`PolicySearch::evaluations`] a tour), no clock. With the
/// interior policy shipped today it returns less than the same search started from the
/// previous action (docs/benchmarks.md § Anytime), so no default uses it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PolicySearch {
    /// Samples per generation, 2..=[`planner::MAX_POPSIZE`]. Default 24.
    pub popsize: usize,
    /// Generations per step, at least 1. Default 6.
    pub generations: u64,
    /// Initial step size in action units (actions lie in [−1, 1]). Default 0.3: the
    /// proposal is near a good step, and a wide search would leave it.
    pub sigma: f64,
    /// Side in pixels of the search's views. Default 84 (the judge's ranks at 84 px
    /// agree with 240 px: docs/benchmarks.md § Performance).
    pub aesthetic_size: u32,
}

impl Default for PolicySearch {
    fn default() -> Self {
        Self { popsize: 24, generations: 6, sigma: 0.3, aesthetic_size: 84 }
    }
}

impl PolicySearch {
    /// Candidate moves the search judges over a tour of `steps` steps (each rendered,
    /// unless the move is refused).
    pub fn evaluations(&self, steps: usize) -> u64 {
        self.popsize as u64 * self.generations * steps as u64
    }

    /// Checks the ranges of the fields.
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad = |name, reason: String| Err(PlanError::BadOption { name, reason });
        if !(2..=planner::MAX_POPSIZE).contains(&self.popsize) {
            return bad("policy_search.popsize", format!("must be in 2..={}, got {}", planner::MAX_POPSIZE, self.popsize));
        }
        if self.generations == 0 {
            return bad("policy_search.generations", "must be at least 1".into());
        }
        if !(self.sigma.is_finite() && self.sigma > 0.0) {
            return bad("policy_search.sigma", format!("must be finite and > 0, got {}", self.sigma));
        }
        if self.aesthetic_size == 0 {
            return bad("policy_search.aesthetic_size", "must be positive".into());
        }
        Ok(())
    }
}

/// Population, generations and step size (action units) of the local search that
/// repairs a keyframe breaking the [`TourConstraints`] (96 views at the planner's search
/// size, [`PlannerOptions::aesthetic_size`](crate::plan::PlannerOptions::aesthetic_size);
/// the repair found is kept only if it ranks higher at the configured size).
const REPAIR_POPSIZE: usize = 16;
const REPAIR_GENERATIONS: u64 = 6;
const REPAIR_SIGMA: f64 = 0.5;
/// Rounds of sampling for a start pose that satisfies the constraints: up to this many
/// times `start_candidates`.
const START_ROUNDS: u64 = 8;

/// Where a tour's actions came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum TourSource {
    /// A trained policy ([`Actor`]).
    Policy,
    /// CMA-ES over the whole action sequence.
    CmaEsSequence,
    /// CMA-ES one step at a time.
    CmaEsGreedy,
    /// An object move ([`crate::plan::moves::ObjectMove`]): a parametric path on the
    /// orbit shell.
    ObjectMove,
}

/// One keyframe of a tour.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Keyframe {
    /// Camera pose (meters, radians).
    pub pose: Pose5,
    /// The same pose in normalized units.
    pub normalized: NormalizedPose,
    /// Aesthetic score ∈ [0, 1] of the view at the configured aesthetic size. For a
    /// refused move (the camera stayed) it is the score of the unchanged view.
    pub aesthetic: f32,
    /// The action that led here (in [−1, 1]⁵); `None` for the start.
    pub action: Option<[f32; 5]>,
    /// The reward parts of the step that led here; `None` for the start.
    pub parts: Option<RewardParts>,
    /// r_t of that step; `None` for the start.
    pub reward: Option<f32>,
    /// Why that step was refused, if it was.
    pub invalid: Option<Invalid>,
    /// True when the planner's or policy's step broke the [`TourConstraints`] and a local
    /// search replaced it.
    pub repaired: bool,
    /// The rig's joint values here (empty without a rig; [`crate::rig::Rig::dofs`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub joints: Vec<f32>,
    /// What the view is of, and for how many keyframes in a row
    /// ([`TourConstraints::max_subject_run`]).
    pub subject: SubjectRun,
}

/// CMA-ES statistics of a planned tour.
pub type PlanStats = PlanOutcome;

/// The views a tour rendered, by what rendered them; each pose of a batch is one view,
/// whatever its size and outputs. A search's share is fixed by its options (population
/// × generations × steps candidate moves, less the refused ones, which are not
/// rendered), the others by the scene: [`Tour::views`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct TourViews {
    /// Start candidates scored (or the given start).
    pub start: u64,
    /// The planner's or the policy search's views.
    pub search: u64,
    /// The final rollout: each keyframe's aesthetic view and observation.
    pub rollout: u64,
    /// Local searches that repaired keyframes.
    pub repair: u64,
}

impl TourViews {
    /// Every view the tour rendered.
    pub fn total(&self) -> u64 {
        self.start + self.search + self.rollout + self.repair
    }
}

/// A camera tour: keyframes, rewards and the dense path.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Tour {
    /// T + 1 keyframes, the start first.
    pub keyframes: Vec<Keyframe>,
    /// r_1 … r_T.
    pub rewards: Vec<f32>,
    /// Σ r_t (undiscounted).
    pub total_return: f32,
    /// Σ 0.99^(t−1) r_t.
    pub discounted_return: f32,
    /// The exclusions the tour was planned against.
    pub exclusions: Vec<Exclusion>,
    /// Where the actions came from.
    pub source: TourSource,
    /// Planner statistics (CMA-ES tours only).
    pub planning: Option<PlanStats>,
    /// The views rendered to make the tour.
    pub views: TourViews,
    /// The interpolation of the dense path.
    pub interpolation: Interpolation,
    /// Dense path: every keyframe and `frames_between` poses between consecutive ones,
    /// all valid camera poses (meters, radians).
    pub frames: Vec<Pose5>,
    /// Dense poses between consecutive keyframes.
    pub frames_between: usize,
    /// Per keyframe segment, what the collision repair did.
    pub repairs: Vec<SegmentRepair>,
    /// Duration in seconds.
    pub duration_s: f32,
    /// Frame rate of `frames` in frames per second: (frames − 1) / duration.
    pub fps: f32,
    /// With a rig: the joints of every frame and the timing report
    /// ([`crate::plan::rig_path`]); the frames are then the rig's camera poses and the
    /// duration the one its velocity limits allow.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rig: Option<RigTrack>,
}

impl Tour {
    /// The pose at `seconds` ∈ [0, duration] (clamped): between dense frames, linear
    /// position and slerped orientation. Exactly frame i at i / fps.
    pub fn sample(&self, seconds: f32) -> Pose5 {
        let n = self.frames.len();
        if n <= 1 || self.duration_s.is_nan() || self.duration_s <= 0.0 {
            return self.frames.first().copied().unwrap_or_else(|| self.end_pose());
        }
        let s = if seconds.is_finite() { seconds.clamp(0.0, self.duration_s) } else { 0.0 };
        let mut u = s / self.duration_s * (n - 1) as f32;
        if (u - u.round()).abs() < 1e-4 {
            // On a frame time up to rounding: that frame exactly.
            u = u.round();
        }
        let i = (u.floor() as usize).min(n - 1);
        if i + 1 >= n {
            return self.frames[n - 1];
        }
        interp::lerp_pose(&self.frames[i], &self.frames[i + 1], u - i as f32)
    }

    /// The time in seconds of dense frame `i`.
    pub fn frame_time(&self, i: usize) -> f32 {
        if self.fps > 0.0 {
            i as f32 / self.fps
        } else {
            0.0
        }
    }

    /// The last keyframe's pose (what [`crate::plan::ExclusionSession`] remembers).
    pub fn end_pose(&self) -> Pose5 {
        self.keyframes.last().map(|k| k.pose).unwrap_or_else(|| Pose5::new(glam::Vec3::ZERO, 0.0, 0.0))
    }

    /// The keyframe poses.
    pub fn keyframe_poses(&self) -> Vec<Pose5> {
        self.keyframes.iter().map(|k| k.pose).collect()
    }
}

/// Picks the start: the given one (validated) or the best of the sampled candidates,
/// preferring those that satisfy the constraints (sampling up to [`START_ROUNDS`] times
/// as many while none does). Returns the pose, its aesthetic score at the configured
/// size and the views scored.
fn choose_start(scene: &EnvScene, config: &EnvConfig, request: &TourRequest) -> Result<(Pose5, f32, u64), PlanError> {
    if let Some(p) = request.start {
        if !p.to_array().iter().all(|v| v.is_finite()) {
            return Err(PlanError::BadOption { name: "start", reason: format!("pose {:?} is not finite", p.to_array()) });
        }
        let (p, _) = scene.check_pose(p).map_err(|reason| PlanError::InvalidStart { pose: p.to_array(), reason })?;
        let score = scene.score_poses(&[p], config.aesthetic_size)?;
        return Ok((p, score.first().copied().unwrap_or(0.0), 1));
    }
    if request.start_candidates == 0 {
        return Err(PlanError::BadOption { name: "start_candidates", reason: "must be at least 1 when no start is given".into() });
    }
    super::check_free_space(scene, request.seed)?;
    let domain = scene.domain();
    let n = request.start_candidates as u64;
    // (satisfies the constraints, A · D, pose, A)
    let mut best: Option<(bool, f32, Pose5, f32)> = None;
    let mut views = 0u64;
    for round in 0..START_ROUNDS {
        let candidates: Vec<Pose5> = (round * n..(round + 1) * n).filter_map(|i| scene.sample_start_pose(mix_seed(request.seed, 0x5747_0000 + i)).map(|(p, _)| p)).collect();
        for chunk in candidates.chunks(64) {
            let scores = scene.score_poses(chunk, config.aesthetic_size)?;
            views += chunk.len() as u64;
            for (p, &a) in chunk.iter().zip(&scores) {
                let d = reward::diversity(&domain.normalize(*p), &request.exclusions);
                let parts = RewardParts { aesthetic: a, smoothness: 1.0, diversity: d, valid: true };
                let ok = request.constraints.violation(&parts, 0.0) <= 0.0;
                let value = a * d;
                if best.is_none_or(|(bok, bv, ..)| (ok, value) > (bok, bv)) {
                    best = Some((ok, value, *p, a));
                }
            }
        }
        if best.is_some_and(|b| b.0) {
            break;
        }
    }
    let (_, _, pose, score) = best.ok_or(PlanError::NoStart)?;
    Ok((pose, score, views))
}

/// Runs one episode, asking `next` for each action. A step that breaks `constraints`
/// (or is refused) is replaced by the best step of a local CMA-ES around it when that
/// one ranks higher ([`TourConstraints::ranked_reward`]).
#[allow(clippy::too_many_arguments)]
fn rollout(scene: &Arc<EnvScene>, config: &EnvConfig, search_size: Option<u32>, start: Pose5, start_score: f32, exclusions: &[Exclusion], seed: u64, constraints: &TourConstraints, refine: Option<&PolicySearch>, mut next: impl FnMut(usize, &Observation) -> Result<[f32; 5], PlanError>) -> Result<Rollout, PlanError> {
    let env_config = EnvConfig { training_exclusions: false, ..config.clone() };
    let repair_config = EnvConfig { aesthetic_size: search_size.unwrap_or(config.aesthetic_size), ..env_config.clone() };
    // A search at a smaller size aims above the floor, as the planners' do.
    let repair_margin = if repair_config.aesthetic_size == config.aesthetic_size { 0.0 } else { constraints.planning_margin };
    let mut env = TourEnv::with_scene(scene.clone(), env_config.clone())?;
    let mut obs = env.reset(ResetOptions { start: Some(start), exclusions: Some(exclusions.to_vec()), seed: Some(seed) })?;
    let mut repair_env: Option<VecTourEnv> = None;
    let mut refine_env = match refine {
        Some(rf) => Some(VecTourEnv::with_scene(scene.clone(), rf.popsize, EnvConfig { aesthetic_size: rf.aesthetic_size, ..env_config.clone() })?),
        None => None,
    };
    let mut spent = refine.map(|_| SearchSpent::default());
    let domain = scene.domain();
    let mut keyframes = vec![Keyframe { pose: start, normalized: domain.normalize(start), aesthetic: start_score, action: None, parts: None, reward: None, invalid: None, repaired: false, joints: env.joints().to_vec(), subject: env.subject() }];
    let mut rewards = Vec::with_capacity(config.steps);
    for t in 0..config.steps {
        let mut a = next(t, &obs)?;
        let before = env.snapshot();
        let mut r = env.step(a)?;
        if let (Some(rf), Some(re), Some(spent)) = (refine, refine_env.as_mut(), spent.as_mut()) {
            let margin = if rf.aesthetic_size == config.aesthetic_size { 0.0 } else { constraints.planning_margin };
            let o = StepSearchOptions { sigma: rf.sigma, max_generations: rf.generations, time_budget: None, seed: mix_seed(seed, 0x5EA7C4 + t as u64), margin, stagnation_generations: None, prescreen: 1 };
            let found = planner::search_step(re, &before, &a.map(|v| v.clamp(-1.0, 1.0)), &o, constraints, &mut |_| ControlFlow::Continue(()))?;
            spent.generations += found.generations;
            spent.evaluations += found.evaluations;
            if let Some(better) = replay_if_higher(&mut env, &before, found.action, constraints.ranked_reward(r.reward, &r.parts, r.subject, 0.0), constraints)? {
                (a, r) = (found.action, better);
            }
        }
        let mut repaired = false;
        let ranked = constraints.ranked_reward(r.reward, &r.parts, r.subject, 0.0);
        if constraints.repair && (ranked < r.reward || !r.parts.valid) {
            if repair_env.is_none() {
                repair_env = Some(VecTourEnv::with_scene(scene.clone(), REPAIR_POPSIZE, repair_config.clone())?);
            }
            let search = repair_env.as_mut().map(|re| {
                let o = StepSearchOptions { sigma: REPAIR_SIGMA, max_generations: REPAIR_GENERATIONS, time_budget: None, seed: mix_seed(seed, 0x4E9A + t as u64), margin: repair_margin, stagnation_generations: None, prescreen: 1 };
                planner::search_step(re, &before, &a.map(|v| v.clamp(-1.0, 1.0)), &o, constraints, &mut |_| ControlFlow::Continue(()))
            });
            if let Some(found) = search.transpose()?.filter(|found| found.ranked > ranked) {
                if let Some(better) = replay_if_higher(&mut env, &before, found.action, ranked, constraints)? {
                    (a, r, repaired) = (found.action, better, true);
                }
            }
        }
        let aesthetic = if r.parts.valid { r.parts.aesthetic } else { keyframes.last().map_or(0.0, |k| k.aesthetic) };
        keyframes.push(Keyframe { pose: r.pose, normalized: r.observation.pose, aesthetic, action: Some(a.map(|v| v.clamp(-1.0, 1.0))), parts: Some(r.parts), reward: Some(r.reward), invalid: r.invalid, repaired, joints: env.joints().to_vec(), subject: r.subject });
        rewards.push(r.reward);
        obs = r.observation;
    }
    let views = TourViews {
        search: refine_env.as_ref().map_or(0, |e| e.views_rendered()),
        rollout: env.views_rendered(),
        repair: repair_env.as_ref().map_or(0, |e| e.views_rendered()),
        start: 0,
    };
    Ok(Rollout { keyframes, rewards, spent, views })
}

/// What [`rollout`] made: the keyframes, their rewards, what a policy search spent and
/// the views rendered (all but the start's).
struct Rollout {
    keyframes: Vec<Keyframe>,
    rewards: Vec<f32>,
    spent: Option<SearchSpent>,
    views: TourViews,
}

/// An action a search found at its own (smaller) size, replayed from `before` at the
/// configured size: its step when it ranks above `ranked` there, else `None` with `env`
/// back where it was.
fn replay_if_higher(env: &mut TourEnv, before: &EpisodeSnapshot, action: [f32; 5], ranked: f32, constraints: &TourConstraints) -> Result<Option<StepResult>, PlanError> {
    let current = env.snapshot();
    env.restore(before);
    let candidate = env.step(action)?;
    if constraints.ranked_reward(candidate.reward, &candidate.parts, candidate.subject, 0.0) > ranked {
        Ok(Some(candidate))
    } else {
        env.restore(&current);
        Ok(None)
    }
}

/// What a [`PolicySearch`] spent over a tour.
#[derive(Clone, Copy, Debug, Default)]
struct SearchSpent {
    generations: u64,
    /// Candidate actions evaluated (refused ones included).
    evaluations: u64,
}

/// Plans a tour on `scene` with the environment settings `config` (T, step sizes,
/// aesthetic size, clearance).
///
/// With `actor`, the policy is rolled out in a [`TourEnv`] (one observation render and one
/// aesthetic render per step). Without, CMA-ES plans the actions
/// ([`crate::plan::planner`]) and the best sequence is replayed in a [`TourEnv`] at the
/// configured aesthetic size, so every reported score and reward is the environment's.
///
/// Errors: more than 4 exclusions or a bad radius, an invalid given start, bad options,
/// renderer or policy failures. Nothing panics on bad input.
pub fn suggest_tour(scene: &Arc<EnvScene>, config: &EnvConfig, request: &TourRequest, actor: Option<&dyn Actor>) -> Result<Tour, PlanError> {
    suggest_tour_with_progress(scene, config, request, actor, &mut |_| ControlFlow::Continue(()))
}

/// [`suggest_tour`], calling `progress` after each CMA-ES generation or policy step; a
/// `progress` that returns [`ControlFlow::Break`] cancels planning with
/// [`PlanError::Cancelled`] (the viewer's cancel button).
pub fn suggest_tour_with_progress(scene: &Arc<EnvScene>, config: &EnvConfig, request: &TourRequest, actor: Option<&dyn Actor>, progress: &mut dyn FnMut(Progress) -> ControlFlow<()>) -> Result<Tour, PlanError> {
    check_exclusions(&request.exclusions)?;
    if !(request.duration_s.is_finite() && request.duration_s > 0.0) {
        return Err(PlanError::BadOption { name: "duration_s", reason: format!("must be finite and > 0 seconds, got {}", request.duration_s) });
    }
    if config.steps == 0 {
        return Err(PlanError::BadOption { name: "steps", reason: "the environment needs at least one step".into() });
    }
    if actor.is_none() {
        request.planner.validate()?;
    }
    request.constraints.validate()?;
    if request.frames_between > MAX_FRAMES_BETWEEN {
        return Err(PlanError::BadOption { name: "frames_between", reason: format!("at most {MAX_FRAMES_BETWEEN}, got {}", request.frames_between) });
    }
    if request.start.is_none() && request.start_candidates > MAX_START_CANDIDATES {
        return Err(PlanError::BadOption { name: "start_candidates", reason: format!("at most {MAX_START_CANDIDATES}, got {}", request.start_candidates) });
    }
    let (start, start_score, start_views) = choose_start(scene, config, request)?;
    let seed = mix_seed(request.seed, 0xE17);
    let (keyframes, rewards, views, source, planning) = match actor {
        Some(actor) => {
            let total = config.steps as u64;
            if let Some(rf) = &request.policy_search {
                rf.validate()?;
            }
            let started = std::time::Instant::now();
            let ro = rollout(scene, config, request.planner.aesthetic_size, start, start_score, &request.exclusions, seed, &request.constraints, request.policy_search.as_ref(), |step, obs| {
                if progress(Progress { unit: "steps", done: step as u64, total }).is_break() {
                    return Err(PlanError::Cancelled);
                }
                let out = actor.act(std::slice::from_ref(obs)).map_err(|source| PlanError::Actor { step, source })?;
                match out.as_slice() {
                    [a] if a.iter().all(|v| v.is_finite()) => Ok(*a),
                    [a] => Err(PlanError::BadAction { step, reason: format!("action {a:?} is not finite") }),
                    other => Err(PlanError::BadAction { step, reason: format!("expected 1 action for 1 observation, got {}", other.len()) }),
                }
            })?;
            // With a search, the tour reports what it evaluated, as a planner's does.
            let planning = ro.spent.map(|sp| PlanOutcome {
                actions: ro.keyframes.iter().filter_map(|kf| kf.action).collect(),
                planned_return: ro.rewards.iter().sum(),
                generations: sp.generations,
                evaluations: sp.evaluations,
                views: ro.views.search,
                stop_reason: None,
                seconds: started.elapsed().as_secs_f64(),
            });
            (ro.keyframes, ro.rewards, ro.views, TourSource::Policy, planning)
        }
        None => {
            let outcome = planner::plan_actions_with_progress(scene, config, start, &request.exclusions, &request.planner, &request.constraints, progress)?;
            let actions = outcome.actions.clone();
            let ro = rollout(scene, config, request.planner.aesthetic_size, start, start_score, &request.exclusions, seed, &request.constraints, None, |step, _| Ok(actions.get(step).copied().unwrap_or([0.0; 5])))?;
            let source = match request.planner.mode {
                PlannerMode::Sequence => TourSource::CmaEsSequence,
                PlannerMode::Greedy => TourSource::CmaEsGreedy,
            };
            (ro.keyframes, ro.rewards, TourViews { search: outcome.views, ..ro.views }, source, Some(outcome))
        }
    };
    Ok(finish_tour(scene, request, keyframes, rewards, TourViews { start: start_views, ..views }, source, planning))
}

/// The tour of `keyframes`: returns, the dense collision-checked path, timing.
fn finish_tour(scene: &EnvScene, request: &TourRequest, keyframes: Vec<Keyframe>, rewards: Vec<f32>, views: TourViews, source: TourSource, planning: Option<PlanOutcome>) -> Tour {
    let total_return: f32 = rewards.iter().sum();
    let discounted_return: f32 = rewards.iter().rev().fold(0.0, |acc, r| r + DISCOUNT * acc);
    let (frames, repairs, frames_between, duration_s, rig) = match scene.rig() {
        Some(rig) => {
            let joints: Vec<Vec<f32>> = keyframes.iter().map(|k| k.joints.clone()).collect();
            let path = rig_path::follow(rig, scene.collision(), &joints, request.interpolation, request.frames_between, request.duration_s);
            let duration = path.track.duration_s;
            (path.poses, path.repairs, path.frames_between, duration, Some(path.track))
        }
        None => {
            let poses: Vec<Pose5> = keyframes.iter().map(|k| k.pose).collect();
            let (frames, repairs) = interp::dense_path(&poses, request.interpolation, request.frames_between, Some(scene.collision()));
            (frames, repairs, request.frames_between, request.duration_s, None)
        }
    };
    let fps = (frames.len().saturating_sub(1)) as f32 / duration_s;
    Tour { keyframes, rewards, total_return, discounted_return, exclusions: request.exclusions.clone(), source, planning, views, interpolation: request.interpolation, frames, frames_between, repairs, duration_s, fps, rig }
}

/// A tour of given actions from a given start (an object's orbit or turntable,
/// [`crate::plan::moves`]): rolled out in the environment, each refused step replaced
/// by a local search, with the dense path of [`suggest_tour`]. `request.start` must be
/// set; its planner options are unused.
pub(crate) fn scripted_tour(scene: &Arc<EnvScene>, config: &EnvConfig, request: &TourRequest, actions: &[[f32; 5]], source: TourSource) -> Result<Tour, PlanError> {
    check_exclusions(&request.exclusions)?;
    if !(request.duration_s.is_finite() && request.duration_s > 0.0) {
        return Err(PlanError::BadOption { name: "duration_s", reason: format!("must be finite and > 0 seconds, got {}", request.duration_s) });
    }
    let config = EnvConfig { steps: actions.len(), ..config.clone() };
    let (start, start_score, start_views) = choose_start(scene, &config, request)?;
    let ro = rollout(scene, &config, request.planner.aesthetic_size, start, start_score, &request.exclusions, mix_seed(request.seed, 0xE17), &TourConstraints::NONE, None, |step, _| Ok(actions[step]))?;
    Ok(finish_tour(scene, request, ro.keyframes, ro.rewards, TourViews { start: start_views, ..ro.views }, source, None))
}
