//! Camera rigs: a tree of links joined by joints, with a camera on one link
//! (docs/architecture.md § Rigs). A rig answers where its camera is for given joint
//! values (forward kinematics, [`Rig::camera_transform`]), which joint values put the
//! camera at a wanted pose (inverse kinematics, [`Rig::solve`]), and whether a pose can be
//! reached at all. Tours constrained to a rig build on these answers.
//!
//! Frames. A rig is described in its own frame, as URDF is: right-handed, **+Z up**,
//! meters, radians. [`RigBase`] places that frame in the world (+Y up): the rig's +Z
//! becomes world +Y and its +X turns by the base's yaw about world +Y (yaw 0: rig +X
//! along world +X). The camera looks along its link's +Z with +Y down
//! ([`CameraConvention::Optical`], ROS optical frames such as the RealSense's
//! `*_optical_frame`) or along its link's +X with +Z up ([`CameraConvention::XForward`],
//! ROS body frames, REP 103).
//!
//! Joint values `q` hold one value per movable joint on the path from the root link to
//! the camera link, root first ([`Rig::dofs`]): radians for revolute and continuous
//! joints, meters for prismatic ones. Movable joints off that path stay at 0.

mod constraint;
mod ik;

pub use constraint::{RigConstraint, RigConstraintOptions, RigReach};
pub use ik::{view_angle, IkOptions, IkSolution, IkTarget, Unreachable};

use glam::{Affine3A, Quat, Vec3, Vec3A};

use crate::camera::Pose5;

/// How a joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Turns about its axis within [lower, upper] radians.
    Revolute,
    /// Turns about its axis without limits.
    Continuous,
    /// Slides along its axis within [lower, upper] meters.
    Prismatic,
    /// Does not move.
    Fixed,
}

/// A joint: its child link sits at `origin · motion(q)` in its parent link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct RigJoint {
    /// Its name in the rig description.
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// Index of the parent link in [`Rig::links`].
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// The joint frame in the parent link's frame (meters), at q = 0.
    pub origin: Affine3A,
    /// Unit axis of motion in the joint frame.
    pub axis: Vec3,
    /// Lowest value (rad or m; −∞ for a continuous joint).
    pub lower: f32,
    /// Highest value (rad or m; +∞ for a continuous joint).
    pub upper: f32,
    /// Largest speed (rad/s or m/s; +∞ when the description gives none).
    pub velocity: f32,
}

impl RigJoint {
    /// Whether it moves.
    pub fn is_movable(&self) -> bool {
        self.kind != JointKind::Fixed
    }

    /// `value` clamped into the joint's limits.
    pub fn clamp(&self, value: f32) -> f32 {
        if self.kind == JointKind::Continuous { value } else { value.clamp(self.lower, self.upper) }
    }

    /// The child frame relative to the joint frame for joint value `q`.
    fn motion(&self, q: f32) -> Affine3A {
        match self.kind {
            JointKind::Revolute | JointKind::Continuous => Affine3A::from_quat(Quat::from_axis_angle(self.axis, q)),
            JointKind::Prismatic => Affine3A::from_translation(self.axis * q),
            JointKind::Fixed => Affine3A::IDENTITY,
        }
    }
}

/// A collision shape of a link, in the link's frame (meters).
#[derive(Clone, Debug, PartialEq)]
pub enum LinkShape {
    /// A box with these half extents, centered at `origin`.
    Box { origin: Affine3A, half_extents: Vec3 },
    /// A cylinder along `origin`'s +Z.
    Cylinder { origin: Affine3A, radius: f32, length: f32 },
    /// A sphere centered at `origin`.
    Sphere { origin: Affine3A, radius: f32 },
    /// A triangle mesh.
    Mesh { origin: Affine3A, positions: Vec<Vec3>, indices: Vec<u32> },
}

/// A link: a rigid body of the rig.
#[derive(Clone, Debug, PartialEq)]
pub struct RigLink {
    /// Its name in the rig description.
    pub name: String,
    /// Its collision shapes.
    pub shapes: Vec<LinkShape>,
}

