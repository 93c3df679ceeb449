//! Framing of a moving subject, scored per frame from geometry alone
//! (docs/architecture.md § Moving subjects).
//!
//! Screen coordinates here are fractions of the frame: `x` from 0 (left edge) to 1
//! (right), `y` from 0 (top) to 1 (bottom). The framing error is the screen distance of
//! the subject's center (its keypoints' box center) from the target point, in fractions of
//! the frame **width** (a vertical offset counts in the same units). A frame *cuts* the
//! subject when a keypoint falls outside the frame shrunk by [`FramingRules::edge_margin`]
//! or behind the camera; it *occludes* it when less than
//! [`FramingRules::min_visible`] of the keypoints can be seen (a keypoint is hidden when
//! the segment from the camera to it crosses the static scene).

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::camera::Pose5;
use crate::collide::CollisionWorld;
use crate::subject::SubjectState;

/// Where in the frame the subject should sit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FramingAnchor {
    /// The center, shifted by the lead room against the motion.
    #[default]
    Center,
    /// A vertical third line: the one behind the motion, so the space ahead is open.
    Thirds,
}

/// The framing rules a shot keeps and the judge measures.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FramingRules {
    /// Anchor of the subject's center. Default [`FramingAnchor::Center`].
    pub anchor: FramingAnchor,
    /// Lead room, fraction of the width: a subject crossing the frame sits this far from
    /// the center, behind its motion (Center anchor). Default 0.1.
    pub lead_room: f32,
    /// Screen speed (m/s across the view, at the subject) at which the full lead room
    /// applies; slower lateral motion gets a proportional share. Default 0.5 m/s.
    pub lead_speed_mps: f32,
    /// Space kept above the subject's highest keypoint, fraction of the height. Default
    /// 0.1.
    pub headroom: f32,
    /// Margin inside the frame edges every keypoint must keep, fraction of the width.
    /// Default 0.02.
    pub edge_margin: f32,
    /// Least fraction of the keypoints that must be visible. Default 0.5.
    pub min_visible: f32,
    /// Longest the subject may stay occluded, seconds. Default 0.5.
    pub max_occlusion_s: f32,
}

impl Default for FramingRules {
    fn default() -> Self {
        Self { anchor: FramingAnchor::Center, lead_room: 0.1, lead_speed_mps: 0.5, headroom: 0.1, edge_margin: 0.02, min_visible: 0.5, max_occlusion_s: 0.5 }
    }
}

/// A pinhole camera's projection onto the frame (no roll).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameProjection {
    /// Vertical field of view, radians.
    pub vertical_fov: f32,
    /// Width / height.
    pub aspect: f32,
}

impl FrameProjection {
    fn tans(&self) -> (f32, f32) {
        let ty = (self.vertical_fov * 0.5).tan();
        (ty * self.aspect, ty)
    }

    /// Screen point `[x, y]` of world point `p` seen from `pose`, `None` behind the camera
    /// (or within 1 mm of its plane).
    pub fn project(&self, pose: &Pose5, p: Vec3) -> Option<[f32; 2]> {
        let c = pose.view_matrix().transform_point3(p);
        if c.z > -1e-3 {
            return None;
        }
        let (tx, ty) = self.tans();
        let nx = c.x / (-c.z * tx);
        let ny = c.y / (-c.z * ty);
        Some([0.5 + 0.5 * nx, 0.5 - 0.5 * ny])
    }

    /// Yaw and pitch of a camera at `position` that shows world point `p` at screen point
    /// `target` (`[x, y]` fractions). Exact for a roll-free pinhole: the pitch that gives
    /// the target ray's elevation the direction's, then the yaw that lines up their
    /// headings.
    pub fn aim(&self, position: Vec3, p: Vec3, target: [f32; 2]) -> Option<(f32, f32)> {
        let d = (p - position).try_normalize()?;
        let (tx, ty) = self.tans();
        let ray = Vec3::new((2.0 * target[0] - 1.0) * tx, (1.0 - 2.0 * target[1]) * ty, -1.0).normalize();
        // Rotating `ray` by pitch θ about +X gives y' = ray.y cos θ − ray.z sin θ; solve
        // y' = d.y: r cos(θ + φ) = d.y with r = |(ray.y, ray.z)| and φ = atan2(ray.z, ray.y).
        let r = (ray.y * ray.y + ray.z * ray.z).sqrt();
        let phi = ray.z.atan2(ray.y);
        let a = (d.y / r).clamp(-1.0, 1.0).acos();
        let naive = d.y.asin() - (ray.y / -ray.z).atan();
        let wrap = |x: f32| (x + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
        let pitch = [wrap(a - phi), wrap(-a - phi)].into_iter().min_by(|x, y| (x - naive).abs().total_cmp(&(y - naive).abs()))?;
        let (s, c) = pitch.sin_cos();
        let w = Vec3::new(ray.x, ray.y * c - ray.z * s, ray.y * s + ray.z * c);
        // Yaw rotates headings: heading(v) = atan2(−v.x, −v.z) for yaw 0 looking along −Z.
        let heading = |v: Vec3| (-v.x).atan2(-v.z);
        Some((wrap(heading(d) - heading(w)), pitch))
    }
}

/// How one frame frames the subject.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameFraming {
    /// Screen point of the subject's center (`None` behind the camera).
    pub center: Option<[f32; 2]>,
    /// The point the shot aims the center at.
    pub target: [f32; 2],
    /// Screen distance of center from target in fractions of the width (1 when behind).
    pub error: f32,
    /// A keypoint is outside the frame's margin or behind the camera.
    pub cut: bool,
    /// Fraction of keypoints visible from the camera.
    pub visible: f32,
    /// Fewer than [`FramingRules::min_visible`] are visible.
    pub occluded: bool,
    /// Framing score ∈ [0, 1]: `exp(−(error / 0.05)²)`, × 0.3 when cut, × the visible
    /// fraction.
    pub score: f32,
}

