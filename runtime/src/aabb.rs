//! Axis-aligned boxes: scene bounds, camera domains, culling. Its own module so the scene
//! model, the camera and the collision world all use it without importing each other.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Axis-aligned box in world space, meters. An empty box has `min > max`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (extending it by a point gives that point).
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    /// A box from two corners (any order).
    pub fn from_corners(a: Vec3, b: Vec3) -> Self {
        Self { min: a.min(b), max: a.max(b) }
    }

    /// The box around `points` (empty when there are none).
    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Self {
        points.into_iter().fold(Self::EMPTY, |b, p| b.including(p))
    }

    /// True when no point is inside.
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// This box grown to contain `p`.
    pub fn including(self, p: Vec3) -> Self {
        Self { min: self.min.min(p), max: self.max.max(p) }
    }

    /// The smallest box containing both.
    pub fn union(self, o: Aabb) -> Self {
        Self { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    /// Center point.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Edge lengths in meters.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// Length of the diagonal in meters (0 for an empty box).
    pub fn diagonal(&self) -> f32 {
        if self.is_empty() { 0.0 } else { self.size().length() }
    }

    /// True when `p` is inside or on the boundary.
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The box shrunk by `margin` meters on every side; an axis narrower than twice the
    /// margin collapses to its center rather than inverting.
    pub fn shrunk(&self, margin: f32) -> Self {
        let c = self.center();
        let half = (self.size() * 0.5 - Vec3::splat(margin)).max(Vec3::ZERO);
        Self { min: c - half, max: c + half }
    }
}
