//! Planners: how the runtime chooses camera keyframes, one concept per file.
//!
//! - [`tour`]: [`suggest_tour`], the product's main job: a start pose, then T = 15 steps →
//!   16 keyframes, from a trained policy ([`Actor`]) or, without one, from CMA-ES; plus the
//!   dense, collision-checked interpolated path ([`Tour`]).
//! - [`planner`]: the CMA-ES tour planner (GAIT's baseline, the no-policy fallback):
//!   whole action sequences or one step at a time, evaluated with the environment's own
//!   stepping so that the reward is exactly the environment's.
//! - [`interp`]: keyframe interpolation (linear + slerp, or a C² cubic spline) and the
//!   collision repair of the dense path.
//! - [`shots`]: [`suggest_shots`], the k best distinct single views.
//! - [`follow`]: [`plan_follow`], shots of a moving subject (follow, side, lead, orbit,
//!   dronie, rise, reveal, lock-off) with per-frame framing.
//! - [`moves`]: an object's preset shots (hero, front, side, top) and moves (orbit,
//!   turntable) on its orbit shell.
//! - [`session`]: [`ExclusionSession`], exclusion control across successive requests.
//! - [`cmaes`]: the (μ/μ_w, λ)-CMA-ES optimizer itself (Hansen's tutorial), in
//!   ask-and-tell form so that a whole population renders in one batch.
//!
//! Units everywhere: world poses ([`crate::Pose5`]) in meters and radians (+Y up); actions
//! and exclusions in normalized pose units (docs/architecture.md § Conventions).

pub mod cmaes;
pub mod follow;
pub mod interp;
pub mod moves;
pub mod planner;
pub mod rig_path;
pub mod session;
pub mod shots;
pub mod tour;

pub use follow::{judge_path, plan_follow, FollowError, FollowMetrics, FollowRequest, FollowShot, ShotMode, ShotSide};
pub use interp::{Interpolation, SegmentRepair};
pub use moves::{object_move_tour, preset_shots, ObjectMove, ShotPreset};
pub use planner::{PlannerMode, PlannerOptions};
pub use rig_path::RigTrack;
pub use session::{ActiveExclusion, ExclusionId, ExclusionSession};
pub use shots::{suggest_shots, Shot, ShotOptions};
pub use tour::{suggest_tour, suggest_tour_with_progress, Keyframe, PolicySearch, Tour, TourRequest, TourSource};

use crate::collide::Invalid;
use crate::env::{EnvError, Observation, SubjectRun, EXCLUSION_SLOTS};
use crate::reward::RewardParts;

/// Default [`TourConstraints::score_floor`].
pub const DEFAULT_SCORE_FLOOR: f32 = 0.5;

/// What every keyframe of a planned tour must satisfy while a valid alternative exists
/// (docs/architecture.md § Planners): every planner ranks a candidate that breaks them
/// below every one that does not (and above an invalid move), and the final rollout
/// repairs a keyframe that still breaks them with a local search.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TourConstraints {
    /// Lowest aesthetic score A ∈ [0, 1] a keyframe may have. Default
    /// [`DEFAULT_SCORE_FLOOR`] (0.5); 0 turns the floor off.
    pub score_floor: f32,
    /// Searches at a smaller aesthetic size aim this much above the floor, since the
    /// final keyframes are scored at the configured size. Default 0.05.
    pub planning_margin: f32,
    /// Keep keyframes outside every exclusion's radius (diversity D = 1). Default true.
    pub avoid_exclusions: bool,
    /// Replace a step of the final rollout that breaks the constraints or is refused
    /// (invalid) by the best step of a local search around it. Default true.
    pub repair: bool,
    /// Most consecutive keyframes (the start included) whose main subject is the same
    /// object ([`SubjectRun`]): a tour is a tour of the room, not a slow dolly past one
    /// bookshelf, which GAIT's smoothness term alone would favour. Default
    /// [`DEFAULT_MAX_SUBJECT_RUN`] (4); 0 turns the rule off.
    #[serde(default = "default_max_subject_run")]
    pub max_subject_run: u32,
}

