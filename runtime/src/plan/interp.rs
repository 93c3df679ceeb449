//! Keyframe interpolation and the collision repair of a tour's dense path.
//!
//! Keyframes are equally spaced in time. The curve parameter `u` is in keyframe units:
//! `u = k` is keyframe k exactly, `u = k + s` (0 < s < 1) lies between keyframes k and
//! k + 1.
//!
//! - [`Interpolation::Linear`]: position linear, orientation by spherical linear
//!   interpolation (slerp) of the yaw-then-pitch rotation, the short way around (so yaw
//!   170° → −170° passes through 180°, not 0°). Velocity jumps at keyframes.
//! - [`Interpolation::Smooth`]: a natural cubic spline through the keyframes with uniform
//!   knots (one per keyframe time), for x, y, z, the unwrapped yaw (each step taken the
//!   short way) and pitch. Position, velocity and acceleration are continuous (C²); pitch
//!   is clamped to ±89° afterwards.
//!
//! [`dense_path`] samples the curve and checks every pose with
//! [`CollisionWorld::check_point`] and every consecutive pair with
//! [`CollisionWorld::check_step`]; see [`SegmentRepair`] for what it does when a curve
//! would leave free space.

use glam::{Quat, Vec3};

use crate::camera::Pose5;
use crate::collide::{CollisionWorld, Invalid};

/// How poses between keyframes are made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Interpolation {
    /// Linear position and slerped orientation (C⁰; velocity jumps at keyframes).
    #[default]
    Linear,
    /// Natural cubic spline in time for position, yaw (unwrapped) and pitch (C²).
    Smooth,
}

/// What [`dense_path`] had to do to keep one keyframe segment in free space.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SegmentRepair {
    /// The curve was valid as it is.
    None,
    /// Some poses of the curve were pushed out of geometry, away from the nearest surface
    /// to the clearance distance (or back into the camera domain).
    PushedOut,
    /// The curve could not be repaired; the straight keyframe segment (valid: the
    /// environment validated that step) was used for the positions, pushed out where it
    /// passes closer than the clearance to a surface. Orientation still follows the curve.
    Straight,
    /// Even the straight segment had poses closer than the clearance that could not be
    /// pushed out: those poses hold the last valid position on it (the camera turns in
    /// place), then the path continues along the straight segment.
    Held,
}

/// A curve through keyframes (see the module doc for the parameterization).
#[derive(Clone, Debug)]
pub struct KeyframeCurve {
    keys: Vec<Pose5>,
    kind: Interpolation,
    /// Per keyframe: x, y, z, unwrapped yaw, pitch.
    values: Vec<[f32; 5]>,
    /// Spline second derivatives per keyframe and channel (Smooth only).
    second: Vec<[f32; 5]>,
}

fn wrap_pi(a: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    let w = (a + std::f32::consts::PI).rem_euclid(tau) - std::f32::consts::PI;
    if w.is_finite() {
        w
    } else {
        0.0
    }
}

fn rotation(p: &Pose5) -> Quat {
    Quat::from_rotation_y(p.yaw) * Quat::from_rotation_x(p.pitch)
}

/// Slerp of the orientations of `a` and `b` the short way; yaw and pitch of the result's
/// view direction.
fn slerp_orientation(a: &Pose5, b: &Pose5, s: f32) -> (f32, f32) {
    let qa = rotation(a);
    let mut qb = rotation(b);
    if qa.dot(qb) < 0.0 {
        qb = -qb;
    }
    let q = qa.slerp(qb, s).normalize();
    let f = q * Vec3::NEG_Z;
    match Pose5::looking_along(Vec3::ZERO, f) {
        Some(p) => (p.yaw, p.pitch),
        None => (a.yaw, a.pitch),
    }
}

/// Second derivatives of the natural cubic spline with unit knot spacing through `y`.
pub(crate) fn natural_spline(y: &[f32]) -> Vec<f32> {
    let n = y.len();
    let mut m = vec![0.0f32; n];
    if n < 3 {
        return m;
    }
    // Thomas algorithm on M[i-1] + 4 M[i] + M[i+1] = 6 (y[i+1] - 2 y[i] + y[i-1]), i = 1..n-1.
    let k = n - 2;
    let mut c = vec![0.0f64; k];
    let mut d = vec![0.0f64; k];
    for i in 0..k {
        let rhs = 6.0 * (y[i + 2] as f64 - 2.0 * y[i + 1] as f64 + y[i] as f64);
        if i == 0 {
            c[i] = 1.0 / 4.0;
            d[i] = rhs / 4.0;
        } else {
            let denom = 4.0 - c[i - 1];
            c[i] = 1.0 / denom;
            d[i] = (rhs - d[i - 1]) / denom;
        }
    }
    let mut next = 0.0f64;
    for i in (0..k).rev() {
        let v = d[i] - c[i] * next;
        m[i + 1] = v as f32;
        next = v;
    }
    m
}

