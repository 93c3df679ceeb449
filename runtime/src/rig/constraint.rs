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
