//! Shots of a moving subject: follow, side tracking, lead, orbit, dronie, rise, reveal and
//! lock-off (docs/architecture.md § Moving subjects).
//!
//! A shot is planned in four passes, every one deterministic:
//!
//! 1. **Subject track.** The subject is sampled at every frame time; its center is
//!    smoothed with a Gaussian of [`FollowRequest::subject_smoothing_s`] (so the camera
//!    does not copy the bob of a gait) and its heading with one of three times that.
//! 2. **Placement.** Each mode gives a desired camera position per frame relative to the
//!    smoothed subject (azimuth, distance, height above its floor; follow and lead take
//!    the point on the subject's own trail). Every 0.25 s a stage offers candidates around
//!    it, on the subject's trail and near the previous stage's best, each priced by its
//!    distance from the desired position, by what it lacks of the distance at which the
//!    subject fits the frame, and by the subject hidden from it; dynamic programming finds
//!    the cheapest sequence whose moves keep the speed limit and free space
//!    ([`stage_path`]), so the camera sees ahead.
//! 3. **Smoothing.** The placements are smoothed with a Gaussian of
//!    [`FollowRequest::path_smoothing_s`]; a frame the smoothing moved somewhere refused
//!    is pulled back to its placement with a blend over its neighbours, so every frame
//!    stays valid. (The tours' spline through keyframes was tried first: its push-out
//!    repair near walls made 8 m/s jumps in a follow shot through a doorway.)
//! 4. **Framing.** Each frame's yaw and pitch put the smoothed subject center exactly on
//!    the frame's target ([`FrameProjection::aim`]): the rules' anchor, shifted by the
//!    lead room against the subject's motion across the view (eased over 0.5 s), and
//!    lowered when the headroom would be lost. The judge then measures every frame
//!    against the raw subject ([`crate::aesthetics::framing::judge_frame`]).
//!
//! Reveal and lock-off place the camera once: reveal searches an end position that sees
//! the subject and a start beside it from which an occluder hides it, and moves between
//! them with an ease; lock-off searches the fixed position that sees the subject for most
//! of the shot, and only pans and tilts.

use std::time::Instant;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::aesthetics::framing::{framed_aim, judge_frame, visible_fraction, FrameFraming, FrameProjection, FramingRules};
use crate::camera::Pose5;
use crate::collide::CollisionWorld;
use crate::subject::{Subject, SubjectState};

/// Most frames in one shot (10 minutes at 60 fps).
pub const MAX_FOLLOW_FRAMES: usize = 36_000;

/// A shot mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShotMode {
    /// Behind the subject, keeping its distance.
    Follow,
    /// Beside the subject, tracking along.
    Side,
    /// In front of the subject, backing away as it comes.
    Lead,
    /// Circling the subject.
    Orbit,
    /// Starts close in front and pulls back and up.
    Dronie,
    /// Rises from low beside the subject to high.
    Rise,
    /// Starts with the subject hidden behind an occluder and moves until it is seen.
    Reveal,
    /// Stands still and pans to keep the subject framed.
    LockOff,
}

impl ShotMode {
    /// Every mode.
    pub const ALL: [ShotMode; 8] = [ShotMode::Follow, ShotMode::Side, ShotMode::Lead, ShotMode::Orbit, ShotMode::Dronie, ShotMode::Rise, ShotMode::Reveal, ShotMode::LockOff];

    /// Kebab-case name (`follow`, `lock-off`, ...).
    pub fn name(self) -> &'static str {
        match self {
            ShotMode::Follow => "follow",
            ShotMode::Side => "side",
            ShotMode::Lead => "lead",
            ShotMode::Orbit => "orbit",
            ShotMode::Dronie => "dronie",
            ShotMode::Rise => "rise",
            ShotMode::Reveal => "reveal",
            ShotMode::LockOff => "lock-off",
        }
    }

    /// The mode called `name`.
    pub fn from_name(name: &str) -> Option<ShotMode> {
        ShotMode::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Default camera distance from the subject, meters (a dronie's end distance).
    pub fn default_distance_m(self) -> f32 {
        match self {
            ShotMode::Dronie => 4.5,
            ShotMode::Rise => 2.5,
            ShotMode::LockOff => 4.0,
            _ => 3.0,
        }
    }

    /// Default camera height above the subject's floor, meters (a rise's end height is
    /// the top of the camera domain, a dronie's this plus 1.5 m).
    pub fn default_height_m(self) -> f32 {
        match self {
            ShotMode::Rise => 0.5,
            ShotMode::Side => 1.4,
            _ => 1.6,
        }
    }
}

/// Which side of the subject a side, orbit, rise or dronie shot takes (seen facing the
/// way the subject faces); an orbit on the left turns clockwise seen from above.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShotSide {
    /// The subject's left.
    #[default]
    Left,
    /// The subject's right.
    Right,
}

/// A moving-subject shot request. Every field has a documented default
/// ([`FollowRequest::new`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FollowRequest {
    /// The mode.
    pub mode: ShotMode,
    /// Camera distance from the subject's center on the floor plane, meters (default per
    /// mode, [`ShotMode::default_distance_m`]).
    pub distance_m: f32,
    /// Camera height above the subject's floor, meters (default per mode).
    pub height_m: f32,
    /// Side (default left).
    pub side: ShotSide,
    /// Subject clock time of the first frame, seconds (default 0).
    pub start_s: f32,
    /// Shot length, seconds (default: the subject's motion from `start_s`, at most 10 s
    /// and at least 2 s).
    pub duration_s: f32,
    /// Frames per second (default 24).
    pub fps: f32,
    /// Vertical field of view, radians (default 60°, the renderer's).
    pub vertical_fov: f32,
    /// Frame width / height (default 16 / 9).
    pub aspect: f32,
    /// Orbit angular speed, radians per second (default 25°/s).
    pub orbit_rate: f32,
    /// Framing rules.
    pub framing: FramingRules,
    /// Closest the camera may come to any keypoint, meters (default 0.8).
    pub min_subject_distance_m: f32,
    /// Largest share of the frame's height (and width) the subject may span; placements
    /// closer than that are used only when no other sees the subject (default 0.8).
    pub max_subject_height: f32,
    /// Fastest the camera may move, m/s (default 3).
    pub max_speed_mps: f32,
    /// Gaussian σ of the subject-center smoothing, seconds (default 0.25).
    pub subject_smoothing_s: f32,
    /// Gaussian σ of the camera-path smoothing, seconds (default 0.3).
    pub path_smoothing_s: f32,
}

