//! Shots of a moving subject (docs/architecture.md § Moving subjects): the C spelling of
//! the host layer's [`FollowSpec`], the planned shot behind a handle read back frame by
//! frame, and its exports (`gait_host::write_follow`).

use std::ffi::c_char;
use std::sync::Arc;

use gait_host::export::FollowExportOptions;
use gait_host::{FollowSpec, HostScene};
use gait_runtime::aesthetics::framing::FramingAnchor;
use gait_runtime::plan::{FollowShot, ShotMode, ShotSide};

use crate::abi::{read_struct, OutStruct, Versioned};
use crate::error::{checked_ptr, guard, out_ptr, string_arg, FfiError, FfiResult, GaitStatus};
use crate::handle::{self, Call, Object};
use crate::render::GaitPose;
use crate::rig::text;
use crate::scene::{scene, GaitScene};

/// Opaque handle of a planned moving-subject shot: a camera pose, a subject clock time
/// and the judge's framing per frame, and the shot's measures. It keeps what its export
/// needs of the scene (the renderer, the subject) until it is freed, so it stays valid
/// after `gait_scene_free`. Free with `gait_follow_free` (or with its runtime). Made by
/// `gait_follow` (ABI 7) or, in a learned style, `gait_imitate` (ABI 8).
pub struct GaitFollow {
    _private: [u8; 0],
}

/// A shot mode (`GaitFollowRequest::mode`). (ABI 7)
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitShotMode {
    /// Behind the subject, keeping its distance (the default).
    Follow = 0,
    /// Beside the subject, tracking along.
    Side = 1,
    /// In front of the subject, backing away as it comes.
    Lead = 2,
    /// Circling the subject.
    Orbit = 3,
    /// Starts close in front and pulls back and up.
    Dronie = 4,
    /// Rises from low beside the subject to high.
    Rise = 5,
    /// Starts with the subject hidden behind an occluder and moves until it is seen.
    Reveal = 6,
    /// Stands still and pans to keep the subject framed.
    LockOff = 7,
}

impl GaitShotMode {
    /// The C value of `mode`.
    fn of(mode: ShotMode) -> u32 {
        (match mode {
            ShotMode::Follow => GaitShotMode::Follow,
            ShotMode::Side => GaitShotMode::Side,
            ShotMode::Lead => GaitShotMode::Lead,
            ShotMode::Orbit => GaitShotMode::Orbit,
            ShotMode::Dronie => GaitShotMode::Dronie,
            ShotMode::Rise => GaitShotMode::Rise,
            ShotMode::Reveal => GaitShotMode::Reveal,
            ShotMode::LockOff => GaitShotMode::LockOff,
        }) as u32
    }

    /// The mode of a C value.
    fn mode(value: u32) -> Option<ShotMode> {
        Some(match value {
            0 => ShotMode::Follow,
            1 => ShotMode::Side,
            2 => ShotMode::Lead,
            3 => ShotMode::Orbit,
            4 => ShotMode::Dronie,
            5 => ShotMode::Rise,
            6 => ShotMode::Reveal,
            7 => ShotMode::LockOff,
            _ => return None,
        })
    }
}

/// Which side of the subject a side, orbit, rise or dronie shot takes, seen facing the way
/// the subject faces (`GaitFollowRequest::side`). (ABI 7)
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitShotSide {
    /// The subject's left (the default); an orbit on the left turns clockwise seen from
    /// above.
    Left = 0,
    /// The subject's right.
    Right = 1,
}

/// Where in the frame the subject sits (`GaitFollowRequest::anchor`). (ABI 7)
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitFramingAnchor {
    /// The center, shifted by the lead room against the motion (the default).
    Center = 0,
    /// The vertical third line behind the motion, so the space ahead is open.
    Thirds = 1,
}