/// Which axes of the camera link are the view direction and up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraConvention {
    /// +Z forward, +X right, +Y down (ROS camera optical frames).
    Optical,
    /// +X forward, +Y left, +Z up (ROS body frames, REP 103; a tool flange).
    XForward,
}

impl CameraConvention {
    /// The view direction and the up direction in the link's frame.
    pub fn axes(self) -> (Vec3, Vec3) {
        match self {
            CameraConvention::Optical => (Vec3::Z, Vec3::NEG_Y),
            CameraConvention::XForward => (Vec3::X, Vec3::Z),
        }
    }
}

/// Where a rig stands in the world: its root link's frame at `position` (meters, +Y
/// up), turned by `yaw` radians about world +Y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigBase {
    /// World position of the root link's origin (meters).
    pub position: Vec3,
    /// Turn about world +Y (radians; 0: the rig's +X along world +X).
    pub yaw: f32,
}

impl RigBase {
    /// World from rig frame: the rig's +Z up becomes world +Y up.
    pub fn transform(&self) -> Affine3A {
        // Rig (x, y, z) → world (x, z, −y): a −90° turn about X.
        let z_up_to_y_up = Affine3A::from_mat3(glam::Mat3::from_cols(Vec3::X, Vec3::NEG_Z, Vec3::Y));
        Affine3A::from_translation(self.position) * Affine3A::from_rotation_y(self.yaw) * z_up_to_y_up
    }
}

/// Why a rig description cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    /// A joint names a link the rig does not have.
    #[error("joint {joint:?} names link {link:?}, which the rig does not have")]
    UnknownLink { joint: String, link: String },
    /// No link of that name for the camera.
    #[error("camera link {0:?} is not a link of the rig (its links: {1})")]
    NoCameraLink(String, String),
    /// A link is the child of more than one joint, or the joints form a loop.
    #[error("link {0:?} is the child of more than one joint or lies on a loop; a rig must be a tree")]
    NotATree(String),
    /// The rig has no root (every link has a parent) or several.
    #[error("a rig needs exactly one root link (a link no joint moves), found {0}")]
    Roots(String),
    /// A movable joint's axis is zero or not finite.
    #[error("joint {0:?} has a zero or non-finite axis")]
    BadAxis(String),
    /// A joint's limits are not lower ≤ upper, or its speed is not positive.
    #[error("joint {joint:?}: {reason}")]
    BadLimits { joint: String, reason: String },
}

/// A camera rig (module documentation for its frames and units).
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    /// Its name.
    pub name: String,
    /// Its links; `root` is the one no joint moves.
    pub links: Vec<RigLink>,
    /// Its joints.
    pub joints: Vec<RigJoint>,
    /// Where it stands.
    pub base: RigBase,
    /// Which axes of the camera link look and point up.
    pub camera: CameraConvention,
    root: usize,
    camera_link: usize,
    /// Joints from the root to the camera link, in order.
    chain: Vec<usize>,
    /// Links in an order where a parent comes before its children, with the joint that
    /// moves each (none for the root).
    order: Vec<(usize, Option<usize>)>,
}

