//! What a product photographer asks of an object scene (docs/architecture.md § Planners,
//! objects): the preset shots (hero, front, side, top) and the two classic moves, an orbit
//! and a turntable. All live on the scene's orbit shell ([`crate::domain::OrbitShell`]):
//! a preset fixes the heading and the elevation and lets the judge pick the distance; a
//! move is a fixed action sequence rolled out in the environment, so its keyframes carry
//! the same scores and rewards as any tour.
//!
//! Headings follow the conventions of glTF and of USD assets turned +Y up: an object's
//! front faces +Z, so the front camera stands on +Z looking along −Z (yaw 0), the side
//! camera on +X (yaw +90°), the hero camera between them (yaw +45°).

use std::sync::Arc;

use crate::camera::NormalizedPose;
use crate::domain::{CameraDomain, OrbitShell};
use crate::env::{EnvConfig, EnvScene};
use crate::plan::shots::Shot;
use crate::plan::tour::{scripted_tour, Tour, TourRequest, TourSource};
use crate::plan::PlanError;

/// A preset shot of an object.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShotPreset {
    /// Three-quarter front, from [`HERO_ELEVATION_DEG`] above: the catalogue shot.
    Hero,
    /// Straight at the front, from just above ([`LOW_ELEVATION_DEG`]).
    Front,
    /// Straight at the side (+X), from just above.
    Side,
    /// From nearly straight above (the shell's highest elevation).
    Top,
}

impl ShotPreset {
    /// Every preset, in the order of the docs.
    pub const ALL: [ShotPreset; 4] = [ShotPreset::Hero, ShotPreset::Front, ShotPreset::Side, ShotPreset::Top];

    /// The lowercase name used in flags and JSON.
    pub fn name(self) -> &'static str {
        match self {
            ShotPreset::Hero => "hero",
            ShotPreset::Front => "front",
            ShotPreset::Side => "side",
            ShotPreset::Top => "top",
        }
    }

    /// The preset named `name` (case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name().eq_ignore_ascii_case(name.trim()))
    }

    /// Heading (yaw / π) and elevation (radians) on `shell`.
    fn heading_and_elevation(self, shell: &OrbitShell) -> (f32, f32) {
        match self {
            ShotPreset::Hero => (0.25, HERO_ELEVATION_DEG.to_radians()),
            ShotPreset::Front => (0.0, LOW_ELEVATION_DEG.to_radians()),
            ShotPreset::Side => (0.5, LOW_ELEVATION_DEG.to_radians()),
            ShotPreset::Top => (0.25, shell.elevation[1]),
        }
    }
}

/// A camera move around an object.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectMove {
    /// Half a turn around the object from the hero heading, rising from
    /// [`LOW_ELEVATION_DEG`] to [`ORBIT_TOP_ELEVATION_DEG`] (a crane orbit).
    Orbit,
    /// A full turn at [`TURNTABLE_ELEVATION_DEG`] and constant speed, ending where it
    /// began (it loops), as if the object turned on a turntable before a still camera.
    Turntable,
}

impl ObjectMove {
    /// The lowercase name used in flags and JSON.
    pub fn name(self) -> &'static str {
        match self {
            ObjectMove::Orbit => "orbit",
            ObjectMove::Turntable => "turntable",
        }
    }

    /// The move named `name` (case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        [ObjectMove::Orbit, ObjectMove::Turntable].into_iter().find(|m| m.name().eq_ignore_ascii_case(name.trim()))
    }
}

/// Elevation of the hero shot, degrees.
pub const HERO_ELEVATION_DEG: f32 = 20.0;
/// Elevation of the front and side shots and of the orbit's start, degrees.
pub const LOW_ELEVATION_DEG: f32 = 8.0;
/// Elevation the orbit rises to, degrees.
pub const ORBIT_TOP_ELEVATION_DEG: f32 = 40.0;
/// Elevation of the turntable, degrees.
pub const TURNTABLE_ELEVATION_DEG: f32 = 15.0;
/// Distances a preset tries (normalized, from the shell's nearest to its farthest).
pub const PRESET_DISTANCES: usize = 9;

fn shell_of(scene: &EnvScene) -> Result<OrbitShell, PlanError> {
    match scene.domain() {
        CameraDomain::Orbit(shell) => Ok(shell),
        CameraDomain::Box(_) => Err(PlanError::BadOption { name: "preset", reason: "presets and object moves need an object scene (scene kind `object`: the camera on a shell around it); this scene's camera domain is a box".into() }),
    }
}

