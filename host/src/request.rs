//! Tour, shot, view and exclusion requests: every default, every limit and every check a
//! host sees, once (docs/architecture.md § Hardening).
//!
//! Every numeric field has a documented range, one associated constant per limit
//! ([`TourSpec::MAX_GENERATIONS`], [`ShotSpec::MAX_SAMPLES`], [`HostScene::MAX_VIEW_SIDE`],
//! …). A value outside it is a [`HostError::Argument`] naming the field, whichever front
//! end passed it, before any work starts: a request cannot panic (`1e30` seconds) or run
//! unbounded (`u32::MAX` samples).

use std::fmt::{Debug, Display};
use std::ops::RangeInclusive;
use std::sync::Arc;
use std::time::Duration;

use gait_runtime::camera::MAX_PITCH;
use gait_runtime::plan::{self, ExclusionId, Interpolation, ObjectMove, PlannerMode, PlannerOptions, PolicySearch, ShotOptions, TourConstraints, TourRequest};
use gait_runtime::policy::Policy;
use gait_runtime::render::{Camera, Outputs, RenderSettings};
use gait_runtime::{Pose5, SceneKind};

use crate::{HostError, HostScene, RigSpec, AESTHETIC_SIZE_RANGE};

/// Largest normalized distance two poses can have, rounded up: √(3·2² + 1² + (2·89/90)²)
/// ≈ 4.11 (position in [−1, 1]³, yaw/π wrapping to at most 1, pitch/(π/2) within ±89/90).
/// A separation or exclusion radius beyond it means nothing more.
const MAX_NORMALIZED_DISTANCE: f32 = 4.2;

/// `value` if it lies in `range`, else the out-of-range error naming `name` (`unit` after
/// the range in the message). Values print as `{:?}`, so 1e30 stays short.
fn in_range<T: PartialOrd + Display + Debug + Copy>(name: &'static str, value: T, range: RangeInclusive<T>, unit: &str) -> Result<T, HostError> {
    if range.contains(&value) {
        return Ok(value);
    }
    Err(HostError::out_of_range(name, format!("{value:?}"), format!("{}..={}{unit}", range.start(), range.end())))
}

/// `value` if it is finite and in (0, `max`], else the out-of-range error (NaN and ±∞
/// included) naming `name`.
fn positive_at_most<T: PartialOrd + Display + Debug + Copy + Default>(name: &'static str, value: T, max: T, unit: &str) -> Result<T, HostError> {
    // `value > 0 && value <= max` is false for NaN, so NaN is refused too.
    if value > T::default() && value <= max {
        return Ok(value);
    }
    Err(HostError::out_of_range(name, format!("{value:?}"), format!("(0, {max}]{unit}")))
}

/// How far past [`MAX_PITCH`] a pitch may be and still count as the limit (radians).
const PITCH_ROUNDING: f32 = 1e-5;

/// A camera pose `[x, y, z, yaw, pitch]` (meters, radians) as every front end takes it:
/// finite, with |pitch| ≤ 89° ([`MAX_PITCH`]); a larger pitch is refused, not clamped.
pub(crate) fn checked_pose(name: &'static str, pose: [f32; 5]) -> Result<Pose5, HostError> {
    if !pose.iter().all(|v| v.is_finite()) {
        return Err(HostError::argument(name, format!("pose {pose:?} is not finite")));
    }
    // A hair over the limit is the rounding of "89 degrees" converted to radians.
    if pose[4].abs() > MAX_PITCH + PITCH_ROUNDING {
        return Err(HostError::out_of_range(name, format!("pitch {} rad", pose[4]), format!("[-{MAX_PITCH}, {MAX_PITCH}] rad (±89°)")));
    }
    let mut pose = pose;
    pose[4] = pose[4].clamp(-MAX_PITCH, MAX_PITCH);
    Ok(Pose5::from_array(pose))
}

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

