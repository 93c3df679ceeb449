//! A shot in a learned style (docs/architecture.md § Style imitation): the network's
//! predicted motion drives the camera, step by step, with the runtime's collision checks
//! and smoothing.
//!
//! 1. **Warm start.** The network reads M past steps, so the shot opens with the first
//!    M steps (one second) of the style's parametric mode.
//! 2. **Closed loop at 8 Hz.** Each step renders the features of the newest step, runs
//!    the network on the last M, and takes its first predicted step: recovered from the
//!    predicted flow with the rendered depth ([`step_from_flow`], the default) or the
//!    step regressed beside the flow ([`StepMotion::Regressed`]). The position is pulled
//!    toward the style's parametric plan by [`ImitateRequest::path_assist`] of its offset
//!    (more while the subject is hidden: the network sees one second back and cannot plan
//!    a way through a doorway), the aim toward the subject by
//!    [`ImitateRequest::framing_assist`] of its error (0 and 0: the network alone), and
//!    the move is capped at the speed limit. A move whose end or chord leaves the
//!    clearance, that crosses a surface or comes too near the subject is shortened (½,
//!    ¼) or dropped.
//! 3. **Frames.** The steps are interpolated to the shot's frame rate (Catmull–Rom;
//!    where a curved frame is refused, the chord's point, pushed off a corner if need be)
//!    and smoothed with a Gaussian of [`ImitateRequest::path_smoothing_s`], a refused
//!    smoothed frame blended back to its raw position with its neighbours; then
//!    judged like any moving-subject shot ([`judge_path`]).

use std::time::Instant;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::aesthetics::framing::{framed_aim, visible_fraction, FrameProjection};
use crate::camera::Pose5;
use crate::collide::CollisionWorld;
use crate::plan::follow::{gaussian, lateral_motion};
use crate::plan::{judge_path, plan_follow, FollowError, FollowRequest, FollowShot};
use crate::render::{RenderError, Renderer};
use crate::subject::Subject;

use super::features::{keypoints_at, FeatureRenderer, FeatureSequence, STEP_VALUES};
use super::flow::{apply_step, step_from_flow, CameraStep};
use super::model::{ModelError, StyleModel};
use super::{Style, RENDER_SCALE, STEP_HZ};

/// Where a step's camera motion comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepMotion {
    /// Recovered from the predicted flow and the rendered depth (the paper's way, with the
    /// depth giving the scale).
    #[default]
    Flow,
    /// The step the network regresses beside the flow.
    Regressed,
}

/// A learned-style shot request. [`ImitateRequest::new`] gives the documented defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImitateRequest {
    /// The style.
    pub style: Style,
    /// Subject clock time of the first frame, seconds (default 0).
    pub start_s: f32,
    /// Length, seconds (default: the subject's motion, 2 to 10 s).
    pub duration_s: f32,
    /// Frames per second of the output (default 24).
    pub fps: f32,
    /// Vertical field of view, radians (default 60°).
    pub vertical_fov: f32,
    /// Frame width / height (default 16 / 9).
    pub aspect: f32,
    /// Where each step's motion comes from (default the flow).
    pub motion: StepMotion,
    /// Share of the aim's framing error corrected at each step, 0..1 (default 0.3).
    pub framing_assist: f32,
    /// Share of the camera's offset from the style's parametric plan corrected at each
    /// step while the subject is seen, 0..1 (default 0.1; 0: the network alone). While the
    /// subject is hidden the share is [`ImitateRequest::hidden_path_assist`]: the network
    /// sees only the last second and cannot plan a way through a doorway; the plan can.
    pub path_assist: f32,
    /// The share while the subject is hidden from the camera, 0..1 (default 0.5).
    pub hidden_path_assist: f32,
    /// Fastest the camera may move, m/s (default 3).
    pub max_speed_mps: f32,
    /// Closest the camera may come to a keypoint, meters (default 0.6).
    pub min_subject_distance_m: f32,
    /// Gaussian σ of the frame smoothing, seconds (default 0.15).
    pub path_smoothing_s: f32,
}

impl ImitateRequest {
    /// A request for `style` with the defaults, lasting the subject's motion (2 to 10 s).
    pub fn new(style: Style, subject: &Subject) -> Self {
        Self {
            style,
            start_s: 0.0,
            duration_s: subject.duration_s().clamp(2.0, 10.0),
            fps: 24.0,
            vertical_fov: crate::render::DEFAULT_VERTICAL_FOV,
            aspect: 16.0 / 9.0,
            motion: StepMotion::Flow,
            framing_assist: 0.3,
            path_assist: 0.1,
            hidden_path_assist: 0.5,
            max_speed_mps: 3.0,
            min_subject_distance_m: 0.6,
            path_smoothing_s: 0.15,
        }
    }

