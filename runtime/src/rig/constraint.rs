//! A rig standing in a scene: the camera poses it can take with every moving link clear
//! of the scene's geometry, and the joint-space moves between them
//! (docs/architecture.md § Rigs). The environment asks it on every step, so planners and
//! policies see an unreachable pose as a refused move, like one inside geometry.

use glam::{Affine3A, Quat, Vec3};
use parry3d::math::Pose;
use parry3d::shape::SharedShape;

use super::{IkOptions, IkTarget, JointKind, LinkShape, Rig};
use crate::camera::Pose5;
use crate::collide::{CollisionWorld, Invalid};
use crate::seed::SplitMix64;

/// What the environment does with a pose the rig cannot reach exactly.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RigReach {
    /// Refuse the move, like a pose inside geometry.
    Exact,
    /// Move to the closest pose the rig reaches (the inverse kinematics' best attempt):
    /// what a rig with fewer than five degrees of freedom, such as a pan-tilt head, can do.
    Nearest,
}

/// How a rig constrains the camera. Defaults are documented per field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigConstraintOptions {
    /// `None` (default): [`RigReach::Exact`] for rigs with at least 5 degrees of freedom on
    /// the camera's path, [`RigReach::Nearest`] below.
    pub reach: Option<RigReach>,
    /// Keep the horizon level (the rendered views have no roll). Default true.
    pub level: bool,
    /// The inverse kinematics of each step. Default [`IkOptions::default`] with 8 random
    /// restarts (the previous step's joints are tried first and nearly always converge).
    pub ik: IkOptions,
    /// Largest change of any joint between two collision checks along a move, radians
    /// or meters. Default 0.05.
    pub check_step: f32,
    /// Seconds the rig has for one step of a tour (the tour's duration over its steps):
    /// a move that would drive a joint past its velocity limit in that time is refused,
    /// so the planners keep to moves the rig makes on time (and to one configuration of
    /// an arm rather than flipping between them). `None` (default): no limit; the
    /// dense path is slowed down instead ([`crate::plan::rig_path`]).
    pub step_time_s: Option<f32>,
}

impl Default for RigConstraintOptions {
    fn default() -> Self {
        Self { reach: None, level: true, ik: IkOptions { restarts: 8, ..IkOptions::default() }, check_step: 0.05, step_time_s: None }
    }
}

/// A rig with its collision shapes ready for queries against one scene.
#[derive(Clone)]
pub struct RigConstraint {
    rig: Rig,
    /// Shapes of the links the joints move: (link, shape pose in the link's frame, shape).
    /// Links no joint of the camera's path moves stand where the user put them and are
    /// not checked (a track on the floor touches it).
    shapes: Vec<(usize, Pose, SharedShape)>,
    reach: RigReach,
    options: RigConstraintOptions,
}

impl std::fmt::Debug for RigConstraint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigConstraint").field("rig", &self.rig.name).field("shapes", &self.shapes.len()).field("reach", &self.reach).finish()
    }
}

/// A rigid transform as parry's pose (URDF transforms have no scale).
fn to_pose(t: &Affine3A) -> Pose {
    Pose::from_parts(Vec3::from(t.translation), Quat::from_mat3a(&t.matrix3).normalize())
}

/// The parry shape of a link shape, and its pose in the link's frame.
fn parry_shape(shape: &LinkShape) -> Option<(Pose, SharedShape)> {
    match shape {
        LinkShape::Box { origin, half_extents } => Some((to_pose(origin), SharedShape::cuboid(half_extents.x, half_extents.y, half_extents.z))),
        // parry's cylinders run along +Y, URDF's along +Z.
        LinkShape::Cylinder { origin, radius, length } => Some((to_pose(&(*origin * Affine3A::from_rotation_x(std::f32::consts::FRAC_PI_2))), SharedShape::cylinder(length / 2.0, *radius))),
        LinkShape::Sphere { origin, radius } => Some((to_pose(origin), SharedShape::ball(*radius))),
        // A mesh link collides as its convex hull (links are convex enough; a concave
        // mesh against the scene's concave mesh is not a query parry answers).
        LinkShape::Mesh { origin, positions, .. } => SharedShape::convex_hull(positions).map(|s| (to_pose(origin), s)),
    }
}