/// What `gait_follow` plans. Zero (and NULL) means "the default" for every field; a value
/// outside a field's range is `GAIT_STATUS_INVALID_ARGUMENT` naming it. (ABI 7)
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitFollowRequest {
    /// `sizeof(GaitFollowRequest)`.
    pub struct_size: u32,
    /// A `GaitShotMode` (0: follow). Ignored when `mode_name` is set, except that the two
    /// must agree when both are given.
    pub mode: u32,
    /// The mode by name, NUL-terminated UTF-8 ("follow", "side", "lead", "orbit",
    /// "dronie", "rise", "reveal", "lock-off", as the CLI's `--mode`), or NULL: `mode`.
    pub mode_name: *const c_char,
    /// The subject's name, NUL-terminated UTF-8 (a figure's or path subject's name, or an
    /// animated node of the file), or NULL: the scene's only subject.
    pub subject: *const c_char,
    /// Camera distance from the subject in meters, (0, 100]; 0: the mode's (3; dronie's
    /// end 4.5, rise 2.5, lock-off 4).
    pub distance_m: f32,
    /// Camera height above the subject's floor in meters, within ±100; 0: the mode's
    /// (1.6; side 1.4, rise's start 0.5). (Exactly 0 m is not expressible: use 0.001.)
    pub height_m: f32,
    /// A `GaitShotSide` (0: left).
    pub side: u32,
    /// Subject clock time of the first frame in seconds, ≥ 0 (0: the start of its
    /// motion).
    pub start_s: f32,
    /// Length in seconds, > 0 and at most 36,000 frames at `fps`; 0: the subject's motion
    /// from `start_s`, 2 to 10 s.
    pub duration_s: f32,
    /// Frames per second, (0, 240]; 0: 24.
    pub fps: f32,
    /// Vertical field of view in radians, (0, π); 0: 60°.
    pub vertical_fov: f32,
    /// Frame width / height, 0.1..=10; 0: 16 / 9.
    pub aspect: f32,
    /// A `GaitFramingAnchor` (0: center).
    pub anchor: u32,
    /// Orbit speed in radians per second, within ±10; 0: 25°/s.
    pub orbit_rate: f32,
}

// SAFETY: repr(C), struct_size first, integers, floats and raw pointers.
unsafe impl Versioned for GaitFollowRequest {
    const NAME: &'static str = "GaitFollowRequest";
    const MIN_SIZE: usize = std::mem::size_of::<GaitFollowRequest>();
}

/// Summary of a moving-subject shot (`gait_follow_info`): its request with every default
/// filled in. (ABI 7)
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitFollowInfo {
    /// Set by the caller to `sizeof(GaitFollowInfo)`; on return, the bytes the library
    /// filled.
    pub struct_size: u32,
    /// Frames: the duration at the frame rate, both ends included.
    pub frame_count: u32,
    /// The `GaitShotMode`.
    pub mode: u32,
    /// The `GaitShotSide`.
    pub side: u32,
    /// The `GaitFramingAnchor`.
    pub anchor: u32,
    /// Nonzero for a reveal shot that shows the subject: `revealed_frame` is set.
    pub revealed: u32,
    /// A reveal's first frame with the subject seen (0 unless `revealed`).
    pub revealed_frame: u32,
    /// Bytes of the subject's name (UTF-8, without the NUL): `gait_follow_subject_name`
    /// needs `subject_name_len + 1`.
    pub subject_name_len: u32,
    /// Frames per second.
    pub fps: f32,
    /// Subject clock time of the first frame, seconds.
    pub start_s: f32,
    /// Length, seconds.
    pub duration_s: f32,
    /// Vertical field of view, radians.
    pub vertical_fov: f32,
    /// Frame width / height.
    pub aspect: f32,
    /// Camera distance from the subject, meters.
    pub distance_m: f32,
    /// Camera height above the subject's floor, meters.
    pub height_m: f32,
    /// Orbit speed, radians per second.
    pub orbit_rate: f32,
}