impl Rig {
    /// A rig from its links and joints, checked: a tree with one root, known links,
    /// usable axes and limits; the camera on link `camera_link`.
    pub fn new(name: impl Into<String>, links: Vec<RigLink>, joints: Vec<RigJoint>, camera_link: &str, camera: CameraConvention, base: RigBase) -> Result<Self, RigError> {
        let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
        for (j, joint) in joints.iter().enumerate() {
            for link in [joint.parent, joint.child] {
                if link >= links.len() {
                    return Err(RigError::UnknownLink { joint: joint.name.clone(), link: format!("#{link}") });
                }
            }
            if parent_joint[joint.child].replace(j).is_some() || joint.child == joint.parent {
                return Err(RigError::NotATree(links[joint.child].name.clone()));
            }
            if joint.is_movable() && !(joint.axis.is_finite() && joint.axis.length() > 1e-6) {
                return Err(RigError::BadAxis(joint.name.clone()));
            }
            if matches!(joint.kind, JointKind::Revolute | JointKind::Prismatic) && !(joint.lower <= joint.upper) {
                return Err(RigError::BadLimits { joint: joint.name.clone(), reason: format!("lower limit {} is above upper limit {}", joint.lower, joint.upper) });
            }
            if joint.is_movable() && !(joint.velocity > 0.0) {
                return Err(RigError::BadLimits { joint: joint.name.clone(), reason: format!("velocity limit {} is not positive", joint.velocity) });
            }
        }
        let roots: Vec<usize> = (0..links.len()).filter(|&l| parent_joint[l].is_none()).collect();
        if roots.len() != 1 {
            let names: Vec<&str> = roots.iter().map(|&l| links[l].name.as_str()).collect();
            return Err(RigError::Roots(if names.is_empty() { "none".into() } else { names.join(", ") }));
        }
        let root = roots[0];
        // Parents before children; a link never reached from the root lies on a loop.
        let mut order = vec![(root, None)];
        let mut i = 0;
        while i < order.len() {
            let link = order[i].0;
            for (j, joint) in joints.iter().enumerate().filter(|(_, jt)| jt.parent == link) {
                order.push((joint.child, Some(j)));
            }
            i += 1;
        }
        if let Some(l) = (0..links.len()).find(|l| !order.iter().any(|(o, _)| o == l)) {
            return Err(RigError::NotATree(links[l].name.clone()));
        }
        let camera_index = links.iter().position(|l| l.name == camera_link).ok_or_else(|| RigError::NoCameraLink(camera_link.to_string(), links.iter().map(|l| l.name.as_str()).collect::<Vec<_>>().join(", ")))?;
        let mut chain = Vec::new();
        let mut at = camera_index;
        while let Some(j) = parent_joint[at] {
            chain.push(j);
            at = joints[j].parent;
        }
        chain.reverse();
        let joints = joints.into_iter().map(|j| RigJoint { axis: j.axis.normalize_or_zero(), ..j }).collect();
        Ok(Self { name: name.into(), links, joints, base, camera, root, camera_link: camera_index, chain, order })
    }

    /// The movable joints on the path from the root to the camera, root first: what the
    /// entries of `q` drive.
    pub fn dofs(&self) -> Vec<&RigJoint> {
        self.chain.iter().map(|&j| &self.joints[j]).filter(|j| j.is_movable()).collect()
    }

    /// Number of entries of `q`.
    pub fn dof_count(&self) -> usize {
        self.chain.iter().filter(|&&j| self.joints[j].is_movable()).count()
    }

    /// The camera link's name.
    pub fn camera_link(&self) -> &str {
        &self.links[self.camera_link].name
    }

    /// The root link's name.
    pub fn root_link(&self) -> &str {
        &self.links[self.root].name
    }

    /// `q` with every entry clamped into its joint's limits.
    pub fn clamp(&self, q: &mut [f32]) {
        for (v, joint) in q.iter_mut().zip(self.dofs()) {
            *v = joint.clamp(*v);
        }
    }

    /// Whether every entry of `q` is finite and within its joint's limits.
    pub fn within_limits(&self, q: &[f32]) -> bool {
        q.len() == self.dof_count() && q.iter().zip(self.dofs()).all(|(&v, j)| v.is_finite() && j.clamp(v) == v)
    }

    /// The value of each joint (0 for movable joints off the camera's path).
    fn joint_values(&self, q: &[f32]) -> Vec<f32> {
        let mut values = vec![0.0; self.joints.len()];
        let mut next = q.iter();
        for &j in &self.chain {
            if self.joints[j].is_movable() {
                values[j] = next.next().copied().unwrap_or(0.0);
            }
        }
        values
    }