impl RigConstraint {
    /// Prepares `rig` for collision queries.
    pub fn new(rig: Rig, options: RigConstraintOptions) -> Self {
        let mut moving = vec![false; rig.links.len()];
        let on_path: Vec<usize> = rig.chain.iter().copied().filter(|&j| rig.joints[j].is_movable()).collect();
        for &(link, joint) in &rig.order {
            if let Some(j) = joint {
                moving[link] = moving[rig.joints[j].parent] || on_path.contains(&j);
            }
        }
        let shapes = rig.links.iter().enumerate().filter(|(l, _)| moving[*l]).flat_map(|(l, link)| link.shapes.iter().filter_map(move |s| parry_shape(s).map(|(p, sh)| (l, p, sh)))).collect();
        let reach = options.reach.unwrap_or(if rig.dof_count() >= 5 { RigReach::Exact } else { RigReach::Nearest });
        Self { rig, shapes, reach, options }
    }

    /// The rig.
    pub fn rig(&self) -> &Rig {
        &self.rig
    }

    /// What happens to a pose the rig does not reach exactly.
    pub fn reach(&self) -> RigReach {
        self.reach
    }

    /// The options it was made with.
    pub fn options(&self) -> &RigConstraintOptions {
        &self.options
    }

    /// The pose the camera takes when asked for `pose` (`pose` itself, or the closest
    /// reachable one under [`RigReach::Nearest`]) and the joints there, solved from
    /// `from` (the current joints) first. Only the kinematics: see [`RigConstraint::check`].
    pub fn solve(&self, pose: &Pose5, from: Option<&[f32]>) -> Result<(Pose5, Vec<f32>), Invalid> {
        let target = IkTarget { pose: *pose, level: self.options.level };
        match self.rig.solve(&target, from, &self.options.ik) {
            Ok(s) => Ok((*pose, s.q)),
            Err(u) if self.reach == RigReach::Nearest && u.closest.len() == self.rig.dof_count() => {
                let (reached, roll) = self.rig.camera_pose(&u.closest);
                if self.options.level && roll.abs() > self.options.ik.angle_tolerance_rad {
                    return Err(Invalid::Unreachable);
                }
                Ok((reached, u.closest))
            }
            Err(_) => Err(Invalid::Unreachable),
        }
    }

    /// True when no moving link at joints `q` is inside or touches `world`'s geometry.
    pub fn links_clear(&self, world: &CollisionWorld, q: &[f32]) -> bool {
        if self.shapes.is_empty() {
            return true;
        }
        let links = self.rig.link_transforms(q);
        self.shapes.iter().all(|(l, local, shape)| !world.shape_intersects(&(to_pose(&links[*l]) * *local), shape.as_ref()))
    }

    /// Checks the camera at joints `q`: within the joint limits, inside the domain, clear
    /// of surfaces, links clear.
    pub fn check_joints(&self, world: &CollisionWorld, q: &[f32]) -> Result<Pose5, Invalid> {
        if !self.rig.within_limits(q) {
            return Err(Invalid::Unreachable);
        }
        let (pose, _) = self.rig.camera_pose(q);
        world.check_point(pose.position)?;
        if !self.links_clear(world, q) {
            return Err(Invalid::RigCollides);
        }
        Ok(pose)
    }

    /// Checks the straight joint-space move `from → to`: at every
    /// [`RigConstraintOptions::check_step`] of joint change, the camera stays valid (and
    /// crosses no surface between checks) and the links stay clear. The end is checked too.
    /// With [`RigConstraintOptions::step_time_s`], no joint may need more than its
    /// velocity limit for the move.
    pub fn check_move(&self, world: &CollisionWorld, from: &[f32], to: &[f32]) -> Result<(), Invalid> {
        if let Some(seconds) = self.options.step_time_s {
            if self.rig.dofs().iter().zip(from.iter().zip(to)).any(|(j, (a, b))| (b - a).abs() > j.velocity * seconds) {
                return Err(Invalid::TooFast);
            }
        }
        let largest = from.iter().zip(to).fold(0.0f32, |m, (a, b)| m.max((b - a).abs()));
        let steps = ((largest / self.options.check_step.max(1e-4)).ceil() as usize).clamp(1, 10_000);
        let mut previous = self.rig.camera_pose(from).0.position;
        let mut q = from.to_vec();
        for i in 1..=steps {
            let s = i as f32 / steps as f32;
            for ((v, a), b) in q.iter_mut().zip(from).zip(to) {
                *v = a + (b - a) * s;
            }
            let pose = self.check_joints(world, &q)?;
            if world.segment_hits(previous, pose.position) {
                return Err(Invalid::CrossesGeometry);
            }
            previous = pose.position;
        }
        Ok(())
    }

