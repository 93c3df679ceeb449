//! Inverse kinematics: joint values that put a rig's camera at a wanted position looking
//! along a wanted direction, by damped least squares (Wampler 1986; Buss 2004's survey),
//! from several starts, within the joint limits.
//!
//! The task has 5 rows (position, and the view direction's two degrees of freedom: the
//! rotation error `f × f*` projected on the plane across the view), so the roll about the
//! view is free; with [`IkTarget::level`] a sixth row drives the roll
//! `atan2(right · Y, up · Y)` to 0 (right vector horizontal, up vector above it). Each iteration solves `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e` (without the joints
//! that sit at a limit the step pushes against), clamps the step and the joints, and
//! stops when the camera is within [`IkOptions::position_tolerance_m`] and
//! [`IkOptions::angle_tolerance_rad`].

use glam::Vec3A;
use nalgebra::{Matrix6, Vector6};

use super::Rig;
use crate::camera::Pose5;
use crate::seed::SplitMix64;

/// Where the camera should be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkTarget {
    /// Position (yaw and pitch give the view direction; meters, radians).
    pub pose: Pose5,
    /// Also keep the horizon level (no roll).
    pub level: bool,
}

/// Tolerances and effort of [`Rig::solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    /// Largest position error of a solution, meters. Default 1 mm.
    pub position_tolerance_m: f32,
    /// Largest view-direction (and, when level, roll) error, radians. Default 0.1°.
    pub angle_tolerance_rad: f32,
    /// Iterations per start. Default 100.
    pub max_iterations: usize,
    /// Random starts after the given one (and all-zero). Default 32.
    pub restarts: usize,
    /// The damping λ, meters. Default 0.05.
    pub damping: f32,
    /// Largest change of one joint per iteration (rad or m). Default 0.3.
    pub max_step: f32,
    /// Seed of the random starts.
    pub seed: u64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self { position_tolerance_m: 1e-3, angle_tolerance_rad: 0.1f32.to_radians(), max_iterations: 100, restarts: 32, damping: 0.05, max_step: 0.3, seed: 0 }
    }
}

/// Joint values that reach a target.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// One value per [`Rig::dofs`] entry, within limits.
    pub q: Vec<f32>,
    /// Remaining position error, meters.
    pub position_error_m: f32,
    /// Remaining view-direction error, radians.
    pub angle_error_rad: f32,
    /// Iterations spent over all starts.
    pub iterations: usize,
}

/// A target no start reached: the closest the search got.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("the rig cannot reach the pose: closest {position_error_m:.4} m and {:.2}° away", angle_error_rad.to_degrees())]
pub struct Unreachable {
    /// Joint values of the closest attempt.
    pub closest: Vec<f32>,
    /// Its position error, meters.
    pub position_error_m: f32,
    /// Its view-direction error, radians.
    pub angle_error_rad: f32,
}

/// Meters of position error one radian of direction error weighs as, so that both
/// parts of the task are minimized together.
const ANGLE_WEIGHT_M: f32 = 0.3;

/// Iterations without an improvement of [`STALL_IMPROVEMENT`] (relative) that end a
/// start's descent.
const STALL_ITERATIONS: usize = 12;
/// Relative improvement of the task error that counts as progress.
const STALL_IMPROVEMENT: f32 = 1e-3;

impl Rig {
    /// Joint values that put the camera at `target`, searched from `start` (e.g. the
    /// previous frame's joints, so that a path stays in one configuration), then from all
    /// zeros, then from random values within the limits; the first start that converges
    /// wins. Errors with the closest attempt when none does.
    pub fn solve(&self, target: &IkTarget, start: Option<&[f32]>, options: &IkOptions) -> Result<IkSolution, Unreachable> {
        let n = self.dof_count();
        let mut rng = SplitMix64::new(options.seed);
        let limits: Vec<(f32, f32)> = self.dofs().iter().map(|j| (j.lower.max(-std::f32::consts::PI), j.upper.min(std::f32::consts::PI))).collect();
        let mut starts: Vec<Vec<f32>> = Vec::with_capacity(options.restarts + 2);
        if let Some(s) = start.filter(|s| s.len() == n) {
            starts.push(s.to_vec());
        }
        starts.push(vec![0.0; n]);
        for _ in 0..options.restarts {
            starts.push(limits.iter().map(|&(lo, hi)| lo + (hi - lo) * rng.unit()).collect());
        }
        let mut best: Option<(f32, Vec<f32>, f32, f32)> = None;
        let mut iterations = 0;
        for mut q in starts {
            self.clamp(&mut q);
            let (pe, ae, used) = self.descend(target, &mut q, options);
            iterations += used;
            if pe <= options.position_tolerance_m && ae <= options.angle_tolerance_rad {
                return Ok(IkSolution { q, position_error_m: pe, angle_error_rad: ae, iterations });
            }
            let cost = pe + ANGLE_WEIGHT_M * ae;
            if best.as_ref().is_none_or(|b| cost < b.0) {
                best = Some((cost, q, pe, ae));
            }
        }
        let (_, closest, position_error_m, angle_error_rad) = best.unwrap_or((f32::INFINITY, vec![0.0; n], f32::INFINITY, f32::INFINITY));
        Err(Unreachable { closest, position_error_m, angle_error_rad })
    }

