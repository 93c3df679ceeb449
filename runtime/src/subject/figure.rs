//! The built-in articulated figure: 13 keypoints (head, shoulders, elbows, wrists, hips,
//! knees, ankles) and 12 rigid box parts, with procedural walk, jog, turn-on-the-spot and
//! stretch motions along a floor path (docs/architecture.md § Moving subjects).
//!
//! Proportions are the usual anthropometric fractions of the height (pelvis 0.53 H,
//! shoulders 0.82 H, thigh 0.245 H, ...). Gait is a sine model of the sagittal plane: the
//! legs swing with amplitude `A` about the hips in antiphase, the knee bends during the
//! swing, the arms swing against the legs, and the pelvis bobs twice per stride. The phase
//! advances with the distance walked (one stride per [`Gait::stride_m`]), so the feet keep
//! pace with the ground whatever the speed. Every part keeps its length, so each is a
//! rigid transform of its mesh.

use glam::{Affine3A, Mat3, Vec3};
use serde::{Deserialize, Serialize};

use super::SubjectError;
use crate::scene::{Material, Mesh};

/// Default figure height, meters.
pub const DEFAULT_HEIGHT_M: f32 = 1.75;

/// Names of the parts, in the order of [`FigurePose::parts`].
pub const PART_NAMES: [&str; 12] = [
    "torso",
    "head",
    "left_upper_arm",
    "right_upper_arm",
    "left_forearm",
    "right_forearm",
    "left_thigh",
    "right_thigh",
    "left_shin",
    "right_shin",
    "left_foot",
    "right_foot",
];

/// Seconds of one turn-on-the-spot (a full turn) and of one stretch cycle.
const TURN_SECONDS: f32 = 4.0;
const STRETCH_SECONDS: f32 = 6.0;

/// A procedural motion of the figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Gait {
    /// Walks the path at 1.3 m/s by default.
    Walk,
    /// Jogs the path at 2.6 m/s by default.
    Jog,
    /// Turns on the spot at the path's start, a full turn every 4 s (stepping in place).
    Turn,
    /// Stands at the path's start and raises the arms overhead and back, every 6 s.
    Stretch,
}

impl Gait {
    /// Every gait, for `--figure` and the benchmark.
    pub const ALL: [Gait; 4] = [Gait::Walk, Gait::Jog, Gait::Turn, Gait::Stretch];

    /// Lower-case name (`walk`, `jog`, `turn`, `stretch`).
    pub fn name(self) -> &'static str {
        match self {
            Gait::Walk => "walk",
            Gait::Jog => "jog",
            Gait::Turn => "turn",
            Gait::Stretch => "stretch",
        }
    }

    /// The gait called `name`.
    pub fn from_name(name: &str) -> Option<Gait> {
        Gait::ALL.into_iter().find(|g| g.name() == name)
    }

    /// Default speed along the path, m/s (0 for the gaits that stay in place).
    pub fn default_speed_mps(self) -> f32 {
        match self {
            Gait::Walk => 1.3,
            Gait::Jog => 2.6,
            Gait::Turn | Gait::Stretch => 0.0,
        }
    }

    /// Distance of one stride (two steps), meters.
    pub fn stride_m(self) -> f32 {
        match self {
            Gait::Jog => 2.2,
            _ => 1.4,
        }
    }
}

/// The figure moving along a floor path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FigureMotion {
    /// The gait.
    pub gait: Gait,
    /// Floor points the pelvis passes over (meters; `y` is the floor's height there).
    pub path: Vec<Vec3>,
    /// Speed along the path, m/s (walk and jog).
    pub speed_mps: f32,
    /// Height of the figure, meters.
    pub height_m: f32,
    /// Arc length at each path point, meters.
    #[serde(skip)]
    arc: Vec<f32>,
}

/// Where the figure's joints and parts are at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct FigurePose {
    /// World keypoints in the order of [`super::KEYPOINT_NAMES`].
    pub keypoints: [Vec3; 13],
    /// Local-to-world transform of each part of [`PART_NAMES`].
    pub parts: [Affine3A; 12],
    /// Unit horizontal facing direction.
    pub heading: Vec3,
}