/// A tour request. [`TourSpec::for_kind`] (through [`HostScene::default_tour_spec`]) is
/// what every front end asks for when the user gives nothing: a sampled start, seed 0,
/// the built-in policy trained on the scene where there is one, else greedy CMA-ES (small
/// steps on interiors). `TourSpec::default()` is GAIT's configuration: population 100,
/// 20 generations per step, σ = 1.
#[derive(Clone, Debug)]
pub struct TourSpec {
    /// Start pose (meters, radians); must be a valid camera pose. `None`: the best of
    /// `start_candidates` sampled valid poses.
    pub start: Option<Pose5>,
    /// Sampled start candidates when `start` is `None`, 1..=[`TourSpec::MAX_START_CANDIDATES`].
    /// Default 32.
    pub start_candidates: usize,
    /// Seed of the start sampling and the planner: the same seed gives the same tour.
    pub seed: u64,
    /// Who picks the actions. Default [`PolicyChoice::Auto`].
    pub policy: PolicyChoice,
    /// With a policy that was not trained on this scene (the built-in interior policy on
    /// any other interior, a multi-scene policy): the search that refines each action it
    /// proposes ([`PolicySearch`]: 24 × 6 views at 84 px a step, 2,160 a tour, about
    /// 3 s on 2 cores); a policy on its own scene runs alone. Default `None`: measured
    /// on held-out interiors, the search seeded by the interior policy returns 63 % of
    /// GAIT's search, the pre-screened search from the previous action 95 %
    /// (docs/benchmarks.md § Anytime), so the default interior tour is that search.
    pub policy_search: Option<PolicySearch>,
    /// CMA-ES search. Default [`PlannerMode::Greedy`].
    pub planner: PlannerMode,
    /// CMA-ES population per generation, [`TourSpec::MIN_POPSIZE`]..=[`TourSpec::MAX_POPSIZE`].
    /// Default 100 (GAIT).
    pub popsize: usize,
    /// CMA-ES initial step size in action units, (0, [`TourSpec::MAX_SIGMA`]]. Default 1.0 (GAIT).
    pub sigma: f64,
    /// CMA-ES generations (per step when greedy), 1..=[`TourSpec::MAX_GENERATIONS`]. Default 20.
    pub generations: u64,
    /// Greedy: generations without improvement (by 0.001 in reward) that end a step's
    /// search early, 0..=[`TourSpec::MAX_GENERATIONS`] (faster, usually a lower return);
    /// 0 runs every generation. Default 0.
    pub stagnation_generations: u64,
    /// Greedy: candidates CMA-ES draws per view it renders, 1..=[`TourSpec::MAX_PRESCREEN`];
    /// above 1 only the most promising by their exact smoothness and diversity and an
    /// estimated A are rendered ([`PlannerOptions::prescreen`]). Views stay `popsize`
    /// per generation. Default 1 (GAIT).
    pub prescreen: usize,
    /// Level-of-detail error bound in pixels of the search's views, 0..=
    /// [`TourSpec::MAX_PLAN_LOD_ERROR_PX`] ([`PlannerOptions::lod_error_px`]); the
    /// keyframes are still scored at full detail. Default 0 (full detail, GAIT).
    pub plan_lod_error_px: f32,
    /// Wall-clock limit of the search in seconds, (0, [`TourSpec::MAX_TIME_BUDGET_S`]]
    /// (makes the result machine-dependent). Default none.
    pub time_budget_s: Option<f64>,
    /// Side in pixels of the judge's views during the search, in [`AESTHETIC_SIZE_RANGE`];
    /// 0: the scene's `aesthetic_size`. Default 120.
    pub plan_size: u32,
    /// Poses between keyframes. Default [`Interpolation::Linear`] (GAIT).
    pub interpolation: Interpolation,
    /// Dense poses between consecutive keyframes, 1..=[`TourSpec::MAX_FRAMES_BETWEEN`].
    /// Default 9 (151 frames).
    pub frames_between: usize,
    /// Tour length in seconds, (0, [`TourSpec::MAX_DURATION_S`]]. Default 5.
    pub duration_s: f32,
    /// What every keyframe must satisfy while an alternative exists (score floor,
    /// exclusions). Default [`TourConstraints::default`].
    pub constraints: TourConstraints,
    /// Add the tour's end pose to the scene's exclusions, so the next tour differs.
    pub remember: bool,
    /// An object's orbit or turntable ([`ObjectMove`]) instead of a planned tour: object
    /// scenes only; `policy`, the planner options and the constraints are unused.
    /// Default none.
    pub camera_move: Option<ObjectMove>,
    /// The rig that carries the camera: every keyframe reachable, the in-betweens in
    /// joint space within its velocity limits (the tour slows down when they need it),
    /// its links clear of the scene. Default none (a free camera).
    pub rig: Option<RigSpec>,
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
            policy_search: None,
            planner: planner.mode,
            popsize: planner.popsize,
            sigma: planner.sigma,
            generations: planner.max_generations,
            stagnation_generations: planner.stagnation_generations.unwrap_or(0),
            prescreen: planner.prescreen,
            plan_lod_error_px: planner.lod_error_px,
            time_budget_s: None,
            plan_size: planner.aesthetic_size.unwrap_or(0),
            interpolation: request.interpolation,
            frames_between: request.frames_between,
            duration_s: request.duration_s,
            constraints: request.constraints,
            remember: false,
            camera_move: None,
            rig: None,
        }
    }
}