    /// Whether some joint values put the camera at `target` ([`Rig::solve`]).
    pub fn reaches(&self, target: &IkTarget, options: &IkOptions) -> bool {
        self.solve(target, None, options).is_ok()
    }

    /// Damped least squares from `q` (updated in place); returns the final position and
    /// angle errors and the iterations used.
    fn descend(&self, target: &IkTarget, q: &mut [f32], o: &IkOptions) -> (f32, f32, usize) {
        let n = q.len();
        let want_f = Vec3A::from(target.pose.forward());
        let want_p = Vec3A::from(target.pose.position);
        let (local_f, local_u) = self.camera.axes();
        // The task is at most 6 rows: fixed-size algebra, no allocation per iteration (the
        // sixth row stays 0 when the roll is free).
        let mut j = vec![Vector6::<f32>::zeros(); n];
        let mut e = Vector6::<f32>::zeros();
        let dofs = self.dofs();
        let mut errors = (f32::INFINITY, f32::INFINITY);
        let (mut best_cost, mut best_at) = (f32::INFINITY, 0);
        for it in 0..=o.max_iterations {
            let chain = self.chain_transforms(q);
            let camera = chain.last().map_or_else(|| self.base.transform(), |c| c.0);
            let p = camera.translation;
            let f = camera.matrix3 * Vec3A::from(local_f);
            let u = camera.matrix3 * Vec3A::from(local_u);
            let right = f.cross(u);
            // The rotation that turns f onto f*, and a basis across the view.
            let rot_err = f.cross(want_f);
            let angle = f.dot(want_f).clamp(-1.0, 1.0).acos();
            let (a, b) = across(f);
            // Roll: the right vector's rise against the up vector's, so that an upside-down
            // camera (right level too) is π away, not level.
            let (right_y, up_y) = (right.dot(Vec3A::Y), u.dot(Vec3A::Y));
            let roll = if target.level { right_y.atan2(up_y) } else { 0.0 };
            let pos_err = (want_p - p).length();
            errors = (pos_err, angle.max(roll.abs()));
            if (pos_err <= o.position_tolerance_m && errors.1 <= o.angle_tolerance_rad) || it == o.max_iterations {
                return (errors.0, errors.1, it);
            }
            // A descent that has not improved for a while is stuck (the target is out of
            // reach from here): give the next start its turn.
            let cost = pos_err + ANGLE_WEIGHT_M * errors.1;
            if cost < best_cost * (1.0 - STALL_IMPROVEMENT) {
                (best_cost, best_at) = (cost, it);
            } else if it - best_at >= STALL_ITERATIONS {
                return (errors.0, errors.1, it);
            }
            let d = want_p - p;
            // When f points away from f*, f × f* vanishes: turn the error a quarter
            // turn across the view so the search still rotates.
            let rot = if angle > 3.0 { a * std::f32::consts::FRAC_PI_2 } else if rot_err.length() > 1e-9 { rot_err.normalize() * angle } else { Vec3A::ZERO };
            e[0] = d.x;
            e[1] = d.y;
            e[2] = d.z;
            e[3] = ANGLE_WEIGHT_M * rot.dot(a);
            e[4] = ANGLE_WEIGHT_M * rot.dot(b);
            if target.level {
                e[5] = -ANGLE_WEIGHT_M * roll;
            }
            // d(roll) = ω · roll_axis (the derivative of atan2(right·Y, up·Y) under a
            // rotation ω: d(v·Y) = ω · (v × Y)).
            let roll_axis = {
                let norm = (right_y * right_y + up_y * up_y).max(1e-6);
                (right.cross(Vec3A::Y) * up_y - u.cross(Vec3A::Y) * right_y) / norm
            };
            let mut col = 0;
            for (k, &ji) in self.chain.iter().enumerate() {
                let joint = &self.joints[ji];
                if !joint.is_movable() {
                    continue;
                }
                let frame = chain[k].1;
                let axis = (frame.matrix3 * Vec3A::from(joint.axis)).normalize();
                let (lin, ang) = match joint.kind {
                    super::JointKind::Prismatic => (axis, Vec3A::ZERO),
                    _ => (axis.cross(p - frame.translation), axis),
                };
                let level_row = if target.level { ANGLE_WEIGHT_M * ang.dot(roll_axis) } else { 0.0 };
                j[col] = Vector6::new(lin.x, lin.y, lin.z, ANGLE_WEIGHT_M * ang.dot(a), ANGLE_WEIGHT_M * ang.dot(b), level_row);
                col += 1;
            }
            // A joint at a limit that the step would push further is taken out of the
            // Jacobian and the step solved again, so the others make up for it instead
            // of the search stalling against the limit.
            let mut dq = vec![0.0f32; n];
            for _ in 0..=n {
                let mut jjt = Matrix6::<f32>::identity() * (o.damping * o.damping);
                for c in &j {
                    jjt += c * c.transpose();
                }
                let Some(y) = jjt.cholesky().map(|c| c.solve(&e)) else { return (errors.0, errors.1, it) };
                let mut blocked = false;
                for k in 0..n {
                    dq[k] = j[k].dot(&y);
                    if (dq[k] > 0.0 && q[k] >= dofs[k].upper) || (dq[k] < 0.0 && q[k] <= dofs[k].lower) {
                        j[k] = Vector6::zeros();
                        blocked = true;
                    }
                }
                if !blocked {
                    break;
                }
            }
            let largest = dq.iter().fold(0.0f32, |m, v| m.max(v.abs()));
            let scale = if largest > o.max_step { o.max_step / largest } else { 1.0 };
            for (k, v) in q.iter_mut().enumerate() {
                *v += dq[k] * scale;
            }
            self.clamp(q);
        }
        (errors.0, errors.1, o.max_iterations)
    }
}

