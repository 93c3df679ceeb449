//! Tour and shot requests: every default and every check a host sees, once.

use std::sync::Arc;
use std::time::Duration;

use gait_runtime::plan::{Interpolation, PlannerMode, PlannerOptions, ShotOptions, TourConstraints, TourRequest};
use gait_runtime::policy::Policy;
use gait_runtime::Pose5;

use crate::HostError;

/// Who picks a tour's actions.
#[derive(Clone, Default)]
pub enum PolicyChoice {
    /// The built-in policy trained on this scene for this runtime's reward, if there is
    /// one ([`crate::bundled`]; today builtin:room), else the default planner. The default.
    #[default]
    Auto,
    /// Never a policy: the CMA-ES planner ([`TourSpec::planner`]).
    Planner,
    /// This policy (its manifest is checked against the scene).
    Policy(Arc<Policy>),
}

impl std::fmt::Debug for PolicyChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Auto => f.write_str("Auto"),
            Self::Planner => f.write_str("Planner"),
            Self::Policy(p) => write!(f, "Policy({})", p.manifest().algorithm),
        }
    }
}

/// A tour request. `TourSpec::default()` is what every front end asks for when the user
/// gives nothing: a sampled start, seed 0, the built-in policy where one fits the scene,
/// else greedy CMA-ES with GAIT's population.
#[derive(Clone, Debug)]
pub struct TourSpec {
    /// Start pose (meters, radians); must be a valid camera pose. `None`: the best of
    /// `start_candidates` sampled valid poses.
    pub start: Option<Pose5>,
    /// Sampled start candidates when `start` is `None`, at least 1. Default 32.
    pub start_candidates: usize,
    /// Seed of the start sampling and the planner: the same seed gives the same tour.
    pub seed: u64,
    /// Who picks the actions. Default [`PolicyChoice::Auto`].
    pub policy: PolicyChoice,
    /// CMA-ES search. Default [`PlannerMode::Greedy`].
    pub planner: PlannerMode,
    /// CMA-ES population per generation. Default 100 (GAIT).
    pub popsize: usize,
    /// CMA-ES initial step size in action units. Default 1.0 (GAIT).
    pub sigma: f64,
    /// CMA-ES generations (per step when greedy), at least 1. Default 20.
    pub generations: u64,
    /// Wall-clock limit of the search in seconds (makes the result machine-dependent).
    /// Default none.
    pub time_budget_s: Option<f64>,
    /// Side in pixels of the judge's views during the search; 0: the scene's
    /// `aesthetic_size`. Default 120.
    pub plan_size: u32,
    /// Poses between keyframes. Default [`Interpolation::Linear`] (GAIT).
    pub interpolation: Interpolation,
    /// Dense poses between consecutive keyframes, at least 1. Default 9 (151 frames).
    pub frames_between: usize,
    /// Tour length in seconds. Default 5.
    pub duration_s: f32,
    /// What every keyframe must satisfy while an alternative exists (score floor,
    /// exclusions). Default [`TourConstraints::default`].
    pub constraints: TourConstraints,
    /// Add the tour's end pose to the scene's exclusions, so the next tour differs.
    pub remember: bool,
}

impl Default for TourSpec {
    fn default() -> Self {
        let request = TourRequest::default();
        let planner = PlannerOptions::default();
        Self {
            start: request.start,
            start_candidates: request.start_candidates,
            seed: request.seed,
            policy: PolicyChoice::Auto,
            planner: planner.mode,
            popsize: planner.popsize,
            sigma: planner.sigma,
            generations: planner.max_generations,
            time_budget_s: None,
            plan_size: planner.aesthetic_size.unwrap_or(0),
            interpolation: request.interpolation,
            frames_between: request.frames_between,
            duration_s: request.duration_s,
            constraints: request.constraints,
            remember: false,
        }
    }
}