impl FollowRequest {
    /// A request for `mode` with the defaults, lasting the subject's motion (2 to 10 s).
    pub fn new(mode: ShotMode, subject: &Subject) -> Self {
        let duration = subject.duration_s().clamp(2.0, 10.0);
        Self {
            mode,
            distance_m: mode.default_distance_m(),
            height_m: mode.default_height_m(),
            side: ShotSide::Left,
            start_s: 0.0,
            duration_s: duration,
            fps: 24.0,
            vertical_fov: crate::render::DEFAULT_VERTICAL_FOV,
            aspect: 16.0 / 9.0,
            orbit_rate: 25f32.to_radians(),
            framing: FramingRules::default(),
            min_subject_distance_m: 0.8,
            max_subject_height: 0.8,
            max_speed_mps: 3.0,
            subject_smoothing_s: 0.25,
            path_smoothing_s: 0.3,
        }
    }

    /// Checks every field's range; the error names the field.
    pub fn validate(&self) -> Result<(), FollowError> {
        let bad = |field: &'static str, reason: String| Err(FollowError::BadRequest { field, reason });
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if !positive(self.distance_m) || self.distance_m > 100.0 {
            return bad("distance_m", format!("{} m must be in (0, 100]", self.distance_m));
        }
        if !self.height_m.is_finite() || self.height_m.abs() > 100.0 {
            return bad("height_m", format!("{} m must be within ±100 m", self.height_m));
        }
        if !self.start_s.is_finite() || self.start_s < 0.0 {
            return bad("start_s", format!("{} s must be ≥ 0", self.start_s));
        }
        if !positive(self.fps) || self.fps > 240.0 {
            return bad("fps", format!("{} must be in (0, 240]", self.fps));
        }
        if !positive(self.duration_s) || self.duration_s * self.fps > MAX_FOLLOW_FRAMES as f32 {
            return bad("duration_s", format!("{} s must be > 0 and at most {MAX_FOLLOW_FRAMES} frames at {} fps", self.duration_s, self.fps));
        }
        if !(self.vertical_fov > 0.0 && self.vertical_fov < std::f32::consts::PI) {
            return bad("vertical_fov", format!("{} rad must be in (0, π)", self.vertical_fov));
        }
        if !positive(self.aspect) || self.aspect > 10.0 || self.aspect < 0.1 {
            return bad("aspect", format!("{} must be in [0.1, 10]", self.aspect));
        }
        if !self.orbit_rate.is_finite() || self.orbit_rate.abs() > 10.0 {
            return bad("orbit_rate", format!("{} rad/s must be within ±10", self.orbit_rate));
        }
        if !(self.min_subject_distance_m.is_finite() && self.min_subject_distance_m >= 0.0) {
            return bad("min_subject_distance_m", format!("{} m must be ≥ 0", self.min_subject_distance_m));
        }
        if !positive(self.max_speed_mps) {
            return bad("max_speed_mps", format!("{} m/s must be > 0", self.max_speed_mps));
        }
        if !(self.subject_smoothing_s.is_finite() && self.subject_smoothing_s >= 0.0 && self.subject_smoothing_s <= 10.0) {
            return bad("subject_smoothing_s", format!("{} s must be in [0, 10]", self.subject_smoothing_s));
        }
        if !(self.path_smoothing_s.is_finite() && self.path_smoothing_s >= 0.0 && self.path_smoothing_s <= 10.0) {
            return bad("path_smoothing_s", format!("{} s must be in [0, 10]", self.path_smoothing_s));
        }
        let f = &self.framing;
        if !(self.max_subject_height.is_finite() && self.max_subject_height > 0.05 && self.max_subject_height <= 1.0) {
            return bad("max_subject_height", format!("{} must be in (0.05, 1]", self.max_subject_height));
        }
        for (field, v, max) in [("framing.lead_room", f.lead_room, 0.5), ("framing.headroom", f.headroom, 0.5), ("framing.edge_margin", f.edge_margin, 0.25), ("framing.min_visible", f.min_visible, 1.0)] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return bad(field, format!("{v} must be in [0, {max}]"));
            }
        }
        if !positive(f.lead_speed_mps) {
            return bad("framing.lead_speed_mps", format!("{} m/s must be > 0", f.lead_speed_mps));
        }
        if !(f.max_occlusion_s.is_finite() && f.max_occlusion_s >= 0.0) {
            return bad("framing.max_occlusion_s", format!("{} s must be ≥ 0", f.max_occlusion_s));
        }
        Ok(())
    }

    /// Frames of the shot: the duration at the frame rate, both ends included.
    pub fn frame_count(&self) -> usize {
        (self.duration_s * self.fps).round().max(1.0) as usize + 1
    }
}

/// Why a shot could not be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FollowError {
    /// A request field is out of range.
    #[error("follow request: {field}: {reason}")]
    BadRequest {
        /// The field.
        field: &'static str,
        /// Its range.
        reason: String,
    },
    /// No acceptable camera position exists at some frame.
    #[error("{mode} shot of {subject:?}: at {time_s:.2} s no camera position in free space is within reach of the path so far (try another mode, a larger distance, or a smaller min_subject_distance_m)")]
    NoPlacement {
        /// The mode's name.
        mode: &'static str,
        /// The subject.
        subject: String,
        /// Subject clock time of the frame.
        time_s: f32,
    },
    /// No occluder near the subject for a reveal.
    #[error("reveal shot of {subject:?}: {reason}")]
    NoReveal {
        /// The subject.
        subject: String,
        /// What was searched.
        reason: String,
    },
}

/// Per-shot measures (docs/architecture.md § Moving subjects).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FollowMetrics {
    /// Mean framing error, fraction of the frame width.
    pub framing_error_mean: f32,
    /// 95th percentile of the framing error.
    pub framing_error_p95: f32,
    /// Frames with the subject cut by the frame edge.
    pub cut_frames: usize,
    /// Frames with the subject occluded (a reveal's frames before the subject is first
    /// seen are not counted).
    pub occluded_frames: usize,
    /// Longest run of occluded frames, seconds (same exception).
    pub longest_occlusion_s: f32,
    /// Mean magnitude of the camera's jerk (third derivative of position), m/s³.
    pub jerk_mean: f32,
    /// 95th percentile of the jerk magnitude, m/s³.
    pub jerk_p95: f32,
    /// Closest approach of the camera to the static scene, meters.
    pub min_clearance_m: f32,
    /// Closest approach of the camera to a subject keypoint, meters.
    pub min_subject_distance_m: f32,
    /// Fastest camera motion, m/s.
    pub max_speed_mps: f32,
    /// Mean framing score ∈ [0, 1].
    pub framing_score_mean: f32,
    /// Wall-clock planning time, seconds.
    pub planning_s: f64,
}