/// Two unit vectors across `f` (with `f`, an orthonormal basis).
fn across(f: Vec3A) -> (Vec3A, Vec3A) {
    let helper = if f.y.abs() < 0.9 { Vec3A::Y } else { Vec3A::X };
    let a = f.cross(helper).normalize();
    (a, f.cross(a))
}

/// The view direction's angle between two poses, radians.
pub fn view_angle(a: &Pose5, b: &Pose5) -> f32 {
    a.forward().dot(b.forward()).clamp(-1.0, 1.0).acos()
}

#[cfg(test)]
mod tests {
    use super::super::tests::pan_tilt;
    use super::super::RigBase;
    use super::*;
    use glam::Vec3;

    #[test]
    fn a_pan_tilt_head_reaches_what_it_can_and_refuses_the_rest() {
        let rig = pan_tilt(RigBase { position: Vec3::ZERO, yaw: 0.0 });
        // Any view direction from the head's center is a pan and a tilt; the camera sits
        // 0.1 m ahead of the tilt axis, so the target is where FK puts it.
        for q in [[0.3f32, -0.2], [-1.2, 0.5], [2.5, 1.0]] {
            let (pose, _) = rig.camera_pose(&q);
            let solved = rig.solve(&IkTarget { pose, level: false }, None, &IkOptions::default()).unwrap();
            let (got, _) = rig.camera_pose(&solved.q);
            assert!((got.position - pose.position).length() <= 1e-3 && view_angle(&got, &pose) <= 0.1f32.to_radians(), "{q:?} → {solved:?}");
        }
        // A point 1 m away is out of the head's reach.
        let far = Pose5::new(Vec3::new(1.0, 1.0, 0.0), 0.0, 0.0);
        let e = rig.solve(&IkTarget { pose: far, level: false }, None, &IkOptions::default()).unwrap_err();
        assert!(e.position_error_m > 0.5, "{e}");
    }
}
