//! Camera rigs (docs/architecture.md § Rigs): the C spelling of the host layer's
//! [`RigSpec`] for tour and shot requests, and a rig tour's joints read back.

use std::collections::BTreeMap;
use std::ffi::c_char;
use std::path::PathBuf;

use gait_host::RigSpec;

use crate::abi::{read_struct, OutStruct, Versioned};
use crate::error::{checked_ptr, guard, slice_arg, string_arg, FfiError, FfiResult, GaitStatus};
use crate::handle::Call;
use crate::tour::{tour, GaitTour};
use crate::{GAIT_MAX_RIG_ATTACHMENTS, GAIT_MAX_RIG_PACKAGES};

/// A camera rig for `GaitTourRequest::rig` and `GaitShotsRequest::rig`: the URDF file
/// `urdf` with the `attach` files mounted in order, each on the deepest link so far (a
/// camera on an arm's flange), standing at `base_position` turned by `base_yaw`. Paths
/// are NUL-terminated UTF-8; a relative one is taken from the process's working
/// directory. Everything is read during the call only (copied). (ABI 6)
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitRigDesc {
    /// `sizeof(GaitRigDesc)`.
    pub struct_size: u32,
    /// The rig's URDF file (revolute, continuous, prismatic and fixed joints). Required.
    pub urdf: *const c_char,
    /// Number of `attach` paths, 0..=`GAIT_MAX_RIG_ATTACHMENTS` (64).
    pub attach_count: u32,
    /// `attach_count` URDF files mounted on the rig, in order, each by a fixed joint on
    /// the deepest link so far; NULL when `attach_count` is 0. Link names must be unique
    /// across all the files.
    pub attach: *const *const c_char,
    /// Where the rig's root link stands: meters in the scene (+Y up), finite, within
    /// `GAIT_MAX_RIG_BASE_DISTANCE` (100 km) of the origin.
    pub base_position: [f32; 3],
    /// The base's yaw about +Y in radians, finite: 0 puts the rig's +X along the scene's
    /// +X, positive turns it left. (The URDF's +Z becomes the scene's +Y.)
    pub base_yaw: f32,
    /// The link that carries the camera, or NULL: a `*color_optical_frame`, else any
    /// `*_optical_frame`, else the deepest link.
    pub camera_link: *const c_char,
    /// Number of packages, 0..=`GAIT_MAX_RIG_PACKAGES` (64).
    pub package_count: u32,
    /// `package_count` package names, each distinct: `package://NAME/…` URIs in the
    /// files resolve to `package_folders[i]/…` for `package_names[i]` = NAME. NULL when
    /// `package_count` is 0.
    pub package_names: *const *const c_char,
    /// `package_count` folders, one per name (a relative one from the working directory).
    pub package_folders: *const *const c_char,
}

// SAFETY: repr(C), struct_size first, integers, floats and raw pointers.
unsafe impl Versioned for GaitRigDesc {
    const NAME: &'static str = "GaitRigDesc";
    const MIN_SIZE: usize = std::mem::size_of::<GaitRigDesc>();
}

/// A non-empty UTF-8 string argument.
///
/// # Safety
/// `ptr` is NULL or a NUL-terminated string.
pub(crate) unsafe fn text(ptr: *const c_char, name: &str, what: &str) -> FfiResult<String> {
    // SAFETY: forwarded contract.
    let s = unsafe { string_arg(ptr, name) }?;
    if s.is_empty() {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("`{name}` is empty ({what})")));
    }
    Ok(s)
}

/// `count` if it is at most `max`, else the out-of-range error naming `name`.
pub(crate) fn count_arg(count: u32, max: u32, name: &str) -> FfiResult<usize> {
    if count > max {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("{name} {count} is out of range (allowed: 0..={max})")));
    }
    Ok(count as usize)
}

/// `count` strings from an array argument named `name`.
///
/// # Safety
/// `ptr` is NULL or points to `count` pointers, each NULL or a NUL-terminated string.
unsafe fn texts(ptr: *const *const c_char, count: usize, name: &str, what: &str) -> FfiResult<Vec<String>> {
    // SAFETY: forwarded contract.
    let items = unsafe { slice_arg(ptr, count, name) }?;
    // SAFETY (each): forwarded contract.
    items.iter().enumerate().map(|(i, &p)| unsafe { text(p, &format!("{name}[{i}]"), what) }).collect()
}