    /// A random valid camera pose of the rig and its joints: joint values drawn within
    /// the limits (continuous joints within ±π), leveled when the options ask, checked
    /// against `world` and the pitch limit `max_pitch` (radians). `None` after `tries`.
    pub fn sample(&self, world: &CollisionWorld, max_pitch: f32, seed: u64, tries: usize) -> Option<(Pose5, Vec<f32>)> {
        let mut rng = SplitMix64::new(seed);
        let limits: Vec<(f32, f32)> = self.rig.dofs().iter().map(|j| match j.kind {
            JointKind::Continuous => (-std::f32::consts::PI, std::f32::consts::PI),
            _ => (j.lower.max(-std::f32::consts::PI), j.upper.min(std::f32::consts::PI)),
        }).collect();
        (0..tries).find_map(|_| {
            let mut q: Vec<f32> = limits.iter().map(|&(lo, hi)| lo + (hi - lo) * rng.unit()).collect();
            let (drawn, roll) = self.rig.camera_pose(&q);
            if self.options.level && roll.abs() > self.options.ik.angle_tolerance_rad {
                // Level the drawn view: the same position and direction without roll.
                q = self.rig.solve(&IkTarget { pose: drawn, level: true }, Some(&q), &IkOptions { restarts: 0, ..self.options.ik }).ok()?.q;
            }
            let pose = self.check_joints(world, &q).ok()?;
            (pose.pitch.abs() <= max_pitch).then_some((pose, q))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collide::tests::room_with_cabinet;
    use crate::rig::{CameraConvention, RigBase, RigJoint, RigLink};

    /// A slider on a rail along world +X at `height` m: its link carries a vertical
    /// cylinder (URDF +Z, world +Y) of `length` m, and the camera 0.5 m above it.
    pub(crate) fn slider(height: f32, length: f32) -> Rig {
        let links = vec![
            RigLink { name: "rail".into(), shapes: vec![] },
            RigLink { name: "carriage".into(), shapes: vec![LinkShape::Cylinder { origin: Affine3A::IDENTITY, radius: 0.05, length }] },
            RigLink { name: "camera".into(), shapes: vec![] },
        ];
        let joints = vec![
            RigJoint { name: "slide".into(), kind: JointKind::Prismatic, parent: 0, child: 1, origin: Affine3A::IDENTITY, axis: Vec3::X, lower: 0.0, upper: 4.0, velocity: 1.0 },
            RigJoint { name: "mount".into(), kind: JointKind::Fixed, parent: 1, child: 2, origin: Affine3A::from_translation(Vec3::new(0.0, 0.0, 0.5)), axis: Vec3::Z, lower: 0.0, upper: 0.0, velocity: f32::INFINITY },
        ];
        // The rail starts at x = −2.5, z = 0.5 (through the cabinet's middle).
        Rig::new("slider", links, joints, "camera", CameraConvention::XForward, RigBase { position: Vec3::new(-2.5, height, 0.5), yaw: 0.0 }).unwrap()
    }

    #[test]
    fn moving_links_collide_with_the_scene_by_their_true_shape() {
        let world = CollisionWorld::new(&room_with_cabinet()).unwrap();
        // At 1.15 m over the 1 m cabinet: a 0.4 m vertical cylinder reaches down to
        // 0.95 m (into the cabinet), a 0.2 m one to 1.05 m (clear). A cylinder lying
        // along X or Z (the wrong axis) would clear the top either way.
        let long = RigConstraint::new(slider(1.15, 0.4), RigConstraintOptions::default());
        let short = RigConstraint::new(slider(1.15, 0.2), RigConstraintOptions::default());
        let over_cabinet = [3.0]; // x = 0.5
        let beside = [1.0]; // x = −1.5
        assert_eq!(long.check_joints(&world, &over_cabinet), Err(Invalid::RigCollides));
        assert!(short.check_joints(&world, &over_cabinet).is_ok());
        assert!(long.check_joints(&world, &beside).is_ok());
        // Outside the joint's limits: not a pose the rig takes.
        assert_eq!(long.check_joints(&world, &[4.5]), Err(Invalid::Unreachable));
        // Moving across the cabinet: the long carriage hits it on the way, the short
        // one passes over.
        assert_eq!(long.check_move(&world, &beside, &[4.0]), Err(Invalid::RigCollides));
        assert_eq!(short.check_move(&world, &beside, &[4.0]), Ok(()));
        // A step of 0.1 s allows 0.1 m at 1 m/s.
        let timed = RigConstraint::new(slider(1.15, 0.2), RigConstraintOptions { step_time_s: Some(0.1), ..RigConstraintOptions::default() });
        assert_eq!(timed.check_move(&world, &beside, &[1.5]), Err(Invalid::TooFast));
        assert_eq!(timed.check_move(&world, &beside, &[1.09]), Ok(()));
        // A one-joint rig follows the nearest reachable pose: asked for a view off
        // the rail, it slides to the closest point and keeps the view direction.
        assert_eq!(long.reach(), RigReach::Nearest);
        let wanted = Pose5::new(Vec3::new(-1.0, 1.9, 0.9), -std::f32::consts::FRAC_PI_2, 0.0);
        let (reached, q) = long.solve(&wanted, Some(&beside)).unwrap();
        assert!((q[0] - 1.5).abs() < 0.01 && (reached.position - Vec3::new(-1.0, 1.65, 0.5)).length() < 0.01, "{q:?} {reached:?}");
    }

    #[test]
    fn a_tour_too_fast_for_the_rig_is_slowed_down_and_keeps_its_frame_rate() {
        use crate::plan::rig_path::follow;
        use crate::plan::Interpolation;
        let world = CollisionWorld::new(&room_with_cabinet()).unwrap();
        let rig = RigConstraint::new(slider(1.15, 0.2), RigConstraintOptions::default());
        // 1 m there and back in 0.5 s: 4 m/s on a 1 m/s slide.
        let keys = vec![vec![1.0], vec![2.0], vec![1.0]];
        for interpolation in [Interpolation::Linear, Interpolation::Smooth] {
            let path = follow(&rig, &world, &keys, interpolation, 9, 0.5);
            let track = &path.track;
            assert!(track.retimed() && track.limiting_joint.as_deref() == Some("slide"), "{interpolation:?}");
            assert!(track.duration_s >= 2.0 && track.duration_s < 2.0 * 1.6, "{interpolation:?}: {}", track.duration_s);
            // As many frames per second as asked (20 frames over 0.5 s: 38 fps).
            let fps = (path.poses.len() - 1) as f32 / track.duration_s;
            assert!((fps - 20.0 / 0.5).abs() < 2.0, "{interpolation:?}: {fps} fps");
            assert_eq!(path.poses.len(), 2 * (path.frames_between + 1) + 1);
            let dt = track.duration_s / (path.poses.len() - 1) as f32;
            for w in track.frames.windows(2) {
                assert!((w[1][0] - w[0][0]).abs() / dt <= 1.0 + 1e-4, "{interpolation:?}: {w:?}");
            }
            assert!(track.peak_velocity[0] <= 1.0 + 1e-4 && track.peak_velocity[0] > 0.9);
            // The keyframes stay where they were, the camera is the rig's.
            assert_eq!(track.frames[path.frames_between + 1], vec![2.0]);
            assert!((path.poses[0].position - rig.rig().camera_pose(&[1.0]).0.position).length() < 1e-6);
            assert!(track.blocked_frames.is_empty());
        }
        // Slow enough already: untouched.
        let path = follow(&rig, &world, &keys, Interpolation::Linear, 9, 10.0);
        assert!(!path.track.retimed() && path.frames_between == 9 && path.track.duration_s == 10.0);
    }
}