    /// The world transform of every link for joint values `q` (forward kinematics).
    pub fn link_transforms(&self, q: &[f32]) -> Vec<Affine3A> {
        let values = self.joint_values(q);
        let mut out = vec![Affine3A::IDENTITY; self.links.len()];
        for &(link, joint) in &self.order {
            out[link] = match joint {
                None => self.base.transform(),
                Some(j) => {
                    let jt = &self.joints[j];
                    out[jt.parent] * jt.origin * jt.motion(values[j])
                }
            };
        }
        out
    }

    /// The camera link's world transform for `q`, walking the camera's path only.
    pub fn camera_transform(&self, q: &[f32]) -> Affine3A {
        self.chain_transforms(q).last().map_or_else(|| self.base.transform(), |(t, _)| *t)
    }

    /// For each joint on the camera's path: the child link's world transform, and the
    /// joint frame's world transform (at the joint's value).
    fn chain_transforms(&self, q: &[f32]) -> Vec<(Affine3A, Affine3A)> {
        let mut at = self.base.transform();
        let mut next = q.iter();
        let mut out = Vec::with_capacity(self.chain.len());
        for &j in &self.chain {
            let jt = &self.joints[j];
            let frame = at * jt.origin;
            let value = if jt.is_movable() { next.next().copied().unwrap_or(0.0) } else { 0.0 };
            at = frame * jt.motion(value);
            out.push((at, frame));
        }
        out
    }

    /// The camera's pose for `q`: position, yaw and pitch of its view direction, and its
    /// roll (radians, positive when the camera's up leans to its right).
    pub fn camera_pose(&self, q: &[f32]) -> (Pose5, f32) {
        camera_pose_of(&self.camera_transform(q), self.camera)
    }
}

