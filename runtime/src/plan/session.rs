//! Exclusion control: "remember what I have already used, so the next answer differs".
//!
//! An [`ExclusionSession`] holds up to 4 active exclusions (the observation's slots,
//! [`EXCLUSION_SLOTS`]), each a world pose with a radius in normalized pose units; the
//! diversity term D = min(1, min_j ‖p − p̄_j‖ / d_j) of every tour and the separation of
//! every shot set it plans take them into account — GAIT's diversity regularization at
//! run time.
//!
//! - [`ExclusionSession::add`] beyond 4 active exclusions is an error
//!   ([`PlanError::TooManyExclusions`]); remove or clear first.
//! - With `remember`, [`ExclusionSession::suggest_tour`] adds the tour's end pose and
//!   [`ExclusionSession::suggest_shots`] the best shots (at most 4), each with radius
//!   [`ExclusionSession::remember_radius`]. When the slots are full, a remembered result
//!   replaces the oldest *remembered* exclusion (like GAIT's training scheme, which
//!   excludes the previous 4 episodes' end poses); exclusions added by hand are never
//!   evicted, and if all 4 slots hold those, the call fails before planning.

use std::sync::Arc;

use crate::camera::{NormalizedPose, Pose5};
use crate::env::{EnvConfig, EnvScene, EXCLUSION_SLOTS};
use crate::plan::shots::{suggest_shots, Shot, ShotOptions};
use crate::plan::tour::{suggest_tour, Tour, TourRequest};
use crate::plan::{check_exclusions, Actor, PlanError};
use crate::reward::Exclusion;

/// Identifies an exclusion of a session; never reused within it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub struct ExclusionId(pub u64);

impl std::fmt::Display for ExclusionId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// One active exclusion.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ActiveExclusion {
    /// Its id.
    pub id: ExclusionId,
    /// The excluded camera pose (meters, radians).
    pub pose: Pose5,
    /// The same pose in normalized units (what the diversity term measures).
    pub normalized: NormalizedPose,
    /// Radius d_j in normalized pose units (> 0).
    pub radius: f32,
    /// True when a `remember` call added it (evictable), false when added by hand.
    pub remembered: bool,
}

impl ActiveExclusion {
    /// As the reward's [`Exclusion`].
    pub fn exclusion(&self) -> Exclusion {
        Exclusion { pose: self.normalized, radius: self.radius }
    }
}

/// Exclusions kept across successive tour and shot requests on one scene.
pub struct ExclusionSession {
    scene: Arc<EnvScene>,
    config: EnvConfig,
    active: Vec<ActiveExclusion>,
    next_id: u64,
    /// Radius (normalized units) given to remembered results. Default
    /// [`ExclusionSession::DEFAULT_REMEMBER_RADIUS`].
    pub remember_radius: f32,
}

impl ExclusionSession {
    /// The default [`ExclusionSession::remember_radius`] in normalized pose units: the
    /// mean of GAIT's training radii U[0.3, 1.3].
    pub const DEFAULT_REMEMBER_RADIUS: f32 = 0.8;

    /// A session on `scene` with the environment settings `config` and no exclusions.
    pub fn new(scene: Arc<EnvScene>, config: EnvConfig) -> Self {
        Self { scene, config, active: Vec::new(), next_id: 1, remember_radius: Self::DEFAULT_REMEMBER_RADIUS }
    }

    /// The scene.
    pub fn scene(&self) -> &Arc<EnvScene> {
        &self.scene
    }