// SAFETY: repr(C), struct_size first, integers and floats.
unsafe impl Versioned for GaitFollowInfo {
    const NAME: &'static str = "GaitFollowInfo";
    const MIN_SIZE: usize = std::mem::size_of::<GaitFollowInfo>();
}

/// The measures of a moving-subject shot (`gait_follow_metrics`). Screen distances are
/// fractions of the frame's width. (ABI 7)
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitFollowMetrics {
    /// Set by the caller to `sizeof(GaitFollowMetrics)`; on return, the bytes the library
    /// filled.
    pub struct_size: u32,
    /// Frames with the subject cut by the frame's edge (a keypoint outside the margin or
    /// behind the camera).
    pub cut_frames: u32,
    /// Frames with the subject occluded (a reveal's frames before it is first seen are
    /// not counted).
    pub occluded_frames: u32,
    /// Mean framing error: the subject's center from its target.
    pub framing_error_mean: f32,
    /// 95th percentile of the framing error.
    pub framing_error_p95: f32,
    /// Longest run of occluded frames, seconds.
    pub longest_occlusion_s: f32,
    /// Mean magnitude of the camera's jerk, m/s³.
    pub jerk_mean: f32,
    /// 95th percentile of the jerk magnitude, m/s³.
    pub jerk_p95: f32,
    /// Closest approach of the camera to the static scene, meters.
    pub min_clearance_m: f32,
    /// Closest approach of the camera to a subject keypoint, meters.
    pub min_subject_distance_m: f32,
    /// Fastest camera motion, m/s.
    pub max_speed_mps: f32,
    /// Mean framing score in [0, 1].
    pub framing_score_mean: f32,
    /// Wall-clock planning time, seconds.
    pub planning_s: f64,
}

// SAFETY: repr(C), struct_size first, integers and floats.
unsafe impl Versioned for GaitFollowMetrics {
    const NAME: &'static str = "GaitFollowMetrics";
    const MIN_SIZE: usize = std::mem::size_of::<GaitFollowMetrics>();
}

/// One frame of a moving-subject shot (`gait_follow_frame`). Screen points are fractions
/// of the frame, x right and y down from the top left corner. (ABI 7)
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitFollowFrame {
    /// Set by the caller to `sizeof(GaitFollowFrame)`; on return, the bytes the library
    /// filled.
    pub struct_size: u32,
    /// Camera pose (meters, radians).
    pub pose: GaitPose,
    /// Subject clock time of the frame, seconds.
    pub time_s: f32,
    /// Screen distance of the subject's center from `target`, fraction of the width (1
    /// when the center is behind the camera).
    pub error: f32,
    /// Fraction of the subject's keypoints visible from the camera, in [0, 1].
    pub visible: f32,
    /// Framing score in [0, 1].
    pub score: f32,
    /// Nonzero when a keypoint is outside the frame's margin or behind the camera.
    pub cut: u32,
    /// Nonzero when too few keypoints are visible.
    pub occluded: u32,
    /// Nonzero when the subject's center is in front of the camera: `center` is set.
    pub has_center: u32,
    /// Screen point of the subject's center (0, 0 unless `has_center`).
    pub center: [f32; 2],
    /// The screen point the shot aims the subject's center at.
    pub target: [f32; 2],
}

// SAFETY: repr(C), struct_size first, integers and floats.
unsafe impl Versioned for GaitFollowFrame {
    const NAME: &'static str = "GaitFollowFrame";
    const MIN_SIZE: usize = std::mem::size_of::<GaitFollowFrame>();
}

/// What `gait_follow_export` writes besides the JSON, USD and glTF files and the contact
/// sheet. Zero means "the default" for every field. (ABI 7)
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitFollowExportOptions {
    /// `sizeof(GaitFollowExportOptions)`.
    pub struct_size: u32,
    /// Width in pixels of the dense frames, 1..=`GAIT_MAX_VIEW_SIDE` (the height follows
    /// the shot's aspect); 0: 384.
    pub frame_width: u32,
    /// Nonzero: no frames and no MP4 (`frame_width` must then be 0).
    pub no_frames: u32,
    /// Nonzero: write into a non-empty folder that holds no earlier export of ours.
    pub force: u32,
}

