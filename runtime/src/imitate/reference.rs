//! Reference shots (docs/architecture.md § Style imitation): a camera path paired with a
//! subject's motion, and the generator of labelled styles that the network learns from.
//!
//! A generated reference is a parametric shot ([`plan_follow`]) of its style's mode with
//! seeded settings (distance, height, side, orbit speed), flown by a simulated operator
//! ([`OperatorVariation`]): the operator reacts late (a delay), moves the camera and the
//! aim as a damped spring toward where the plan and the subject are (so moves ease in,
//! lag and overshoot a little), and holds it by hand (a slow wobble of a few centimeters
//! and a fraction of a degree). Every frame stays in free space: where the operator's
//! path would leave it, the frame takes the plan's position.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::aesthetics::framing::FrameProjection;
use crate::camera::Pose5;
use crate::collide::CollisionWorld;
use crate::plan::{plan_follow, FollowError, FollowRequest, FollowShot, ShotMode, ShotSide};
use crate::seed::SplitMix64;
use crate::subject::Subject;

use super::STEP_HZ;

/// A labelled camera style: the paper's six kinds of professional move, each generated
/// from one of our parametric shot modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Style {
    /// Behind the subject, keeping its distance.
    Follow,
    /// Beside it, tracking along.
    Side,
    /// In front, backing away as it comes.
    Lead,
    /// Circling it.
    Orbit,
    /// Pulling back and up from close in front (a dronie).
    ZoomOut,
    /// Rising from low beside it.
    Rise,
}

impl Style {
    /// Every style, in style-id order.
    pub const ALL: [Style; 6] = [Style::Follow, Style::Side, Style::Lead, Style::Orbit, Style::ZoomOut, Style::Rise];

    /// Kebab-case name.
    pub fn name(self) -> &'static str {
        match self {
            Style::Follow => "follow",
            Style::Side => "side",
            Style::Lead => "lead",
            Style::Orbit => "orbit",
            Style::ZoomOut => "zoom-out",
            Style::Rise => "rise",
        }
    }

    /// The style called `name`.
    pub fn from_name(name: &str) -> Option<Style> {
        Style::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The parametric mode that generates it.
    pub fn mode(self) -> ShotMode {
        match self {
            Style::Follow => ShotMode::Follow,
            Style::Side => ShotMode::Side,
            Style::Lead => ShotMode::Lead,
            Style::Orbit => ShotMode::Orbit,
            Style::ZoomOut => ShotMode::Dronie,
            Style::Rise => ShotMode::Rise,
        }
    }
}

/// How a simulated operator flies a planned shot. [`OperatorVariation::sample`] draws
/// one; [`OperatorVariation::IDEAL`] flies the plan exactly.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OperatorVariation {
    /// Reaction delay of the camera's position behind the plan, seconds.
    pub lag_s: f32,
    /// Natural frequency of the position spring, rad/s (0: no spring, the plan itself).
    pub omega: f32,
    /// Its damping ratio (below 1: a small overshoot).
    pub zeta: f32,
    /// Natural frequency of the aim spring toward the subject, rad/s (0: exact aim).
    pub aim_omega: f32,
    /// Its damping ratio.
    pub aim_zeta: f32,
    /// Hand-held wobble of the position, meters (amplitude of each axis).
    pub wobble_m: f32,
    /// Hand-held wobble of the aim, radians.
    pub wobble_rad: f32,
    /// Wobble frequencies, Hz, and phases, radians.
    pub wobble_hz: [f32; 3],
    /// Phases of the five wobbling coordinates.
    pub phases: [f32; 5],
}

impl OperatorVariation {
    /// An operator who flies the plan exactly.
    pub const IDEAL: OperatorVariation = OperatorVariation { lag_s: 0.0, omega: 0.0, zeta: 1.0, aim_omega: 0.0, aim_zeta: 1.0, wobble_m: 0.0, wobble_rad: 0.0, wobble_hz: [0.0; 3], phases: [0.0; 5] };