/// Default [`TourConstraints::max_subject_run`]: at most 4 keyframes in a row on one
/// subject (at 16 keyframes in 5 s, about 1.3 s).
pub const DEFAULT_MAX_SUBJECT_RUN: u32 = 4;

fn default_max_subject_run() -> u32 {
    DEFAULT_MAX_SUBJECT_RUN
}

impl Default for TourConstraints {
    fn default() -> Self {
        Self { score_floor: DEFAULT_SCORE_FLOOR, planning_margin: 0.05, avoid_exclusions: true, repair: true, max_subject_run: DEFAULT_MAX_SUBJECT_RUN }
    }
}

impl TourConstraints {
    /// No constraints: planners rank by the reward alone and nothing is repaired (GAIT's
    /// planners as published).
    pub const NONE: Self = Self { score_floor: 0.0, planning_margin: 0.0, avoid_exclusions: false, repair: false, max_subject_run: 0 };

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), PlanError> {
        if !(0.0..=1.0).contains(&self.score_floor) {
            return Err(PlanError::BadOption { name: "score_floor", reason: format!("must be in [0, 1], got {}", self.score_floor) });
        }
        if !(0.0..=1.0).contains(&self.planning_margin) {
            return Err(PlanError::BadOption { name: "planning_margin", reason: format!("must be in [0, 1], got {}", self.planning_margin) });
        }
        Ok(())
    }

    /// How far a valid step with reward parts `parts` is from keeping the score floor
    /// (`margin` added to it) and the exclusions (0: it keeps them).
    pub fn violation(&self, parts: &RewardParts, margin: f32) -> f32 {
        let mut v = 0.0;
        if self.score_floor > 0.0 {
            v += (self.score_floor + margin - parts.aesthetic).max(0.0);
        }
        if self.avoid_exclusions {
            v += (1.0 - parts.diversity).max(0.0);
        }
        v
    }

    /// How far a step leaving the camera on `subject` is past
    /// [`TourConstraints::max_subject_run`]: 0.1 per keyframe past it (0: within it).
    pub fn run_violation(&self, subject: SubjectRun) -> f32 {
        if self.max_subject_run > 0 && subject.length > self.max_subject_run {
            0.1 * (subject.length - self.max_subject_run) as f32
        } else {
            0.0
        }
    }

    /// The reward a planner ranks by, for a valid step: r when it keeps every
    /// constraint; r − 2 − run violation when it only runs too long on one subject;
    /// r − 4 − both violations when it breaks the floor or an exclusion. So the floor and
    /// the exclusions come first, the run second, and every valid step ranks above an
    /// invalid one (r itself, B = −10).
    pub fn ranked_reward(&self, reward: f32, parts: &RewardParts, subject: SubjectRun, margin: f32) -> f32 {
        if !parts.valid {
            return reward;
        }
        let (v, run) = (self.violation(parts, margin), self.run_violation(subject));
        if v > 0.0 {
            reward - 4.0 - v - run
        } else if run > 0.0 {
            reward - 2.0 - run
        } else {
            reward
        }
    }
}

/// How far a long planning call has got, reported after each unit of work so that a
/// host can draw a progress bar.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// What `done` and `total` count: `"generations"` (CMA-ES) or `"steps"` (a policy
    /// rollout).
    pub unit: &'static str,
    /// Units finished.
    pub done: u64,
    /// Units planned; a search that stops early ends below it.
    pub total: u64,
}

/// A tour policy: maps a batch of observations to one action per observation, each
/// component in [−1, 1] (normalized units, scaled by the environment's step size).
///
/// The ONNX policy (docs/architecture.md § Policies) implements it; tests use scripted
/// actors.
pub trait Actor: Send + Sync {
    /// One action per observation, in the same order.
    fn act(&self, observations: &[Observation]) -> Result<Vec<[f32; 5]>, Box<dyn std::error::Error + Send + Sync>>;
}

