//! The environment's settings, the observation's slot counts and what can go wrong.

use crate::aesthetics::AestheticsError;
use crate::collide::{CollideError, Invalid};
use crate::render::{RenderError, DEFAULT_OBSERVATION_LOD_ERROR_PX};
use crate::reward;

/// Exclusion slots in an observation.
pub const EXCLUSION_SLOTS: usize = 4;
/// Previous actions in an observation (and in the smoothness term).
pub const ACTION_HISTORY: usize = reward::SMOOTHNESS_HISTORY;
/// Values per exclusion slot: normalized pose (5), current distance, radius.
pub const EXCLUSION_FEATURES: usize = 7;

/// Episode and observation settings. Defaults are GAIT's.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvConfig {
    /// Steps per episode T (frames = T + 1). Default 15.
    pub steps: usize,
    /// Step size per action component in normalized units: an action of 1 moves
    /// `scale` along that axis. Default 0.25 on every axis.
    pub action_scale: [f32; 5],
    /// Side in pixels of the observation image. Default 84.
    pub observation_size: u32,
    /// Side in pixels of the view the aesthetic model scores. Default 240.
    pub aesthetic_size: u32,
    /// Minimum camera-to-surface distance in meters. Default 0.15.
    pub clearance: f32,
    /// GAIT's training scheme: when a reset gives no exclusions, use the end poses of the
    /// previous 4 episodes with radii drawn from `exclusion_radius`. Default false.
    pub training_exclusions: bool,
    /// Radius range (normalized units) of training exclusions. Default [0.3, 1.3].
    pub exclusion_radius: [f32; 2],
    /// Threshold of the reward's motion term ([`reward::motion`]) in action units: S_t is
    /// multiplied by min(1, ‖ã_t‖ / `min_motion`), ã_t the move the camera made
    /// ([`reward::realized_action`]), so a camera that stands still earns nothing. Default [`reward::DEFAULT_MIN_MOTION`] (0.2); 0 turns the term off.
    #[serde(default = "default_min_motion")]
    pub min_motion: f32,
    /// Level-of-detail error bound of observation renders in pixels
    /// ([`RenderSettings::lod_error_px`](crate::render::RenderSettings::lod_error_px)).
    /// Default [`DEFAULT_OBSERVATION_LOD_ERROR_PX`] (0.5); 0 renders observations at full
    /// detail.
    #[serde(default = "default_observation_lod_error_px")]
    pub observation_lod_error_px: f32,
    /// Level-of-detail error bound of the aesthetic views in pixels. Default 0: the
    /// judge sees full detail, as in training; a planner's search may coarsen its own
    /// views ([`crate::plan::PlannerOptions::lod_error_px`]).
    #[serde(default)]
    pub aesthetic_lod_error_px: f32,
}

fn default_min_motion() -> f32 {
    reward::DEFAULT_MIN_MOTION
}

fn default_observation_lod_error_px() -> f32 {
    DEFAULT_OBSERVATION_LOD_ERROR_PX
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self { steps: 15, action_scale: [0.25; 5], observation_size: 84, aesthetic_size: 240, clearance: crate::collide::DEFAULT_CLEARANCE_M, training_exclusions: false, exclusion_radius: [0.3, 1.3], min_motion: reward::DEFAULT_MIN_MOTION, observation_lod_error_px: DEFAULT_OBSERVATION_LOD_ERROR_PX, aesthetic_lod_error_px: 0.0 }
    }
}

/// Why the environment refused a call.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The aesthetic model failed.
    #[error(transparent)]
    Aesthetics(#[from] AestheticsError),
    /// The collision structure could not be built.
    #[error(transparent)]
    Collide(#[from] CollideError),
    /// No valid start pose was found by sampling.
    #[error("scene {0:?}: found no free space for a start pose in the camera domain")]
    NoFreeSpace(String),
    /// A given start pose is not a valid camera pose.
    #[error("start pose {pose:?} is not valid: {reason:?}")]
    InvalidStart { pose: [f32; 5], reason: Invalid },
    /// More exclusions than slots, or a bad radius.
    #[error("exclusions: {0}")]
    BadExclusions(String),
    /// Wrong number of actions for the batch.
    #[error("expected {expected} actions (one per environment), got {got}")]
    ActionCount { expected: usize, got: usize },
    /// An action holds NaN or infinity.
    #[error("environment {env}: action {action:?} is not finite")]
    NonFiniteAction { env: usize, action: [f32; 5] },
    /// `step` before `reset`, or after the episode ended.
    #[error("environment {env}: the episode has ended or was never reset; call reset first")]
    NeedsReset { env: usize },
    /// Bad configuration.
    #[error("config: {0}")]
    Config(String),
}