    /// A seeded operator: delay 0.1–0.35 s, position spring 2.5–5 rad/s with damping
    /// 0.55–0.9, aim spring 3–6 rad/s with damping 0.6–0.9, wobble 1–3 cm and 0.2–0.6°
    /// at 0.3–1.2 Hz.
    pub fn sample(rng: &mut SplitMix64) -> Self {
        Self {
            lag_s: rng.range(0.1, 0.35),
            omega: rng.range(2.5, 5.0),
            zeta: rng.range(0.55, 0.9),
            aim_omega: rng.range(3.0, 6.0),
            aim_zeta: rng.range(0.6, 0.9),
            wobble_m: rng.range(0.01, 0.03),
            wobble_rad: rng.range(0.2, 0.6).to_radians(),
            wobble_hz: [rng.range(0.3, 0.6), rng.range(0.5, 0.9), rng.range(0.8, 1.2)],
            phases: [(); 5].map(|_| rng.range(0.0, std::f32::consts::TAU)),
        }
    }

    fn wobble(&self, t: f32, k: usize) -> f32 {
        let tau = std::f32::consts::TAU;
        let f = self.wobble_hz;
        let p = self.phases[k];
        ((tau * f[0] * t + p).sin() + 0.6 * (tau * f[1] * t + 1.7 * p).sin() + 0.3 * (tau * f[2] * t + 2.3 * p).sin()) / 1.9
    }
}

/// A reference shot: the camera of every frame and the subject clock it was shot at.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReferenceShot {
    /// Its style.
    pub style: Style,
    /// The seed it was generated with.
    pub seed: u64,
    /// The parametric request it was flown from.
    pub request: FollowRequest,
    /// The operator.
    pub operator: OperatorVariation,
    /// The plan the operator flew (the style's parametric mode with the same settings).
    pub plan: Vec<Pose5>,
    /// The camera of every frame (meters, radians), at the request's fps.
    pub frames: Vec<Pose5>,
    /// Subject clock time of every frame, seconds.
    pub times_s: Vec<f32>,
}

impl ReferenceShot {
    /// Frames per network step (the request's fps over [`STEP_HZ`], at least 1).
    pub fn stride(&self) -> usize {
        (self.request.fps / STEP_HZ).round().max(1.0) as usize
    }

    /// The camera and time of every network step: every [`ReferenceShot::stride`]-th frame.
    pub fn steps(&self) -> (Vec<Pose5>, Vec<f32>) {
        let s = self.stride();
        (self.frames.iter().step_by(s).copied().collect(), self.times_s.iter().step_by(s).copied().collect())
    }

    /// The plan's camera at every network step.
    pub fn plan_steps(&self) -> Vec<Pose5> {
        self.plan.iter().step_by(self.stride()).copied().collect()
    }
}

/// The request of a `style` reference with the seeded settings: distance × 0.8–1.25,
/// height −0.25 to +0.3 m, either side, orbit 15–35°/s, 24 fps, from `start_s` for
/// `duration_s` seconds.
pub fn varied_request(style: Style, subject: &Subject, rng: &mut SplitMix64, start_s: f32, duration_s: f32) -> FollowRequest {
    let mut r = FollowRequest::new(style.mode(), subject);
    r.distance_m *= rng.range(0.8, 1.25);
    r.height_m += rng.range(-0.25, 0.3);
    r.side = if rng.unit() < 0.5 { ShotSide::Left } else { ShotSide::Right };
    r.orbit_rate = rng.range(15.0, 35.0).to_radians();
    r.start_s = start_s;
    r.duration_s = duration_s;
    r
}

/// A reference shot of `subject` in `world` in `style`, seeded: the varied request
/// ([`varied_request`]) planned, then flown by a sampled operator.
pub fn reference_shot(world: &CollisionWorld, subject: &Subject, style: Style, seed: u64, start_s: f32, duration_s: f32) -> Result<ReferenceShot, FollowError> {
    let mut rng = SplitMix64::new(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (style as u64 + 1));
    let request = varied_request(style, subject, &mut rng, start_s, duration_s);
    let planned = plan_follow(world, subject, &request)?;
    let operator = OperatorVariation::sample(&mut rng);
    let frames = fly(world, subject, &planned, &operator);
    Ok(ReferenceShot { style, seed, request, operator, plan: planned.frames.clone(), frames, times_s: planned.times_s })
}