/// Judges one frame: `pose` filming `state` with `projection`, aiming at `target`.
pub fn judge_frame(pose: &Pose5, projection: &FrameProjection, state: &SubjectState, target: [f32; 2], world: &CollisionWorld, rules: &FramingRules) -> FrameFraming {
    let aspect = projection.aspect;
    let center = projection.project(pose, state.center());
    let error = center.map_or(1.0, |c| ((c[0] - target[0]).powi(2) + ((c[1] - target[1]) / aspect).powi(2)).sqrt());
    let cut = is_cut(pose, projection, state, rules);
    let visible = visible_fraction(world, pose.position, &state.keypoints);
    let occluded = visible < rules.min_visible;
    let score = (-(error / 0.05).powi(2)).exp() * if cut { 0.3 } else { 1.0 } * visible;
    FrameFraming { center, target, error, cut, visible, occluded, score }
}

/// A keypoint of `state` falls outside the frame's [`FramingRules::edge_margin`] or behind
/// the camera.
pub fn is_cut(pose: &Pose5, projection: &FrameProjection, state: &SubjectState, rules: &FramingRules) -> bool {
    let m = rules.edge_margin;
    let (mx, my) = (m, m * projection.aspect);
    state.keypoints.iter().any(|&k| match projection.project(pose, k) {
        Some([x, y]) => x < mx || x > 1.0 - mx || y < my || y > 1.0 - my,
        None => true,
    })
}

/// The aim from `position` at `aim_point` (the subject's center, or the planner's
/// smoothed track of it) that frames `state` by `rules` with sideways motion `lateral`
/// ([`crate::plan::follow::lateral_motion`]), and the screen point it puts the aim point
/// at (x right, y down, fractions of the frame): the anchor with lead room ahead of the
/// motion, lowered for headroom, centered where that would cut the subject. The planner
/// aims there, and every shot, planned or not, is judged against it.
pub fn framed_aim(projection: &FrameProjection, position: Vec3, state: &SubjectState, aim_point: Vec3, lateral: f32, rules: &FramingRules) -> (Pose5, [f32; 2]) {
    let x = match rules.anchor {
        FramingAnchor::Center => 0.5 - rules.lead_room * lateral,
        FramingAnchor::Thirds => 0.5 - (1.0 / 6.0) * (3.0 * lateral).clamp(-1.0, 1.0),
    };
    let mut target = [x, 0.5];
    let first = projection.aim(position, aim_point, target).unwrap_or((0.0, 0.0));
    // Headroom: lower the subject when its top would come closer to the frame's top.
    let pose = Pose5::new(position, first.0, first.1);
    let top = state.keypoints.iter().filter_map(|&k| projection.project(&pose, k)).map(|p| p[1]).fold(1.0f32, f32::min);
    if top < rules.headroom {
        target[1] = (0.5 + rules.headroom - top).min(0.75);
    }
    let (yaw, pitch) = projection.aim(position, aim_point, target).unwrap_or(first);
    let pose = Pose5::new(position, yaw, pitch);
    if is_cut(&pose, projection, state, rules) {
        // The lead room or the headroom pushed a tight subject over an edge: center it.
        let centered = [0.5, 0.5];
        if let Some((yaw, pitch)) = projection.aim(position, aim_point, centered) {
            let alt = Pose5::new(position, yaw, pitch);
            if !is_cut(&alt, projection, state, rules) {
                return (alt, centered);
            }
        }
    }
    (pose, target)
}

/// Fraction of `points` whose segment from `eye` crosses no surface of the static scene.
pub fn visible_fraction(world: &CollisionWorld, eye: Vec3, points: &[Vec3]) -> f32 {
    if points.is_empty() {
        return 0.0;
    }
    points.iter().filter(|&&p| !world.segment_hits(eye, p)).count() as f32 / points.len() as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aim_puts_the_point_on_the_target() {
        let proj = FrameProjection { vertical_fov: 50f32.to_radians(), aspect: 16.0 / 9.0 };
        let eye = Vec3::new(0.3, 1.6, 2.0);
        for (p, target) in [(Vec3::new(0.0, 1.0, -1.0), [0.5, 0.5]), (Vec3::new(2.0, 0.2, -1.5), [1.0 / 3.0, 0.45]), (Vec3::new(-3.0, 2.5, 4.0), [0.7, 0.3]), (Vec3::new(0.3, -1.0, 1.9), [0.5, 0.5])] {
            let (yaw, pitch) = proj.aim(eye, p, target).unwrap();
            let got = proj.project(&Pose5::new(eye, yaw, pitch), p).unwrap();
            assert!((got[0] - target[0]).abs() < 1e-3 && (got[1] - target[1]).abs() < 1e-3, "{p} {target:?} → {got:?}");
        }
    }
}