    /// The environment settings.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    fn insert(&mut self, pose: Pose5, radius: f32, remembered: bool) -> Result<ExclusionId, PlanError> {
        if !pose.to_array().iter().all(|v| v.is_finite()) {
            return Err(PlanError::BadExclusion { index: self.active.len(), reason: format!("pose {:?} is not finite", pose.to_array()) });
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(PlanError::BadExclusion { index: self.active.len(), reason: format!("radius {radius} must be finite and > 0 (normalized units)") });
        }
        if self.active.len() >= EXCLUSION_SLOTS {
            if !remembered {
                return Err(PlanError::TooManyExclusions(self.active.len() + 1));
            }
            let oldest = self.active.iter().position(|e| e.remembered).ok_or(PlanError::TooManyExclusions(self.active.len() + 1))?;
            self.active.remove(oldest);
        }
        let id = ExclusionId(self.next_id);
        self.next_id += 1;
        self.active.push(ActiveExclusion { id, pose, normalized: self.scene.domain().normalize(pose), radius, remembered });
        Ok(id)
    }

    /// Adds an exclusion at world `pose` (meters, radians) with `radius` in normalized
    /// pose units. Errors when 4 are already active or the values are not finite/positive.
    pub fn add(&mut self, pose: Pose5, radius: f32) -> Result<ExclusionId, PlanError> {
        self.insert(pose, radius, false)
    }

    /// Adds `pose` as a remembered result (radius [`ExclusionSession::remember_radius`]),
    /// evicting the oldest remembered exclusion when the 4 slots are full; what
    /// `suggest_tour` with `remember` does after planning, for callers that plan
    /// themselves.
    pub fn remember(&mut self, pose: Pose5) -> Result<ExclusionId, PlanError> {
        self.insert(pose, self.remember_radius, true)
    }

    /// Removes exclusion `id` and returns it.
    pub fn remove(&mut self, id: ExclusionId) -> Result<ActiveExclusion, PlanError> {
        let i = self.active.iter().position(|e| e.id == id).ok_or(PlanError::UnknownExclusion(id.0))?;
        Ok(self.active.remove(i))
    }

    /// The active exclusions, oldest first.
    pub fn list(&self) -> &[ActiveExclusion] {
        &self.active
    }

    /// Removes every exclusion.
    pub fn clear(&mut self) {
        self.active.clear();
    }

    /// Number of active exclusions (0..=4).
    pub fn count(&self) -> usize {
        self.active.len()
    }

    /// The active exclusions as the reward sees them.
    pub fn exclusions(&self) -> Vec<Exclusion> {
        self.active.iter().map(ActiveExclusion::exclusion).collect()
    }

    fn combined(&self, extra: &[Exclusion]) -> Result<Vec<Exclusion>, PlanError> {
        let mut all = self.exclusions();
        all.extend_from_slice(extra);
        check_exclusions(&all)?;
        Ok(all)
    }

    /// Errors when a `remember` could not be honoured: all 4 slots hold exclusions added
    /// by hand, none of them evictable. Checked before planning, so no work is wasted.
    pub fn can_remember(&self) -> Result<(), PlanError> {
        if self.active.len() >= EXCLUSION_SLOTS && !self.active.iter().any(|e| e.remembered) {
            return Err(PlanError::TooManyExclusions(self.active.len() + 1));
        }
        Ok(())
    }

    /// The exclusions a request plans against: the session's plus `extra` (at most 4
    /// together), after checking that a `remember` could be honoured. A host that shares
    /// the session between threads takes this snapshot under its lock, plans without it,
    /// and calls [`ExclusionSession::remember`] or [`ExclusionSession::remember_shots`]
    /// afterwards.
    pub fn snapshot(&self, extra: &[Exclusion], remember: bool) -> Result<Vec<Exclusion>, PlanError> {
        if remember {
            self.can_remember()?;
        }
        self.combined(extra)
    }

    /// Remembers the best min(k, 4) of `shots` (best first), evicting older remembered
    /// exclusions; exclusions added by hand stay.
    pub fn remember_shots(&mut self, shots: &[Shot]) -> Result<(), PlanError> {
        let free_or_evictable = EXCLUSION_SLOTS - self.active.iter().filter(|e| !e.remembered).count();
        // Insert the best last so that they survive eviction.
        for s in shots.iter().take(free_or_evictable.min(EXCLUSION_SLOTS)).rev() {
            self.insert(s.pose, self.remember_radius, true)?;
        }
        Ok(())
    }

    /// [`suggest_tour`] against the session's exclusions plus the request's own (at most
    /// 4 together). With `remember`, the tour's end pose becomes an exclusion. Plans
    /// while borrowing the session; a shared host uses [`ExclusionSession::snapshot`].
    pub fn suggest_tour(&mut self, request: &TourRequest, actor: Option<&dyn Actor>, remember: bool) -> Result<Tour, PlanError> {
        let request = TourRequest { exclusions: self.snapshot(&request.exclusions, remember)?, ..request.clone() };
        let tour = suggest_tour(&self.scene, &self.config, &request, actor)?;
        if remember {
            self.remember(tour.end_pose())?;
        }
        Ok(tour)
    }

    /// [`suggest_shots`] against the session's exclusions. With `remember`, the best
    /// min(k, 4) shots become exclusions (evicting older remembered ones).
    pub fn suggest_shots(&mut self, k: usize, min_separation: f32, options: &ShotOptions, remember: bool) -> Result<Vec<Shot>, PlanError> {
        let shots = suggest_shots(&self.scene, k, &self.snapshot(&[], remember)?, min_separation, options)?;
        if remember {
            self.remember_shots(&shots)?;
        }
        Ok(shots)
    }
}