/// The host layer's rig for the `GaitRigDesc` at `ptr` (NULL: `None`, a free camera),
/// read and checked as a C argument named `name` (pointers, counts, UTF-8, empty strings,
/// repeated package names). The host layer checks the rest (the files, the base) when
/// the request runs.
///
/// # Safety
/// `ptr` is NULL or points to `struct_size` readable bytes whose pointers are as
/// `GaitRigDesc` documents.
pub(crate) unsafe fn rig_spec(ptr: *const GaitRigDesc, name: &str) -> FfiResult<Option<RigSpec>> {
    if ptr.is_null() {
        return Ok(None);
    }
    // SAFETY: forwarded contract.
    let d = unsafe { read_struct(ptr, name) }?;
    let field = |f: &str| format!("{name}->{f}");
    // SAFETY (every read below): the pointers and lengths are as documented (contract).
    let urdf = unsafe { text(d.urdf, &field("urdf"), "the rig's URDF file is required") }?;
    let attach_count = count_arg(d.attach_count, GAIT_MAX_RIG_ATTACHMENTS, &field("attach_count"))?;
    let attach = unsafe { texts(d.attach, attach_count, &field("attach"), "a URDF file") }?;
    let camera_link = if d.camera_link.is_null() { None } else { Some(unsafe { text(d.camera_link, &field("camera_link"), "NULL picks the default camera link") }?) };
    let package_count = count_arg(d.package_count, GAIT_MAX_RIG_PACKAGES, &field("package_count"))?;
    let names = unsafe { texts(d.package_names, package_count, &field("package_names"), "a package name") }?;
    let folders = unsafe { texts(d.package_folders, package_count, &field("package_folders"), "a folder") }?;
    if let Some((i, j)) = (0..names.len()).find_map(|i| names[..i].iter().position(|n| *n == names[i]).map(|j| (i, j))) {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("{}[{i}] {:?} repeats package_names[{j}] (each package once)", field("package_names"), names[i])));
    }
    let packages: BTreeMap<String, PathBuf> = names.into_iter().zip(folders.into_iter().map(PathBuf::from)).collect();
    Ok(Some(RigSpec {
        urdf: PathBuf::from(urdf),
        attach: attach.into_iter().map(PathBuf::from).collect(),
        base_position: d.base_position,
        base_yaw: d.base_yaw,
        camera_link,
        packages,
    }))
}

/// The unit of a rig joint's values (`GaitRigJointInfo::unit`). (ABI 6)
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitJointUnit {
    /// Radians (revolute and continuous joints); velocities in rad/s.
    Radian = 0,
    /// Meters (prismatic joints); velocities in m/s.
    Meter = 1,
}

/// The rig of a tour (`gait_tour_rig_info`). Without a rig every field past `struct_size`
/// is 0. (ABI 6)
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitTourRigInfo {
    /// Set by the caller to `sizeof(GaitTourRigInfo)`; on return, the bytes the library
    /// filled.
    pub struct_size: u32,
    /// Nonzero when the tour was planned with a rig (`GaitTourRequest::rig`).
    pub has_rig: u32,
    /// Joints of each frame's joint vector: the movable joints from the rig's root to the
    /// camera link, root first.
    pub joint_count: u32,
    /// Frames with joints: the tour's dense frame count (`GaitTourInfo::frame_count`).
    pub frame_count: u32,
    /// Nonzero when the tour was slowed down to keep every joint within its velocity
    /// limit (`duration_s` > `requested_duration_s`).
    pub retimed: u32,
    /// Frames where the camera or a link is not in free space (0 when the path is clear).
    pub blocked_frame_count: u32,
    /// Keyframe segments whose smooth joint curve was replaced by the straight joint
    /// move (it would have left free space).
    pub straight_segment_count: u32,
    /// The duration the request asked for, seconds.
    pub requested_duration_s: f32,
    /// The tour's duration, seconds (≥ `requested_duration_s`; `GaitTourInfo::duration_s`).
    pub duration_s: f32,
    /// Largest roll of the camera about its view over the frames, radians (keyframes are
    /// level; a joint-space in-between may roll a little).
    pub max_roll: f32,
}

