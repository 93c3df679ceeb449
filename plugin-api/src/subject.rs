//! Moving subjects (docs/architecture.md § Moving subjects): the C spelling of the host
//! layer's [`FigureSpec`] and [`PathSubjectSpec`], added to a scene builder before the
//! scene is prepared (`gait_scene_add_figure`, `gait_scene_add_path_subject`).

use std::ffi::c_char;

use gait_host::{FigureSpec, PathSubjectSpec, SubjectSpec};
use gait_runtime::subject::Gait;

use crate::abi::{read_struct, Versioned};
use crate::error::{guard, slice_arg, FfiError, FfiResult, GaitStatus};
use crate::handle::Call;
use crate::rig::{count_arg, text};
use crate::scene::{builder, GaitSceneBuilder};
use crate::{GAIT_MAX_PATH_POINTS, GAIT_MAX_SUBJECTS};

/// What the built-in figure does (`GaitFigureDesc::gait`). (ABI 7)
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitFigureGait {
    /// Walks its path, 1.3 m/s by default.
    Walk = 0,
    /// Jogs its path, 2.6 m/s by default.
    Jog = 1,
    /// Turns on the spot at the path's start, a full turn every 4 s.
    Turn = 2,
    /// Stands at the path's start and stretches, every 6 s.
    Stretch = 3,
}

/// The built-in figure (a person 1.75 m tall by default, with 13 keypoints the framing
/// is judged on) added to a scene by `gait_scene_add_figure`. Zero means "the default"
/// for every field. Everything is read during the call only (copied). (ABI 7)
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitFigureDesc {
    /// `sizeof(GaitFigureDesc)`.
    pub struct_size: u32,
    /// A `GaitFigureGait`: walk (0), jog, turn or stretch.
    pub gait: u32,
    /// The subject's name (what `GaitFollowRequest::subject` names), NUL-terminated
    /// UTF-8, or NULL: "figure". Names are unique in a scene.
    pub name: *const c_char,
    /// `3 * path_point_count` floats: the floor points the figure walks through, x, y, z
    /// in meters in the scene (+Y up; y the floor's height), or NULL when
    /// `path_point_count` is 0.
    pub path_points: *const f32,
    /// Points of `path_points`, 0..=`GAIT_MAX_PATH_POINTS`; 0: a walk across the scene's
    /// floor seeded by `seed`. Walk and jog need 2 or more; turn and stretch stand at the
    /// first.
    pub path_point_count: u32,
    /// Speed along the path in m/s, (0, 12]; 0: the gait's (walk 1.3, jog 2.6).
    pub speed_mps: f32,
    /// Seed of the walk across the floor when `path_point_count` is 0: the same seed
    /// gives the same walk.
    pub seed: u64,
    /// Height in meters, 0.3..=3; 0: 1.75.
    pub height_m: f32,
}

// SAFETY: repr(C), struct_size first, integers, floats and raw pointers.
unsafe impl Versioned for GaitFigureDesc {
    const NAME: &'static str = "GaitFigureDesc";
    const MIN_SIZE: usize = std::mem::size_of::<GaitFigureDesc>();
}

/// Meshes of the scene moved along a path as one subject, added by
/// `gait_scene_add_path_subject`: the meshes `select` picks (a mesh name, label or
/// `id:N`, as `gait_scene_set_role` selects) leave the static scene; the subject's frame
/// starts at the bottom center of their box, faces −Z, and passes through `points`
/// facing its direction of travel. Everything is read during the call only (copied).
/// (ABI 7)
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitPathSubjectDesc {
    /// `sizeof(GaitPathSubjectDesc)`.
    pub struct_size: u32,
    /// Points of `points` (and of `times_s`), 1..=`GAIT_MAX_PATH_POINTS`.
    pub point_count: u32,
    /// Which meshes move, NUL-terminated UTF-8. Required; it must pick some meshes and
    /// not all of them.
    pub select: *const c_char,
    /// The subject's name, NUL-terminated UTF-8, or NULL: `select`.
    pub name: *const c_char,
    /// `3 * point_count` floats: the points the subject's frame passes, x, y, z in meters
    /// in the scene (+Y up).
    pub points: *const f32,
    /// `point_count` increasing times in seconds, one per point, or NULL: at `speed_mps`.
    pub times_s: *const f32,
    /// Speed along the path in m/s when `times_s` is NULL, > 0; 0: 1 m/s.
    pub speed_mps: f32,
}