/// Lengths and widths of the figure in meters, from its height.
struct Body {
    pelvis: f32,
    shoulder: f32,
    head: f32,
    hip_half: f32,
    shoulder_half: f32,
    thigh: f32,
    shin: f32,
    upper_arm: f32,
    forearm: f32,
}

impl Body {
    fn new(h: f32) -> Self {
        Self { pelvis: 0.53 * h, shoulder: 0.82 * h, head: 0.93 * h, hip_half: 0.05 * h, shoulder_half: 0.11 * h, thigh: 0.245 * h, shin: 0.246 * h, upper_arm: 0.186 * h, forearm: 0.146 * h }
    }
}

/// Per part of [`PART_NAMES`]: width and depth (across the bone), in fractions of the
/// figure's height.
const PART_SECTIONS: [(f32, f32); 12] = [
    (0.19, 0.11),
    (0.095, 0.115),
    (0.05, 0.05),
    (0.05, 0.05),
    (0.04, 0.04),
    (0.04, 0.04),
    (0.075, 0.075),
    (0.075, 0.075),
    (0.06, 0.06),
    (0.06, 0.06),
    (0.05, 0.04),
    (0.05, 0.04),
];

fn part_lengths(h: f32) -> [f32; 12] {
    let b = Body::new(h);
    let torso = b.shoulder - b.pelvis;
    let head = 0.14 * h;
    let foot = 0.14 * h;
    [torso, head, b.upper_arm, b.upper_arm, b.forearm, b.forearm, b.thigh, b.thigh, b.shin, b.shin, foot, foot]
}

impl FigureMotion {
    /// The figure doing `gait` along `path` (at least one point; two for walk and jog) at
    /// `speed_mps` (the gait's default when `None`), `height_m` tall.
    pub fn new(gait: Gait, path: Vec<Vec3>, speed_mps: Option<f32>, height_m: f32) -> Result<Self, SubjectError> {
        let bad = |reason: String| SubjectError::BadPath { subject: "figure".into(), reason };
        let moving = matches!(gait, Gait::Walk | Gait::Jog);
        if path.is_empty() || (moving && path.len() < 2) {
            return Err(bad(format!("{} needs {} path points, got {}", gait.name(), if moving { 2 } else { 1 }, path.len())));
        }
        if !path.iter().all(|p| p.is_finite()) {
            return Err(bad("a path point is not finite".into()));
        }
        if !(height_m.is_finite() && (0.3..=3.0).contains(&height_m)) {
            return Err(bad(format!("height {height_m} m is outside 0.3..=3 m")));
        }
        let speed = speed_mps.unwrap_or(gait.default_speed_mps());
        if moving && !(speed.is_finite() && speed > 0.0 && speed <= 12.0) {
            return Err(bad(format!("speed {speed} m/s is outside (0, 12] m/s")));
        }
        let mut arc = vec![0.0];
        for w in path.windows(2) {
            arc.push(arc.last().copied().unwrap_or(0.0) + w[0].distance(w[1]));
        }
        if moving && arc.last().copied().unwrap_or(0.0) < 1e-3 {
            return Err(bad("the path has no length".into()));
        }
        Ok(Self { gait, path, speed_mps: speed, height_m, arc })
    }