// SAFETY: repr(C), struct_size first, integers.
unsafe impl Versioned for GaitFollowExportOptions {
    const NAME: &'static str = "GaitFollowExportOptions";
    const MIN_SIZE: usize = std::mem::size_of::<GaitFollowExportOptions>();
}

/// What `gait_follow_export` wrote. (ABI 7)
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitFollowExportInfo {
    /// Set by the caller to `sizeof(GaitFollowExportInfo)`; on return, the bytes the
    /// library filled.
    pub struct_size: u32,
    /// Files and folders written (the `frames` folder counts as one; the list the
    /// folder's `gait-export.json` holds).
    pub written_count: u32,
    /// PNG frames written under `frames/` (0 with `no_frames`).
    pub frame_count: u32,
    /// Nonzero when `follow.mp4` was written.
    pub has_mp4: u32,
    /// Nonzero when the frames were written but `ffmpeg` is not on PATH, so there is no
    /// `follow.mp4`.
    pub no_ffmpeg: u32,
}

// SAFETY: repr(C), struct_size first, integers.
unsafe impl Versioned for GaitFollowExportInfo {
    const NAME: &'static str = "GaitFollowExportInfo";
    const MIN_SIZE: usize = std::mem::size_of::<GaitFollowExportInfo>();
}

/// What a follow handle holds: the shot and the scene it was planned on (its export
/// renders the scene and reads the subject), and for a learned-style shot how the
/// network made it.
pub struct FollowState {
    pub scene: Arc<HostScene>,
    pub shot: FollowShot,
    /// `Some` for a shot from `gait_imitate`.
    pub imitation: Option<Imitation>,
}

/// What `gait_follow_imitation_info` reports of a learned-style shot (the parts of
/// `gait_runtime::imitate::ImitationShot` beside its `FollowShot`).
pub struct Imitation {
    pub style: gait_runtime::imitate::Style,
    pub motion: gait_runtime::imitate::StepMotion,
    /// Share of the aim's framing error corrected per step.
    pub framing_assist: f32,
    /// Network steps, the warm start's included.
    pub steps: usize,
    pub warm_steps: usize,
    pub corrected_steps: usize,
}

/// Every mode's name, as the host layer spells them.
fn mode_names() -> String {
    ShotMode::ALL.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
}

/// The host layer's follow spec for `r` (zero fields keep the host's defaults; the host
/// layer checks every range).
///
/// # Safety
/// `r.mode_name` and `r.subject` are NULL or NUL-terminated strings.
pub(crate) unsafe fn follow_spec(r: &GaitFollowRequest) -> FfiResult<FollowSpec> {
    let bad = |message: String| FfiError::new(GaitStatus::InvalidArgument, message);
    let by_value = GaitShotMode::mode(r.mode).ok_or_else(|| bad(format!("request->mode is {}: expected a GaitShotMode, GAIT_SHOT_MODE_FOLLOW (0) to GAIT_SHOT_MODE_LOCK_OFF (7) ({})", r.mode, mode_names())))?;
    let mode = if r.mode_name.is_null() {
        by_value
    } else {
        // SAFETY: NUL-terminated by contract.
        let name = unsafe { string_arg(r.mode_name, "request->mode_name") }?;
        let mode = ShotMode::from_name(&name).ok_or_else(|| bad(format!("request->mode_name: unknown mode {name:?} ({})", mode_names())))?;
        if r.mode != 0 && by_value != mode {
            return Err(bad(format!("request->mode_name {name:?} and request->mode {} ({}) disagree (give one, or both alike)", r.mode, by_value.name())));
        }
        mode
    };
    // SAFETY: NUL-terminated by contract.
    let subject = if r.subject.is_null() { None } else { Some(unsafe { text(r.subject, "request->subject", "NULL takes the scene's only subject") }?) };
    let side = match r.side {
        x if x == GaitShotSide::Left as u32 => ShotSide::Left,
        x if x == GaitShotSide::Right as u32 => ShotSide::Right,
        other => return Err(bad(format!("request->side is {other}: expected GAIT_SHOT_SIDE_LEFT (0) or GAIT_SHOT_SIDE_RIGHT (1)"))),
    };
    let anchor = match r.anchor {
        x if x == GaitFramingAnchor::Center as u32 => FramingAnchor::Center,
        x if x == GaitFramingAnchor::Thirds as u32 => FramingAnchor::Thirds,
        other => return Err(bad(format!("request->anchor is {other}: expected GAIT_FRAMING_ANCHOR_CENTER (0) or GAIT_FRAMING_ANCHOR_THIRDS (1)"))),
    };
    let given = |v: f32| (v != 0.0).then_some(v);
    Ok(FollowSpec {
        subject,
        mode,
        distance_m: given(r.distance_m),
        height_m: given(r.height_m),
        side,
        start_s: r.start_s,
        duration_s: given(r.duration_s),
        fps: given(r.fps),
        vertical_fov: given(r.vertical_fov),
        aspect: given(r.aspect),
        anchor,
        orbit_rate: given(r.orbit_rate),
    })
}

