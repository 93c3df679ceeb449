//! A moving-subject shot request as hosts give it ([`FollowSpec`]) and its planning on a
//! [`HostScene`] (docs/architecture.md § Moving subjects).

use serde::{Deserialize, Serialize};

use gait_runtime::aesthetics::framing::FramingAnchor;
use gait_runtime::plan::{plan_follow, FollowRequest, FollowShot, ShotMode, ShotSide};
use gait_runtime::Subject;

use crate::{HostError, HostScene};

/// A moving-subject shot. `None` fields take the mode's defaults
/// ([`FollowRequest::new`]); the front ends translate their arguments into this.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FollowSpec {
    /// The subject's name; `None` takes the scene's only subject.
    #[serde(default)]
    pub subject: Option<String>,
    /// The mode. Default follow.
    #[serde(default = "default_mode")]
    pub mode: ShotMode,
    /// Camera distance from the subject, meters.
    #[serde(default)]
    pub distance_m: Option<f32>,
    /// Camera height above the subject's floor, meters.
    #[serde(default)]
    pub height_m: Option<f32>,
    /// Side. Default left.
    #[serde(default)]
    pub side: ShotSide,
    /// Subject clock time of the first frame, seconds. Default 0.
    #[serde(default)]
    pub start_s: f32,
    /// Length, seconds. Default: the subject's motion, 2 to 10 s.
    #[serde(default)]
    pub duration_s: Option<f32>,
    /// Frames per second. Default 24.
    #[serde(default)]
    pub fps: Option<f32>,
    /// Vertical field of view, radians. Default 60°.
    #[serde(default)]
    pub vertical_fov: Option<f32>,
    /// Width / height of the frame. Default 16 / 9.
    #[serde(default)]
    pub aspect: Option<f32>,
    /// Where the subject sits. Default center (with lead room).
    #[serde(default)]
    pub anchor: FramingAnchor,
    /// Orbit speed, radians per second. Default 25°/s.
    #[serde(default)]
    pub orbit_rate: Option<f32>,
}

/// A moving-subject shot's length when the host gives none (follow and imitate shots):
/// the subject's remaining motion from `start_s`, 2 to 10 s.
pub(crate) fn default_shot_duration(subject: &Subject, start_s: f32) -> f32 {
    (subject.duration_s() - start_s).clamp(2.0, 10.0)
}

fn default_mode() -> ShotMode {
    ShotMode::Follow
}

impl Default for FollowSpec {
    fn default() -> Self {
        Self { subject: None, mode: ShotMode::Follow, distance_m: None, height_m: None, side: ShotSide::Left, start_s: 0.0, duration_s: None, fps: None, vertical_fov: None, aspect: None, anchor: FramingAnchor::Center, orbit_rate: None }
    }
}

impl FollowSpec {
    /// The runtime request for `subject`, checked.
    pub fn to_request(&self, subject: &Subject) -> Result<FollowRequest, HostError> {
        let mut r = FollowRequest::new(self.mode, subject);
        r.distance_m = self.distance_m.unwrap_or(r.distance_m);
        r.height_m = self.height_m.unwrap_or(r.height_m);
        r.side = self.side;
        r.start_s = self.start_s;
        r.duration_s = self.duration_s.unwrap_or_else(|| default_shot_duration(subject, self.start_s));
        r.fps = self.fps.unwrap_or(r.fps);
        r.vertical_fov = self.vertical_fov.unwrap_or(r.vertical_fov);
        r.aspect = self.aspect.unwrap_or(r.aspect);
        r.orbit_rate = self.orbit_rate.unwrap_or(r.orbit_rate);
        r.framing.anchor = self.anchor;
        r.validate().map_err(|e| match e {
            gait_runtime::plan::FollowError::BadRequest { field, reason } => HostError::argument(field, reason),
            other => HostError::argument("follow", other.to_string()),
        })?;
        Ok(r)
    }
}

impl HostScene {
    /// The subject `name`, or the only one when `None`.
    pub fn subject(&self, name: Option<&str>) -> Result<&Subject, HostError> {
        let subjects = &self.scene().subjects;
        let names = || subjects.iter().map(|s| format!("{:?}", s.name)).collect::<Vec<_>>().join(", ");
        match name {
            Some(n) => subjects.iter().find(|s| s.name == n).ok_or_else(|| {
                HostError::argument("subject", if subjects.is_empty() { format!("{n:?}: the scene has no moving subjects (add the built-in figure, or give a path)") } else { format!("{n:?} is not a subject of the scene (subjects: {})", names()) })
            }),
            None => match subjects.len() {
                1 => Ok(&subjects[0]),
                0 => Err(HostError::argument("subject", "the scene has no moving subjects: add the built-in figure (--figure walk), give a path (--subject-path), or load a file with an animated node")),
                _ => Err(HostError::argument("subject", format!("the scene has several subjects; name one ({})", names()))),
            },
        }
    }

    /// Plans the moving-subject shot `spec`.
    pub fn follow(&self, spec: &FollowSpec) -> Result<FollowShot, HostError> {
        let subject = self.subject(spec.subject.as_deref())?;
        let request = spec.to_request(subject)?;
        plan_follow(self.stage().collision(), subject, &request).map_err(|source| HostError::Follow { scene: self.source().to_string(), source })
    }
}
