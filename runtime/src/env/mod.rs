//! The GAIT environment (docs/architecture.md § The MDP): a camera moves through a scene
//! for T steps, rewarded by r_t = A_t · S_t · D_t for valid poses and B = −10 otherwise.
//!
//! [`VecTourEnv`] steps B episodes per call with one batched render for the observations
//! (84×84 RGB) and one for the aesthetic views (240×240 RGB + depth + ids) of the valid
//! steps; [`TourEnv`] is the single-episode face of it. Everything a policy sees is in
//! normalized units ([`Pose5::normalized`]).
//!
//! An invalid step (the camera would leave the domain, enter or graze geometry, or pass
//! through a surface) is refused: the camera stays where it was, the reward is B and the
//! episode goes on, so one bad action does not end a tour.
//!
//! Three parts (docs/architecture.md § The MDP): [`config`](EnvConfig) (the settings,
//! the observation layout's sizes and the errors), the prepared stage [`EnvScene`]
//! (renderer, collision and judge of one scene, shared by every episode on it) and the
//! episodes themselves ([`VecTourEnv`], [`TourEnv`]).

mod config;
mod stage;
mod tour_env;

pub use config::{EnvConfig, EnvError, ACTION_HISTORY, EXCLUSION_FEATURES, EXCLUSION_SLOTS};
pub use stage::{EnvScene, RIG_START_TRIES};
pub use tour_env::{EpisodeSnapshot, Observation, ResetOptions, StepResult, StepReward, StepTimings, SubjectRun, TourEnv, VecTourEnv};