/// Plans a shot of a moving subject of `scene` (a figure or path subject added to its
/// builder, or a node its file animates): the camera's pose at every frame, placed by the
/// mode relative to the subject, smoothed, kept in free space and aimed so the subject
/// sits on its framing target, and the judge's framing of each frame. On success `*out`
/// owns the shot (free it with `gait_follow_free`); on failure `*out` is NULL. An unknown
/// subject, mode or out-of-range field is `GAIT_STATUS_INVALID_ARGUMENT` naming it; a
/// shot that cannot be placed (no free position sees the subject) `GAIT_STATUS_PLAN`.
/// The same request on the same scene gives the same shot. If the scene or its runtime is
/// freed while this call plans, it returns `GAIT_STATUS_DESTROYED` and creates nothing.
/// (ABI 7)
///
/// # Safety
/// `request` points to `request->struct_size` readable bytes whose strings are NULL or
/// NUL-terminated; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_follow(scene_handle: *mut GaitScene, request: *const GaitFollowRequest, out: *mut *mut GaitFollow) -> GaitStatus {
    guard("gait_follow", || {
        // SAFETY (both): valid or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        let r = unsafe { read_struct(request, "request") }?;
        let mut call = Call::new();
        let (s, owner) = scene(&mut call, scene_handle)?;
        // SAFETY: the strings of `r` are NULL or NUL-terminated by contract.
        let spec = unsafe { follow_spec(&r) }?;
        let shot = s.follow(&spec)?;
        let key = call.insert(owner, Object::Follow(Arc::new(FollowState { scene: s, shot, imitation: None })))?;
        // SAFETY: checked non-null above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

pub(crate) fn follow(call: &mut Call, ptr: *const GaitFollow) -> FfiResult<Arc<FollowState>> {
    call.get(handle::key(ptr), "follow shot", |o| match o {
        Object::Follow(f) => Some(f.clone()),
        _ => None,
    })
    .map(|(f, _)| f)
}

/// Fills `*info` with the shot's summary: the caller sets `struct_size`, the library
/// writes `min(struct_size, sizeof(GaitFollowInfo))` bytes and sets `struct_size` to
/// that. (ABI 7)
///
/// # Safety
/// `info` points to `info->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_follow_info(follow_handle: *mut GaitFollow, info: *mut GaitFollowInfo) -> GaitStatus {
    guard("gait_follow_info", || {
        let f = follow(&mut Call::new(), follow_handle)?;
        // SAFETY: valid by contract when non-null.
        let out = unsafe { OutStruct::new(info, "info") }?;
        let (shot, r) = (&f.shot, &f.shot.request);
        out.write(GaitFollowInfo {
            struct_size: 0,
            frame_count: shot.frames.len() as u32,
            mode: GaitShotMode::of(r.mode),
            side: match r.side {
                ShotSide::Left => GaitShotSide::Left,
                ShotSide::Right => GaitShotSide::Right,
            } as u32,
            anchor: match r.framing.anchor {
                FramingAnchor::Center => GaitFramingAnchor::Center,
                FramingAnchor::Thirds => GaitFramingAnchor::Thirds,
            } as u32,
            revealed: u32::from(shot.revealed_at.is_some()),
            revealed_frame: shot.revealed_at.unwrap_or(0) as u32,
            subject_name_len: u32::try_from(shot.subject.len()).unwrap_or(u32::MAX),
            fps: r.fps,
            start_s: r.start_s,
            duration_s: r.duration_s,
            vertical_fov: r.vertical_fov,
            aspect: r.aspect,
            distance_m: r.distance_m,
            height_m: r.height_m,
            orbit_rate: r.orbit_rate,
        });
        Ok(())
    })
}

/// Fills `*metrics` with the shot's measures: the caller sets `struct_size`, the library
/// writes `min(struct_size, sizeof(GaitFollowMetrics))` bytes and sets `struct_size` to
/// that. (ABI 7)
///
/// # Safety
/// `metrics` points to `metrics->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_follow_metrics(follow_handle: *mut GaitFollow, metrics: *mut GaitFollowMetrics) -> GaitStatus {
    guard("gait_follow_metrics", || {
        let f = follow(&mut Call::new(), follow_handle)?;
        // SAFETY: valid by contract when non-null.
        let out = unsafe { OutStruct::new(metrics, "metrics") }?;
        let m = &f.shot.metrics;
        out.write(GaitFollowMetrics {
            struct_size: 0,
            cut_frames: u32::try_from(m.cut_frames).unwrap_or(u32::MAX),
            occluded_frames: u32::try_from(m.occluded_frames).unwrap_or(u32::MAX),
            framing_error_mean: m.framing_error_mean,
            framing_error_p95: m.framing_error_p95,
            longest_occlusion_s: m.longest_occlusion_s,
            jerk_mean: m.jerk_mean,
            jerk_p95: m.jerk_p95,
            min_clearance_m: m.min_clearance_m,
            min_subject_distance_m: m.min_subject_distance_m,
            max_speed_mps: m.max_speed_mps,
            framing_score_mean: m.framing_score_mean,
            planning_s: m.planning_s,
        });
        Ok(())
    })
}