/// A planned moving-subject shot.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FollowShot {
    /// The request it answers.
    pub request: FollowRequest,
    /// The subject's name.
    pub subject: String,
    /// Camera pose of every frame (meters, radians).
    pub frames: Vec<Pose5>,
    /// Subject clock time of every frame, seconds.
    pub times_s: Vec<f32>,
    /// The judge's framing of every frame.
    pub framing: Vec<FrameFraming>,
    /// For a reveal, the first frame with the subject seen.
    pub revealed_at: Option<usize>,
    /// The shot's measures.
    pub metrics: FollowMetrics,
}

/// Gaussian smoothing of `values` with σ = `sigma` samples, truncated at 3σ and, near the
/// ends, at the distance to the nearer end, so the window stays symmetric and a motion
/// that starts at full speed is not pulled ahead of itself (the first and last values
/// stay as they are).
pub(crate) fn gaussian<T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>>(values: &[T], sigma: f32, zero: T) -> Vec<T> {
    if sigma < 0.5 || values.len() < 2 {
        return values.to_vec();
    }
    let r = (3.0 * sigma).ceil() as isize;
    let weights: Vec<f32> = (-r..=r).map(|k| (-(k as f32).powi(2) / (2.0 * sigma * sigma)).exp()).collect();
    let n = values.len() as isize;
    (0..n)
        .map(|i| {
            let reach = r.min(i).min(n - 1 - i);
            let (mut acc, mut wsum) = (zero, 0.0);
            for (k, w) in (-r..=r).zip(&weights) {
                if k.abs() <= reach {
                    acc = acc + values[(i + k) as usize] * *w;
                    wsum += w;
                }
            }
            acc * (1.0 / wsum)
        })
        .collect()
}

fn smoothstep(u: f32) -> f32 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// Horizontal unit vector at `azimuth` radians (0 along +X, counter-clockwise seen from
/// above, i.e. toward −Z).
fn dir(azimuth: f32) -> Vec3 {
    Vec3::new(azimuth.cos(), 0.0, -azimuth.sin())
}

fn azimuth(v: Vec3) -> f32 {
    (-v.z).atan2(v.x)
}

/// The subject as the planner reads it, per frame.
struct Track {
    states: Vec<SubjectState>,
    /// Smoothed centers.
    centers: Vec<Vec3>,
    /// Smoothed headings (unit, horizontal).
    headings: Vec<Vec3>,
    /// Floor height under the subject per frame.
    floors: Vec<f32>,
}

impl Track {
    fn new(subject: &Subject, times: &[f32], fps: f32, smoothing_s: f32) -> Self {
        let states: Vec<SubjectState> = times.iter().map(|&t| subject.state_at(t)).collect();
        let raw: Vec<Vec3> = states.iter().map(SubjectState::center).collect();
        let centers = gaussian(&raw, smoothing_s * fps, Vec3::ZERO);
        let mut headings = gaussian(&states.iter().map(|s| s.heading).collect::<Vec<_>>(), 3.0 * smoothing_s * fps, Vec3::ZERO);
        let mut last = states.first().map_or(Vec3::NEG_Z, |s| s.heading);
        for h in &mut headings {
            let flat = Vec3::new(h.x, 0.0, h.z);
            *h = if flat.length() > 0.2 { flat.normalize() } else { last };
            last = *h;
        }
        let floors = gaussian(&states.iter().map(|s| s.bounds.min.y).collect::<Vec<_>>(), smoothing_s * fps, 0.0);
        Self { states, centers, headings, floors }
    }

    /// The floor point under the smoothed center of frame `i`.
    fn ground(&self, i: usize) -> Vec3 {
        Vec3::new(self.centers[i].x, self.floors[i], self.centers[i].z)
    }
}

/// Everything a placement check reads.
struct Placer<'a> {
    world: &'a CollisionWorld,
    request: &'a FollowRequest,
}

impl Placer<'_> {
    /// The horizontal distance from the subject's center beyond which it spans at most
    /// [`FollowRequest::max_subject_height`] of the frame's height (and width), meters.
    fn fit_distance(&self, state: &SubjectState) -> f32 {
        let r = self.request;
        let size = state.bounds.size();
        let per_meter = 2.0 * (r.vertical_fov * 0.5).tan() * r.max_subject_height;
        size.y.max(size.x.max(size.z) / r.aspect) / per_meter
    }

    /// True when the subject, seen from `p`, fits the frame ([`Placer::fit_distance`]).
    fn fits(&self, state: &SubjectState, p: Vec3) -> bool {
        let c = state.center();
        Vec3::new(c.x - p.x, 0.0, c.z - p.z).length() >= self.fit_distance(state)
    }

}

/// Seconds between the stages of [`stage_path`].
const STAGE_S: f32 = 0.25;
/// Stage cost of a hidden subject (fewer than [`FramingRules::min_visible`] keypoints
/// seen), in meters of deviation from the desired position.
const HIDDEN_COST: f32 = 20.0;
/// Stage cost of the share of keypoints hidden, at any visibility.
const PARTLY_HIDDEN_COST: f32 = 4.0;
/// Stage cost per meter a position lacks of the distance at which the subject fits.
const FIT_COST: f32 = 20.0;