// SAFETY: repr(C), struct_size first, integers and floats.
unsafe impl Versioned for GaitTourRigInfo {
    const NAME: &'static str = "GaitTourRigInfo";
    const MIN_SIZE: usize = std::mem::size_of::<GaitTourRigInfo>();
}

/// One joint of a rig tour (`gait_tour_rig_joint_info`). (ABI 6)
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitRigJointInfo {
    /// Set by the caller to `sizeof(GaitRigJointInfo)`; on return, the bytes the library
    /// filled.
    pub struct_size: u32,
    /// A `GaitJointUnit`: radians or meters.
    pub unit: u32,
    /// The joint's velocity limit, rad/s or m/s; +∞ when the rig gives none.
    pub velocity_limit: f32,
    /// Its largest speed between consecutive frames at the tour's timing, rad/s or m/s.
    pub peak_velocity: f32,
    /// Bytes of its name (UTF-8, without the NUL): `gait_tour_rig_joint_name` needs
    /// `name_len + 1`.
    pub name_len: u32,
}

// SAFETY: repr(C), struct_size first, integers and floats.
unsafe impl Versioned for GaitRigJointInfo {
    const NAME: &'static str = "GaitRigJointInfo";
    const MIN_SIZE: usize = std::mem::size_of::<GaitRigJointInfo>();
}

/// The rig track of `t`, or the error a joint readback gives without one.
fn track(t: &gait_runtime::plan::Tour) -> FfiResult<&gait_runtime::plan::RigTrack> {
    t.rig.as_ref().ok_or_else(|| FfiError::new(GaitStatus::InvalidArgument, "the tour has no rig (it was planned with request->rig NULL); gait_tour_rig_info reports has_rig = 0"))
}

/// Joint `index` of `track`, or the out-of-range error.
fn joint_index(track: &gait_runtime::plan::RigTrack, index: u32) -> FfiResult<usize> {
    let n = track.joints.len();
    if index as usize >= n {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("joint {index} is out of range (the rig has {n} joints)")));
    }
    Ok(index as usize)
}

/// Fills `*info` with the tour's rig: the caller sets `struct_size`, the library writes
/// `min(struct_size, sizeof(GaitTourRigInfo))` bytes and sets `struct_size` to that. A
/// tour without a rig is not an error: `has_rig` is 0 (and every count 0). (ABI 6)
///
/// # Safety
/// `info` points to `info->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_tour_rig_info(tour_handle: *mut GaitTour, info: *mut GaitTourRigInfo) -> GaitStatus {
    guard("gait_tour_rig_info", || {
        let t = tour(&mut Call::new(), tour_handle)?;
        // SAFETY: valid by contract when non-null.
        let out = unsafe { OutStruct::new(info, "info") }?;
        let value = match &t.rig {
            None => GaitTourRigInfo::default(),
            Some(r) => GaitTourRigInfo {
                struct_size: 0,
                has_rig: 1,
                joint_count: r.joints.len() as u32,
                frame_count: r.frames.len() as u32,
                retimed: u32::from(r.retimed()),
                blocked_frame_count: r.blocked_frames.len() as u32,
                straight_segment_count: r.straight_segments.len() as u32,
                requested_duration_s: r.requested_duration_s,
                duration_s: r.duration_s,
                max_roll: r.max_roll_rad,
            },
        };
        out.write(value);
        Ok(())
    })
}