    fn arc(&self) -> std::borrow::Cow<'_, [f32]> {
        if self.arc.len() == self.path.len() {
            return std::borrow::Cow::Borrowed(&self.arc);
        }
        // Deserialized without the cache.
        let mut arc = vec![0.0];
        for w in self.path.windows(2) {
            arc.push(arc.last().copied().unwrap_or(0.0) + w[0].distance(w[1]));
        }
        std::borrow::Cow::Owned(arc)
    }

    /// Path length in meters.
    pub fn length_m(&self) -> f32 {
        self.arc().last().copied().unwrap_or(0.0)
    }

    /// Seconds of the motion: walking the path, one full turn, or one stretch.
    pub fn duration_s(&self) -> f32 {
        match self.gait {
            Gait::Walk | Gait::Jog => self.length_m() / self.speed_mps,
            Gait::Turn => TURN_SECONDS,
            Gait::Stretch => STRETCH_SECONDS,
        }
    }

    /// Floor point at arc length `s` (clamped to the path).
    fn point_at(&self, s: f32) -> Vec3 {
        let arc = self.arc();
        let n = self.path.len();
        if n == 1 || s <= 0.0 {
            return self.path[0];
        }
        let i = arc.partition_point(|&a| a <= s);
        if i >= n {
            return self.path[n - 1];
        }
        let (a0, a1) = (arc[i - 1], arc[i]);
        self.path[i - 1].lerp(self.path[i], if a1 > a0 { (s - a0) / (a1 - a0) } else { 0.0 })
    }

    /// Facing at arc length `s`: the chord over ±0.4 m, so the body turns smoothly through
    /// the path's corners.
    fn heading_at(&self, s: f32) -> Vec3 {
        let d = self.point_at(s + 0.4) - self.point_at(s - 0.4);
        let d = Vec3::new(d.x, 0.0, d.z);
        if d.length() > 1e-4 {
            return d.normalize();
        }
        let (a, b) = (self.path[0], *self.path.last().unwrap_or(&self.path[0]));
        Vec3::new(b.x - a.x, 0.0, b.z - a.z).try_normalize().unwrap_or(Vec3::NEG_Z)
    }

    /// The figure's pose at `t` seconds.
    pub fn pose_at(&self, t: f32) -> FigurePose {
        use std::f32::consts::{PI, TAU};
        let h = self.height_m;
        let body = Body::new(h);
        let t = if t.is_finite() { t } else { 0.0 };
        // Base point, facing, gait phase θ and the amplitudes.
        let (floor, heading, theta, moving) = match self.gait {
            Gait::Walk | Gait::Jog => {
                let s = (t.max(0.0) * self.speed_mps).min(self.length_m());
                let walking = t > 0.0 && s < self.length_m();
                (self.point_at(s), self.heading_at(s), TAU * s / self.gait.stride_m(), walking)
            }
            Gait::Turn => {
                let f0 = self.heading_at(0.0);
                let yaw = TAU * t / TURN_SECONDS;
                (self.path[0], Mat3::from_rotation_y(yaw) * f0, TAU * t / 1.0, true)
            }
            Gait::Stretch => (self.path[0], self.heading_at(0.0), 0.0, false),
        };
        let (hip_amp, knee_amp, arm_amp, elbow, bounce, lean) = match (self.gait, moving) {
            (Gait::Walk, true) => (0.40, 0.9, 0.35, 0.25, 0.012 * h, 0.03f32),
            (Gait::Jog, true) => (0.60, 1.4, 0.55, 1.4, 0.03 * h, 0.14),
            (Gait::Turn, _) => (0.12, 0.35, 0.08, 0.2, 0.004 * h, 0.0),
            _ => (0.0, 0.0, 0.0, 0.12, 0.0, 0.0),
        };
        let up = Vec3::Y;
        let right = heading.cross(up).normalize_or_zero();
        // A limb at flexion `a` from straight down, forward positive.
        let limb = |a: f32| -up * a.cos() + heading * a.sin();
        let torso_up = up * lean.cos() + heading * lean.sin();
        let pelvis = floor + up * (body.pelvis + bounce * (2.0 * theta).cos());
        let shoulders = pelvis + torso_up * (body.shoulder - body.pelvis);
        let head = pelvis + torso_up * (body.head - body.pelvis);
        let mut kp = [Vec3::ZERO; 13];
        kp[0] = head;
        // Stretch: the arms rise forward to overhead and back down.
        let raise = if self.gait == Gait::Stretch { 2.9 * (0.5 - 0.5 * (TAU * t / STRETCH_SECONDS).cos()) } else { 0.0 };
        for (side, sign, phase) in [(0usize, -1.0f32, 0.0f32), (1, 1.0, PI)] {
            let leg = theta + phase;
            let hip_angle = hip_amp * leg.sin();
            // The knee bends while the leg swings forward (hip angle rising).
            let knee = 0.05 + knee_amp * leg.cos().max(0.0).powi(2);
            let hip = pelvis + right * (sign * body.hip_half);
            let knee_p = hip + limb(hip_angle) * body.thigh;
            let ankle = knee_p + limb(hip_angle - knee) * body.shin;
            let shoulder = shoulders + right * (sign * body.shoulder_half);
            let arm = -arm_amp * leg.sin() + raise;
            let elbow_p = shoulder + limb(arm) * body.upper_arm;
            let wrist = elbow_p + limb(arm + elbow) * body.forearm;
            kp[1 + side] = shoulder;
            kp[3 + side] = elbow_p;
            kp[5 + side] = wrist;
            kp[7 + side] = hip;
            kp[9 + side] = knee_p;
            kp[11 + side] = ankle;
        }
        // Parts: a start point and a direction each.
        let foot_dir = (heading - up * 0.35).normalize();
        let starts_dirs: [(Vec3, Vec3); 12] = [
            (pelvis, torso_up),
            (head - torso_up * 0.07 * h, torso_up),
            (kp[1], (kp[3] - kp[1]).normalize_or_zero()),
            (kp[2], (kp[4] - kp[2]).normalize_or_zero()),
            (kp[3], (kp[5] - kp[3]).normalize_or_zero()),
            (kp[4], (kp[6] - kp[4]).normalize_or_zero()),
            (kp[7], (kp[9] - kp[7]).normalize_or_zero()),
            (kp[8], (kp[10] - kp[8]).normalize_or_zero()),
            (kp[9], (kp[11] - kp[9]).normalize_or_zero()),
            (kp[10], (kp[12] - kp[10]).normalize_or_zero()),
            (kp[11] - heading * 0.03 * h, foot_dir),
            (kp[12] - heading * 0.03 * h, foot_dir),
        ];
        let parts = starts_dirs.map(|(start, dir)| {
            let y = if dir.length() > 0.5 { dir } else { -up };
            let x = (right - y * right.dot(y)).try_normalize().unwrap_or_else(|| y.any_orthonormal_vector());
            let z = x.cross(y);
            Affine3A::from_mat3_translation(Mat3::from_cols(x, y, z), start)
        });
        FigurePose { keypoints: kp, parts, heading }
    }
}