impl TourSpec {
    /// The request every front end starts from on a scene of `kind`, before the user's
    /// own settings (docs/architecture.md § Planners):
    ///
    /// - interior: greedy CMA-ES with small, pre-screened steps: population 24, 6
    ///   generations per step, σ = 0.15, 4 candidates drawn per rendered view, views
    ///   judged at 84 px with a 0.5 px level-of-detail bound (2,160 candidate views,
    ///   4.1 s on 2 cores on average). Measured on held-out interiors it returns 95 % of
    ///   GAIT's search (population 100, 20 generations, σ = 1: about a minute), where the
    ///   interior policy alone returns 45 % (docs/benchmarks.md § Anytime). A scene with its own policy
    ///   (builtin:room) still gets it ([`PolicyChoice::Auto`]);
    /// - object and open: GAIT's search ([`TourSpec::default`]); small steps return
    ///   66–76 % of it there.
    pub fn for_kind(kind: SceneKind) -> Self {
        match kind {
            SceneKind::Interior => Self { popsize: 24, generations: 6, sigma: 0.15, prescreen: 4, plan_size: 84, plan_lod_error_px: 0.5, ..Self::default() },
            SceneKind::Object | SceneKind::Open => Self::default(),
        }
    }

    /// Most sampled start candidates (the runtime's own limit).
    pub const MAX_START_CANDIDATES: usize = plan::tour::MAX_START_CANDIDATES;
    /// Least CMA-ES population (CMA-ES needs two samples to rank).
    pub const MIN_POPSIZE: usize = 2;
    /// Most CMA-ES population (the runtime's own limit).
    pub const MAX_POPSIZE: usize = plan::planner::MAX_POPSIZE;
    /// Largest CMA-ES initial step size in action units (actions lie in [−1, 1]).
    pub const MAX_SIGMA: f64 = 10.0;
    /// Largest level-of-detail error bound of the search's views, in pixels.
    pub const MAX_PLAN_LOD_ERROR_PX: f32 = 16.0;
    /// Most candidates drawn per rendered view (the runtime's own limit).
    pub const MAX_PRESCREEN: usize = plan::planner::MAX_PRESCREEN;
    /// Most CMA-ES generations (per step when greedy; GAIT uses 20).
    pub const MAX_GENERATIONS: u64 = 1_000;
    /// Longest wall-clock budget, in seconds (a day).
    pub const MAX_TIME_BUDGET_S: f64 = 86_400.0;
    /// Most dense poses between two keyframes (the runtime's own limit).
    pub const MAX_FRAMES_BETWEEN: usize = plan::tour::MAX_FRAMES_BETWEEN;
    /// Longest tour, in seconds (an hour).
    pub const MAX_DURATION_S: f32 = 3_600.0;

