//! The C ABI's argument structs from arbitrary bytes: the first byte picks the struct,
//! the rest are its bytes (an 8-aligned copy, at least as long as the current struct so
//! any `struct_size` the bytes claim up to that is readable). Runtime configs and scene
//! descriptions go through the real entry points; tour and shot requests, and rig
//! descriptions on a tour request, are read and checked as `gait_suggest_tour` /
//! `gait_suggest_shots` read them, without planning (nor loading the rig's files);
//! follow and imitate requests, figure and path-subject descriptions as `gait_follow` /
//! `gait_imitate` / `gait_scene_add_figure` / `gait_scene_add_path_subject` read them
//! (an imitate request without a model or a network).
//! Pointer fields are kept NULL or valid, as the header requires of a caller (a rig's
//! arrays hold `GAIT_MAX_RIG_*` strings, so any count the bytes claim up to that is
//! readable). A panic crossing the boundary (`GAIT_STATUS_INTERNAL`) or a read past
//! `struct_size` (ASan) is a bug.

use std::mem::size_of;

use std::ffi::{c_char, CString};

use gait::{
    GaitFigureDesc, GaitFollowRequest, GaitImitateRequest, GaitPathSubjectDesc, GaitRigDesc, GaitRuntime, GaitRuntimeConfig, GaitSceneBuilder, GaitSceneDesc, GaitShotsRequest, GaitStatus, GaitTourRequest, GAIT_MAX_PATH_POINTS,
    GAIT_MAX_RIG_ATTACHMENTS, GAIT_MAX_RIG_PACKAGES,
};

/// `bytes` in 8-aligned storage of at least `size_of::<T>()` bytes, and the caller's
/// `struct_size` clamped to what that storage holds.
fn as_struct<T>(bytes: &[u8]) -> Vec<u64> {
    let words = bytes.len().max(size_of::<T>()).div_ceil(8);
    let mut storage = vec![0u64; words];
    // SAFETY: `storage` holds `words * 8 ≥ bytes.len()` bytes.
    unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), storage.as_mut_ptr().cast::<u8>(), bytes.len()) };
    let first = storage[0] as u32;
    let clamped = first.min((words * 8) as u32);
    storage[0] = (storage[0] & !0xFFFF_FFFF) | u64::from(clamped);
    storage
}

/// Strings and arrays of them that a fuzzed `GaitRigDesc`'s non-NULL pointers are
/// replaced by: distinct names, so a repeated one is the fuzzer's choice of count only.
struct RigStrings {
    strings: Vec<CString>,
    pointers: Vec<*const c_char>,
}

impl RigStrings {
    fn new() -> Self {
        let n = GAIT_MAX_RIG_ATTACHMENTS.max(GAIT_MAX_RIG_PACKAGES) as usize;
        let strings: Vec<CString> = (0..n).map(|i| CString::new(format!("fuzz{i}")).unwrap()).collect();
        let pointers = strings.iter().map(|s| s.as_ptr()).collect();
        Self { strings, pointers }
    }

    /// `desc`'s pointers kept NULL or made valid.
    fn fix(&self, desc: &mut GaitRigDesc) {
        let one = |p: *const c_char| if p.is_null() { p } else { self.strings[0].as_ptr() };
        let many = |p: *const *const c_char| if p.is_null() { p } else { self.pointers.as_ptr() };
        desc.urdf = one(desc.urdf);
        desc.camera_link = one(desc.camera_link);
        desc.attach = many(desc.attach);
        desc.package_names = many(desc.package_names);
        desc.package_folders = many(desc.package_folders);
    }
}

/// A request's `rig`, kept NULL or pointed at a valid description.
fn fix_rig(rig: &mut *const GaitRigDesc, valid: &GaitRigDesc) {
    if !rig.is_null() {
        *rig = valid;
    }
}