// SAFETY: repr(C), struct_size first, integers, floats and raw pointers.
unsafe impl Versioned for GaitPathSubjectDesc {
    const NAME: &'static str = "GaitPathSubjectDesc";
    const MIN_SIZE: usize = std::mem::size_of::<GaitPathSubjectDesc>();
}

/// The gait of a `GaitFigureGait` value, or the error naming `name`.
fn gait_arg(value: u32, name: &str) -> FfiResult<Gait> {
    Ok(match value {
        x if x == GaitFigureGait::Walk as u32 => Gait::Walk,
        x if x == GaitFigureGait::Jog as u32 => Gait::Jog,
        x if x == GaitFigureGait::Turn as u32 => Gait::Turn,
        x if x == GaitFigureGait::Stretch as u32 => Gait::Stretch,
        other => return Err(FfiError::new(GaitStatus::InvalidArgument, format!("{name} is {other}: expected GAIT_FIGURE_GAIT_WALK (0), _JOG (1), _TURN (2) or _STRETCH (3)"))),
    })
}

/// `count` points of 3 floats at `ptr` (NULL only when `count` is 0).
///
/// # Safety
/// `ptr` is NULL or points to `3 * count` floats.
unsafe fn points(ptr: *const f32, count: usize, name: &str) -> FfiResult<Vec<[f32; 3]>> {
    // SAFETY: forwarded contract.
    let flat = unsafe { slice_arg(ptr, 3 * count, name) }?;
    Ok(flat.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect())
}

/// A name field: NULL is `None`, an empty string an error naming `name`.
///
/// # Safety
/// `ptr` is NULL or a NUL-terminated string.
unsafe fn optional_name(ptr: *const c_char, name: &str, what: &str) -> FfiResult<Option<String>> {
    if ptr.is_null() {
        return Ok(None);
    }
    // SAFETY: forwarded contract.
    unsafe { text(ptr, name, what) }.map(Some)
}

/// The host layer's figure for the `GaitFigureDesc` at `ptr`, read and checked as a C
/// argument named `name` (pointer, enum, count, UTF-8); the host layer checks the rest
/// (the path, the speed, the height) when the scene is prepared.
///
/// # Safety
/// `ptr` is NULL or points to `struct_size` readable bytes whose pointers are as
/// `GaitFigureDesc` documents.
pub(crate) unsafe fn figure_spec(ptr: *const GaitFigureDesc, name: &str) -> FfiResult<FigureSpec> {
    // SAFETY: forwarded contract.
    let d = unsafe { read_struct(ptr, name) }?;
    let field = |f: &str| format!("{name}->{f}");
    let defaults = FigureSpec::default();
    let gait = gait_arg(d.gait, &field("gait"))?;
    // SAFETY (both): the pointers and lengths are as documented (contract).
    let figure_name = unsafe { optional_name(d.name, &field("name"), "NULL names it \"figure\"") }?;
    let count = count_arg(d.path_point_count, GAIT_MAX_PATH_POINTS, &field("path_point_count"))?;
    let path = if count == 0 { None } else { Some(unsafe { points(d.path_points, count, &field("path_points")) }?) };
    Ok(FigureSpec {
        name: figure_name.unwrap_or(defaults.name),
        gait,
        path,
        seed: d.seed,
        speed_mps: (d.speed_mps != 0.0).then_some(d.speed_mps),
        height_m: if d.height_m == 0.0 { defaults.height_m } else { d.height_m },
    })
}