/// Frame `index` of `shot`, or the out-of-range error.
fn frame_index(shot: &FollowShot, index: u32) -> FfiResult<usize> {
    let n = shot.frames.len();
    if index as usize >= n {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("frame {index} is out of range (the shot has {n} frames)")));
    }
    Ok(index as usize)
}

/// Fills `*frame` with frame `index` (0-based, below `GaitFollowInfo::frame_count`): its
/// camera pose, time and framing. The caller sets `struct_size`, the library writes
/// `min(struct_size, sizeof(GaitFollowFrame))` bytes and sets `struct_size` to that.
/// (ABI 7)
///
/// # Safety
/// `frame` points to `frame->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_follow_frame(follow_handle: *mut GaitFollow, index: u32, frame: *mut GaitFollowFrame) -> GaitStatus {
    guard("gait_follow_frame", || {
        let f = follow(&mut Call::new(), follow_handle)?;
        // SAFETY: valid by contract when non-null.
        let out = unsafe { OutStruct::new(frame, "frame") }?;
        let i = frame_index(&f.shot, index)?;
        let framing = &f.shot.framing[i];
        out.write(GaitFollowFrame {
            struct_size: 0,
            pose: f.shot.frames[i].into(),
            time_s: f.shot.times_s[i],
            error: framing.error,
            visible: framing.visible,
            score: framing.score,
            cut: u32::from(framing.cut),
            occluded: u32::from(framing.occluded),
            has_center: u32::from(framing.center.is_some()),
            center: framing.center.unwrap_or([0.0; 2]),
            target: framing.target,
        });
        Ok(())
    })
}