/// The placements of every frame as a shortest path over stages every [`STAGE_S`]: at
/// each stage, candidate positions around the desired one (turned, nearer, farther,
/// higher), on the subject's trail, and the previous stage's best (holding still); a
/// candidate costs its distance from the desired position, [`FIT_COST`] per meter it lacks
/// of the fitting distance now and half that 0.75 s later, [`HIDDEN_COST`] when the subject is hidden and
/// [`PARTLY_HIDDEN_COST`] times the share of keypoints hidden; a move between stages must stay within the speed limit and
/// in free space, and costs half its difference from the desired position's own move.
/// Dynamic programming (Viterbi) finds the cheapest sequence, which sees ahead: a camera
/// walks around a wall before the subject disappears behind it. Frames between stages
/// lie on the straight move, each of them valid. The error is the frame of the first
/// stage with no valid candidate or none reachable.
fn stage_path(placer: &Placer<'_>, subject: &Subject, track: &Track, desired: &[Vec3]) -> Result<Vec<Vec3>, usize> {
    let r = placer.request;
    let world = placer.world;
    let n = desired.len();
    let every = ((STAGE_S * r.fps).round() as usize).max(1);
    let mut stages: Vec<usize> = (0..n).step_by(every).collect();
    if stages.last() != Some(&(n - 1)) {
        stages.push(n - 1);
    }
    let soon = (0.75 * r.fps) as usize;
    let near_ok = |i: usize, p: Vec3, near: f32| track.states[i].keypoints.iter().all(|k| k.distance(p) >= near);
    // Candidates and their costs, stage by stage.
    let mut cands: Vec<Vec<(Vec3, f32)>> = Vec::with_capacity(stages.len());
    for (s, &i) in stages.iter().enumerate() {
        let g = track.ground(i);
        let o = desired[i] - g;
        let (a0, d0, h0) = (azimuth(o), Vec3::new(o.x, 0.0, o.z).length().max(0.3), o.y);
        // Heights inside the camera domain: a dronie or a rise asks for more than a
        // room has.
        let top = world.domain().bounds().max.y - world.clearance;
        let clamp_y = |p: Vec3| Vec3::new(p.x, p.y.min(top), p.z);
        let mut points = vec![desired[i], clamp_y(desired[i])];
        for da in [0.0f32, 20.0, -20.0, 40.0, -40.0, 60.0, -60.0, 90.0, -90.0, 120.0, -120.0, 150.0, -150.0, 180.0] {
            let a = a0 + da.to_radians();
            for (ds, dh) in [(1.0f32, 0.0f32), (0.75, 0.0), (1.3, 0.0), (1.6, 0.0), (1.0, 0.4), (1.0, -0.5)] {
                points.push(clamp_y(g + dir(a) * d0 * ds + Vec3::Y * (h0 + dh)));
            }
        }
        let t = track.states[i].time_s;
        // The subject's trail every STAGE_S, so that consecutive stages hold the same
        // trail points a stage apart: a chain through every doorway it used.
        for k in 2..=16 {
            let st = subject.state_at(t - k as f32 * STAGE_S);
            let c = st.center();
            for height in [h0, r.height_m] {
                points.push(clamp_y(Vec3::new(c.x, st.bounds.min.y + height, c.z)));
            }
        }
        if s > 0 {
            // Holding still, and a stage's reach toward the desired position, from the
            // previous stage's cheapest candidates.
            let mut prev: Vec<(Vec3, f32)> = cands[s - 1].clone();
            prev.sort_by(|a, b| a.1.total_cmp(&b.1));
            let reach = r.max_speed_mps * (i - stages[s - 1]) as f32 / r.fps;
            for c in prev.iter().take(16) {
                points.push(c.0);
                points.push(clamp_y(c.0 + (desired[i] - c.0).clamp_length_max(reach)));
            }
        }
        let state = &track.states[i];
        let later = &track.states[(i + soon).min(n - 1)];
        let fit = placer.fit_distance(state);
        let lack = |p: Vec3, c: Vec3| (fit - Vec3::new(p.x - c.x, 0.0, p.z - c.z).length()).max(0.0);
        // Nearer than this the subject would overflow 95 % of the frame: such positions
        // are used only where a stage has nothing else.
        let overflow = fit * r.max_subject_height / 0.95;
        let flat = |p: Vec3, c: Vec3| Vec3::new(p.x - c.x, 0.0, p.z - c.z).length();
        let mut stage: Vec<(Vec3, f32)> = Vec::new();
        for (near, roomy) in [(r.min_subject_distance_m, true), (r.min_subject_distance_m.min(LAST_RESORT_SUBJECT_DISTANCE_M), false)] {
            stage = points
                .iter()
                .copied()
                .filter(|&p| world.check_point(p).is_ok() && near_ok(i, p, near) && (!roomy || flat(p, state.center()) >= overflow))
                .map(|p| {
                    let vis = visible_fraction(world, p, &state.keypoints);
                    let hidden = if vis < r.framing.min_visible { HIDDEN_COST } else { 0.0 } + PARTLY_HIDDEN_COST * (1.0 - vis);
                    (p, p.distance(desired[i]) + FIT_COST * lack(p, state.center()) + 0.5 * FIT_COST * lack(p, later.center()) + hidden)
                })
                .collect();
            if !stage.is_empty() {
                break;
            }
        }
        if stage.is_empty() {
            return Err(i);
        }
        cands.push(stage);
    }
    // Viterbi. A move is tried only when it would improve its end's cost: then it must
    // stay within the speed limit, cross no surface, and keep each frame between the
    // stages (on the straight move) valid.
    let near_last = LAST_RESORT_SUBJECT_DISTANCE_M.min(r.min_subject_distance_m);
    let mut acc: Vec<Vec<f32>> = vec![cands[0].iter().map(|c| c.1).collect()];
    let mut back: Vec<Vec<usize>> = vec![vec![usize::MAX; cands[0].len()]];
    for s in 1..stages.len() {
        let (i0, i1) = (stages[s - 1], stages[s]);
        let dt = (i1 - i0) as f32 / r.fps;
        let reach = r.max_speed_mps * dt * 1.001;
        let want = desired[i1] - desired[i0];
        let mut row = vec![f32::INFINITY; cands[s].len()];
        let mut from = vec![usize::MAX; cands[s].len()];
        for (j, &(b, cost_b)) in cands[s].iter().enumerate() {
            let mut order: Vec<(f32, usize)> = cands[s - 1]
                .iter()
                .enumerate()
                .filter(|(k, _)| acc[s - 1][*k].is_finite())
                .map(|(k, &(a, _))| (acc[s - 1][k] + cost_b + 0.5 * ((b - a) - want).length(), k))
                .collect();
            order.sort_by(|x, y| x.0.total_cmp(&y.0));
            // The cheapest feasible move into this candidate.
            if let Some(&(total, k)) = order.iter().find(|&&(_, k)| {
                let a = cands[s - 1][k].0;
                a.distance(b) <= reach && !world.segment_hits(a, b) && (i0 + 1..i1).all(|i| {
                    let p = a.lerp(b, (i - i0) as f32 / (i1 - i0) as f32);
                    world.check_point(p).is_ok() && near_ok(i, p, near_last)
                })
            }) {
                row[j] = total;
                from[j] = k;
            }
        }
        if row.iter().all(|c| !c.is_finite()) {
            return Err(i1);
        }
        acc.push(row);
        back.push(from);
    }
    let last = stages.len() - 1;
    let (mut j, _) = acc[last].iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).ok_or(0usize)?;
    let mut chosen = vec![0usize; stages.len()];
    for s in (0..stages.len()).rev() {
        chosen[s] = j;
        j = back[s][j];
    }
    let mut out = vec![cands[0][chosen[0]].0; n];
    for s in 1..stages.len() {
        let (a, b) = (cands[s - 1][chosen[s - 1]].0, cands[s][chosen[s]].0);
        let (i0, i1) = (stages[s - 1], stages[s]);
        for (i, slot) in out.iter_mut().enumerate().take(i1 + 1).skip(i0) {
            *slot = a.lerp(b, (i - i0) as f32 / (i1 - i0) as f32);
        }
    }
    Ok(out)
}

