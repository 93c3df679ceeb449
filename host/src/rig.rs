//! The camera rig of a tour or shot request (docs/architecture.md § Rigs): which URDF
//! files, where the rig stands, which link carries the camera. Every front end fills a
//! [`RigSpec`]; loading and checking it is written here once.

use std::collections::BTreeMap;
use std::path::PathBuf;

use gait_importers::urdf::{load_rig, Attachment, RigOptions};
use gait_runtime::rig::{Rig, RigBase, RigConstraint, RigConstraintOptions};
use glam::{Affine3A, Vec3};

use crate::HostError;

/// A rig for a request: `urdf` with the `attach` files mounted in order, each on the
/// deepest link so far (an arm's flange), standing at `base`.
#[derive(Clone, Debug, PartialEq)]
pub struct RigSpec {
    /// The rig's URDF file.
    pub urdf: PathBuf,
    /// URDF files mounted on it (a camera on an arm), in order. Default none.
    pub attach: Vec<PathBuf>,
    /// Where the rig's root link stands in the scene: position in meters (+Y up) and yaw
    /// in radians about +Y (0: the rig's +X along the scene's +X). Default the origin.
    pub base_position: [f32; 3],
    /// The base's yaw, radians.
    pub base_yaw: f32,
    /// The link that carries the camera. Default: a `*color_optical_frame`, else any
    /// `*_optical_frame`, else the deepest link.
    pub camera_link: Option<String>,
    /// `package://NAME/…` → the folder of package NAME. Default empty.
    pub packages: BTreeMap<String, PathBuf>,
}

impl RigSpec {
    /// A rig from one file standing at the origin.
    pub fn new(urdf: impl Into<PathBuf>) -> Self {
        Self { urdf: urdf.into(), attach: Vec::new(), base_position: [0.0; 3], base_yaw: 0.0, camera_link: None, packages: BTreeMap::new() }
    }

    /// Largest distance of a rig's base from the scene's origin, meters.
    pub const MAX_BASE_DISTANCE_M: f32 = 100_000.0;
    /// Most URDF files mounted on one rig.
    pub const MAX_ATTACHMENTS: usize = 64;
    /// Most entries of the package map.
    pub const MAX_PACKAGES: usize = 64;

    /// Reads and checks the rig: the files exist and describe one tree, the camera link is
    /// one of its links, the base is finite.
    pub fn load(&self) -> Result<Rig, HostError> {
        let [x, y, z] = self.base_position;
        if !(self.base_position.iter().all(|v| v.is_finite()) && self.base_yaw.is_finite()) {
            return Err(HostError::argument("rig_base", format!("({x}, {y}, {z}) m, yaw {} rad is not finite", self.base_yaw)));
        }
        if Vec3::new(x, y, z).length() > Self::MAX_BASE_DISTANCE_M {
            return Err(HostError::out_of_range("rig_base", format!("({x}, {y}, {z}) m"), format!("within {} m of the origin", Self::MAX_BASE_DISTANCE_M)));
        }
        if self.attach.len() > Self::MAX_ATTACHMENTS {
            return Err(HostError::out_of_range("rig_attach", format!("{} files", self.attach.len()), format!("at most {}", Self::MAX_ATTACHMENTS)));
        }
        if self.packages.len() > Self::MAX_PACKAGES {
            return Err(HostError::out_of_range("rig_packages", format!("{} packages", self.packages.len()), format!("at most {}", Self::MAX_PACKAGES)));
        }
        let options = RigOptions {
            camera_link: self.camera_link.clone(),
            camera: None,
            base: Some(RigBase { position: Vec3::new(x, y, z), yaw: self.base_yaw }),
            packages: self.packages.clone(),
            attach: self.attach.iter().map(|path| Attachment { path: path.clone(), parent_link: None, origin: Affine3A::IDENTITY }).collect(),
        };
        load_rig(&self.urdf, &options).map_err(|e| HostError::argument("rig", e.to_string()))
    }

    /// The loaded rig as the constraint the planners check: the runtime's defaults, and
    /// for a tour `step_time_s`, the seconds one keyframe step lasts (moves the rig cannot
    /// make in that time are refused).
    pub fn constraint(&self, step_time_s: Option<f32>) -> Result<RigConstraint, HostError> {
        Ok(RigConstraint::new(self.load()?, RigConstraintOptions { step_time_s, ..RigConstraintOptions::default() }))
    }
}
