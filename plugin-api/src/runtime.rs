//! The runtime handle: settings shared by everything created from it.

use std::ffi::c_char;

use gait_host::SceneOptions;

use crate::error::{arg, check_size, guard, out_ptr, FfiError, FfiResult, GaitStatus};
use crate::handle::{self, Object};

/// Opaque runtime handle. Create with `gait_runtime_create`, free with
/// `gait_runtime_destroy`, which also frees every scene, policy, tour and shot list
/// created from it.
pub struct GaitRuntime {
    _private: [u8; 0],
}

/// Settings of a runtime. Zero means "the default" for every numeric field, so
/// `GaitRuntimeConfig c = {sizeof c, GAIT_ABI_VERSION};` is a complete configuration.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitRuntimeConfig {
    /// `sizeof(GaitRuntimeConfig)`.
    pub struct_size: u32,
    /// `GAIT_ABI_VERSION` of the header the caller was compiled with.
    pub abi_version: u32,
    /// Side in pixels of the view the aesthetic model scores, 16..=4096; 0: 240 (GAIT).
    pub aesthetic_size: u32,
    /// Minimum camera-to-surface distance in meters, > 0; 0: 0.15.
    pub clearance_m: f32,
}

/// What a runtime holds.
pub struct RuntimeState {
    /// How every scene of this runtime is prepared (the host layer's defaults where the
    /// config says 0).
    pub scene_options: SceneOptions,
}

/// Version of this library as a NUL-terminated string, e.g. "0.1.0". Static; never NULL.
#[no_mangle]
pub extern "C" fn gait_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// The ABI version this library implements (`GAIT_ABI_VERSION` of its header).
#[no_mangle]
pub extern "C" fn gait_abi_version() -> u32 {
    crate::GAIT_ABI_VERSION
}

fn create(config: Option<&GaitRuntimeConfig>) -> FfiResult<RuntimeState> {
    let mut options = SceneOptions::default();
    if let Some(c) = config {
        check_size(c.struct_size, std::mem::size_of::<GaitRuntimeConfig>(), "GaitRuntimeConfig")?;
        if c.abi_version != crate::GAIT_ABI_VERSION {
            return Err(FfiError::new(GaitStatus::InvalidArgument, format!("GaitRuntimeConfig.abi_version is {}, this library implements {}", c.abi_version, crate::GAIT_ABI_VERSION)));
        }
        if c.aesthetic_size != 0 {
            options.aesthetic_size = c.aesthetic_size;
        }
        if c.clearance_m != 0.0 {
            options.clearance_m = c.clearance_m;
        }
    }
    options.env_config().map_err(FfiError::from)?;
    Ok(RuntimeState { scene_options: options })
}

/// Creates a runtime. `config` may be NULL for the defaults. On success `*out` holds the
/// new handle; the caller owns it and frees it with `gait_runtime_destroy`.
///
/// # Safety
/// `config` is NULL or points to a `GaitRuntimeConfig`; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_runtime_create(config: *const GaitRuntimeConfig, out: *mut *mut GaitRuntime) -> GaitStatus {
    guard("gait_runtime_create", || {
        let out = out_ptr(out)?;
        // SAFETY: NULL or a valid config by contract.
        let config = if config.is_null() { None } else { Some(unsafe { arg(config, "config") }?) };
        let state = create(config)?;
        let key = handle::insert(0, Object::Runtime(std::sync::Arc::new(state)));
        // SAFETY: `out` is non-null and writable by contract.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

/// Frees a runtime and everything created from it. Using any of those handles afterwards
/// returns `GAIT_STATUS_INVALID_HANDLE`. NULL is an error too, so a double free is reported.
#[no_mangle]
pub extern "C" fn gait_runtime_destroy(runtime: *mut GaitRuntime) -> GaitStatus {
    guard("gait_runtime_destroy", || {
        let key = handle::key(runtime);
        handle::get(key, "runtime", |o| matches!(o, Object::Runtime(_)).then_some(()))?;
        drop(handle::remove_owned_by(key));
        Ok(())
    })
}

/// The runtime behind a handle.
pub fn runtime(ptr: *const GaitRuntime) -> FfiResult<(std::sync::Arc<RuntimeState>, u64)> {
    let key = handle::key(ptr);
    let (state, _) = handle::get(key, "runtime", |o| match o {
        Object::Runtime(r) => Some(r.clone()),
        _ => None,
    })?;
    Ok((state, key))
}
