//! The dense path of a rig-constrained tour (docs/architecture.md § Rigs): the keyframes'
//! joint values interpolated in joint space, timed so that no joint exceeds its velocity
//! limit, and checked frame by frame against the scene.
//!
//! Each keyframe segment follows a natural cubic spline through the keyframes' joints
//! ([`Interpolation::Smooth`]) or the straight joint move ([`Interpolation::Linear`]); a
//! spline segment on which the camera or a link would leave free space falls back to the
//! straight move, which the environment checked when it took the step. The camera poses
//! are the rig's forward kinematics at each frame, so the exported camera is the camera
//! the rig carries.
//!
//! Timing: keyframes stay equally spaced. When the planned duration would drive a joint
//! faster than its limit, the whole tour is slowed uniformly (its duration grows by the
//! factor the fastest joint needs) and more frames are put between keyframes so the
//! frame rate stays as asked; [`RigTrack::retimed`] reports it.

use std::sync::Arc;

use crate::camera::Pose5;
use crate::collide::CollisionWorld;
use crate::plan::interp::{natural_spline, Interpolation, SegmentRepair};
use crate::rig::{JointKind, Rig, RigConstraint};

/// Samples per keyframe segment when a spline segment is checked and its speed measured.
const SEGMENT_SAMPLES: usize = 64;

/// Headroom on the velocity limits when a tour is slowed down, so that the sampled
/// speed estimate does not land a hair above a limit.
const RETIME_MARGIN: f32 = 1.02;

/// A rig's joint values along a tour's dense path, one row per frame.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RigTrack {
    /// The rig's name.
    pub rig: String,
    /// The rig itself, as it stood (its links, for drawing and checking the frames).
    #[serde(skip)]
    pub model: Arc<Rig>,
    /// Where its root link stands: position in meters (+Y up) and yaw in radians.
    pub base: [f32; 4],
    /// The joints the rows hold, root first ([`crate::rig::Rig::dofs`]).
    pub joints: Vec<String>,
    /// Per joint: `"rad"` or `"m"`.
    pub units: Vec<&'static str>,
    /// Per joint: the velocity limit (rad/s or m/s; infinite when the rig gives none).
    pub velocity_limits: Vec<f32>,
    /// Per frame of the tour: the joint values.
    pub frames: Vec<Vec<f32>>,
    /// Per joint: the largest speed between consecutive frames at the final timing.
    pub peak_velocity: Vec<f32>,
    /// The duration the tour was asked for, seconds.
    pub requested_duration_s: f32,
    /// The duration the rig needs, seconds (≥ the requested one).
    pub duration_s: f32,
    /// The joint that set the duration when the tour was slowed down.
    pub limiting_joint: Option<String>,
    /// Keyframe segments whose spline was replaced by the straight joint move.
    pub straight_segments: Vec<usize>,
    /// Frames where the camera or a link is not in free space (empty when the path is
    /// clear; kept rather than hidden, so a host can see it).
    pub blocked_frames: Vec<usize>,
    /// Largest roll of the camera over the frames, radians (the keyframes are level; a
    /// joint-space in-between may roll a little).
    pub max_roll_rad: f32,
}

impl RigTrack {
    /// True when the tour was slowed down to respect the velocity limits.
    pub fn retimed(&self) -> bool {
        self.duration_s > self.requested_duration_s
    }

    /// The track as CSV: a header `frame,time_s,JOINT…` then one row per frame (joint
    /// values in the units of [`RigTrack::units`]), at `fps` frames per second.
    pub fn to_csv(&self, fps: f32) -> String {
        let mut out = String::from("frame,time_s");
        for j in &self.joints {
            out.push(',');
            out.push_str(j);
        }
        out.push('\n');
        for (f, q) in self.frames.iter().enumerate() {
            let t = if fps > 0.0 { f as f32 / fps } else { 0.0 };
            out.push_str(&format!("{f},{t:.6}"));
            for v in q {
                out.push_str(&format!(",{v:.6}"));
            }
            out.push('\n');
        }
        out
    }
}

/// What [`follow`] made.
pub struct RigPath {
    /// The camera pose of every frame (the rig's forward kinematics).
    pub poses: Vec<Pose5>,
    /// The joints of every frame and the timing report.
    pub track: RigTrack,
    /// Per keyframe segment: `Straight` where the spline was replaced.
    pub repairs: Vec<SegmentRepair>,
    /// Frames between keyframes at the final timing.
    pub frames_between: usize,
}

/// The joint-space curve through the keyframes' joints.
struct JointCurve<'a> {
    keys: &'a [Vec<f32>],
    /// Per keyframe and joint, the spline's second derivative.
    second: Vec<Vec<f32>>,
    /// Per segment: follow the spline (else the straight move).
    smooth: Vec<bool>,
}

impl JointCurve<'_> {
    /// The joints at `u` (keyframe units).
    fn at(&self, u: f32) -> Vec<f32> {
        let n = self.keys.len();
        let i = (u.floor().max(0.0) as usize).min(n - 1);
        let s = u - i as f32;
        if i + 1 >= n || s <= 0.0 {
            return self.keys[i].clone();
        }
        let (a, b) = (&self.keys[i], &self.keys[i + 1]);
        if !self.smooth[i] {
            return a.iter().zip(b).map(|(x, y)| x + (y - x) * s).collect();
        }
        let t = 1.0 - s;
        let (ma, mb) = (&self.second[i], &self.second[i + 1]);
        (0..a.len()).map(|j| t * a[j] + s * b[j] + ((t * t * t - t) * ma[j] + (s * s * s - s) * mb[j]) / 6.0).collect()
    }
}

