//! URDF camera rigs in, through `urdf-rs`, as a runtime [`Rig`] (docs/architecture.md
//! § Rigs): links, revolute / continuous / prismatic / fixed joints with their limits,
//! collision geometry (box, cylinder, sphere, and meshes in the formats this crate reads:
//! glTF, USD, STL, OBJ, PLY, COLLADA), several descriptions composed (a camera's URDF
//! mounted on an arm's flange), `package://NAME/…` URIs resolved through a package map as ROS and Drake resolve them.
//!
//! URDF is +Z up in meters and radians, as a [`Rig`]'s own frame; [`RigBase`] stands it
//! in the world.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use gait_runtime::rig::{CameraConvention, JointKind, LinkShape, Rig, RigBase, RigError, RigJoint, RigLink};
use gait_runtime::{SourceFrame, UpAxis};
use glam::{Affine3A, EulerRot, Quat, Vec3};

/// The frame of a link's coordinates, in which frameless mesh files are read.
const LINK_FRAME: SourceFrame = SourceFrame { up_axis: UpAxis::Z, meters_per_unit: 1.0 };

/// How to read a rig.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RigOptions {
    /// The link the camera sits on. Default: a link named `*color_optical_frame`, else any
    /// `*_optical_frame`, else the deepest link of the rig (the tip of its longest chain).
    pub camera_link: Option<String>,
    /// Which axes of the camera link look and point up. Default: optical (+Z forward,
    /// +Y down) for a link named `*_optical_frame`, else +X forward, +Z up (REP 103).
    pub camera: Option<CameraConvention>,
    /// Where the rig stands in the world.
    pub base: Option<RigBase>,
    /// `package://NAME/…` → the folder of package NAME.
    pub packages: BTreeMap<String, PathBuf>,
    /// Descriptions mounted on this one, in order (each may mount on the links of the
    /// ones before it).
    pub attach: Vec<Attachment>,
}

/// A URDF mounted on a link of the rig: its root link is fixed to `parent_link`.
#[derive(Clone, Debug, PartialEq)]
pub struct Attachment {
    /// The URDF file.
    pub path: PathBuf,
    /// The link it is mounted on. Default: the deepest link of the rig so far (an arm's
    /// flange).
    pub parent_link: Option<String>,
    /// Its root link's frame in the parent link's frame (meters). Default identity.
    pub origin: Affine3A,
}

/// Why a rig could not be read. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum UrdfError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a URDF urdf-rs understands.
    #[error("{}: not a valid URDF: {reason}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// A joint of a type a camera rig cannot use.
    #[error("{}: joint {joint:?} is of type {kind}; a rig takes revolute, continuous, prismatic and fixed joints", path.display())]
    JointType {
        /// The file.
        path: PathBuf,
        /// The joint.
        joint: String,
        /// Its type as written.
        kind: String,
    },
    /// A link's collision mesh could not be used.
    #[error("{}: link {link:?}: collision mesh {uri:?}: {reason}", path.display())]
    Mesh {
        /// The file.
        path: PathBuf,
        /// The link.
        link: String,
        /// The mesh's filename as written.
        uri: String,
        /// Why.
        reason: String,
    },
    /// Two descriptions share a link name, or an attachment names a link the rig lacks.
    #[error("{}: {reason}", path.display())]
    Compose {
        /// The attached file.
        path: PathBuf,
        /// What clashes.
        reason: String,
    },
    /// The links and joints do not make a rig.
    #[error("{}: {source}", path.display())]
    Rig {
        /// The (first) file.
        path: PathBuf,
        /// Why.
        source: RigError,
    },
}