    /// The runtime's request, once every field is checked against its documented range.
    pub fn to_request(&self) -> Result<TourRequest, HostError> {
        if let Some(p) = self.start {
            checked_pose("start", p.to_array())?;
        }
        in_range("start_candidates", self.start_candidates, 1..=Self::MAX_START_CANDIDATES, "")?;
        in_range("popsize", self.popsize, Self::MIN_POPSIZE..=Self::MAX_POPSIZE, "")?;
        positive_at_most("sigma", self.sigma, Self::MAX_SIGMA, " action units")?;
        in_range("generations", self.generations, 1..=Self::MAX_GENERATIONS, "")?;
        in_range("stagnation_generations", self.stagnation_generations, 0..=Self::MAX_GENERATIONS, "")?;
        in_range("prescreen", self.prescreen, 1..=Self::MAX_PRESCREEN, "")?;
        in_range("plan_lod_error_px", self.plan_lod_error_px, 0.0..=Self::MAX_PLAN_LOD_ERROR_PX, " px")?;
        if self.plan_size != 0 {
            in_range("plan_size", self.plan_size, AESTHETIC_SIZE_RANGE, " pixels")?;
        }
        in_range("frames_between", self.frames_between, 1..=Self::MAX_FRAMES_BETWEEN, "")?;
        if let Some(search) = &self.policy_search {
            search.validate().map_err(|e| option_error(e, "policy_search"))?;
        }
        positive_at_most("duration_s", self.duration_s, Self::MAX_DURATION_S, " s")?;
        // In range, so Duration cannot overflow (1e30 s used to panic inside it).
        let time_budget = self.time_budget_s.map(|s| positive_at_most("time_budget_s", s, Self::MAX_TIME_BUDGET_S, " s").map(Duration::from_secs_f64)).transpose()?;
        let planner = PlannerOptions {
            mode: self.planner,
            popsize: self.popsize,
            sigma: self.sigma,
            max_generations: self.generations,
            time_budget,
            seed: self.seed,
            aesthetic_size: (self.plan_size > 0).then_some(self.plan_size),
            stagnation_generations: (self.stagnation_generations > 0).then_some(self.stagnation_generations),
            prescreen: self.prescreen,
            lod_error_px: self.plan_lod_error_px,
        };
        planner.validate().map_err(|e| option_error(e, "planner"))?;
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
            policy_search: self.policy_search,
        })
    }
}

/// A runtime option check's error as the host's argument error (named by the option, or
/// by `what` for any other failure).
fn option_error(e: plan::PlanError, what: &'static str) -> HostError {
    match e {
        plan::PlanError::BadOption { name, reason } => HostError::argument(name, reason),
        other => HostError::argument(what, other.to_string()),
    }
}

/// Most shots one request may ask for ([`ShotSpec::MAX_K`]).
pub const MAX_SHOTS: usize = 64;

/// A request for the k best distinct views. `ShotSpec::default()` is what every front
/// end asks for when the user gives nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct ShotSpec {
    /// Shots wanted, 1..=[`MAX_SHOTS`]. Default 5.
    pub k: usize,
    /// Least normalized pose distance between two shots and from each exclusion
    /// (position in domain units [−1, 1], yaw/π, pitch/(π/2)), (0,
    /// [`ShotSpec::MAX_MIN_SEPARATION`]]. Default 0.5.
    pub min_separation: f32,
    /// Valid poses sampled and scored, 1..=[`ShotSpec::MAX_SAMPLES`]. Default 256.
    pub samples: usize,
    /// CMA-ES generations refining each of the best 2k samples (0: none),
    /// 0..=[`ShotSpec::MAX_GENERATIONS`]. Default 6.
    pub generations: u64,
    /// Seed of the sampling and refinement: the same seed gives the same shots.
    pub seed: u64,
    /// Add the best shots (at most 4) to the scene's exclusions.
    pub remember: bool,
    /// The rig that carries the camera: only views it reaches with its links clear.
    /// Default none.
    pub rig: Option<RigSpec>,
}

impl Default for ShotSpec {
    fn default() -> Self {
        let o = ShotOptions::default();
        Self { k: 5, min_separation: 0.5, samples: o.samples, generations: o.generations, seed: o.seed, remember: false, rig: None }
    }
}

impl ShotSpec {
    /// Most shots one request may ask for.
    pub const MAX_K: usize = MAX_SHOTS;
    /// Largest `min_separation`: the largest normalized distance two poses can have.
    pub const MAX_MIN_SEPARATION: f32 = MAX_NORMALIZED_DISTANCE;
    /// Most poses sampled and scored (each is one rendered view; the default is 256).
    pub const MAX_SAMPLES: usize = 16_384;
    /// Most CMA-ES generations refining each shot (the default is 6).
    pub const MAX_GENERATIONS: u64 = 1_000;