/// Copies `values` into the caller's array `dst` of `len` elements named `name`: NULL is
/// `GAIT_STATUS_NULL_POINTER`, fewer than `values.len()` `GAIT_STATUS_BUFFER_TOO_SMALL`
/// (nothing written).
///
/// # Safety
/// `dst` is NULL or points to `len` writable elements.
unsafe fn copy_out<T: Copy>(values: &[T], dst: *mut T, len: usize, name: &str, what: &str) -> FfiResult {
    let dst = checked_ptr(dst.cast_const(), std::mem::align_of::<T>(), name)?.cast_mut();
    if len < values.len() {
        return Err(FfiError::new(GaitStatus::BufferTooSmall, format!("{name}_len is {len}, the shot has {} {what}", values.len())));
    }
    // SAFETY: `dst` holds `len ≥ values.len()` writable, aligned elements (checked).
    unsafe { std::ptr::copy_nonoverlapping(values.as_ptr(), dst, values.len()) };
    Ok(())
}

/// Writes the camera pose of every frame into `poses`, in frame order: `poses_len` is the
/// array's length, at least `GaitFollowInfo::frame_count`, else
/// `GAIT_STATUS_BUFFER_TOO_SMALL` (nothing written). (ABI 7)
///
/// # Safety
/// `poses` points to `poses_len` writable `GaitPose`s.
#[no_mangle]
pub unsafe extern "C" fn gait_follow_poses(follow_handle: *mut GaitFollow, poses: *mut GaitPose, poses_len: usize) -> GaitStatus {
    guard("gait_follow_poses", || {
        let f = follow(&mut Call::new(), follow_handle)?;
        let values: Vec<GaitPose> = f.shot.frames.iter().map(|&p| p.into()).collect();
        // SAFETY: forwarded contract.
        unsafe { copy_out(&values, poses, poses_len, "poses", "frames") }
    })
}

/// Writes the subject clock time of every frame in seconds into `times`, in frame order:
/// `times_len` is the array's length, at least `GaitFollowInfo::frame_count`, else
/// `GAIT_STATUS_BUFFER_TOO_SMALL` (nothing written). (ABI 7)
///
/// # Safety
/// `times` points to `times_len` writable floats.
#[no_mangle]
pub unsafe extern "C" fn gait_follow_times(follow_handle: *mut GaitFollow, times: *mut f32, times_len: usize) -> GaitStatus {
    guard("gait_follow_times", || {
        let f = follow(&mut Call::new(), follow_handle)?;
        // SAFETY: forwarded contract.
        unsafe { copy_out(&f.shot.times_s, times, times_len, "times", "frames") }
    })
}

/// Writes the name of the shot's subject into `name` as NUL-terminated UTF-8. `name_len`
/// is the buffer's size in bytes, at least the name's bytes plus the NUL
/// (`GaitFollowInfo::subject_name_len` + 1), else `GAIT_STATUS_BUFFER_TOO_SMALL` (nothing
/// written). (ABI 7)
///
/// # Safety
/// `name` points to `name_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_follow_subject_name(follow_handle: *mut GaitFollow, name: *mut c_char, name_len: usize) -> GaitStatus {
    guard("gait_follow_subject_name", || {
        let f = follow(&mut Call::new(), follow_handle)?;
        let text = f.shot.subject.as_bytes();
        let dst = checked_ptr(name.cast_const(), 1, "name")?.cast_mut();
        if name_len < text.len() + 1 {
            return Err(FfiError::new(GaitStatus::BufferTooSmall, format!("name_len is {name_len} bytes, the subject's name ({:?}) needs {} (its UTF-8 and the NUL)", f.shot.subject, text.len() + 1)));
        }
        // SAFETY: `name` holds `name_len ≥ len + 1` writable bytes (checked above).
        unsafe {
            std::ptr::copy_nonoverlapping(text.as_ptr(), dst.cast::<u8>(), text.len());
            dst.add(text.len()).write(0);
        }
        Ok(())
    })
}

