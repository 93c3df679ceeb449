//! Moving subjects: a character, a product or a car that the camera films while it moves
//! (docs/architecture.md § Moving subjects).
//!
//! A [`Subject`] is a set of rigid parts (meshes in part-local coordinates, meters) and a
//! [`SubjectMotion`] that places every part at any time `t` in seconds on the subject's
//! clock. Two motions exist:
//!
//! - [`SubjectMotion::Rigid`]: every part moves with one [`RigidTrack`] (a glTF node's
//!   animation, USD time samples, or a path the host gives);
//! - [`SubjectMotion::Figure`]: the built-in articulated figure ([`figure`]), 13
//!   keypoints, walking, jogging, turning on the spot or stretching along a floor path.
//!
//! [`Subject::state_at`] gives what planners and the judge read: each part's transform,
//! the keypoints (the figure's 13 joints, or the 8 corners of a rigid subject's box), their
//! box, and the facing direction. Subjects are drawn by the renderer at the time of each
//! view ([`crate::Renderer::render_at`]); they are not part of the collision world, which
//! holds the static scene only.

pub mod figure;
pub mod walk;

use glam::{Affine3A, Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::aabb::Aabb;
use crate::scene::Mesh;
pub use figure::{FigureMotion, Gait};

/// The figure's keypoints, in the order of [`SubjectState::keypoints`] (the 13 joints of
/// "Learning to Film from Professional Human Motion Videos").
pub const KEYPOINT_NAMES: [&str; 13] = [
    "head",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
];

/// Most samples in one [`RigidTrack`] (an hour at 240 Hz): bounds what a file can make us
/// allocate and evaluate.
pub const MAX_TRACK_SAMPLES: usize = 864_000;

/// Why a subject or its motion was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SubjectError {
    /// A track with no samples, or arrays of different lengths.
    #[error("subject {subject:?}: {reason}")]
    BadTrack {
        /// The subject's name.
        subject: String,
        /// What is wrong.
        reason: String,
    },
    /// A path with fewer than the points its motion needs, or a non-finite point.
    #[error("subject {subject:?}: bad path: {reason}")]
    BadPath {
        /// The subject's name.
        subject: String,
        /// What is wrong.
        reason: String,
    },
    /// No walkable floor was found for a seeded walking path.
    #[error("no walking path: {0}")]
    NoWalkPath(String),
}

/// A rigid motion sampled in time: translation linear and rotation slerped between
/// samples, held before the first and after the last.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigidTrack {
    /// Sample times in seconds, strictly increasing.
    pub times_s: Vec<f32>,
    /// World translation of the subject's frame at each time, meters.
    pub translations: Vec<Vec3>,
    /// World rotation of the subject's frame at each time (unit quaternions).
    pub rotations: Vec<Quat>,
}

impl RigidTrack {
    /// A track from samples; refuses empty or unequal arrays, non-finite values and times
    /// that do not increase. Rotations are normalized.
    pub fn new(subject: &str, times_s: Vec<f32>, translations: Vec<Vec3>, rotations: Vec<Quat>) -> Result<Self, SubjectError> {
        let bad = |reason: String| SubjectError::BadTrack { subject: subject.to_string(), reason };
        if times_s.is_empty() {
            return Err(bad("the track has no samples".into()));
        }
        if times_s.len() > MAX_TRACK_SAMPLES {
            return Err(bad(format!("the track has {} samples, more than the limit of {MAX_TRACK_SAMPLES}", times_s.len())));
        }
        if translations.len() != times_s.len() || rotations.len() != times_s.len() {
            return Err(bad(format!("{} times, {} translations and {} rotations: each sample needs all three", times_s.len(), translations.len(), rotations.len())));
        }
        if let Some(i) = times_s.windows(2).position(|w| !(w[1] > w[0])) {
            return Err(bad(format!("sample times must increase: {} then {}", times_s[i], times_s[i + 1])));
        }
        if !times_s.iter().all(|t| t.is_finite()) || !translations.iter().all(|p| p.is_finite()) || !rotations.iter().all(|q| q.is_finite() && q.length() > 1e-6) {
            return Err(bad("a sample is not finite (or a rotation is zero)".into()));
        }
        let rotations = rotations.into_iter().map(Quat::normalize).collect();
        Ok(Self { times_s, translations, rotations })
    }