/// Largest URDF file read, bytes (a UR arm's description is about 20 kB; the limit keeps
/// `/dev/zero` or a mistaken path to a large file from filling the memory).
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// The text of the URDF file `path`, at most [`MAX_URDF_BYTES`].
fn read_text(path: &Path) -> Result<String, UrdfError> {
    use std::io::Read;
    let fail = |source| UrdfError::Read { path: path.to_path_buf(), source };
    let file = std::fs::File::open(path).map_err(fail)?;
    let mut bytes = Vec::new();
    file.take(MAX_URDF_BYTES + 1).read_to_end(&mut bytes).map_err(fail)?;
    if bytes.len() as u64 > MAX_URDF_BYTES {
        return Err(fail(std::io::Error::new(std::io::ErrorKind::InvalidData, format!("larger than {MAX_URDF_BYTES} bytes, the most a URDF may have"))));
    }
    String::from_utf8(bytes).map_err(|_| fail(std::io::Error::new(std::io::ErrorKind::InvalidData, "not UTF-8 text")))
}

/// Reads the rig in `path` with its attachments.
pub fn load_rig(path: &Path, options: &RigOptions) -> Result<Rig, UrdfError> {
    let text = read_text(path)?;
    rig_from_str(&text, path, options)
}

/// The rig described by `text`, as if read from `path` (named in messages; relative mesh
/// paths resolve beside it), with its attachments (read from their files).
pub fn rig_from_str(text: &str, path: &Path, options: &RigOptions) -> Result<Rig, UrdfError> {
    let mut links = Vec::new();
    let mut joints = Vec::new();
    let robot = parse(text, path)?;
    let name = robot.name.clone();
    add_robot(path, &robot, options, &mut links, &mut joints)?;
    for a in &options.attach {
        let attached = read(&a.path)?;
        let parent = match &a.parent_link {
            Some(l) => links.iter().position(|k: &RigLink| &k.name == l).ok_or_else(|| UrdfError::Compose { path: a.path.clone(), reason: format!("it is mounted on link {l:?}, which the rig does not have") })?,
            None => deepest_link(&links, &joints),
        };
        let first = links.len();
        add_robot(&a.path, &attached, options, &mut links, &mut joints)?;
        let root = (first..links.len()).find(|&l| !joints.iter().any(|j: &RigJoint| j.child == l)).ok_or_else(|| UrdfError::Compose { path: a.path.clone(), reason: "it has no root link".into() })?;
        joints.push(RigJoint { name: format!("{}_mount", attached.name), kind: JointKind::Fixed, parent, child: root, origin: a.origin, axis: Vec3::Z, lower: 0.0, upper: 0.0, velocity: f32::INFINITY });
    }
    let camera_link = match &options.camera_link {
        Some(l) => l.clone(),
        None => default_camera_link(&links, &joints),
    };
    let camera = options.camera.unwrap_or(if camera_link.ends_with("_optical_frame") { CameraConvention::Optical } else { CameraConvention::XForward });
    let base = options.base.unwrap_or(RigBase { position: Vec3::ZERO, yaw: 0.0 });
    Rig::new(name, links, joints, &camera_link, camera, base).map_err(|source| UrdfError::Rig { path: path.to_path_buf(), source })
}

fn read(path: &Path) -> Result<urdf_rs::Robot, UrdfError> {
    let text = read_text(path)?;
    parse(&text, path)
}

fn parse(text: &str, path: &Path) -> Result<urdf_rs::Robot, UrdfError> {
    urdf_rs::read_from_string(text).map_err(|e| UrdfError::Parse { path: path.to_path_buf(), reason: e.to_string() })
}

/// URDF's `rpy` (fixed axes X, then Y, then Z) and `xyz` as a transform.
fn pose(p: &urdf_rs::Pose) -> Affine3A {
    let [r, pi, y] = p.rpy.0.map(|v| v as f32);
    let t = Vec3::from(p.xyz.0.map(|v| v as f32));
    Affine3A::from_rotation_translation(Quat::from_euler(EulerRot::ZYX, y, pi, r), t)
}