/// Over [`PRESET_DISTANCES`] distances, the one whose worst score over `headings`
/// (yaw / π) at `elevation` is highest, as the pose at the first heading; `None` when no
/// distance is valid at every heading. One heading is a preset; a move's headings make
/// its distance frame the object all the way round.
fn best_distance(scene: &EnvScene, shell: &OrbitShell, headings: &[f32], elevation: f32, size: u32) -> Result<Option<Shot>, PlanError> {
    let e = shell.normalized_elevation(elevation);
    let valid = |n: &NormalizedPose| scene.collision().check_point(shell.pose(*n).position).is_ok();
    let distances: Vec<f32> = (0..PRESET_DISTANCES).map(|i| -1.0 + 2.0 * i as f32 / (PRESET_DISTANCES - 1) as f32).filter(|&d| headings.iter().all(|&h| valid(&[0.0, e, d, h, 0.0]))).collect();
    if distances.is_empty() {
        return Ok(None);
    }
    let poses: Vec<_> = distances.iter().flat_map(|&d| headings.iter().map(move |&h| shell.pose([0.0, e, d, h, 0.0]))).collect();
    let scores = scene.score_poses(&poses, size)?;
    let worst: Vec<f32> = scores.chunks(headings.len()).map(|c| c.iter().copied().fold(f32::INFINITY, f32::min)).collect();
    // Ties go to the nearer distance (the first).
    let best = (0..worst.len()).fold(0, |b, i| if worst[i] > worst[b] { i } else { b });
    let n = [0.0, e, distances[best], headings[0], 0.0];
    Ok(Some(Shot { pose: shell.pose(n), normalized: n, score: scores[best * headings.len()] }))
}

/// The preset shots of an object scene, in the order asked, each at the distance the
/// judge scores best at `size` pixels. Errors: the scene's domain is not an orbit shell,
/// or no distance of a preset is a valid camera position.
pub fn preset_shots(scene: &EnvScene, presets: &[ShotPreset], size: u32) -> Result<Vec<(ShotPreset, Shot)>, PlanError> {
    let shell = shell_of(scene)?;
    presets
        .iter()
        .map(|&p| {
            let (heading, elevation) = p.heading_and_elevation(&shell);
            best_distance(scene, &shell, &[heading], elevation, size)?.map(|s| (p, s)).ok_or_else(|| PlanError::NoFreeSpace(format!("every distance of the {} shot is inside or too close to geometry", p.name())))
        })
        .collect()
}

/// The tour of `movement` around an object scene: T = `config.steps` steps from the
/// hero heading, at the distance whose worst view along the move the judge scores best
/// (`request.start`, if given, replaces that start), each keyframe scored by the
/// environment.
pub fn object_move_tour(scene: &Arc<EnvScene>, config: &EnvConfig, request: &TourRequest, movement: ObjectMove) -> Result<Tour, PlanError> {
    let shell = shell_of(scene)?;
    let steps = config.steps.max(1);
    let (turn, e0, e1) = match movement {
        ObjectMove::Orbit => (1.0, LOW_ELEVATION_DEG, ORBIT_TOP_ELEVATION_DEG),
        ObjectMove::Turntable => (2.0, TURNTABLE_ELEVATION_DEG, TURNTABLE_ELEVATION_DEG),
    };
    // The distance is judged at the start and at three more headings along the move.
    let headings: Vec<f32> = (0..4).map(|i| crate::reward::wrap_unit(0.25 + turn * i as f32 / 4.0)).collect();
    let start = match request.start {
        Some(p) => p,
        None => best_distance(scene, &shell, &headings, e0.to_radians(), config.aesthetic_size)?.ok_or_else(|| PlanError::NoFreeSpace(format!("every distance of the {} move's start is inside or too close to geometry", movement.name())))?.pose,
    };
    // Per step: the heading by turn / steps (normalized yaw), the elevation by its share.
    let de = (shell.normalized_elevation(e1.to_radians()) - shell.normalized_elevation(e0.to_radians())) / steps as f32;
    let scale = config.action_scale;
    let action = [0.0, de / scale[1], 0.0, turn / steps as f32 / scale[3], 0.0];
    if action.iter().any(|a| a.abs() > 1.0) {
        return Err(PlanError::BadOption { name: "steps", reason: format!("the {} move needs a step larger than one action ({action:?}); use more steps", movement.name()) });
    }
    scripted_tour(scene, config, &TourRequest { start: Some(start), ..request.clone() }, &vec![action; steps], TourSource::ObjectMove)
}
