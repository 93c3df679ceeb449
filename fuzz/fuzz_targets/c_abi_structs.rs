//! The C ABI's argument structs from arbitrary bytes: the first byte picks the struct,
//! the rest are its bytes (an 8-aligned copy, at least as long as the current struct so
//! any `struct_size` the bytes claim up to that is readable). Runtime configs and scene
//! descriptions go through the real entry points; tour and shot requests are read and
//! checked as `gait_suggest_tour` / `gait_suggest_shots` read them, without planning.
//! Pointer fields are kept NULL or valid, as the header requires of a caller. A panic
//! crossing the boundary (`GAIT_STATUS_INTERNAL`) or a read past `struct_size` (ASan) is
//! a bug.
#![no_main]

use std::mem::size_of;

use gait::{GaitRuntime, GaitRuntimeConfig, GaitSceneBuilder, GaitSceneDesc, GaitShotsRequest, GaitStatus, GaitTourRequest};
use libfuzzer_sys::fuzz_target;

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

fuzz_target!(|data: &[u8]| {
    let Some((&kind, bytes)) = data.split_first() else { return };
    let status = match kind % 4 {
        0 => {
            let storage = as_struct::<GaitRuntimeConfig>(bytes);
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
            let storage = as_struct::<GaitTourRequest>(bytes);
            // SAFETY: `storage` holds `struct_size` readable bytes.
            unsafe { gait::fuzzing::check_tour_request(storage.as_ptr().cast()) }
        }
        _ => {
            let storage = as_struct::<GaitShotsRequest>(bytes);
            // SAFETY: `storage` holds `struct_size` readable bytes.
            unsafe { gait::fuzzing::check_shots_request(storage.as_ptr().cast()) }
        }
    };
    assert_ne!(status, GaitStatus::Internal, "an internal error (a caught panic) on a caller's struct");
});