/// The point `d` meters (on the floor plane) from the subject's center at `t` along its
/// own trail, behind it (`ahead` false: where it was) or ahead (where it will be), at
/// `h` above its floor; `None` when the trail within 10 s is shorter than `d`.
fn trail_point(subject: &Subject, t: f32, d: f32, h: f32, ahead: bool) -> Option<Vec3> {
    let here = subject.state_at(t).center();
    let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
    (1..=100).find_map(|k| {
        let tau = k as f32 * 0.1;
        let s = subject.state_at(if ahead { t + tau } else { t - tau });
        let c = s.center();
        (flat(c - here).length() >= d).then(|| Vec3::new(c.x, s.bounds.min.y + h, c.z))
    })
}

/// Plans a `request` shot of `subject` in the static scene `world` (whose camera domain
/// and clearance apply).
pub fn plan_follow(world: &CollisionWorld, subject: &Subject, request: &FollowRequest) -> Result<FollowShot, FollowError> {
    request.validate()?;
    let started = Instant::now();
    let fps = request.fps;
    let n = request.frame_count();
    let times: Vec<f32> = (0..n).map(|i| request.start_s + i as f32 / fps).collect();
    let track = Track::new(subject, &times, fps, request.subject_smoothing_s);
    let placer = Placer { world, request };
    let no_place = |i: usize| FollowError::NoPlacement { mode: request.mode.name(), subject: subject.name.clone(), time_s: times[i] };
    let domain_top = world.domain().bounds().max.y;
    let side = match request.side {
        ShotSide::Left => 1.0,
        ShotSide::Right => -1.0,
    };
    let (d, h) = (request.distance_m, request.height_m);
    // The nearest distance at which the subject fits the frame (a dronie starts there).
    let tallest = track.states.iter().map(|s| s.bounds.size().y).fold(0.0f32, f32::max);
    let fit_distance = tallest / (2.0 * (request.vertical_fov * 0.5).tan() * request.max_subject_height) + 0.1;
    let raw: Vec<Vec3> = match request.mode {
        ShotMode::Reveal => reveal_path(&placer, &track, subject, n)?,
        ShotMode::LockOff => {
            let p = lock_off_position(&placer, &track).ok_or_else(|| no_place(0))?;
            vec![p; n]
        }
        mode => {
            let a_start = azimuth(track.headings[0]);
            let desired: Vec<Vec3> = (0..n)
                .map(|i| {
                    let heading = azimuth(track.headings[i]);
                    let u = i as f32 / (n - 1).max(1) as f32;
                    let ground = track.floors[i];
                    let (a, dist, height) = match mode {
                        ShotMode::Follow => (heading + std::f32::consts::PI, d, h),
                        ShotMode::Side => (heading + side * std::f32::consts::FRAC_PI_2, d, h),
                        ShotMode::Lead => (heading, d, h),
                        ShotMode::Orbit => (a_start + std::f32::consts::PI - side * request.orbit_rate * (times[i] - request.start_s), d, h),
                        ShotMode::Dronie => {
                            let e = smoothstep(u);
                            let near = fit_distance.min(d);
                            (heading + side * 0.5, near + (d - near) * e, h + 1.5 * e)
                        }
                        ShotMode::Rise => {
                            let top = (domain_top - ground - 0.05).max(h);
                            (heading + side * std::f32::consts::FRAC_PI_4, d, h + (top - h) * smoothstep(u))
                        }
                        ShotMode::Reveal | ShotMode::LockOff => unreachable!("placed above"),
                    };
                    let ring = track.ground(i) + dir(a) * dist + Vec3::Y * height;
                    match mode {
                        // Follow and lead keep to the subject's own trail where it is long
                        // enough: the camera goes where the subject went (or is going).
                        ShotMode::Follow | ShotMode::Lead => trail_point(subject, times[i], d, h, mode == ShotMode::Lead).unwrap_or(ring),
                        _ => ring,
                    }
                })
                .collect();
            stage_path(&placer, subject, &track, &desired).map_err(no_place)?
        }
    };

    let positions = if request.mode == ShotMode::LockOff { raw } else { smooth_positions(world, &raw, &track, request) };

    // Framing: targets with lead room, then the aim.
    let projection = FrameProjection { vertical_fov: request.vertical_fov, aspect: request.aspect };
    let rules = &request.framing;
    let lateral = lateral_motion(&track.centers[..n], &positions, fps, rules);
    let mut frames = Vec::with_capacity(n);
    let mut framing = Vec::with_capacity(n);
    for i in 0..n {
        let (pose, target) = framed_aim(&projection, positions[i], &track.states[i], track.centers[i], lateral[i], rules);
        framing.push(judge_frame(&pose, &projection, &track.states[i], target, world, rules));
        frames.push(pose);
    }
    let revealed_at = matches!(request.mode, ShotMode::Reveal).then(|| framing.iter().position(|f| !f.occluded)).flatten();
    let mut metrics = measure(world, &frames, &framing, &track.states[..n], fps, revealed_at.unwrap_or(0));
    metrics.planning_s = started.elapsed().as_secs_f64();
    Ok(FollowShot { request: request.clone(), subject: subject.name.clone(), frames, times_s: times[..n].to_vec(), framing, revealed_at, metrics })
}