/// The pose and roll of a camera link at world transform `t`.
pub fn camera_pose_of(t: &Affine3A, camera: CameraConvention) -> (Pose5, f32) {
    let (forward, up) = camera.axes();
    let m = t.matrix3;
    let f = (m * Vec3A::from(forward)).normalize();
    let u = (m * Vec3A::from(up)).normalize();
    let position = Vec3::from(t.translation);
    let pose = Pose5::looking_along(position, f.into()).unwrap_or(Pose5::new(position, 0.0, 0.0));
    // Roll: the camera's up against the up a level camera with the same view has.
    let right = f.cross(Vec3A::Y).normalize_or_zero();
    let level_up = right.cross(f);
    let roll = if right == Vec3A::ZERO { 0.0 } else { u.dot(right).atan2(u.dot(level_up)) };
    (pose, roll)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_PI_2;

    fn link(name: &str) -> RigLink {
        RigLink { name: name.into(), shapes: vec![] }
    }

    fn joint(name: &str, kind: JointKind, parent: usize, child: usize, origin: Vec3, axis: Vec3) -> RigJoint {
        RigJoint { name: name.into(), kind, parent, child, origin: Affine3A::from_translation(origin), axis, lower: -3.0, upper: 3.0, velocity: 1.0 }
    }

    /// A pan (about rig Z) and tilt (about rig Y) head 1 m up, camera 0.1 m ahead on X.
    pub(super) fn pan_tilt(base: RigBase) -> Rig {
        let links = vec![link("base"), link("pan"), link("tilt"), link("camera")];
        let joints = vec![
            joint("pan", JointKind::Revolute, 0, 1, Vec3::new(0.0, 0.0, 1.0), Vec3::Z),
            joint("tilt", JointKind::Revolute, 1, 2, Vec3::ZERO, Vec3::Y),
            joint("mount", JointKind::Fixed, 2, 3, Vec3::new(0.1, 0.0, 0.0), Vec3::Z),
        ];
        Rig::new("head", links, joints, "camera", CameraConvention::XForward, base).unwrap()
    }

    #[test]
    fn forward_kinematics_matches_a_hand_computation() {
        let rig = pan_tilt(RigBase { position: Vec3::new(1.0, 0.0, 2.0), yaw: 0.0 });
        assert_eq!(rig.dof_count(), 2);
        // q = 0: the camera 1 m up (world +Y) and 0.1 m along world +X, looking along +X.
        let (pose, roll) = rig.camera_pose(&[0.0, 0.0]);
        assert!((pose.position - Vec3::new(1.1, 1.0, 2.0)).length() < 1e-6, "{pose:?}");
        assert!((pose.yaw + FRAC_PI_2).abs() < 1e-6 && pose.pitch.abs() < 1e-6 && roll.abs() < 1e-6, "+X is yaw −90°: {pose:?}");
        // Pan +90° about rig +Z (world +Y): the camera swings to rig +Y = world −Z.
        let (pose, _) = rig.camera_pose(&[FRAC_PI_2, 0.0]);
        assert!((pose.position - Vec3::new(1.0, 1.0, 1.9)).length() < 1e-6, "{pose:?}");
        assert!(pose.yaw.abs() < 1e-6, "looking along world −Z is yaw 0: {pose:?}");
        // Tilt +30° about rig +Y pitches +X down (right-hand rule): pitch −30°.
        let (pose, _) = rig.camera_pose(&[0.0, 30f32.to_radians()]);
        assert!((pose.pitch + 30f32.to_radians()).abs() < 1e-6, "{pose:?}");
        assert!((pose.position - Vec3::new(1.0 + 0.1 * 30f32.to_radians().cos(), 1.0 - 0.1 * 30f32.to_radians().sin(), 2.0)).length() < 1e-6);
        // The base's yaw turns everything about world +Y.
        let turned = pan_tilt(RigBase { position: Vec3::ZERO, yaw: FRAC_PI_2 });
        let (pose, _) = turned.camera_pose(&[0.0, 0.0]);
        assert!((pose.position - Vec3::new(0.0, 1.0, -0.1)).length() < 1e-6, "{pose:?}");
        // Every link's transform agrees with the camera's path.
        let all = rig.link_transforms(&[0.4, -0.2]);
        assert!((Vec3::from(all[3].translation) - Vec3::from(rig.camera_transform(&[0.4, -0.2]).translation)).length() < 1e-6);
    }

    #[test]
    fn bad_descriptions_are_refused() {
        let base = RigBase { position: Vec3::ZERO, yaw: 0.0 };
        let links = || vec![link("a"), link("b"), link("c")];
        let two_parents = vec![joint("j1", JointKind::Fixed, 0, 2, Vec3::ZERO, Vec3::Z), joint("j2", JointKind::Fixed, 1, 2, Vec3::ZERO, Vec3::Z)];
        assert!(matches!(Rig::new("r", links(), two_parents, "c", CameraConvention::Optical, base), Err(RigError::NotATree(l)) if l == "c"));
        let cycle = vec![joint("j1", JointKind::Fixed, 1, 2, Vec3::ZERO, Vec3::Z), joint("j2", JointKind::Fixed, 2, 1, Vec3::ZERO, Vec3::Z)];
        assert!(matches!(Rig::new("r", links(), cycle, "c", CameraConvention::Optical, base), Err(RigError::NotATree(_))));
        let ok = vec![joint("j1", JointKind::Revolute, 0, 1, Vec3::ZERO, Vec3::Z), joint("j2", JointKind::Fixed, 1, 2, Vec3::ZERO, Vec3::Z)];
        let e = Rig::new("r", links(), ok.clone(), "lens", CameraConvention::Optical, base).unwrap_err();
        assert!(e.to_string().contains("\"lens\" is not a link") && e.to_string().contains("a, b, c"), "{e}");
        let mut zero_axis = ok.clone();
        zero_axis[0].axis = Vec3::ZERO;
        assert_eq!(Rig::new("r", links(), zero_axis, "c", CameraConvention::Optical, base).unwrap_err(), RigError::BadAxis("j1".into()));
        let mut inverted = ok;
        inverted[0].lower = 1.0;
        inverted[0].upper = -1.0;
        assert!(matches!(Rig::new("r", links(), inverted, "c", CameraConvention::Optical, base), Err(RigError::BadLimits { .. })));
    }
}