/// `planned` flown by `operator`: the position follows the plan delayed by the lag
/// through a damped spring; the aim follows the exact aim at the subject's center from
/// where the camera is, through its own spring, delayed by half the lag; both wobble.
/// A frame the operator would take out of free space, through a surface or within
/// 0.5 m of the subject takes the plan's position and velocity.
pub fn fly(world: &CollisionWorld, subject: &Subject, planned: &FollowShot, operator: &OperatorVariation) -> Vec<Pose5> {
    let r = &planned.request;
    let n = planned.frames.len();
    if n == 0 || operator.omega <= 0.0 {
        return planned.frames.clone();
    }
    let dt = 1.0 / r.fps;
    let at = |t: f32| -> Vec3 {
        // The plan's position at shot time t (seconds from the first frame), linear.
        let u = (t / dt).clamp(0.0, (n - 1) as f32);
        let i = (u.floor() as usize).min(n - 1);
        let j = (i + 1).min(n - 1);
        planned.frames[i].position.lerp(planned.frames[j].position, u - i as f32)
    };
    let projection = FrameProjection { vertical_fov: r.vertical_fov, aspect: r.aspect };
    let substeps = 4;
    let h = dt / substeps as f32;
    let mut x = planned.frames[0].position;
    let mut v = Vec3::ZERO;
    let first_aim = planned.frames[0];
    let mut aim = glam::Vec2::new(first_aim.yaw, first_aim.pitch);
    let mut aim_v = glam::Vec2::ZERO;
    let mut out = Vec::with_capacity(n);
    let mut previous: Option<Vec3> = None;
    for i in 0..n {
        let t = i as f32 * dt;
        if i > 0 {
            for s in 0..substeps {
                let ts = t - dt + (s + 1) as f32 * h;
                let target = at(ts - operator.lag_s);
                let a = operator.omega * operator.omega * (target - x) - 2.0 * operator.zeta * operator.omega * v;
                v += a * h;
                x += v * h;
            }
        }
        let w = operator.wobble_m;
        let mut p = x + Vec3::new(w * operator.wobble(t, 0), w * 0.5 * operator.wobble(t, 1), w * operator.wobble(t, 2));
        let state = subject.state_at(planned.times_s[i]);
        let near_subject = state.keypoints.iter().any(|k| k.distance(p) < 0.5);
        if world.check_point(p).is_err() || near_subject || previous.is_some_and(|q| world.segment_hits(q, p)) {
            p = planned.frames[i].position;
            x = p;
            v = if i > 0 { (planned.frames[i].position - planned.frames[i - 1].position) / dt } else { Vec3::ZERO };
        }
        previous = Some(p);
        // The aim: toward the exact aim at the subject from here, delayed.
        let delayed = subject.state_at(planned.times_s[i] - 0.5 * operator.lag_s).center();
        let want = projection.aim(p, delayed, [0.5, 0.5]).map(|(y, q)| glam::Vec2::new(y, q)).unwrap_or(aim);
        if i == 0 {
            aim = want;
        } else if operator.aim_omega > 0.0 {
            for _ in 0..substeps {
                let mut d = want - aim;
                d.x = (d.x + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
                let a = operator.aim_omega * operator.aim_omega * d - 2.0 * operator.aim_zeta * operator.aim_omega * aim_v;
                aim_v += a * h;
                aim += aim_v * h;
            }
        } else {
            aim = want;
        }
        let wr = operator.wobble_rad;
        out.push(Pose5::new(p, aim.x + wr * operator.wobble(t, 3), aim.y + wr * operator.wobble(t, 4)));
    }
    out
}