/// The subject's sideways motion across the view from each camera position, −1..1 of
/// [`FramingRules::lead_speed_mps`] (positive: toward the frame's right), smoothed over
/// a quarter second: what sets the lead room. `centers` are the subject's centers at the
/// frames of `positions`, `fps` apart.
pub fn lateral_motion(centers: &[Vec3], positions: &[Vec3], fps: f32, rules: &FramingRules) -> Vec<f32> {
    let n = centers.len().min(positions.len());
    let lateral: Vec<f32> = (0..n)
        .map(|i| {
            let (a, b) = (centers[i.saturating_sub(1)], centers[(i + 1).min(n - 1)]);
            let dt = ((i + 1).min(n - 1) - i.saturating_sub(1)) as f32 / fps;
            let v = if dt > 0.0 { (b - a) / dt } else { Vec3::ZERO };
            let to = (centers[i] - positions[i]).normalize_or_zero();
            let right = to.cross(Vec3::Y).normalize_or_zero();
            (v.dot(right) / rules.lead_speed_mps).clamp(-1.0, 1.0)
        })
        .collect();
    gaussian(&lateral, 0.5 * fps / 2.0, 0.0)
}

/// A shot of `subject` along a given camera path (`frames` at subject clock `times_s`,
/// one pose each, at `request.fps`): every frame judged against the target
/// [`plan_follow`] would frame the subject at from its position (lead room, headroom:
/// [`framed_aim`]), and the shot's measures as [`plan_follow`] reports them, so a planned
/// shot judged again scores the same. For paths planned elsewhere (a learned style, a
/// reference shot).
pub fn judge_path(world: &CollisionWorld, subject: &Subject, request: &FollowRequest, frames: Vec<Pose5>, times_s: Vec<f32>, planning_s: f64) -> FollowShot {
    let projection = FrameProjection { vertical_fov: request.vertical_fov, aspect: request.aspect };
    // The subject as the planner reads it: each frame is judged against the target the
    // planner would frame it at from the frame's position.
    let track = Track::new(subject, &times_s, request.fps, request.subject_smoothing_s);
    let positions: Vec<Vec3> = frames.iter().map(|p| p.position).collect();
    let lateral = lateral_motion(&track.centers, &positions, request.fps, &request.framing);
    let framing: Vec<FrameFraming> = (0..frames.len())
        .map(|i| {
            let (_, target) = framed_aim(&projection, frames[i].position, &track.states[i], track.centers[i], lateral[i], &request.framing);
            judge_frame(&frames[i], &projection, &track.states[i], target, world, &request.framing)
        })
        .collect();
    let mut metrics = measure(world, &frames, &framing, &track.states, request.fps, 0);
    metrics.planning_s = planning_s;
    FollowShot { request: request.clone(), subject: subject.name.clone(), frames, times_s, framing, revealed_at: None, metrics }
}

/// The camera path smoothed with a Gaussian of [`FollowRequest::path_smoothing_s`], kept
/// valid: a frame whose smoothed position is refused (outside the domain, too near
/// geometry or the subject, a step through a surface or beyond the speed limit) is pulled
/// back to its placement, and its neighbours within one σ blend toward it, until every
/// frame passes (the placements themselves pass by construction).
fn smooth_positions(world: &CollisionWorld, raw: &[Vec3], track: &Track, request: &FollowRequest) -> Vec<Vec3> {
    let sigma = request.path_smoothing_s * request.fps;
    let smooth = gaussian(raw, sigma, Vec3::ZERO);
    let n = raw.len();
    let mut weight = vec![0.0f32; n]; // 1: the placement itself.
    let ramp = sigma.ceil().max(1.0) as usize;
    let step = request.max_speed_mps / request.fps * 1.001;
    let near = request.min_subject_distance_m.min(LAST_RESORT_SUBJECT_DISTANCE_M);
    // Frame `i` at `p`: free space, and not into the subject.
    let frame_ok = |i: usize, p: Vec3| world.check_point(p).is_ok() && track.states[i].keypoints.iter().all(|k| k.distance(p) >= near);
    // The step into frame `i`, from `a` to `b`: no faster than the limit (or the
    // placements' own step), through no surface.
    let step_ok = |i: usize, a: Vec3, b: Vec3| a.distance(b) <= step.max(raw[i - 1].distance(raw[i])) && !world.segment_hits(a, b);
    let ok = |out: &[Vec3], i: usize, p: Vec3| -> bool { frame_ok(i, p) && (i == 0 || step_ok(i, out[i - 1], p)) && (i + 1 >= out.len() || step_ok(i + 1, p, out[i + 1])) };
    let mut valid: Option<Vec<Vec3>> = None;
    for _round in 0..8 {
        let out: Vec<Vec3> = (0..n).map(|i| smooth[i].lerp(raw[i], weight[i])).collect();
        let bad: Vec<usize> = (0..n).filter(|&i| !frame_ok(i, out[i]) || (i > 0 && !step_ok(i, out[i - 1], out[i]))).collect();
        if bad.is_empty() {
            valid = Some(out);
            break;
        }
        for &i in &bad {
            for j in i.saturating_sub(ramp)..(i + ramp + 1).min(n) {
                let w = 1.0 - (j as f32 - i as f32).abs() / (ramp + 1) as f32;
                weight[j] = weight[j].max(w);
            }
            weight[i] = 1.0;
            if i > 0 {
                weight[i - 1] = 1.0;
            }
        }
    }
    let mut out = valid.unwrap_or_else(|| raw.to_vec());
    // Where the blend went back to the placements, relax the path toward the midpoints
    // of its neighbours (a discrete elastic band), each move kept only when the frame and
    // both its steps stay valid: the path slides along walls instead of copying every
    // turn of the placements.
    if n > 2 && sigma >= 0.5 {
        for _ in 0..ELASTIC_ROUNDS {
            for i in 1..n - 1 {
                let target = out[i].lerp((out[i - 1] + out[i + 1]) * 0.5, 0.5);
                if target.distance(out[i]) > 1e-5 && ok(&out, i, target) {
                    out[i] = target;
                }
            }
        }
    }
    out
}

/// The nearest a cornered camera comes to a keypoint when nothing farther is reachable
/// ([`FollowRequest::min_subject_distance_m`] otherwise), meters.
pub const LAST_RESORT_SUBJECT_DISTANCE_M: f32 = 0.4;

/// Relaxation rounds of the camera path's elastic band.
const ELASTIC_ROUNDS: usize = 40;