impl KeyframeCurve {
    /// A curve of `kind` through `keys` (at least one keyframe; an empty list gives a
    /// curve that [`KeyframeCurve::at`] answers with `None`).
    pub fn new(keys: &[Pose5], kind: Interpolation) -> Self {
        let mut values: Vec<[f32; 5]> = Vec::with_capacity(keys.len());
        let mut yaw = 0.0f32;
        for (i, k) in keys.iter().enumerate() {
            yaw = if i == 0 { k.yaw } else { yaw + wrap_pi(k.yaw - keys[i - 1].yaw) };
            values.push([k.position.x, k.position.y, k.position.z, yaw, k.pitch]);
        }
        let mut second = vec![[0.0f32; 5]; keys.len()];
        if kind == Interpolation::Smooth {
            for ch in 0..5 {
                let y: Vec<f32> = values.iter().map(|v| v[ch]).collect();
                for (s, m) in second.iter_mut().zip(natural_spline(&y)) {
                    s[ch] = m;
                }
            }
        }
        Self { keys: keys.to_vec(), kind, values, second }
    }

    /// Number of keyframes.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// True when the curve has no keyframes.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// The interpolation kind.
    pub fn kind(&self) -> Interpolation {
        self.kind
    }

    /// The pose at `u` (keyframe units, clamped to `[0, len − 1]`); exactly keyframe k at
    /// `u = k`. Meters and radians; the yaw is wrapped into (−π, π] between keyframes.
    pub fn at(&self, u: f32) -> Option<Pose5> {
        let n = self.keys.len();
        if n == 0 {
            return None;
        }
        let u = if u.is_finite() { u.clamp(0.0, (n - 1) as f32) } else { 0.0 };
        let i = (u.floor() as usize).min(n - 1);
        let s = u - i as f32;
        if s <= 0.0 || i + 1 >= n {
            return Some(self.keys[i]);
        }
        let (a, b) = (&self.keys[i], &self.keys[i + 1]);
        Some(match self.kind {
            Interpolation::Linear => {
                let p = a.position.lerp(b.position, s);
                let (yaw, pitch) = slerp_orientation(a, b, s);
                Pose5::new(p, yaw, pitch)
            }
            Interpolation::Smooth => {
                let (va, vb, ma, mb) = (&self.values[i], &self.values[i + 1], &self.second[i], &self.second[i + 1]);
                let t = 1.0 - s;
                let mut v = [0.0f32; 5];
                for ch in 0..5 {
                    v[ch] = t * va[ch] + s * vb[ch] + ((t * t * t - t) * ma[ch] + (s * s * s - s) * mb[ch]) / 6.0;
                }
                Pose5::new(Vec3::new(v[0], v[1], v[2]), wrap_pi(v[3]), v[4])
            }
        })
    }
}

/// Moves `p` into free space if it is not: back into the camera domain, or away from the
/// nearest surface to 1.1 × the clearance (up to a few rounds). `None` if that fails.
pub fn push_out(world: &CollisionWorld, p: Vec3) -> Option<Vec3> {
    let mut q = p;
    for _ in 0..8 {
        match world.check_point(q) {
            Ok(()) => return Some(q),
            Err(Invalid::OutsideDomain) => q = world.domain().nearest_inside(q),
            Err(_) => {
                let (surface, behind) = world.nearest_point(q);
                let d = q - surface;
                let len = d.length();
                if len.is_nan() || len <= 1e-6 {
                    return None;
                }
                let outward = if behind { -d / len } else { d / len };
                q = surface + outward * (world.clearance * 1.1 + 1e-4);
            }
        }
    }
    None
}

fn chain_ok(world: &CollisionWorld, from: Vec3, points: &[Vec3], to: Vec3) -> bool {
    let mut prev = from;
    for &p in points.iter().chain(std::iter::once(&to)) {
        if world.check_step(prev, p).is_err() {
            return false;
        }
        prev = p;
    }
    true
}