/// Fills `*joint` with joint `index` (0-based, below `GaitTourRigInfo::joint_count`) of
/// the tour's rig: the caller sets `struct_size`, the library writes `min(struct_size,
/// sizeof(GaitRigJointInfo))` bytes and sets `struct_size` to that. A tour without a rig
/// is `GAIT_STATUS_INVALID_ARGUMENT`. (ABI 6)
///
/// # Safety
/// `joint` points to `joint->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_tour_rig_joint_info(tour_handle: *mut GaitTour, index: u32, joint: *mut GaitRigJointInfo) -> GaitStatus {
    guard("gait_tour_rig_joint_info", || {
        let t = tour(&mut Call::new(), tour_handle)?;
        // SAFETY: valid by contract when non-null.
        let out = unsafe { OutStruct::new(joint, "joint") }?;
        let r = track(&t)?;
        let j = joint_index(r, index)?;
        let unit = if r.units.get(j).copied() == Some("m") { GaitJointUnit::Meter } else { GaitJointUnit::Radian };
        out.write(GaitRigJointInfo {
            struct_size: 0,
            unit: unit as u32,
            velocity_limit: r.velocity_limits.get(j).copied().unwrap_or(f32::INFINITY),
            peak_velocity: r.peak_velocity.get(j).copied().unwrap_or(0.0),
            name_len: u32::try_from(r.joints[j].len()).unwrap_or(u32::MAX),
        });
        Ok(())
    })
}

/// Writes the name of joint `index` (0-based, below `GaitTourRigInfo::joint_count`; the
/// URDF joint's name) into `name` as NUL-terminated UTF-8. `name_len` is the buffer's size
/// in bytes, at least the name's bytes plus the NUL (`GaitRigJointInfo::name_len` + 1),
/// else `GAIT_STATUS_BUFFER_TOO_SMALL` (nothing written). A tour without a rig is
/// `GAIT_STATUS_INVALID_ARGUMENT`. (ABI 6)
///
/// # Safety
/// `name` points to `name_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_tour_rig_joint_name(tour_handle: *mut GaitTour, index: u32, name: *mut c_char, name_len: usize) -> GaitStatus {
    guard("gait_tour_rig_joint_name", || {
        let t = tour(&mut Call::new(), tour_handle)?;
        let r = track(&t)?;
        let j = joint_index(r, index)?;
        let text = r.joints[j].as_bytes();
        let dst = checked_ptr(name.cast_const(), 1, "name")?.cast_mut();
        if name_len < text.len() + 1 {
            return Err(FfiError::new(GaitStatus::BufferTooSmall, format!("name_len is {name_len} bytes, joint {index} ({:?}) needs {} (its UTF-8 and the NUL)", r.joints[j], text.len() + 1)));
        }
        // SAFETY: `name` holds `name_len ≥ len + 1` writable bytes (checked above).
        unsafe {
            std::ptr::copy_nonoverlapping(text.as_ptr(), dst.cast::<u8>(), text.len());
            dst.add(text.len()).write(0);
        }
        Ok(())
    })
}

/// Writes the joint values of dense frame `frame` (0-based, below
/// `GaitTourRigInfo::frame_count`) into `values`: `joint_count` floats in joint order,
/// each in its joint's unit (radians or meters). `values_len` is the buffer's length in
/// floats, at least `joint_count`, else `GAIT_STATUS_BUFFER_TOO_SMALL` (nothing written).
/// Keyframe k is frame k × (frame_count − 1) / (keyframe_count − 1). A tour without a rig
/// is `GAIT_STATUS_INVALID_ARGUMENT`. (ABI 6)
///
/// # Safety
/// `values` points to `values_len` writable floats.
#[no_mangle]
pub unsafe extern "C" fn gait_tour_rig_joints(tour_handle: *mut GaitTour, frame: u32, values: *mut f32, values_len: usize) -> GaitStatus {
    guard("gait_tour_rig_joints", || {
        let t = tour(&mut Call::new(), tour_handle)?;
        let r = track(&t)?;
        let q = r.frames.get(frame as usize).ok_or_else(|| FfiError::new(GaitStatus::InvalidArgument, format!("frame {frame} is out of range (the tour has {} frames)", r.frames.len())))?;
        if q.is_empty() {
            return Ok(());
        }
        let dst = checked_ptr(values.cast_const(), std::mem::align_of::<f32>(), "values")?.cast_mut();
        if values_len < q.len() {
            return Err(FfiError::new(GaitStatus::BufferTooSmall, format!("values_len is {values_len}, the rig has {} joints", q.len())));
        }
        // SAFETY: `values` holds `values_len ≥ q.len()` writable, aligned floats (checked).
        unsafe { std::ptr::copy_nonoverlapping(q.as_ptr(), dst, q.len()) };
        Ok(())
    })
}