    /// The runtime's shot options for views scored at `aesthetic_size` pixels, once every
    /// field is checked against its documented range.
    pub fn to_options(&self, aesthetic_size: u32) -> Result<ShotOptions, HostError> {
        in_range("k", self.k, 1..=Self::MAX_K, "")?;
        positive_at_most("min_separation", self.min_separation, Self::MAX_MIN_SEPARATION, " (normalized pose distance)")?;
        in_range("samples", self.samples, 1..=Self::MAX_SAMPLES, "")?;
        in_range("generations", self.generations, 0..=Self::MAX_GENERATIONS, "")?;
        Ok(ShotOptions { samples: self.samples, generations: self.generations, aesthetic_size, seed: self.seed, ..ShotOptions::default() })
    }
}

/// The view and exclusion requests of a scene: their limits and checks (the requests
/// themselves run on [`HostScene::stage`] and [`HostScene::exclusions`]).
impl HostScene {
    /// Largest side of a rendered view, in pixels.
    pub const MAX_VIEW_SIDE: u32 = 8_192;
    /// Vertical fields of view a view may have, in radians (1° to 179°).
    pub const VERTICAL_FOV_RANGE: RangeInclusive<f32> = 1.0f32.to_radians()..=179.0f32.to_radians();
    /// Largest exclusion radius in normalized pose units (GAIT trains with 0.3..1.3): the
    /// largest distance two normalized poses can have.
    pub const MAX_EXCLUSION_RADIUS: f32 = MAX_NORMALIZED_DISTANCE;

    /// A camera pose `[x, y, z, yaw, pitch]` (meters, radians) checked as every front end
    /// takes one: finite and |pitch| ≤ 89° ([`MAX_PITCH`]); a larger pitch is refused,
    /// not clamped. `name` is the argument's name in the message.
    pub fn pose_arg(name: &'static str, pose: [f32; 5]) -> Result<Pose5, HostError> {
        checked_pose(name, pose)
    }

    /// Color render settings for a `width × height` view (1..=[`HostScene::MAX_VIEW_SIDE`]
    /// pixels a side) with `vertical_fov` radians ([`HostScene::VERTICAL_FOV_RANGE`]).
    pub fn view_settings(width: u32, height: u32, vertical_fov: f32) -> Result<RenderSettings, HostError> {
        in_range("width", width, 1..=Self::MAX_VIEW_SIDE, " pixels")?;
        in_range("height", height, 1..=Self::MAX_VIEW_SIDE, " pixels")?;
        in_range("vertical_fov", vertical_fov, Self::VERTICAL_FOV_RANGE, " rad")?;
        Ok(RenderSettings { width, height, camera: Camera { vertical_fov }, ..RenderSettings::square(1, Outputs::COLOR) })
    }