/// The host layer's export options for `o` (NULL: the defaults).
fn export_options(o: Option<GaitFollowExportOptions>) -> FfiResult<FollowExportOptions> {
    let mut options = FollowExportOptions::default();
    let Some(o) = o else { return Ok(options) };
    let max = HostScene::MAX_VIEW_SIDE;
    if o.frame_width > max {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("options->frame_width {} is out of range (allowed: 1..={max} pixels; 0: {})", o.frame_width, options.frame_width)));
    }
    if o.no_frames != 0 && o.frame_width != 0 {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("options->frame_width is {} and options->no_frames asks for no frames", o.frame_width)));
    }
    if o.no_frames != 0 {
        options.frame_width = 0;
    } else if o.frame_width != 0 {
        options.frame_width = o.frame_width;
    }
    options.force = o.force != 0;
    Ok(options)
}

/// Writes the shot's exports into the folder `dir` (NUL-terminated UTF-8; created if
/// missing; it must be new, empty or hold an earlier export of ours unless
/// `options->force`), as `gait follow --out` does: `follow.json` (the request, the
/// measures and per frame its time, camera pose, framing and the subject's keypoints),
/// `follow.usda` (the camera and the subject's animation, to sublayer over the scene),
/// `follow.glb` (the camera animation), `contact_sheet.png` and, unless
/// `options->no_frames`, `frames/frame_NNN.png` and `follow.mp4` (with `ffmpeg` on PATH).
/// `options` may be NULL (the defaults); `info`, when not NULL, receives what was written
/// (the caller sets `struct_size`). A folder or file that cannot be written is
/// `GAIT_STATUS_EXPORT` naming it. (ABI 7)
///
/// # Safety
/// `dir` is a NUL-terminated string; `options` is NULL or points to
/// `options->struct_size` readable bytes; `info` is NULL or points to
/// `info->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_follow_export(follow_handle: *mut GaitFollow, dir: *const c_char, options: *const GaitFollowExportOptions, info: *mut GaitFollowExportInfo) -> GaitStatus {
    guard("gait_follow_export", || {
        let f = follow(&mut Call::new(), follow_handle)?;
        // SAFETY: NUL-terminated by contract.
        let dir = unsafe { text(dir, "dir", "the export folder") }?;
        // SAFETY: valid by contract when non-null.
        let options = export_options(if options.is_null() { None } else { Some(unsafe { read_struct(options, "options") }?) })?;
        // SAFETY: valid and writable by contract when non-null.
        let info = if info.is_null() { None } else { Some(unsafe { OutStruct::new(info, "info") }?) };
        let written = gait_host::write_follow(std::path::Path::new(&dir), &f.scene, &f.shot, &options, &mut |_, _| {})?;
        if let Some(out) = info {
            out.write(GaitFollowExportInfo {
                struct_size: 0,
                written_count: u32::try_from(written.written.len()).unwrap_or(u32::MAX),
                frame_count: if written.frames.is_some() { f.shot.frames.len() as u32 } else { 0 },
                has_mp4: u32::from(written.mp4.is_some()),
                no_ffmpeg: u32::from(written.no_ffmpeg),
            });
        }
        Ok(())
    })
}

/// Frees a moving-subject shot (waits for the calls in flight on it). (ABI 7)
#[no_mangle]
pub extern "C" fn gait_follow_free(follow_handle: *mut GaitFollow) -> GaitStatus {
    guard("gait_follow_free", || handle::free(handle::key(follow_handle), "follow shot", |o| matches!(o, Object::Follow(_))).map(drop))
}