    /// A track moving through `points` (meters) at `speed_mps`, turned about +Y to face
    /// the direction of travel (the subject's −Z forward, as a glTF node's).
    pub fn along_path(subject: &str, points: &[Vec3], speed_mps: f32) -> Result<Self, SubjectError> {
        let bad = |reason: &str| SubjectError::BadPath { subject: subject.to_string(), reason: reason.to_string() };
        if points.len() < 2 {
            return Err(bad("a path needs at least 2 points"));
        }
        if !(speed_mps.is_finite() && speed_mps > 0.0) {
            return Err(bad("the speed must be a positive number of m/s"));
        }
        let mut t = 0.0;
        let mut timed = vec![(0.0, points[0])];
        for w in points.windows(2) {
            let d = w[0].distance(w[1]);
            if d > 1e-6 {
                t += d / speed_mps;
                timed.push((t, w[1]));
            }
        }
        Self::from_timed_points(subject, &timed)
    }

    /// A track through timed points `(t seconds, position meters)`, facing its direction
    /// of travel on the floor plane (yaw only).
    pub fn from_timed_points(subject: &str, points: &[(f32, Vec3)]) -> Result<Self, SubjectError> {
        if points.len() < 2 {
            return Err(SubjectError::BadPath { subject: subject.to_string(), reason: "a path needs at least 2 points".into() });
        }
        let mut rotations = Vec::with_capacity(points.len());
        let mut last = Quat::IDENTITY;
        for i in 0..points.len() {
            let (a, b) = (points[i.saturating_sub(1)].1, points[(i + 1).min(points.len() - 1)].1);
            let d = Vec3::new(b.x - a.x, 0.0, b.z - a.z);
            if d.length() > 1e-6 {
                last = Quat::from_rotation_y((-d.x).atan2(-d.z));
            }
            rotations.push(last);
        }
        Self::new(subject, points.iter().map(|p| p.0).collect(), points.iter().map(|p| p.1).collect(), rotations)
    }

    /// Seconds from the first sample to the last.
    pub fn duration_s(&self) -> f32 {
        self.times_s.last().copied().unwrap_or(0.0) - self.times_s.first().copied().unwrap_or(0.0)
    }

    /// The subject frame's transform at `t` seconds (clamped to the samples).
    pub fn sample(&self, t: f32) -> Affine3A {
        let n = self.times_s.len();
        let i = self.times_s.partition_point(|&s| s <= t);
        let (p, q) = if i == 0 {
            (self.translations[0], self.rotations[0])
        } else if i >= n {
            (self.translations[n - 1], self.rotations[n - 1])
        } else {
            let (t0, t1) = (self.times_s[i - 1], self.times_s[i]);
            let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
            (self.translations[i - 1].lerp(self.translations[i], s), self.rotations[i - 1].slerp(self.rotations[i], s))
        };
        Affine3A::from_rotation_translation(q, p)
    }
}

/// How a subject moves.
#[derive(Clone, Debug, PartialEq)]
pub enum SubjectMotion {
    /// Every part moves with one track; parts are in the track frame's coordinates.
    Rigid(RigidTrack),
    /// The built-in figure; part `i` is bone `i` of [`figure::PART_NAMES`].
    Figure(FigureMotion),
}

/// A moving subject: rigid parts and their motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Subject {
    /// Name, as a host or a file calls it (`--subject NAME`).
    pub name: String,
    /// Instance id of every part in the renderer's id buffer (unique in the scene).
    pub instance_id: u32,
    /// The parts, each a mesh in its own local coordinates (meters).
    pub parts: Vec<Mesh>,
    /// Their motion.
    pub motion: SubjectMotion,
}

/// Where a subject is at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct SubjectState {
    /// Seconds on the subject's clock.
    pub time_s: f32,
    /// Local-to-world transform of every part.
    pub parts: Vec<Affine3A>,
    /// World keypoints (meters): the figure's 13 ([`KEYPOINT_NAMES`]), or the 8 corners of
    /// a rigid subject's local box.
    pub keypoints: Vec<Vec3>,
    /// Box of the keypoints.
    pub bounds: Aabb,
    /// Unit horizontal direction the subject faces (the figure's chest; a rigid subject's
    /// direction of travel, or its frame's −Z when still).
    pub heading: Vec3,
}

impl SubjectState {
    /// Center of the keypoints' box: the point framing aims at.
    pub fn center(&self) -> Vec3 {
        self.bounds.center()
    }
}

impl Subject {
    /// The built-in figure named `name` with `motion`, drawn with instance id `instance_id`.
    pub fn figure(name: &str, instance_id: u32, motion: FigureMotion) -> Self {
        Self { name: name.to_string(), instance_id, parts: figure::part_meshes(motion.height_m, instance_id), motion: SubjectMotion::Figure(motion) }
    }