/// The host layer's path subject for the `GaitPathSubjectDesc` at `ptr`, read and checked
/// as a C argument named `name`; the host layer checks the rest (the selector against the
/// meshes, the points, the times) when the scene is prepared.
///
/// # Safety
/// `ptr` is NULL or points to `struct_size` readable bytes whose pointers are as
/// `GaitPathSubjectDesc` documents.
pub(crate) unsafe fn path_subject_spec(ptr: *const GaitPathSubjectDesc, name: &str) -> FfiResult<PathSubjectSpec> {
    // SAFETY: forwarded contract.
    let d = unsafe { read_struct(ptr, name) }?;
    let field = |f: &str| format!("{name}->{f}");
    // SAFETY (every read below): the pointers and lengths are as documented (contract).
    let select = unsafe { text(d.select, &field("select"), "a mesh name, label or id:N") }?;
    let subject_name = unsafe { optional_name(d.name, &field("name"), "NULL names it by `select`") }?;
    let count = count_arg(d.point_count, GAIT_MAX_PATH_POINTS, &field("point_count"))?;
    if count == 0 {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("{} is 0 (allowed: 1..={GAIT_MAX_PATH_POINTS})", field("point_count"))));
    }
    let path = unsafe { points(d.points, count, &field("points")) }?;
    let times_s = if d.times_s.is_null() { None } else { Some(unsafe { slice_arg(d.times_s, count, &field("times_s")) }?.to_vec()) };
    Ok(PathSubjectSpec { select, name: subject_name, points: path, times_s, speed_mps: (d.speed_mps != 0.0).then_some(d.speed_mps) })
}

/// Adds `subject` to the builder's subjects, at most `GAIT_MAX_SUBJECTS`.
fn add(scene_builder: *mut GaitSceneBuilder, read: impl FnOnce() -> FfiResult<SubjectSpec>) -> FfiResult {
    let mut call = Call::new();
    let b = builder(&mut call, scene_builder)?;
    let subject = read()?;
    let mut b = b.lock().unwrap_or_else(|e| e.into_inner());
    if b.subjects.len() >= GAIT_MAX_SUBJECTS as usize {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("the builder has {GAIT_MAX_SUBJECTS} subjects, the most a scene may get (GAIT_MAX_SUBJECTS)")));
    }
    b.subjects.push(subject);
    Ok(())
}

/// Adds the built-in figure to a scene under construction (a builder from
/// `gait_scene_begin` or `gait_scene_begin_load`), on its path or on a seeded walk across
/// the scene's floor; `gait_scene_end` places it, after the subjects added before it.
/// The desc's pointers, enum and count are checked here (a bad one is refused and the
/// builder stays usable); the path, speed and height when the scene is prepared. At most
/// `GAIT_MAX_SUBJECTS` subjects per scene. (ABI 7)
///
/// # Safety
/// `figure` points to a `GaitFigureDesc` whose arrays hold the documented number of
/// elements.
#[no_mangle]
pub unsafe extern "C" fn gait_scene_add_figure(scene_builder: *mut GaitSceneBuilder, figure: *const GaitFigureDesc) -> GaitStatus {
    // SAFETY: valid by contract when non-null.
    guard("gait_scene_add_figure", || add(scene_builder, || unsafe { figure_spec(figure, "figure") }.map(SubjectSpec::Figure)))
}

/// Adds meshes of the scene moved along a path as one subject to a scene under
/// construction (a builder from `gait_scene_begin` or `gait_scene_begin_load`);
/// `gait_scene_end` moves them, after the subjects added before. The desc's pointers and
/// counts are checked here (a bad one is refused and the builder stays usable); the
/// selector, points and times when the scene is prepared. At most `GAIT_MAX_SUBJECTS`
/// subjects per scene. (ABI 7)
///
/// # Safety
/// `subject` points to a `GaitPathSubjectDesc` whose arrays hold the documented number of
/// elements.
#[no_mangle]
pub unsafe extern "C" fn gait_scene_add_path_subject(scene_builder: *mut GaitSceneBuilder, subject: *const GaitPathSubjectDesc) -> GaitStatus {
    // SAFETY: valid by contract when non-null.
    guard("gait_scene_add_path_subject", || add(scene_builder, || unsafe { path_subject_spec(subject, "subject") }.map(SubjectSpec::Path)))
}