/// A box mesh spanning `x ∈ [−w/2, w/2]`, `y ∈ [0, len]`, `z ∈ [−d/2, d/2]`, flat normals,
/// counter-clockwise outside.
fn box_mesh(name: &str, w: f32, len: f32, d: f32, color: [f32; 3], instance_id: u32) -> Mesh {
    let (hx, hz) = (w * 0.5, d * 0.5);
    let mut positions = Vec::with_capacity(24);
    let mut normals = Vec::with_capacity(24);
    let mut indices = Vec::with_capacity(36);
    // Each face: normal, and two in-face axes u, v with u × v = normal.
    let faces = [(Vec3::X, Vec3::NEG_Z, Vec3::Y), (Vec3::NEG_X, Vec3::Z, Vec3::Y), (Vec3::Y, Vec3::X, Vec3::NEG_Z), (Vec3::NEG_Y, Vec3::X, Vec3::Z), (Vec3::Z, Vec3::X, Vec3::Y), (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y)];
    let center = Vec3::new(0.0, len * 0.5, 0.0);
    let half = Vec3::new(hx, len * 0.5, hz);
    for (n, u, v) in faces {
        let base = positions.len() as u32;
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            positions.push(center + (n + u * su + v * sv) * half);
            normals.push(n);
        }
        indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    Mesh { name: name.to_string(), label: "person".into(), instance_id, positions, normals, uvs: vec![], indices, material: Material { name: name.to_string(), ..Material::from_color(color) } }
}