fn add_robot(path: &Path, robot: &urdf_rs::Robot, options: &RigOptions, links: &mut Vec<RigLink>, joints: &mut Vec<RigJoint>) -> Result<(), UrdfError> {
    let first = links.len();
    for link in &robot.links {
        if links.iter().any(|l| l.name == link.name) {
            return Err(UrdfError::Compose { path: path.to_path_buf(), reason: format!("link {:?} is already a link of the rig", link.name) });
        }
        let shapes = link.collision.iter().map(|c| shape(path, &link.name, c, options)).collect::<Result<Vec<_>, _>>()?;
        links.push(RigLink { name: link.name.clone(), shapes });
    }
    let index = |joint: &str, name: &str| -> Result<usize, UrdfError> {
        (first..links.len()).find(|&l| links[l].name == name).ok_or_else(|| UrdfError::Rig { path: path.to_path_buf(), source: RigError::UnknownLink { joint: joint.into(), link: name.into() } })
    };
    for j in &robot.joints {
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            ref other => return Err(UrdfError::JointType { path: path.to_path_buf(), joint: j.name.clone(), kind: format!("{other:?}").to_lowercase() }),
        };
        let (lower, upper) = match kind {
            JointKind::Continuous => (f32::NEG_INFINITY, f32::INFINITY),
            _ => (j.limit.lower as f32, j.limit.upper as f32),
        };
        // A movable joint without a speed limit moves as fast as the tour asks.
        let velocity = if j.limit.velocity > 0.0 { j.limit.velocity as f32 } else { f32::INFINITY };
        joints.push(RigJoint {
            name: j.name.clone(),
            kind,
            parent: index(&j.name, &j.parent.link)?,
            child: index(&j.name, &j.child.link)?,
            origin: pose(&j.origin),
            axis: Vec3::from(j.axis.xyz.0.map(|v| v as f32)),
            lower,
            upper,
            velocity,
        });
    }
    Ok(())
}

fn shape(path: &Path, link: &str, c: &urdf_rs::Collision, options: &RigOptions) -> Result<LinkShape, UrdfError> {
    let origin = pose(&c.origin);
    Ok(match &c.geometry {
        urdf_rs::Geometry::Box { size } => LinkShape::Box { origin, half_extents: Vec3::from(size.0.map(|v| v as f32)) * 0.5 },
        urdf_rs::Geometry::Cylinder { radius, length } | urdf_rs::Geometry::Capsule { radius, length } => LinkShape::Cylinder { origin, radius: *radius as f32, length: *length as f32 },
        urdf_rs::Geometry::Sphere { radius } => LinkShape::Sphere { origin, radius: *radius as f32 },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let fail = |reason: String| UrdfError::Mesh { path: path.to_path_buf(), link: link.into(), uri: filename.clone(), reason };
            let file = resolve_uri(path, filename, &options.packages).map_err(fail)?;
            // STL, OBJ and PLY carry no frame: their coordinates are the link's own (+Z up,
            // meters), as ROS reads them; COLLADA's <unit> and <up_axis> still apply.
            let loaded = match crate::MeshFormat::of_path(&file) {
                Some(_) => crate::mesh_file::load_in_frame(&file, &crate::LoadOptions::default(), LINK_FRAME).map_err(crate::ImportError::from),
                None => crate::load_scene(&file.display().to_string()),
            };
            let scene = loaded.map_err(|e| fail(format!("{}: {e}", file.display())))?;
            let scale = Vec3::from(scale.as_ref().map_or([1.0; 3], |s| s.0).map(|v| v as f32));
            // Our importers return +Y-up meters; the link frame is URDF's +Z up.
            let y_up_to_z_up = glam::Mat3::from_cols(Vec3::X, Vec3::Z, Vec3::NEG_Y);
            let (mut positions, mut indices) = (Vec::new(), Vec::new());
            for mesh in &scene.meshes {
                let offset = positions.len() as u32;
                positions.extend(mesh.positions.iter().map(|&p| (y_up_to_z_up * p) * scale));
                indices.extend(mesh.indices.iter().map(|&i| i + offset));
            }
            LinkShape::Mesh { origin, positions, indices }
        }
    })
}