/// The measures of a shot; occlusion is counted from frame `count_from`.
fn measure(world: &CollisionWorld, frames: &[Pose5], framing: &[FrameFraming], states: &[SubjectState], fps: f32, count_from: usize) -> FollowMetrics {
    let p95 = |mut v: Vec<f32>| -> f32 {
        if v.is_empty() {
            return 0.0;
        }
        v.sort_by(f32::total_cmp);
        v[((v.len() as f32 * 0.95).ceil() as usize).clamp(1, v.len()) - 1]
    };
    let errors: Vec<f32> = framing.iter().map(|f| f.error).collect();
    let mut longest = 0usize;
    let mut run = 0usize;
    for f in &framing[count_from.min(framing.len())..] {
        run = if f.occluded { run + 1 } else { 0 };
        longest = longest.max(run);
    }
    let pos: Vec<Vec3> = frames.iter().map(|p| p.position).collect();
    let jerk: Vec<f32> = pos.windows(4).map(|w| ((w[3] - 3.0 * w[2] + 3.0 * w[1] - w[0]) * fps.powi(3)).length()).collect();
    let speed = pos.windows(2).map(|w| w[0].distance(w[1]) * fps).fold(0.0f32, f32::max);
    let n = framing.len().max(1) as f32;
    FollowMetrics {
        framing_error_mean: errors.iter().sum::<f32>() / n,
        framing_error_p95: p95(errors),
        cut_frames: framing.iter().filter(|f| f.cut).count(),
        occluded_frames: framing[count_from.min(framing.len())..].iter().filter(|f| f.occluded).count(),
        longest_occlusion_s: longest as f32 / fps,
        jerk_mean: if jerk.is_empty() { 0.0 } else { jerk.iter().sum::<f32>() / jerk.len() as f32 },
        jerk_p95: p95(jerk),
        min_clearance_m: pos.iter().map(|&p| world.nearest_surface(p).0).fold(f32::INFINITY, f32::min),
        min_subject_distance_m: pos.iter().zip(states).map(|(&p, s)| s.keypoints.iter().map(|k| k.distance(p)).fold(f32::INFINITY, f32::min)).fold(f32::INFINITY, f32::min),
        max_speed_mps: speed,
        framing_score_mean: framing.iter().map(|f| f.score).sum::<f32>() / n,
        planning_s: 0.0,
    }
}

