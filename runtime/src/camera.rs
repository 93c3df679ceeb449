//! Camera poses and their conventions.

use glam::{Mat4, Vec3};

use crate::aabb::Aabb;
use serde::{Deserialize, Serialize};

/// Largest pitch magnitude a pose may have, in radians (89°).
pub const MAX_PITCH: f32 = 89.0 * std::f32::consts::PI / 180.0;

/// A camera pose without roll: position in meters (world, +Y up) plus yaw and pitch in
/// radians.
///
/// - `yaw` rotates about +Y; yaw 0 looks along −Z; positive yaw turns left
///   (counter-clockwise seen from above), so yaw +90° looks along −X.
/// - `pitch` > 0 looks up; it is clamped to ±89° by [`Pose5::new`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose5 {
    /// Camera position in meters.
    pub position: Vec3,
    /// Heading in radians about +Y.
    pub yaw: f32,
    /// Elevation in radians, positive up.
    pub pitch: f32,
}

impl Pose5 {
    /// A pose at `position` (meters) with `yaw` and `pitch` in radians; pitch is clamped to
    /// ±[`MAX_PITCH`].
    pub fn new(position: Vec3, yaw: f32, pitch: f32) -> Self {
        Self { position, yaw, pitch: pitch.clamp(-MAX_PITCH, MAX_PITCH) }
    }

    /// The pose as `[x, y, z, yaw, pitch]`.
    pub fn to_array(self) -> [f32; 5] {
        [self.position.x, self.position.y, self.position.z, self.yaw, self.pitch]
    }

    /// A pose from `[x, y, z, yaw, pitch]` (pitch clamped).
    pub fn from_array(a: [f32; 5]) -> Self {
        Self::new(Vec3::new(a[0], a[1], a[2]), a[3], a[4])
    }

    /// Unit view direction in world space.
    pub fn forward(self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(-sy * cp, sp, -cy * cp)
    }

    /// Camera-to-world transform: camera space as glTF (−Z forward, +Y up, +X right).
    pub fn camera_to_world(self) -> Mat4 {
        Mat4::from_translation(self.position)
            * Mat4::from_rotation_y(self.yaw)
            * Mat4::from_rotation_x(self.pitch)
    }

    /// World-to-camera (view) matrix.
    pub fn view_matrix(self) -> Mat4 {
        self.camera_to_world().inverse()
    }

    /// The yaw and pitch that look along `dir` from `position`; `None` for a zero `dir`.
    pub fn looking_along(position: Vec3, dir: Vec3) -> Option<Self> {
        let d = dir.try_normalize()?;
        let yaw = (-d.x).atan2(-d.z);
        let pitch = d.y.clamp(-1.0, 1.0).asin();
        Some(Self::new(position, yaw, pitch))
    }
}

/// A pose in the policy's normalized units: position mapped from the camera domain box to
/// [−1, 1]³, then yaw/π ∈ [−1, 1) and pitch/(π/2) ∈ [−89/90, 89/90]
/// (docs/architecture.md § Conventions).
pub type NormalizedPose = [f32; 5];

impl Pose5 {
    /// This pose in normalized units relative to `domain`. An axis of zero width maps to 0.
    pub fn normalized(self, domain: &Aabb) -> NormalizedPose {
        let c = domain.center();
        let half = domain.size() * 0.5;
        let n = |v: f32, c: f32, h: f32| if h > 0.0 { (v - c) / h } else { 0.0 };
        let yaw = crate::reward::wrap_unit(self.yaw / std::f32::consts::PI);
        [
            n(self.position.x, c.x, half.x),
            n(self.position.y, c.y, half.y),
            n(self.position.z, c.z, half.z),
            yaw,
            self.pitch / std::f32::consts::FRAC_PI_2,
        ]
    }

    /// The world pose of normalized `n` in `domain` (inverse of [`Pose5::normalized`]).
    pub fn from_normalized(n: NormalizedPose, domain: &Aabb) -> Self {
        let p = domain.center() + domain.size() * 0.5 * Vec3::new(n[0], n[1], n[2]);
        Self::new(p, n[3] * std::f32::consts::PI, n[4] * std::f32::consts::FRAC_PI_2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn yaw_zero_looks_down_negative_z_and_positive_yaw_turns_left() {
        let p = Pose5::new(Vec3::ZERO, 0.0, 0.0);
        assert!(close(p.forward(), Vec3::NEG_Z));
        let left = Pose5::new(Vec3::ZERO, std::f32::consts::FRAC_PI_2, 0.0);
        assert!(close(left.forward(), Vec3::NEG_X));
        let up = Pose5::new(Vec3::ZERO, 0.0, 1.0);
        assert!(up.forward().y > 0.8);
    }

    #[test]
    fn camera_to_world_maps_negative_z_to_forward() {
        for (yaw, pitch) in [(0.3f32, -0.4f32), (2.0, 0.7), (-2.5, 0.1)] {
            let p = Pose5::new(Vec3::new(1.0, 2.0, 3.0), yaw, pitch);
            let f = p.camera_to_world().transform_vector3(Vec3::NEG_Z);
            assert!(close(f, p.forward()));
            // no roll: camera +X stays horizontal
            let right = p.camera_to_world().transform_vector3(Vec3::X);
            assert!(right.y.abs() < 1e-6);
            let back = Pose5::looking_along(p.position, p.forward()).unwrap();
            assert!((back.yaw - yaw).abs() < 1e-5 && (back.pitch - pitch).abs() < 1e-5);
        }
    }

    #[test]
    fn normalization_round_trips_and_maps_the_domain_to_the_unit_cube() {
        let d = Aabb::from_corners(Vec3::new(-2.0, 0.5, -3.0), Vec3::new(2.0, 2.5, 1.0));
        let corner = Pose5::new(d.max, 0.0, 0.0).normalized(&d);
        assert_eq!(&corner[..3], &[1.0, 1.0, 1.0]);
        let p = Pose5::new(Vec3::new(0.5, 1.0, -0.5), 2.0, -0.6);
        let n = p.normalized(&d);
        assert!(n.iter().all(|v| (-1.0..=1.0).contains(v)));
        let q = Pose5::from_normalized(n, &d);
        assert!((q.position - p.position).length() < 1e-5);
        assert!((q.yaw - p.yaw).abs() < 1e-5 && (q.pitch - p.pitch).abs() < 1e-5);
        // yaw wraps into [-1, 1)
        let w = Pose5::new(Vec3::ZERO, 3.0 * std::f32::consts::PI / 2.0, 0.0).normalized(&d);
        assert!((w[3] + 0.5).abs() < 1e-5);
    }

    #[test]
    fn pitch_is_clamped() {
        assert_eq!(Pose5::new(Vec3::ZERO, 0.0, 3.0).pitch, MAX_PITCH);
        assert_eq!(Pose5::from_array([0.0, 0.0, 0.0, 0.0, -3.0]).pitch, -MAX_PITCH);
    }
}
