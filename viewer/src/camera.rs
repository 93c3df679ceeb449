//! The viewer's own camera: a fly camera (WASD + mouse look, speed on the wheel) and an
//! orbit camera (drag to turn around a target, wheel to zoom). Poses follow the
//! runtime's convention (docs/architecture.md § Conventions): meters, +Y up, yaw 0 looks
//! along −Z and +90° along −X, pitch > 0 looks up, |pitch| ≤ 89°.

use gait_runtime::camera::MAX_PITCH;
use gait_runtime::Pose5;
use glam::Vec3;

/// How mouse and keys move the viewer's camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraMode {
    /// WASD moves along the view (Q/E down and up), dragging turns the head.
    Fly,
    /// Dragging turns the camera around its target, the wheel zooms.
    Orbit,
}

/// Radians of turn per pixel of mouse drag.
pub const LOOK_RADIANS_PER_PIXEL: f32 = 0.004;
/// Fly speeds the wheel can choose, in m/s.
pub const FLY_SPEED_RANGE: (f32, f32) = (0.05, 50.0);
/// Orbit distances the wheel can choose, in meters.
pub const ORBIT_DISTANCE_RANGE: (f32, f32) = (0.05, 500.0);

/// The camera a person steers in the 3-D view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeCamera {
    /// Where it is and where it looks.
    pub pose: Pose5,
    /// Fly mode or orbit mode.
    pub mode: CameraMode,
    /// Fly speed in m/s.
    pub speed: f32,
    /// Orbit mode: distance in meters from the camera to the point it turns around, which
    /// lies straight ahead.
    pub orbit_distance: f32,
}

/// Keys held this frame, each −1, 0 or 1.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlyKeys {
    /// W (+1) and S (−1): along the view direction.
    pub forward: f32,
    /// D (+1) and A (−1): sideways.
    pub right: f32,
    /// E (+1) and Q (−1): along world +Y.
    pub up: f32,
}

impl FreeCamera {
    /// A fly camera at `pose` moving at 1.5 m/s, with the orbit target 3 m ahead.
    pub fn new(pose: Pose5) -> Self {
        Self { pose, mode: CameraMode::Fly, speed: 1.5, orbit_distance: 3.0 }
    }

    /// The camera's horizontal right vector.
    pub fn right(&self) -> Vec3 {
        let (s, c) = self.pose.yaw.sin_cos();
        Vec3::new(c, 0.0, -s)
    }

    /// The point an orbit turns around (meters).
    pub fn orbit_target(&self) -> Vec3 {
        self.pose.position + self.pose.forward() * self.orbit_distance
    }

    /// Moves by the held `keys` over `dt` seconds at [`FreeCamera::speed`] (fly mode; in
    /// orbit mode the keys move the target with the camera).
    pub fn fly(&mut self, keys: FlyKeys, dt: f32) {
        let step = self.pose.forward() * keys.forward + self.right() * keys.right + Vec3::Y * keys.up;
        if let Some(dir) = step.try_normalize() {
            self.pose.position += dir * self.speed * dt.max(0.0);
        }
    }

    /// A mouse drag of `dx, dy` pixels: turns the head in fly mode, turns around the
    /// target in orbit mode. Pitch stays within ±89°.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        let target = self.orbit_target();
        self.pose.yaw = wrap_angle(self.pose.yaw - dx * LOOK_RADIANS_PER_PIXEL);
        self.pose.pitch = (self.pose.pitch - dy * LOOK_RADIANS_PER_PIXEL).clamp(-MAX_PITCH, MAX_PITCH);
        if self.mode == CameraMode::Orbit {
            self.pose.position = target - self.pose.forward() * self.orbit_distance;
        }
    }

    /// `notches` of mouse wheel: the fly speed ×1.2 per notch, or the orbit distance
    /// ×0.9 per notch (closer when scrolling up).
    pub fn wheel(&mut self, notches: f32) {
        match self.mode {
            CameraMode::Fly => self.speed = (self.speed * 1.2f32.powf(notches)).clamp(FLY_SPEED_RANGE.0, FLY_SPEED_RANGE.1),
            CameraMode::Orbit => {
                let target = self.orbit_target();
                self.orbit_distance = (self.orbit_distance * 0.9f32.powf(notches)).clamp(ORBIT_DISTANCE_RANGE.0, ORBIT_DISTANCE_RANGE.1);
                self.pose.position = target - self.pose.forward() * self.orbit_distance;
            }
        }
    }
}

/// `[x, y, z, yaw°, pitch°]` of `pose`.
pub fn degrees(pose: Pose5) -> [f32; 5] {
    let [x, y, z, yaw, pitch] = pose.to_array();
    [x, y, z, yaw.to_degrees(), pitch.to_degrees()]
}

fn wrap_angle(a: f32) -> f32 {
    let pi = std::f32::consts::PI;
    (a + pi).rem_euclid(2.0 * pi) - pi
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flying_forward_moves_along_the_view() {
        let mut cam = FreeCamera::new(Pose5::new(Vec3::ZERO, std::f32::consts::FRAC_PI_2, 0.0));
        cam.speed = 2.0;
        cam.fly(FlyKeys { forward: 1.0, ..FlyKeys::default() }, 0.5);
        // Yaw +90° looks along −X.
        assert!((cam.pose.position - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-5, "{:?}", cam.pose.position);
        cam.fly(FlyKeys { right: 1.0, up: 1.0, ..FlyKeys::default() }, 1.0);
        assert!(cam.pose.position.y > 1.0 && cam.pose.position.z < -1.0, "right of −X is −Z: {:?}", cam.pose.position);
    }

    #[test]
    fn dragging_turns_and_clamps_the_pitch() {
        let mut cam = FreeCamera::new(Pose5::new(Vec3::ZERO, 0.0, 0.0));
        cam.drag(100.0, 0.0);
        assert!(cam.pose.yaw < 0.0, "dragging right turns right (towards +X)");
        cam.drag(0.0, -1.0e5);
        assert_eq!(cam.pose.pitch, MAX_PITCH);
        assert_eq!(cam.pose.position, Vec3::ZERO, "fly mode turns on the spot");
    }

    #[test]
    fn orbiting_keeps_the_target_and_its_distance() {
        let mut cam = FreeCamera::new(Pose5::new(Vec3::new(0.0, 1.0, 4.0), 0.0, 0.0));
        cam.mode = CameraMode::Orbit;
        cam.orbit_distance = 4.0;
        let target = cam.orbit_target();
        for _ in 0..10 {
            cam.drag(37.0, 11.0);
        }
        assert!((cam.orbit_target() - target).length() < 1e-4);
        assert!(((cam.pose.position - target).length() - 4.0).abs() < 1e-4);
        cam.wheel(2.0);
        assert!((cam.orbit_distance - 4.0 * 0.81).abs() < 1e-4 && (cam.orbit_target() - target).length() < 1e-4);
    }
}