    /// Seconds of authored motion: a track's span, a walk's length over its speed, one
    /// turn or stretch cycle. States after it hold (tracks, walks) or repeat (turns).
    pub fn duration_s(&self) -> f32 {
        match &self.motion {
            SubjectMotion::Rigid(track) => track.duration_s(),
            SubjectMotion::Figure(m) => m.duration_s(),
        }
    }

    /// Box of every part in local coordinates.
    pub fn local_bounds(&self) -> Aabb {
        self.parts.iter().fold(Aabb::EMPTY, |b, m| b.union(m.bounds()))
    }

    /// The state at `t` seconds.
    pub fn state_at(&self, t: f32) -> SubjectState {
        match &self.motion {
            SubjectMotion::Figure(m) => {
                let pose = m.pose_at(t);
                let bounds = Aabb::from_points(pose.keypoints.iter().copied());
                SubjectState { time_s: t, parts: pose.parts.to_vec(), keypoints: pose.keypoints.to_vec(), bounds, heading: pose.heading }
            }
            SubjectMotion::Rigid(track) => {
                let xf = track.sample(t);
                let b = self.local_bounds();
                let keypoints: Vec<Vec3> = if b.is_empty() {
                    vec![xf.translation.into()]
                } else {
                    (0..8).map(|i| Vec3::new(if i & 1 == 0 { b.min.x } else { b.max.x }, if i & 2 == 0 { b.min.y } else { b.max.y }, if i & 4 == 0 { b.min.z } else { b.max.z })).map(|p| xf.transform_point3(p)).collect()
                };
                let dt = 0.1;
                let ahead = track.sample(t + dt).translation - track.sample(t - dt).translation;
                let travel = Vec3::new(ahead.x, 0.0, ahead.z);
                let facing = xf.transform_vector3(Vec3::NEG_Z);
                let heading = if travel.length() > 0.01 { travel.normalize() } else { Vec3::new(facing.x, 0.0, facing.z).try_normalize().unwrap_or(Vec3::NEG_Z) };
                SubjectState { time_s: t, parts: vec![xf; self.parts.len()], bounds: Aabb::from_points(keypoints.iter().copied()), keypoints, heading }
            }
        }
    }

    /// Names of the keypoints of [`SubjectState::keypoints`].
    pub fn keypoint_names(&self) -> Vec<String> {
        match &self.motion {
            SubjectMotion::Figure(_) => KEYPOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            SubjectMotion::Rigid(_) => (0..8).map(|i| format!("corner_{i}")).collect(),
        }
    }

    /// The parts posed at `t`, as world-space meshes (for exports and tests).
    pub fn posed_meshes(&self, t: f32) -> Vec<Mesh> {
        let state = self.state_at(t);
        self.parts
            .iter()
            .zip(&state.parts)
            .map(|(m, xf)| {
                let mut m = m.clone();
                m.positions.iter_mut().for_each(|p| *p = xf.transform_point3(*p));
                m.normals.iter_mut().for_each(|n| *n = xf.transform_vector3(*n).normalize_or_zero());
                m
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_track_interpolates_and_holds() {
        let track = RigidTrack::along_path("car", &[Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0)], 2.0).unwrap();
        assert!((track.duration_s() - 2.0).abs() < 1e-6);
        let mid = track.sample(1.0);
        assert!((Vec3::from(mid.translation) - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-5);
        // Faces +X, its direction of travel: its −Z axis maps to +X.
        assert!((mid.transform_vector3(Vec3::NEG_Z) - Vec3::X).length() < 1e-5);
        assert_eq!(track.sample(-1.0).translation, track.sample(0.0).translation);
        assert_eq!(track.sample(9.0).translation, track.sample(2.0).translation);
    }

    #[test]
    fn bad_tracks_are_refused_by_name() {
        let e = RigidTrack::new("box", vec![0.0, 0.0], vec![Vec3::ZERO; 2], vec![Quat::IDENTITY; 2]).unwrap_err();
        assert!(e.to_string().contains("\"box\"") && e.to_string().contains("increase"), "{e}");
        assert!(RigidTrack::new("box", vec![], vec![], vec![]).is_err());
        assert!(RigidTrack::new("box", vec![0.0], vec![Vec3::NAN], vec![Quat::IDENTITY]).is_err());
        assert!(RigidTrack::new("box", vec![0.0], vec![Vec3::ZERO; 2], vec![Quat::IDENTITY]).is_err());
        assert!(RigidTrack::along_path("box", &[Vec3::ZERO], 1.0).is_err());
    }
}