impl TourSpec {
    /// The runtime's request, once every field is checked.
    pub fn to_request(&self) -> Result<TourRequest, HostError> {
        if let Some(p) = self.start {
            if !p.to_array().iter().all(|v| v.is_finite()) {
                return Err(HostError::argument("start", format!("pose {:?} is not finite", p.to_array())));
            }
        }
        if self.start_candidates == 0 {
            return Err(HostError::argument("start_candidates", "must be at least 1"));
        }
        if self.frames_between == 0 {
            return Err(HostError::argument("frames_between", "must be at least 1"));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(HostError::argument("duration_s", format!("must be a positive number of seconds, got {}", self.duration_s)));
        }
        let time_budget = match self.time_budget_s {
            Some(s) if s.is_finite() && s > 0.0 => Some(Duration::from_secs_f64(s)),
            Some(s) => return Err(HostError::argument("time_budget_s", format!("must be a positive number of seconds, got {s}"))),
            None => None,
        };
        let planner = PlannerOptions {
            mode: self.planner,
            popsize: self.popsize,
            sigma: self.sigma,
            max_generations: self.generations,
            time_budget,
            seed: self.seed,
            aesthetic_size: (self.plan_size > 0).then_some(self.plan_size),
        };
        planner.validate().map_err(|e| match e {
            gait_runtime::plan::PlanError::BadOption { name, reason } => HostError::argument(name, reason),
            other => HostError::argument("planner", other.to_string()),
        })?;
        Ok(TourRequest {
            start: self.start,
            start_candidates: self.start_candidates,
            exclusions: Vec::new(),
            seed: self.seed,
            planner,
            interpolation: self.interpolation,
            frames_between: self.frames_between,
            duration_s: self.duration_s,
            constraints: self.constraints,
        })
    }
}

/// Most shots one request may ask for.
pub const MAX_SHOTS: usize = 64;

/// A request for the k best distinct views. `ShotSpec::default()` is what every front
/// end asks for when the user gives nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct ShotSpec {
    /// Shots wanted, 1..=[`MAX_SHOTS`]. Default 5.
    pub k: usize,
    /// Least normalized pose distance between two shots and from each exclusion
    /// (position in domain units [−1, 1], yaw/π, pitch/(π/2)). Default 0.5.
    pub min_separation: f32,
    /// Valid poses sampled and scored, at least 1. Default 256.
    pub samples: usize,
    /// CMA-ES generations refining each of the best 2k samples (0: none). Default 6.
    pub generations: u64,
    /// Seed of the sampling and refinement: the same seed gives the same shots.
    pub seed: u64,
    /// Add the best shots (at most 4) to the scene's exclusions.
    pub remember: bool,
}

impl Default for ShotSpec {
    fn default() -> Self {
        let o = ShotOptions::default();
        Self { k: 5, min_separation: 0.5, samples: o.samples, generations: o.generations, seed: o.seed, remember: false }
    }
}

impl ShotSpec {
    /// The runtime's shot options for views scored at `aesthetic_size` pixels, once every
    /// field is checked.
    pub fn to_options(&self, aesthetic_size: u32) -> Result<ShotOptions, HostError> {
        if !(1..=MAX_SHOTS).contains(&self.k) {
            return Err(HostError::argument("k", format!("must be 1..={MAX_SHOTS}, got {}", self.k)));
        }
        if !(self.min_separation.is_finite() && self.min_separation > 0.0) {
            return Err(HostError::argument("min_separation", format!("must be a positive normalized distance, got {}", self.min_separation)));
        }
        if self.samples == 0 {
            return Err(HostError::argument("samples", "must be at least 1"));
        }
        Ok(ShotOptions { samples: self.samples, generations: self.generations, aesthetic_size, seed: self.seed, ..ShotOptions::default() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_runtimes() {
        let request = TourSpec::default().to_request().unwrap();
        let runtime = TourRequest::default();
        assert_eq!(request.planner.popsize, runtime.planner.popsize);
        assert_eq!(request.planner.mode, PlannerMode::Greedy);
        assert_eq!(request.planner.aesthetic_size, Some(120));
        assert_eq!((request.start_candidates, request.frames_between, request.duration_s), (32, 9, 5.0));
        let shots = ShotSpec::default().to_options(240).unwrap();
        assert_eq!((shots.samples, shots.generations, shots.aesthetic_size), (256, 6, 240));
    }

    #[test]
    fn bad_values_name_their_argument() {
        let bad = |spec: TourSpec| spec.to_request().unwrap_err().to_string();
        assert!(bad(TourSpec { popsize: 1, ..TourSpec::default() }).starts_with("popsize:"));
        assert!(bad(TourSpec { time_budget_s: Some(-1.0), ..TourSpec::default() }).starts_with("time_budget_s:"));
        assert!(bad(TourSpec { duration_s: f32::NAN, ..TourSpec::default() }).starts_with("duration_s:"));
        assert!(bad(TourSpec { start_candidates: 0, ..TourSpec::default() }).starts_with("start_candidates:"));
        let shots = |spec: ShotSpec| spec.to_options(240).unwrap_err().to_string();
        assert!(shots(ShotSpec { k: 0, ..ShotSpec::default() }).starts_with("k:"));
        assert!(shots(ShotSpec { k: 65, ..ShotSpec::default() }).starts_with("k:"));
        assert!(shots(ShotSpec { min_separation: 0.0, ..ShotSpec::default() }).starts_with("min_separation:"));
    }
}