/// The figure's part meshes for a figure `height_m` tall (meters, part-local).
pub fn part_meshes(height_m: f32, instance_id: u32) -> Vec<Mesh> {
    let lengths = part_lengths(height_m);
    let shirt = [0.62, 0.12, 0.08];
    let skin = [0.78, 0.56, 0.42];
    let trousers = [0.10, 0.13, 0.30];
    let shoes = [0.06, 0.05, 0.05];
    let colors = [shirt, skin, shirt, shirt, skin, skin, trousers, trousers, trousers, trousers, shoes, shoes];
    (0..12).map(|i| box_mesh(&format!("figure_{}", PART_NAMES[i]), PART_SECTIONS[i].0 * height_m, lengths[i], PART_SECTIONS[i].1 * height_m, colors[i], instance_id)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk() -> FigureMotion {
        FigureMotion::new(Gait::Walk, vec![Vec3::ZERO, Vec3::new(0.0, 0.0, -5.0), Vec3::new(3.0, 0.0, -5.0)], None, DEFAULT_HEIGHT_M).unwrap()
    }

    #[test]
    fn walk_keeps_pace_with_the_path_and_limbs_keep_their_lengths() {
        let m = walk();
        assert!((m.duration_s() - 8.0 / 1.3).abs() < 1e-4);
        let b = Body::new(DEFAULT_HEIGHT_M);
        for i in 0..60 {
            let p = m.pose_at(i as f32 * 0.1);
            let k = p.keypoints;
            assert!((k[7].distance(k[9]) - b.thigh).abs() < 1e-4);
            assert!((k[9].distance(k[11]) - b.shin).abs() < 1e-4);
            assert!((k[1].distance(k[3]) - b.upper_arm).abs() < 1e-4);
            // Head above shoulders above hips above ankles; ankles near the floor.
            assert!(k[0].y > k[1].y && k[1].y > k[7].y && k[7].y > k[11].y);
            // The stance ankle stays near the floor; the swinging one lifts.
            let low = k[11].y.min(k[12].y);
            assert!(low < 0.12 && low > -0.05, "{low}");
            assert!(k[11].y.max(k[12].y) < 0.35);
            assert!(k[0].y > 1.5 && k[0].y < 1.75);
            for xf in p.parts {
                assert!((xf.matrix3.determinant() - 1.0).abs() < 1e-4, "parts are rigid");
            }
        }
        // Halfway along the first leg it faces −Z; near the end it faces +X.
        assert!((m.pose_at(2.5 / 1.3).heading - Vec3::NEG_Z).length() < 1e-3);
        assert!((m.pose_at(7.5 / 1.3).heading - Vec3::X).length() < 1e-3);
        // Legs swing: the ankles do not stay together.
        let spread = (0..30).map(|i| { let k = m.pose_at(i as f32 * 0.05).keypoints; k[11].distance(k[12]) }).fold(0.0f32, f32::max);
        assert!(spread > 0.3, "{spread}");
    }

    #[test]
    fn turn_and_stretch_stay_in_place() {
        let turn = FigureMotion::new(Gait::Turn, vec![Vec3::new(1.0, 0.0, 1.0)], None, 1.8).unwrap();
        let h0 = turn.pose_at(0.0).heading;
        let h1 = turn.pose_at(1.0).heading;
        assert!((h0.dot(h1)).abs() < 1e-3, "a quarter turn per second");
        let stretch = FigureMotion::new(Gait::Stretch, vec![Vec3::ZERO], None, 1.8).unwrap();
        let up = stretch.pose_at(3.0).keypoints;
        assert!(up[5].y > up[0].y, "wrists overhead mid-stretch");
        assert!(FigureMotion::new(Gait::Walk, vec![Vec3::ZERO], None, 1.8).is_err());
        assert!(FigureMotion::new(Gait::Walk, vec![Vec3::ZERO, Vec3::X], Some(-1.0), 1.8).is_err());
    }

    #[test]
    fn part_meshes_sit_on_their_bones() {
        let m = walk();
        let pose = m.pose_at(1.0);
        let meshes = part_meshes(DEFAULT_HEIGHT_M, 9);
        // The left thigh's far end is at the left knee.
        let thigh = &meshes[6];
        let end = pose.parts[6].transform_point3(Vec3::new(0.0, part_lengths(DEFAULT_HEIGHT_M)[6], 0.0));
        assert!(end.distance(pose.keypoints[9]) < 1e-4);
        assert_eq!(thigh.instance_id, 9);
        assert_eq!(thigh.positions.len(), 24);
    }
}