/// One input: the first byte picks the struct, the rest are its bytes.
pub fn c_abi_structs(data: &[u8]) {
    let Some((&kind, bytes)) = data.split_first() else { return };
    let strings = RigStrings::new();
    // The rig a fuzzed request's non-NULL `rig` points to: one URDF, nothing else.
    let valid_rig = GaitRigDesc { struct_size: size_of::<GaitRigDesc>() as u32, urdf: strings.strings[0].as_ptr(), attach_count: 0, attach: std::ptr::null(), base_position: [0.0; 3], base_yaw: 0.0, camera_link: std::ptr::null(), package_count: 0, package_names: std::ptr::null(), package_folders: std::ptr::null() };
    // Any point count up to GAIT_MAX_PATH_POINTS is readable (as the header requires).
    static POINTS: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    let points = POINTS.get_or_init(|| vec![0.5f32; 3 * GAIT_MAX_PATH_POINTS as usize]);
    let fix_str = |p: *const c_char| if p.is_null() { p } else { strings.strings[0].as_ptr() };
    let status = match kind % 9 {
        0 => {
            let mut storage = as_struct::<GaitRuntimeConfig>(bytes);
            // `asset_root` is NULL or a C string, as the header requires of a caller.
            let config = storage.as_mut_ptr().cast::<GaitRuntimeConfig>();
            // SAFETY: `storage` is 8-aligned and holds at least a whole config.
            unsafe { (*config).asset_root = fix_str((*config).asset_root) };
            let mut runtime: *mut GaitRuntime = std::ptr::null_mut();
            // SAFETY: `storage` holds `struct_size` readable bytes.
            let status = unsafe { gait::gait_runtime_create(storage.as_ptr().cast(), &mut runtime) };
            if status == GaitStatus::Ok {
                assert_eq!(gait::gait_runtime_destroy(runtime), GaitStatus::Ok);
            } else {
                assert!(runtime.is_null(), "a failed create leaves *out NULL");
            }
            status
        }
        1 => {
            let mut runtime: *mut GaitRuntime = std::ptr::null_mut();
            // SAFETY: NULL config asks for the defaults.
            assert_eq!(unsafe { gait::gait_runtime_create(std::ptr::null(), &mut runtime) }, GaitStatus::Ok);
            let mut storage = as_struct::<GaitSceneDesc>(bytes);
            // The header's contract: `name` is NULL or a C string. Arbitrary bytes there
            // would be the caller's bug, not the library's, so keep it a valid one.
            let desc = storage.as_mut_ptr().cast::<GaitSceneDesc>();
            // SAFETY: `storage` is 8-aligned and at least `sizeof(GaitSceneDesc)` long.
            unsafe { (*desc).name = if (*desc).name.is_null() { std::ptr::null() } else { c"fuzz scene".as_ptr() } };
            let mut builder: *mut GaitSceneBuilder = std::ptr::null_mut();
            // SAFETY: `storage` holds `struct_size` readable bytes.
            let status = unsafe { gait::gait_scene_begin(runtime, storage.as_ptr().cast(), &mut builder) };
            if status == GaitStatus::Ok {
                assert_eq!(gait::gait_scene_builder_free(builder), GaitStatus::Ok);
            }
            assert_eq!(gait::gait_runtime_destroy(runtime), GaitStatus::Ok);
            status
        }
        2 => {
            let mut storage = as_struct::<GaitTourRequest>(bytes);
            let request = storage.as_mut_ptr().cast::<GaitTourRequest>();
            // SAFETY: `storage` is 8-aligned and at least `sizeof(GaitTourRequest)` long.
            unsafe { fix_rig(&mut (*request).rig, &valid_rig) };
            // SAFETY: `storage` holds `struct_size` readable bytes.
            unsafe { gait::fuzzing::check_tour_request(storage.as_ptr().cast()) }
        }
        3 => {
            let mut storage = as_struct::<GaitShotsRequest>(bytes);
            let request = storage.as_mut_ptr().cast::<GaitShotsRequest>();
            // SAFETY: `storage` is 8-aligned and at least `sizeof(GaitShotsRequest)` long.
            unsafe { fix_rig(&mut (*request).rig, &valid_rig) };
            // SAFETY: `storage` holds `struct_size` readable bytes.
            unsafe { gait::fuzzing::check_shots_request(storage.as_ptr().cast()) }
        }
        4 => {
            // A rig description on an otherwise default tour request.
            let mut storage = as_struct::<GaitRigDesc>(bytes);
            let desc = storage.as_mut_ptr().cast::<GaitRigDesc>();
            // SAFETY: `storage` is 8-aligned and at least `sizeof(GaitRigDesc)` long.
            unsafe { strings.fix(&mut *desc) };
            // SAFETY: all-zero is a valid request (integers, floats, NULL pointers).
            let mut request: GaitTourRequest = unsafe { std::mem::zeroed() };
            request.struct_size = size_of::<GaitTourRequest>() as u32;
            request.rig = desc;
            // SAFETY: the request is complete; its rig holds `struct_size` readable bytes
            // whose pointers are NULL or valid for any count up to the maxima.
            unsafe { gait::fuzzing::check_tour_request(&request) }
        }
        5 => {
            let mut storage = as_struct::<GaitFollowRequest>(bytes);
            let r = storage.as_mut_ptr().cast::<GaitFollowRequest>();
            // SAFETY: `storage` is 8-aligned and at least `sizeof(GaitFollowRequest)` long.
            unsafe {
                (*r).mode_name = if (*r).mode_name.is_null() { std::ptr::null() } else { c"orbit".as_ptr() };
                (*r).subject = fix_str((*r).subject);
            }
            // SAFETY: `storage` holds `struct_size` readable bytes, its strings valid.
            unsafe { gait::fuzzing::check_follow_request(storage.as_ptr().cast()) }
        }
        6 => {
            let mut storage = as_struct::<GaitFigureDesc>(bytes);
            let d = storage.as_mut_ptr().cast::<GaitFigureDesc>();
            // SAFETY: as above; `points` holds GAIT_MAX_PATH_POINTS points.
            unsafe {
                (*d).name = fix_str((*d).name);
                if !(*d).path_points.is_null() {
                    (*d).path_points = points.as_ptr();
                }
            }
            // SAFETY: `storage` holds `struct_size` readable bytes, its pointers valid.
            unsafe { gait::fuzzing::check_figure_desc(storage.as_ptr().cast()) }
        }
        7 => {
            let mut storage = as_struct::<GaitPathSubjectDesc>(bytes);
            let d = storage.as_mut_ptr().cast::<GaitPathSubjectDesc>();
            // SAFETY: as above; `points` holds GAIT_MAX_PATH_POINTS points (and as many times).
            unsafe {
                (*d).select = fix_str((*d).select);
                (*d).name = fix_str((*d).name);
                if !(*d).points.is_null() {
                    (*d).points = points.as_ptr();
                }
                if !(*d).times_s.is_null() {
                    (*d).times_s = points.as_ptr();
                }
            }
            // SAFETY: `storage` holds `struct_size` readable bytes, its pointers valid.
            unsafe { gait::fuzzing::check_path_subject_desc(storage.as_ptr().cast()) }
        }
        _ => {
            let mut storage = as_struct::<GaitImitateRequest>(bytes);
            let r = storage.as_mut_ptr().cast::<GaitImitateRequest>();
            // SAFETY: `storage` is 8-aligned and at least `sizeof(GaitImitateRequest)` long.
            unsafe { (*r).subject = fix_str((*r).subject) };
            // SAFETY: `storage` holds `struct_size` readable bytes, its string valid.
            unsafe { gait::fuzzing::check_imitate_request(storage.as_ptr().cast()) }
        }
    };
    assert_ne!(status, GaitStatus::Internal, "an internal error (a caught panic) on a caller's struct");
}