    /// Adds an exclusion at `pose` (checked like [`HostScene::pose_arg`]) with `radius` in
    /// (0, [`HostScene::MAX_EXCLUSION_RADIUS`]] normalized pose units; later tours and
    /// shots keep away from it. At most 4 at once.
    pub fn add_exclusion(&self, pose: [f32; 5], radius: f32) -> Result<ExclusionId, HostError> {
        let pose = checked_pose("pose", pose)?;
        positive_at_most("radius", radius, Self::MAX_EXCLUSION_RADIUS, " (normalized pose units)")?;
        self.exclusions().add(pose, radius).map_err(|e| HostError::argument("exclusions", e.to_string()))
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

    /// Every limit refuses the first value past it and accepts the value at it; NaN and ∞
    /// are refused wherever a float is taken.
    #[test]
    fn every_limit_is_enforced_at_its_edge() {
        let tour = |spec: TourSpec| spec.to_request().map(drop).map_err(|e| e.to_string());
        let d = TourSpec::default;
        let refused: Vec<(&str, TourSpec)> = vec![
            ("start_candidates", TourSpec { start_candidates: TourSpec::MAX_START_CANDIDATES + 1, ..d() }),
            ("popsize", TourSpec { popsize: TourSpec::MAX_POPSIZE + 1, ..d() }),
            ("sigma", TourSpec { sigma: TourSpec::MAX_SIGMA * 1.01, ..d() }),
            ("sigma", TourSpec { sigma: f64::NAN, ..d() }),
            ("generations", TourSpec { generations: TourSpec::MAX_GENERATIONS + 1, ..d() }),
            ("generations", TourSpec { generations: 0, ..d() }),
            ("time_budget_s", TourSpec { time_budget_s: Some(1e30), ..d() }),
            ("time_budget_s", TourSpec { time_budget_s: Some(f64::MAX), ..d() }),
            ("time_budget_s", TourSpec { time_budget_s: Some(f64::INFINITY), ..d() }),
            ("time_budget_s", TourSpec { time_budget_s: Some(0.0), ..d() }),
            ("plan_size", TourSpec { plan_size: 8, ..d() }),
            ("frames_between", TourSpec { frames_between: TourSpec::MAX_FRAMES_BETWEEN + 1, ..d() }),
            ("duration_s", TourSpec { duration_s: TourSpec::MAX_DURATION_S * 1.01, ..d() }),
            ("start", TourSpec { start: Some(Pose5 { position: glam::Vec3::ZERO, yaw: 0.0, pitch: 1.6 }), ..d() }),
        ];
        for (name, spec) in refused {
            let e = tour(spec.clone()).expect_err(name);
            assert!(e.starts_with(&format!("{name}:")) && e.contains("out of range"), "{name}: {e}");
        }
        assert_eq!(tour(TourSpec { time_budget_s: Some(1e30), ..d() }).unwrap_err(), "time_budget_s: 1e30 is out of range (allowed: (0, 86400] s)");
        assert!(tour(TourSpec { start: Some(Pose5 { position: glam::Vec3::NAN, yaw: 0.0, pitch: 0.0 }), ..d() }).unwrap_err().contains("not finite"));
        let edges = [
            TourSpec { start_candidates: TourSpec::MAX_START_CANDIDATES, ..d() },
            TourSpec { generations: TourSpec::MAX_GENERATIONS, time_budget_s: Some(TourSpec::MAX_TIME_BUDGET_S), ..d() },
            TourSpec { frames_between: TourSpec::MAX_FRAMES_BETWEEN, duration_s: TourSpec::MAX_DURATION_S, sigma: TourSpec::MAX_SIGMA, ..d() },
            TourSpec { start: Some(Pose5::new(glam::Vec3::ZERO, 0.0, MAX_PITCH)), ..d() },
        ];
        for spec in edges {
            assert!(tour(spec.clone()).is_ok(), "{spec:?}");
        }
        let shots = |spec: ShotSpec| spec.to_options(240).map(drop).map_err(|e| e.to_string());
        for (name, spec) in [
            ("samples", ShotSpec { samples: u32::MAX as usize, ..ShotSpec::default() }),
            ("generations", ShotSpec { generations: ShotSpec::MAX_GENERATIONS + 1, ..ShotSpec::default() }),
            ("min_separation", ShotSpec { min_separation: f32::INFINITY, ..ShotSpec::default() }),
        ] {
            assert!(shots(spec).unwrap_err().starts_with(&format!("{name}:")), "{name}");
        }
        assert!(shots(ShotSpec { samples: ShotSpec::MAX_SAMPLES, generations: ShotSpec::MAX_GENERATIONS, min_separation: ShotSpec::MAX_MIN_SEPARATION, ..ShotSpec::default() }).is_ok());
        assert!(HostScene::view_settings(8192, 1, std::f32::consts::FRAC_PI_3).is_ok());
        for (name, (w, h, fov)) in [("width", (8193, 1, 1.0)), ("height", (1, 0, 1.0)), ("vertical_fov", (1, 1, f32::INFINITY)), ("vertical_fov", (1, 1, 0.0))] {
            assert!(HostScene::view_settings(w, h, fov).unwrap_err().to_string().starts_with(&format!("{name}:")), "{name}");
        }
        assert!(HostScene::pose_arg("pose", [0.0, 0.0, 0.0, 0.0, -1.56]).unwrap_err().to_string().contains("pitch"));
        assert_eq!(HostScene::pose_arg("pose", [1.0, 2.0, 3.0, 0.5, -MAX_PITCH]).unwrap().to_array(), [1.0, 2.0, 3.0, 0.5, -MAX_PITCH]);
    }
}
