//! What the `c_abi_structs` fuzz target calls (CONTRIBUTING.md § Fuzz): the C ABI's
//! reading and checking of a request struct, exactly as `gait_suggest_tour`,
//! `gait_suggest_shots`, `gait_follow`, `gait_imitate`, `gait_scene_add_figure` and
//! `gait_scene_add_path_subject` do it, without the planning or the scene preparation
//! that follows. Not part of the C ABI.

use std::sync::LazyLock;

use crate::abi::read_struct;
use crate::error::guard;
use crate::follow::follow_spec;
use crate::imitate::imitate_spec;
use crate::subject::{figure_spec, path_subject_spec};
use crate::tour::{shot_spec, tour_spec};
use crate::{GaitFigureDesc, GaitFollowRequest, GaitImitateRequest, GaitPathSubjectDesc, GaitShotsRequest, GaitStatus, GaitTourRequest};

/// Reads `request` as `gait_suggest_tour` does and checks it in the host layer.
///
/// # Safety
/// As `gait_suggest_tour`'s `request`: NULL or `struct_size` readable bytes, its `rig`
/// NULL or a valid `GaitRigDesc`.
pub unsafe fn check_tour_request(request: *const GaitTourRequest) -> GaitStatus {
    guard("check_tour_request", || {
        // SAFETY: forwarded contract.
        let r = unsafe { read_struct(request, "request") }?;
        // SAFETY: `r.rig` is NULL or valid, as `gait_suggest_tour` requires.
        unsafe { tour_spec(&r, None, gait_host::TourSpec::default()) }?.to_request()?;
        Ok(())
    })
}

/// Reads `request` as `gait_suggest_shots` does and checks it in the host layer (with
/// the default judge size).
///
/// # Safety
/// As `gait_suggest_shots`'s `request`: NULL or `struct_size` readable bytes, its `rig`
/// NULL or a valid `GaitRigDesc`.
pub unsafe fn check_shots_request(request: *const GaitShotsRequest) -> GaitStatus {
    guard("check_shots_request", || {
        // SAFETY: forwarded contract.
        let r = unsafe { read_struct(request, "request") }?;
        // SAFETY: `r.rig` is NULL or valid, as `gait_suggest_shots` requires.
        unsafe { shot_spec(&r) }?.to_options(gait_host::SceneOptions::default().aesthetic_size)?;
        Ok(())
    })
}

/// The subject a fuzzed follow request is checked against: the built-in figure walking
/// 6 m along +X.
static FIGURE: LazyLock<gait_runtime::Subject> = LazyLock::new(|| {
    use gait_runtime::subject::{figure, FigureMotion, Gait};
    let motion = FigureMotion::new(Gait::Walk, vec![glam::Vec3::ZERO, glam::Vec3::new(6.0, 0.0, 0.0)], None, figure::DEFAULT_HEIGHT_M).expect("a straight walk is a valid figure motion");
    gait_runtime::Subject::figure("figure", 1, motion)
});

/// Reads `request` as `gait_follow` does and checks it in the host layer against a
/// walking figure (without planning).
///
/// # Safety
/// As `gait_follow`'s `request`: NULL or `struct_size` readable bytes, its strings NULL
/// or NUL-terminated.
pub unsafe fn check_follow_request(request: *const GaitFollowRequest) -> GaitStatus {
    guard("check_follow_request", || {
        // SAFETY: forwarded contract.
        let r = unsafe { read_struct(request, "request") }?;
        // SAFETY: the strings of `r` are NULL or NUL-terminated, as `gait_follow` requires.
        unsafe { follow_spec(&r) }?.to_request(&FIGURE)?;
        Ok(())
    })
}

/// The host layer's spec that `gait_imitate` reads from `request`, or the message of
/// the error it reports.
///
/// # Safety
/// As [`check_imitate_request`].
pub unsafe fn imitate_spec_of(request: *const GaitImitateRequest) -> Result<gait_host::imitate::ImitateSpec, String> {
    // SAFETY: forwarded contract.
    let r = unsafe { read_struct(request, "request") }.map_err(|e| e.message)?;
    // SAFETY: as above.
    unsafe { imitate_spec(&r) }.map_err(|e| e.message)
}

/// Reads `request` as `gait_imitate` does and checks it in the host layer against a
/// walking figure (without a model, a network or rendering).
///
/// # Safety
/// As `gait_imitate`'s `request`: NULL or `struct_size` readable bytes, its string NULL
/// or NUL-terminated.
pub unsafe fn check_imitate_request(request: *const GaitImitateRequest) -> GaitStatus {
    guard("check_imitate_request", || {
        // SAFETY: forwarded contract.
        let r = unsafe { read_struct(request, "request") }?;
        // SAFETY: the string of `r` is NULL or NUL-terminated, as `gait_imitate` requires.
        unsafe { imitate_spec(&r) }?.to_request(&FIGURE)?;
        Ok(())
    })
}

/// Reads `figure` as `gait_scene_add_figure` does.
///
/// # Safety
/// As `gait_scene_add_figure`'s `figure`: NULL or `struct_size` readable bytes whose
/// pointers are as `GaitFigureDesc` documents.
pub unsafe fn check_figure_desc(figure: *const GaitFigureDesc) -> GaitStatus {
    // SAFETY: forwarded contract.
    guard("check_figure_desc", || unsafe { figure_spec(figure, "figure") }.map(drop))
}

/// Reads `subject` as `gait_scene_add_path_subject` does.
///
/// # Safety
/// As `gait_scene_add_path_subject`'s `subject`: NULL or `struct_size` readable bytes
/// whose pointers are as `GaitPathSubjectDesc` documents.
pub unsafe fn check_path_subject_desc(subject: *const GaitPathSubjectDesc) -> GaitStatus {
    // SAFETY: forwarded contract.
    guard("check_path_subject_desc", || unsafe { path_subject_spec(subject, "subject") }.map(drop))
}