/// Repairs the interior positions of one segment; `Some(pushed)` if the chain is valid.
fn repaired(world: &CollisionWorld, from: Vec3, points: &[Vec3], to: Vec3) -> Option<(Vec<Vec3>, bool)> {
    let mut pushed = false;
    let mut out = Vec::with_capacity(points.len());
    for &p in points {
        if world.check_point(p).is_ok() {
            out.push(p);
        } else {
            out.push(push_out(world, p)?);
            pushed = true;
        }
    }
    chain_ok(world, from, &out, to).then_some((out, pushed))
}

/// The dense path of `keys`: every keyframe, and `frames_between` poses between each
/// consecutive pair (GAIT: 16 keyframes, 9 between → 151 frames, 5 s at 30 fps), with
/// each segment's repair. With a collision world, every returned pose passes
/// [`CollisionWorld::check_point`] and every consecutive pair
/// [`CollisionWorld::check_step`], provided the keyframes are valid and each keyframe
/// step is (as the environment guarantees); `None` skips the checks.
pub fn dense_path(keys: &[Pose5], kind: Interpolation, frames_between: usize, world: Option<&CollisionWorld>) -> (Vec<Pose5>, Vec<SegmentRepair>) {
    let curve = KeyframeCurve::new(keys, kind);
    let mut frames = Vec::with_capacity(keys.len() + keys.len().saturating_sub(1) * frames_between);
    let mut repairs = Vec::with_capacity(keys.len().saturating_sub(1));
    let Some(&first) = keys.first() else {
        return (frames, repairs);
    };
    frames.push(first);
    let div = (frames_between + 1) as f32;
    for k in 0..keys.len() - 1 {
        let (a, b) = (keys[k], keys[k + 1]);
        let poses: Vec<Pose5> = (1..=frames_between).filter_map(|j| curve.at(k as f32 + j as f32 / div)).collect();
        let (positions, repair) = match world {
            None => (poses.iter().map(|p| p.position).collect(), SegmentRepair::None),
            Some(w) => segment_positions(w, a.position, b.position, &poses, div),
        };
        for (p, pos) in poses.iter().zip(positions) {
            frames.push(Pose5::new(pos, p.yaw, p.pitch));
        }
        frames.push(b);
        repairs.push(repair);
    }
    (frames, repairs)
}

fn segment_positions(world: &CollisionWorld, from: Vec3, to: Vec3, poses: &[Pose5], div: f32) -> (Vec<Vec3>, SegmentRepair) {
    let curve: Vec<Vec3> = poses.iter().map(|p| p.position).collect();
    if let Some((out, pushed)) = repaired(world, from, &curve, to) {
        return (out, if pushed { SegmentRepair::PushedOut } else { SegmentRepair::None });
    }
    let straight: Vec<Vec3> = (1..=poses.len()).map(|j| from.lerp(to, j as f32 / div)).collect();
    if let Some((out, _)) = repaired(world, from, &straight, to) {
        return (out, SegmentRepair::Straight);
    }
    // Last resort: along the straight segment, hold the last valid position.
    let mut out = Vec::with_capacity(straight.len());
    let mut prev = from;
    for &p in &straight {
        if world.check_step(prev, p).is_ok() {
            prev = p;
        }
        out.push(prev);
    }
    if world.check_step(prev, to).is_err() {
        out.iter_mut().for_each(|p| *p = from);
    }
    (out, SegmentRepair::Held)
}

/// The pose at fraction `s` ∈ [0, 1] between two poses: linear position, slerped
/// orientation (the short way).
pub fn lerp_pose(a: &Pose5, b: &Pose5, s: f32) -> Pose5 {
    if s <= 0.0 {
        return *a;
    }
    if s >= 1.0 {
        return *b;
    }
    let (yaw, pitch) = slerp_orientation(a, b, s);
    Pose5::new(a.position.lerp(b.position, s), yaw, pitch)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_spline_reproduces_a_line() {
        let y = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert!(natural_spline(&y).iter().all(|m| m.abs() < 1e-6));
    }

    #[test]
    fn wrap_pi_keeps_angles_in_range() {
        assert!((wrap_pi(3.0 * std::f32::consts::PI) - std::f32::consts::PI).abs() < 1e-5 || (wrap_pi(3.0 * std::f32::consts::PI) + std::f32::consts::PI).abs() < 1e-5);
        assert!((wrap_pi(0.5) - 0.5).abs() < 1e-6);
        assert!((wrap_pi(-7.0) - (-7.0 + std::f32::consts::TAU)).abs() < 1e-5);
    }
}