/// Whether the poses of segment `k` sampled `samples` times are all valid.
fn segment_clear(rig: &RigConstraint, world: &CollisionWorld, curve: &JointCurve, k: usize, samples: usize) -> bool {
    let mut previous = rig.rig().camera_pose(&curve.keys[k]).0.position;
    (1..=samples).all(|i| match rig.check_joints(world, &curve.at(k as f32 + i as f32 / samples as f32)) {
        Ok(p) => {
            let crosses = world.segment_hits(previous, p.position);
            previous = p.position;
            !crosses
        }
        Err(_) => false,
    })
}

/// The rig's path through `keys` (one joint vector per keyframe, the environment's
/// solutions): the frames' camera poses, the track, and the frames between keyframes at
/// the final timing. `frames_between` and `duration_s` are the tour's request.
pub fn follow(rig: &RigConstraint, world: &CollisionWorld, keys: &[Vec<f32>], interpolation: Interpolation, frames_between: usize, duration_s: f32) -> RigPath {
    let dofs = rig.rig().dofs();
    let n = dofs.len();
    let segments = keys.len().saturating_sub(1);
    let mut track = RigTrack {
        rig: rig.rig().name.clone(),
        model: Arc::new(rig.rig().clone()),
        base: { let b = rig.rig().base; [b.position.x, b.position.y, b.position.z, b.yaw] },
        joints: dofs.iter().map(|j| j.name.clone()).collect(),
        units: dofs.iter().map(|j| if j.kind == JointKind::Prismatic { "m" } else { "rad" }).collect(),
        velocity_limits: dofs.iter().map(|j| j.velocity).collect(),
        frames: Vec::new(),
        peak_velocity: vec![0.0; n],
        requested_duration_s: duration_s,
        duration_s,
        limiting_joint: None,
        straight_segments: Vec::new(),
        blocked_frames: Vec::new(),
        max_roll_rad: 0.0,
    };
    if keys.is_empty() || keys.iter().any(|k| k.len() != n) {
        return RigPath { poses: Vec::new(), track, repairs: Vec::new(), frames_between };
    }
    let second = if interpolation == Interpolation::Smooth && keys.len() >= 3 {
        let per_joint: Vec<Vec<f32>> = (0..n).map(|j| natural_spline(&keys.iter().map(|k| k[j]).collect::<Vec<_>>())).collect();
        (0..keys.len()).map(|i| per_joint.iter().map(|m| m[i]).collect()).collect()
    } else {
        vec![vec![0.0; n]; keys.len()]
    };
    let mut curve = JointCurve { keys, second, smooth: vec![interpolation == Interpolation::Smooth; segments] };
    let samples = SEGMENT_SAMPLES.max(frames_between + 1);
    for k in 0..segments {
        if curve.smooth[k] && !segment_clear(rig, world, &curve, k, samples) {
            curve.smooth[k] = false;
            track.straight_segments.push(k);
        }
    }
    // Peak joint speed in keyframe units, sampled (exact for straight moves).
    let mut peak_u = vec![0.0f32; n];
    for k in 0..segments {
        let mut previous = curve.at(k as f32);
        for i in 1..=samples {
            let q = curve.at(k as f32 + i as f32 / samples as f32);
            for j in 0..n {
                peak_u[j] = peak_u[j].max((q[j] - previous[j]).abs() * samples as f32);
            }
            previous = q;
        }
    }
    let segment_s = if segments > 0 { duration_s / segments as f32 } else { duration_s };
    let (mut scale, mut limiting) = (1.0f32, None);
    for j in 0..n {
        let need = peak_u[j] / (dofs[j].velocity * segment_s);
        if need.is_finite() && need > scale {
            (scale, limiting) = (need, Some(j));
        }
    }
    let mut frames_between = frames_between;
    if let Some(j) = limiting {
        scale *= RETIME_MARGIN;
        track.duration_s = duration_s * scale;
        track.limiting_joint = Some(dofs[j].name.clone());
        frames_between = (((frames_between + 1) as f32 * scale).round() as usize).max(1) - 1;
    }
    let div = (frames_between + 1) as f32;
    let count = segments * (frames_between + 1) + 1;
    let frame_s = if count > 1 { track.duration_s / (count - 1) as f32 } else { 0.0 };
    let mut poses = Vec::with_capacity(count);
    for f in 0..count {
        let q = curve.at(f as f32 / div);
        let (pose, roll) = rig.rig().camera_pose(&q);
        track.max_roll_rad = track.max_roll_rad.max(roll.abs());
        let valid = rig.check_joints(world, &q).is_ok() && poses.last().is_none_or(|p: &Pose5| !world.segment_hits(p.position, pose.position));
        if !valid {
            track.blocked_frames.push(f);
        }
        if let Some(prev) = track.frames.last() {
            for j in 0..n {
                track.peak_velocity[j] = track.peak_velocity[j].max((q[j] - prev[j]).abs() / frame_s.max(f32::MIN_POSITIVE));
            }
        }
        poses.push(pose);
        track.frames.push(q);
    }
    let repairs = (0..segments).map(|k| if track.straight_segments.contains(&k) { SegmentRepair::Straight } else { SegmentRepair::None }).collect();
    RigPath { poses, track, repairs, frames_between }
}