/// Why a planner could not answer.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The environment (rendering, aesthetics, collision, config) failed.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// The CMA-ES could not be set up.
    #[error(transparent)]
    Cma(#[from] cmaes::CmaError),
    /// More exclusions than the observation has slots.
    #[error("at most {EXCLUSION_SLOTS} exclusions can be active at once, got {0}; remove one first")]
    TooManyExclusions(usize),
    /// An exclusion has a non-finite pose or a radius that is not finite and positive.
    #[error("exclusion {index}: {reason}")]
    BadExclusion {
        /// Its index in the list given.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// The given start pose is not a valid camera pose.
    #[error("start pose (x, y, z, yaw, pitch) = {pose:?} (meters, radians) is not a valid camera pose: {reason:?}")]
    InvalidStart {
        /// `[x, y, z, yaw, pitch]`, meters and radians.
        pose: [f32; 5],
        /// Why (outside the camera domain, inside geometry, closer than the clearance).
        reason: Invalid,
    },
    /// No valid start pose could be sampled.
    #[error("found no valid start pose in the camera domain of the scene")]
    NoStart,
    /// The camera domain holds no valid camera position at all: why, and the remedy
    /// ([`crate::collide::FreeSpaceProbe::explain`]).
    #[error("no valid camera position exists: {0}")]
    NoFreeSpace(String),
    /// An option is out of range.
    #[error("option {name}: {reason}")]
    BadOption {
        /// The option's name.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The actor failed.
    #[error("the policy failed at step {step}: {source}")]
    Actor {
        /// The step (0-based) whose action was asked for.
        step: usize,
        /// The actor's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The actor returned a wrong number of actions or a non-finite one.
    #[error("the policy returned an unusable answer at step {step}: {reason}")]
    BadAction {
        /// The step (0-based).
        step: usize,
        /// What was wrong.
        reason: String,
    },
    /// No exclusion with this id is active in the session.
    #[error("no active exclusion with id {0}")]
    UnknownExclusion(u64),
    /// The progress callback asked planning to stop.
    #[error("planning was cancelled")]
    Cancelled,
}

/// Checks an exclusion list: at most [`EXCLUSION_SLOTS`], finite poses, finite positive radii.
pub(crate) fn check_exclusions(list: &[crate::reward::Exclusion]) -> Result<(), PlanError> {
    if list.len() > EXCLUSION_SLOTS {
        return Err(PlanError::TooManyExclusions(list.len()));
    }
    for (index, e) in list.iter().enumerate() {
        if !e.pose.iter().all(|v| v.is_finite()) {
            return Err(PlanError::BadExclusion { index, reason: format!("pose {:?} is not finite", e.pose) });
        }
        if !(e.radius.is_finite() && e.radius > 0.0) {
            return Err(PlanError::BadExclusion { index, reason: format!("radius {} must be finite and > 0 (normalized units)", e.radius) });
        }
    }
    Ok(())
}

pub(crate) use crate::seed::mix_seed;

/// Fails fast, with the reason and the remedy, when the scene's camera domain holds no
/// valid position: one search of [`crate::collide::START_POSE_TRIES`] positions instead
/// of every start candidate's (docs/architecture.md § Planners).
pub(crate) fn check_free_space(scene: &crate::env::EnvScene, seed: u64) -> Result<(), PlanError> {
    let world = scene.collision();
    if let Some(rig) = scene.rig() {
        if scene.sample_start_pose(crate::seed::mix_seed(seed, 0xF5EE)).is_none() {
            let base = rig.rig().base;
            return Err(PlanError::NoFreeSpace(format!(
                "the rig {:?} standing at ({:.2}, {:.2}, {:.2}) m, yaw {:.1}°, reaches no valid camera pose in {} random joint configurations (the camera inside the domain, {:.3} m from every surface, links clear); move its base into free space",
                rig.rig().name, base.position.x, base.position.y, base.position.z, base.yaw.to_degrees(), crate::env::RIG_START_TRIES, world.clearance
            )));
        }
        return Ok(());
    }
    let probe = world.probe_free_space(crate::seed::mix_seed(seed, 0xF5EE), crate::collide::START_POSE_TRIES);
    if probe.valid == 0 {
        return Err(PlanError::NoFreeSpace(probe.explain(world)));
    }
    Ok(())
}