    /// The parametric request of the style's mode with this request's timing and camera.
    pub fn parametric(&self, subject: &Subject) -> FollowRequest {
        let mut r = FollowRequest::new(self.style.mode(), subject);
        r.start_s = self.start_s;
        r.duration_s = self.duration_s;
        r.fps = self.fps;
        r.vertical_fov = self.vertical_fov;
        r.aspect = self.aspect;
        r.max_speed_mps = self.max_speed_mps;
        r
    }

    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), ImitateError> {
        let bad = |field: &'static str, reason: String| Err(ImitateError::BadRequest { field, reason });
        for (field, v) in [("framing_assist", self.framing_assist), ("path_assist", self.path_assist), ("hidden_path_assist", self.hidden_path_assist)] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return bad(field, format!("{v} must be in [0, 1]"));
            }
        }
        if !(self.min_subject_distance_m.is_finite() && self.min_subject_distance_m >= 0.0) {
            return bad("min_subject_distance_m", format!("{} m must be ≥ 0", self.min_subject_distance_m));
        }
        if !(self.path_smoothing_s.is_finite() && (0.0..=10.0).contains(&self.path_smoothing_s)) {
            return bad("path_smoothing_s", format!("{} s must be in [0, 10]", self.path_smoothing_s));
        }
        if !(self.duration_s.is_finite() && self.duration_s * STEP_HZ >= super::PAST_STEPS as f32) {
            return bad("duration_s", format!("{} s is shorter than the network's {} past steps at {STEP_HZ} Hz", self.duration_s, super::PAST_STEPS));
        }
        Ok(())
    }
}

/// Why a learned-style shot could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ImitateError {
    /// A request field is out of range.
    #[error("imitate request: {field}: {reason}")]
    BadRequest {
        /// The field.
        field: &'static str,
        /// Its range.
        reason: String,
    },
    /// The parametric warm start (or its request) failed.
    #[error(transparent)]
    Follow(#[from] FollowError),
    /// The model failed.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Rendering the features failed.
    #[error("rendering the style features failed: {0}")]
    Render(#[from] RenderError),
}

/// A learned-style shot.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImitationShot {
    /// The style.
    pub style: Style,
    /// The request.
    pub request: ImitateRequest,
    /// The frames, framing and measures, as a moving-subject shot (its `request` is the
    /// style's parametric request; the exports read it).
    pub shot: FollowShot,
    /// The camera at every network step.
    pub steps: Vec<Pose5>,
    /// Subject clock of every network step, seconds.
    pub step_times_s: Vec<f32>,
    /// Steps taken from the parametric warm start.
    pub warm_steps: usize,
    /// Steps the collision checks shortened or dropped.
    pub corrected_steps: usize,
}