/// Lock-off: the fixed position, at 3–5 m from the subject's mid-shot point, that sees it
/// at the most of 12 sampled times (ties: the smaller pan range, then the nearer to the
/// requested distance).
fn lock_off_position(placer: &Placer<'_>, track: &Track) -> Option<Vec3> {
    let n = track.states.len();
    let mid = track.ground(n / 2);
    let samples: Vec<usize> = (0..12).map(|k| k * (n - 1) / 11).collect();
    let (d0, h) = (placer.request.distance_m, placer.request.height_m);
    let mut best: Option<(f32, Vec3)> = None;
    for ds in [1.0f32, 0.8, 1.25, 0.6] {
        for k in 0..24 {
            let p = mid + dir(k as f32 * std::f32::consts::TAU / 24.0) * d0 * ds + Vec3::Y * h;
            if placer.world.check_point(p).is_err() {
                continue;
            }
            if samples.iter().any(|&i| !placer.fits(&track.states[i], p) || track.states[i].keypoints.iter().any(|k| k.distance(p) < placer.request.min_subject_distance_m)) {
                continue;
            }
            let seen = samples.iter().filter(|&&i| visible_fraction(placer.world, p, &track.states[i].keypoints) >= placer.request.framing.min_visible).count() as f32 / samples.len() as f32;
            let azimuths: Vec<f32> = samples.iter().map(|&i| azimuth(track.centers[i] - p)).collect();
            let pan = azimuths.windows(2).map(|w| (w[1] - w[0] + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI).map(f32::abs).sum::<f32>();
            let score = seen - 0.05 * pan - 0.02 * (ds - 1.0).abs();
            if best.is_none_or(|(s, _)| score > s) {
                best = Some((score, p));
            }
        }
    }
    best.filter(|(s, _)| *s > 0.3).map(|b| b.1)
}

/// Farthest a reveal's start may be from its end, meters.
const REVEAL_REACH_M: f32 = 4.0;

/// Reveal: an end position seeing the subject over the shot's last third, and a start
/// beside, behind, below or around it (up to 3 m), one of the nearest places of a 0.4 m
/// grid that hide the subject's start (within [`REVEAL_REACH_M`]), or the end itself, from which the
/// subject is hidden at the first frame, joined by a straight move in free space eased
/// over the first 60 % of the shot. After the subject is first seen it stays seen (no
/// occlusion longer than [`FramingRules::max_occlusion_s`]) and within the frame. Among
/// the pairs found, the one whose subject is first seen nearest 35 % of the shot.
fn reveal_path(placer: &Placer<'_>, track: &Track, subject: &Subject, n: usize) -> Result<Vec<Vec3>, FollowError> {
    let world = placer.world;
    let rules = &placer.request.framing;
    let (d, h) = (placer.request.distance_m, placer.request.height_m);
    let last = n - 1;
    let end_ground = track.ground(last);
    let ease_frames = ((n as f32) * 0.6).round().max(1.0) as usize;
    let path = |s: Vec3, e: Vec3| -> Vec<Vec3> { (0..n).map(|i| s.lerp(e, smoothstep(i as f32 / ease_frames as f32))).collect() };
    let seen = |p: Vec3, i: usize| visible_fraction(world, p, &track.states[i].keypoints) >= rules.min_visible;
    let too_close = |p: Vec3, i: usize| track.states[i].keypoints.iter().any(|k| k.distance(p) < placer.request.min_subject_distance_m);
    let mut best: Option<(f32, Vec<Vec3>)> = None;
    let mut ends = 0;
    let heading = azimuth(track.headings[last]);
    let max_hidden = (rules.max_occlusion_s * placer.request.fps).floor() as usize;
    // Places on a 0.4 m grid over the camera domain (at three heights) from which the
    // subject's first frame is hidden.
    let b = world.domain().bounds();
    let mut hiding = Vec::new();
    let (nx, nz) = (((b.max.x - b.min.x) / 0.4).floor() as usize, ((b.max.z - b.min.z) / 0.4).floor() as usize);
    if nx.saturating_mul(nz) <= 40_000 {
        for ix in 0..=nx {
            for iz in 0..=nz {
                for y in [0.6f32, 1.1, 1.6] {
                    let q = Vec3::new(b.min.x + ix as f32 * 0.4, track.floors[0] + y, b.min.z + iz as f32 * 0.4);
                    if world.check_point(q).is_ok() && !seen(q, 0) {
                        hiding.push(q);
                    }
                }
            }
        }
    }
    // Pairs whose whole path is examined, at most.
    let mut budget = 600usize;
    for (ds, dh) in [(1.0f32, 0.0f32), (0.8, 0.0), (1.25, 0.0), (1.0, 0.4), (0.8, 0.4)] {
        for k in 0..16 {
            let a = heading + std::f32::consts::PI + k as f32 * std::f32::consts::TAU / 16.0;
            let e = end_ground + dir(a) * d * ds + Vec3::Y * (h + dh);
            if world.check_point(e).is_err() || too_close(e, last) || !(0..4).all(|j| seen(e, last - j * (n / 3) / 3)) {
                continue;
            }
            ends += 1;
            let out = dir(a);
            let across = Vec3::new(-out.z, 0.0, out.x);
            // Starts beside the end (a truck), behind it (a push in), below it (a crane
            // up from behind furniture), around it, or the end itself (the subject walks
            // out from behind an occluder).
            let mut starts: Vec<Vec3> = vec![e];
            for (da, db, dy) in [(0.6f32, 0.0f32, 0.0f32), (1.0, 0.0, 0.0), (1.5, 0.0, 0.0), (2.0, 0.0, 0.0), (2.5, 0.0, 0.0), (3.0, 0.0, 0.0), (1.0, 1.0, 0.0), (2.0, 1.0, 0.0), (0.0, 1.5, 0.0), (0.0, 2.5, 0.0), (0.0, 0.0, -0.8), (0.0, 0.0, -1.1), (0.7, 0.0, -0.9), (0.0, 0.7, -1.0)] {
                for sgn in [1.0f32, -1.0] {
                    starts.push(e + across * (sgn * da) + out * db + Vec3::Y * dy);
                }
            }
            for radius in [1.0f32, 2.0, 3.0] {
                for k in 0..12 {
                    starts.push(e + dir(k as f32 * std::f32::consts::TAU / 12.0) * radius);
                }
            }
            // And the nearest few of the places anywhere that hide the subject's start.
            let mut near: Vec<(f32, Vec3)> = hiding.iter().map(|&q| (q.distance(e), q)).filter(|(dist, _)| *dist <= REVEAL_REACH_M).collect();
            near.sort_by(|a, b| a.0.total_cmp(&b.0));
            starts.extend(near.iter().take(4).map(|x| x.1));
            for s in starts {
                if budget == 0 {
                    break;
                }
                if world.check_point(s).is_err() || world.segment_hits(s, e) || seen(s, 0) {
                    continue;
                }
                budget -= 1;
                let p = path(s, e);
                if p.windows(2).any(|w| world.check_step(w[0], w[1]).is_err()) || p.iter().enumerate().any(|(i, &q)| too_close(q, i)) {
                    continue;
                }
                let Some(first_seen) = (0..n).find(|&i| seen(p[i], i)) else { continue };
                // After the reveal the subject stays seen (short occlusions aside) and
                // does not overflow the frame.
                let mut run = 0usize;
                let mut ok = true;
                for i in first_seen..n {
                    run = if seen(p[i], i) { 0 } else { run + 1 };
                    let state = &track.states[i];
                    let c = state.center();
                    let flat = Vec3::new(p[i].x - c.x, 0.0, p[i].z - c.z).length();
                    if run > max_hidden || flat < placer.fit_distance(state) * placer.request.max_subject_height / 0.95 {
                        ok = false;
                        break;
                    }
                }
                if !ok {
                    continue;
                }
                let cost = (first_seen as f32 / n as f32 - 0.35).abs() + 0.02 * s.distance(e);
                if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                    best = Some((cost, p));
                }
            }
        }
    }
    best.map(|b| b.1).ok_or_else(|| FollowError::NoReveal {
        subject: subject.name.clone(),
        reason: if ends == 0 {
            format!("no position {d} m from the subject's end point sees it")
        } else {
            format!("none of {ends} end positions has a start within {REVEAL_REACH_M} m, with a clear straight way to it, from which the subject is hidden at the first frame; try a subject passing a wall or a doorway, or another start time")
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothing_keeps_a_steady_motion_where_it_is_even_at_the_ends() {
        // A subject at 2.6 m/s from a standstill start: a one-sided window at the ends
        // would pull the first frames ahead of it.
        let ramp: Vec<Vec3> = (0..50).map(|i| Vec3::new(2.6 * i as f32 / 24.0, 0.0, 0.0)).collect();
        let smooth = gaussian(&ramp, 6.0, Vec3::ZERO);
        for (a, b) in ramp.iter().zip(&smooth) {
            assert!((*a - *b).length() < 1e-4, "{a} vs {b}");
        }
        // Noise is smoothed.
        let zigzag: Vec<f32> = (0..50).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
        let smooth = gaussian(&zigzag, 3.0, 0.0);
        assert!(smooth[10..40].iter().all(|v| v.abs() < 0.05), "{smooth:?}");
    }

    #[test]
    fn modes_parse_and_requests_refuse_bad_fields_by_name() {
        for m in ShotMode::ALL {
            assert_eq!(ShotMode::from_name(m.name()), Some(m));
        }
        assert_eq!(ShotMode::from_name("spin"), None);
        let figure = Subject::figure("f", 1, crate::subject::FigureMotion::new(crate::subject::Gait::Walk, vec![Vec3::ZERO, Vec3::new(5.0, 0.0, 0.0)], None, 1.75).unwrap());
        let ok = FollowRequest::new(ShotMode::Orbit, &figure);
        assert_eq!(ok.validate(), Ok(()));
        assert!((ok.duration_s - 5.0 / 1.3).abs() < 1e-4, "the walk's length");
        assert_eq!(ok.frame_count(), (ok.duration_s * 24.0).round() as usize + 1);
        for (field, bad) in [
            ("fps", FollowRequest { fps: 0.0, ..ok.clone() }),
            ("distance_m", FollowRequest { distance_m: f32::NAN, ..ok.clone() }),
            ("duration_s", FollowRequest { duration_s: 1e9, ..ok.clone() }),
            ("vertical_fov", FollowRequest { vertical_fov: 4.0, ..ok.clone() }),
            ("framing.lead_room", FollowRequest { framing: FramingRules { lead_room: 0.9, ..ok.framing }, ..ok.clone() }),
        ] {
            match bad.validate() {
                Err(FollowError::BadRequest { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
    }
}