/// The file a mesh URI names: `package://NAME/rest` through `packages`, `file://PATH`,
/// or a path relative to the URDF's folder that stays inside it.
pub fn resolve_uri(urdf: &Path, uri: &str, packages: &BTreeMap<String, PathBuf>) -> Result<PathBuf, String> {
    let inside = |root: &Path, rest: &str| -> Result<PathBuf, String> {
        let rel = Path::new(rest);
        if rel.is_absolute() || rel.components().any(|c| matches!(c, Component::ParentDir)) {
            return Err(format!("{rest:?} leaves its folder"));
        }
        Ok(root.join(rel))
    };
    if let Some(rest) = uri.strip_prefix("package://") {
        let (name, rest) = rest.split_once('/').ok_or_else(|| "expected package://NAME/PATH".to_string())?;
        let root = packages.get(name).ok_or_else(|| format!("package {name:?} is not in the package map (give its folder: `--package {name}=FOLDER` on the command line, `packages` in Python, `package_names` / `package_folders` in C)"))?;
        inside(root, rest)
    } else if let Some(file) = uri.strip_prefix("file://") {
        Ok(PathBuf::from(file))
    } else {
        inside(urdf.parent().unwrap_or(Path::new(".")), uri)
    }
}

/// Depth of every link from its root (links on no chain: 0).
fn depths(links: &[RigLink], joints: &[RigJoint]) -> Vec<usize> {
    let mut depth = vec![0usize; links.len()];
    // Relax along the joints; a tree settles in at most `links.len()` passes.
    for _ in 0..links.len() {
        let mut changed = false;
        for j in joints {
            if j.child < depth.len() && j.parent < depth.len() && depth[j.child] < depth[j.parent] + 1 && depth[j.parent] < links.len() {
                depth[j.child] = depth[j.parent] + 1;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    depth
}

/// The deepest link (the first of the deepest, in file order).
fn deepest_link(links: &[RigLink], joints: &[RigJoint]) -> usize {
    let d = depths(links, joints);
    (0..links.len()).fold(0, |best, l| if d[l] > d[best] { l } else { best })
}

fn default_camera_link(links: &[RigLink], joints: &[RigJoint]) -> String {
    let optical: Vec<&RigLink> = links.iter().filter(|l| l.name.ends_with("_optical_frame")).collect();
    if let Some(l) = optical.iter().find(|l| l.name.ends_with("color_optical_frame")).or(optical.first()) {
        return l.name.clone();
    }
    links.get(deepest_link(links, joints)).map(|l| l.name.clone()).unwrap_or_default()
}

/// A package map entry `NAME=FOLDER`, as `--package` takes it.
pub fn parse_package(text: &str) -> Result<(String, PathBuf), String> {
    let (name, folder) = text.split_once('=').ok_or_else(|| format!("{text:?}: expected NAME=FOLDER"))?;
    if name.is_empty() || folder.is_empty() {
        return Err(format!("{text:?}: expected NAME=FOLDER"));
    }
    Ok((name.to_string(), PathBuf::from(folder)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_resolve_through_the_package_map_and_stay_in_their_folder() {
        let packages = BTreeMap::from([("arm".to_string(), PathBuf::from("/opt/arm"))]);
        let urdf = Path::new("/rigs/crane.urdf");
        assert_eq!(resolve_uri(urdf, "package://arm/meshes/a.glb", &packages).unwrap(), PathBuf::from("/opt/arm/meshes/a.glb"));
        assert!(resolve_uri(urdf, "package://cam/x.glb", &packages).unwrap_err().contains("--package cam=FOLDER"));
        assert_eq!(resolve_uri(urdf, "meshes/b.glb", &packages).unwrap(), PathBuf::from("/rigs/meshes/b.glb"));
        assert!(resolve_uri(urdf, "../secret.glb", &packages).unwrap_err().contains("leaves its folder"));
        assert!(resolve_uri(urdf, "package://arm/../../etc/x", &packages).is_err());
        assert_eq!(parse_package("arm=/opt/arm").unwrap().0, "arm");
        assert!(parse_package("arm").is_err());
    }
}