fn wrap(a: f32) -> f32 {
    (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

/// A `request` shot of `subject` in the style the `model` learned, in the static scene
/// `world` drawn by `renderer` (which must draw the subject).
pub fn imitate(world: &CollisionWorld, renderer: &Renderer, subject: &Subject, model: &StyleModel, request: &ImitateRequest) -> Result<ImitationShot, ImitateError> {
    request.validate()?;
    let started = Instant::now();
    let style_column = model.style_index(request.style)?;
    let parametric = request.parametric(subject);
    parametric.validate()?;
    let m = model.manifest().past_steps;
    // The parametric plan at the step rate: its first M steps are the warm start, the
    // rest guides the path ([`ImitateRequest::path_assist`]).
    let mut plan_request = parametric.clone();
    plan_request.fps = STEP_HZ;
    let warm = plan_follow(world, subject, &plan_request)?;
    let step_count = (request.duration_s * STEP_HZ).floor() as usize + 1;
    let step_times: Vec<f32> = (0..step_count).map(|i| request.start_s + i as f32 / STEP_HZ).collect();
    let features = FeatureRenderer { vertical_fov: request.vertical_fov };
    let fine = features.fine_grid();
    let warm_steps = m.min(warm.frames.len()).min(step_count);
    let mut steps: Vec<Pose5> = warm.frames[..warm_steps].to_vec();
    let mut seq: FeatureSequence = features.sequence(renderer, &steps, &step_times[..warm_steps], &keypoints_at(subject, &step_times[..warm_steps]))?;
    let projection = FrameProjection { vertical_fov: request.vertical_fov, aspect: request.aspect };
    let max_step = request.max_speed_mps / STEP_HZ;
    let mut corrected = 0;
    for k in warm_steps..step_count {
        // The last M steps (the first repeated while fewer exist).
        let mut past = Vec::with_capacity(m * STEP_VALUES);
        for j in 0..m {
            let i = (k as isize - m as isize + j as isize).max(0) as usize;
            past.extend_from_slice(seq.step(i));
        }
        let prediction = model.predict(&past, &[style_column])?;
        let regressed = prediction.steps[0];
        let previous = steps[k - 1];
        let step: CameraStep = match request.motion {
            StepMotion::Regressed => regressed,
            StepMotion::Flow => step_from_flow(&fine, &seq.depths[k - 1], RENDER_SCALE, &prediction.flow_field(0, 0), &previous, regressed),
        };
        let state = subject.state_at(step_times[k]);
        // A step is taken when its end and its chord keep the clearance (the frames between
        // steps lie near the chord) and it stays off the subject.
        let ok = |p: Vec3| [0.25f32, 0.5, 0.75, 1.0].into_iter().all(|f| world.check_point(previous.position.lerp(p, f)).is_ok()) && !world.segment_hits(previous.position, p) && state.keypoints.iter().all(|q| q.distance(p) >= request.min_subject_distance_m);
        let mut pose = apply_step(&previous, &step);
        if let Some(guide) = warm.frames.get(k) {
            let hidden = visible_fraction(world, previous.position, &state.keypoints) < 0.5;
            let g = if hidden { request.hidden_path_assist } else { request.path_assist };
            pose.position += (guide.position - pose.position) * g;
        }
        let travel = pose.position - previous.position;
        if travel.length() > max_step {
            pose.position = previous.position + travel * (max_step / travel.length());
        }
        if !ok(pose.position) {
            corrected += 1;
            let full = pose;
            pose = [0.5f32, 0.25].into_iter().map(|f| Pose5::new(previous.position.lerp(full.position, f), full.yaw, full.pitch)).find(|p| ok(p.position)).unwrap_or(Pose5::new(previous.position, full.yaw, full.pitch));
        }
        // (No aim exists with the subject at the camera.)
        if request.framing_assist > 0.0 && projection.aim(pose.position, state.center(), [0.5, 0.5]).is_some() {
            // Toward the aim a planned shot takes from here (lead room, headroom): the
            // subject's motion two steps either side sets the lead room.
            let around: Vec<f32> = (-2..=2).map(|d| step_times[k] + d as f32 / STEP_HZ).collect();
            let centers: Vec<Vec3> = around.iter().map(|&t| subject.state_at(t).center()).collect();
            let lateral = lateral_motion(&centers, &[pose.position; 5], STEP_HZ, &parametric.framing)[2];
            let (aim, _) = framed_aim(&projection, pose.position, &state, state.center(), lateral, &parametric.framing);
            let g = request.framing_assist;
            pose = Pose5::new(pose.position, pose.yaw + g * wrap(aim.yaw - pose.yaw), pose.pitch + g * (aim.pitch - pose.pitch));
        }
        let (values, depth) = features.step(renderer, &pose, step_times[k], &state.keypoints, Some((&previous, &seq.depths[k - 1])))?;
        seq.push(values, depth);
        steps.push(pose);
    }
    let (frames, times) = dense_frames(world, subject, &steps, request);
    let shot = judge_path(world, subject, &parametric, frames, times, started.elapsed().as_secs_f64());
    Ok(ImitationShot { style: request.style, request: request.clone(), shot, steps, step_times_s: step_times, warm_steps, corrected_steps: corrected })
}

/// The steps at the request's frame rate: Catmull–Rom through the step positions, yaws
/// (unwrapped) and pitches, linear where a curved frame is refused (the nearer step
/// where that is refused too); then the Gaussian
/// smoothing, a smoothed frame kept only where it is valid.
fn dense_frames(world: &CollisionWorld, subject: &Subject, steps: &[Pose5], request: &ImitateRequest) -> (Vec<Pose5>, Vec<f32>) {
    let n = ((steps.len() - 1) as f32 / STEP_HZ * request.fps).round() as usize + 1;
    let times: Vec<f32> = (0..n).map(|i| request.start_s + i as f32 / request.fps).collect();
    let mut yaws: Vec<f32> = steps.iter().map(|p| p.yaw).collect();
    for i in 1..yaws.len() {
        yaws[i] = yaws[i - 1] + wrap(yaws[i] - yaws[i - 1]);
    }
    let at = |i: isize| -> (Vec3, f32, f32) {
        let i = i.clamp(0, steps.len() as isize - 1) as usize;
        (steps[i].position, yaws[i], steps[i].pitch)
    };
    let cr = |p0: f32, p1: f32, p2: f32, p3: f32, u: f32| 0.5 * (2.0 * p1 + (-p0 + p2) * u + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u * u + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * u * u * u);
    let valid = |i: usize, p: Vec3| world.check_point(p).is_ok() && subject.state_at(times[i]).keypoints.iter().all(|q| q.distance(p) >= request.min_subject_distance_m.min(0.4));
    let mut raw = Vec::with_capacity(n);
    for (i, &t) in times.iter().enumerate() {
        let s = (t - request.start_s) * STEP_HZ;
        let k = (s.floor() as isize).min(steps.len() as isize - 2).max(0);
        let u = (s - k as f32).clamp(0.0, 1.0);
        let (a, b, c, d) = (at(k - 1), at(k), at(k + 1), at(k + 2));
        let curved = Vec3::new(cr(a.0.x, b.0.x, c.0.x, d.0.x, u), cr(a.0.y, b.0.y, c.0.y, d.0.y, u), cr(a.0.z, b.0.z, c.0.z, d.0.z, u));
        // The steps themselves are valid: where neither the curve nor the chord is (it
        // cuts a corner within the clearance), the chord's point is pushed off the corner,
        // or else the frame takes the nearest valid point of the chord on its own side.
        let toward = |f: f32| b.0.lerp(c.0, if u < 0.5 { u * (1.0 - f) } else { u + (1.0 - u) * f });
        let nearer = if u < 0.5 { b.0 } else { c.0 };
        let straight = toward(0.0);
        // Pushed off the corner (2 to 15 cm along an axis or a horizontal diagonal), or
        // along the chord.
        let pushed = [0.02f32, 0.05, 0.1, 0.15].into_iter().flat_map(|d| [Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z, Vec3::Y, Vec3::NEG_Y, Vec3::new(0.7, 0.0, 0.7), Vec3::new(-0.7, 0.0, 0.7), Vec3::new(0.7, 0.0, -0.7), Vec3::new(-0.7, 0.0, -0.7)].map(move |a| straight + a * d));
        let p = if valid(i, curved) {
            curved
        } else {
            // The valid candidate nearest the chord and the previous frame: no jumps.
            let before = raw.last().map_or(straight, |q: &Pose5| q.position);
            let cost = |p: Vec3| p.distance(straight) + p.distance(before);
            std::iter::once(straight).chain(pushed).chain((1..=8).map(|k| toward(k as f32 / 8.0))).filter(|&p| valid(i, p)).min_by(|a, b| cost(*a).total_cmp(&cost(*b))).unwrap_or(nearer)
        };
        raw.push(Pose5::new(p, cr(a.1, b.1, c.1, d.1, u), cr(a.2, b.2, c.2, d.2, u)));
    }
    let sigma = request.path_smoothing_s * request.fps;
    let positions = gaussian(&raw.iter().map(|p| p.position).collect::<Vec<_>>(), sigma, Vec3::ZERO);
    let yaw = gaussian(&raw.iter().map(|p| p.yaw).collect::<Vec<_>>(), sigma, 0.0);
    let pitch = gaussian(&raw.iter().map(|p| p.pitch).collect::<Vec<_>>(), sigma, 0.0);
    // A smoothed frame that is refused goes back to its raw position, and its neighbours
    // within a σ blend toward theirs, so the path does not jump between the two.
    let ramp = sigma.ceil().max(1.0) as usize;
    let mut weight = vec![0.0f32; n];
    let mut out: Vec<Vec3> = positions.clone();
    for _round in 0..8 {
        out = (0..n).map(|i| positions[i].lerp(raw[i].position, weight[i])).collect();
        let bad: Vec<usize> = (0..n).filter(|&i| weight[i] < 1.0 && (!valid(i, out[i]) || (i > 0 && world.segment_hits(out[i - 1], out[i])))).collect();
        if bad.is_empty() {
            break;
        }
        for &i in &bad {
            for j in i.saturating_sub(ramp)..(i + ramp + 1).min(n) {
                weight[j] = weight[j].max(1.0 - (j as f32 - i as f32).abs() / (ramp + 1) as f32);
            }
            weight[i] = 1.0;
        }
    }
    let frames: Vec<Pose5> = (0..n).map(|i| Pose5::new(if weight[i] < 1.0 && valid(i, out[i]) { out[i] } else { raw[i].position }, wrap(yaw[i]), pitch[i])).collect();
    (frames, times)
}
