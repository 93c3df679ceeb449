//! The runtime handle: settings shared by everything created from it.

use std::ffi::c_char;
use std::path::PathBuf;

use gait_host::SceneOptions;
use gait_runtime::SceneKind;
use gait_importers::{AssetAccess, LoadLimits, LoadOptions};

use crate::abi::{holds, read_struct, Versioned};
use crate::error::{guard, out_ptr, string_arg, FfiError, FfiResult, GaitStatus};
use crate::handle::{self, Call, Object};

/// Opaque runtime handle. Create with `gait_runtime_create`, free with
/// `gait_runtime_destroy`, which also frees every scene, policy, tour and shot list
/// created from it.
pub struct GaitRuntime {
    _private: [u8; 0],
}

/// Settings of a runtime. Zero means "the default" for every field, so
/// `GaitRuntimeConfig c = {sizeof c, GAIT_ABI_VERSION};` (or `{sizeof c}`) is a complete
/// configuration. A caller compiled against an older header passes a smaller
/// `struct_size` (ABI 3: 16 bytes, up to `clearance_m`): the fields past it take their
/// defaults.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitRuntimeConfig {
    /// `sizeof(GaitRuntimeConfig)`, at least 16 (the first version).
    pub struct_size: u32,
    /// `GAIT_ABI_VERSION` of the header the caller was compiled with,
    /// `GAIT_ABI_VERSION_MIN..=GAIT_ABI_VERSION`; 0: this library's version.
    pub abi_version: u32,
    /// Side in pixels of the view the aesthetic model scores,
    /// `GAIT_MIN_AESTHETIC_SIZE..=GAIT_MAX_AESTHETIC_SIZE` (16..=4096); 0: 240 (GAIT).
    pub aesthetic_size: u32,
    /// Least camera-to-surface distance in meters, finite and > 0; 0: 0.15.
    pub clearance_m: f32,
    /// Most bytes of one scene file or asset a load reads (any value ≥ 1); 0: 2 GiB. (ABI 4)
    pub max_file_bytes: u64,
    /// Most triangles of one loaded scene, after instancing (≥ 1); 0: 50 million. (ABI 4)
    pub max_triangles: u64,
    /// Most meshes (instances included) of one loaded scene (≥ 1); 0: 1 million. (ABI 4)
    pub max_instances: u64,
    /// Most decoded texture bytes (RGBA8) of one loaded scene (≥ 1); 0: 4 GiB. (ABI 4)
    pub max_texture_bytes: u64,
    /// Deepest nesting a load follows (node and prim hierarchies, references, instancers;
    /// ≥ 1); 0: 256. (ABI 4)
    pub max_nesting_depth: u32,
    /// Nonzero: a scene file may read assets anywhere the process can; zero: only regular
    /// files under the asset root (`asset_root`). (ABI 4)
    pub allow_outside_assets: u32,
    /// The kind of every scene this runtime loads or builds (a `GaitSceneKind`): its
    /// camera domain, judge and built-in policy; `GAIT_SCENE_KIND_AUTO` (0): detected
    /// from each scene's geometry. (ABI 5)
    pub scene_kind: u32,
    /// The folder every scene file's assets must lie in (an asset library's root, UTF-8,
    /// relative to the working directory; it must hold the scene file), copied at
    /// creation; NULL: the working directory when the scene lies under it (not `/` or the
    /// home directory), else the scene file's folder. (ABI 10)
    pub asset_root: *const c_char,
    /// Longest side in pixels a texture is kept at, larger ones filtered down (≥ 1); 0:
    /// 1024. (ABI 10)
    pub max_texture_side: u32,
}

// SAFETY: repr(C), struct_size first, plain integers, floats and a raw pointer.
unsafe impl Versioned for GaitRuntimeConfig {
    const NAME: &'static str = "GaitRuntimeConfig";
    const MIN_SIZE: usize = std::mem::offset_of!(GaitRuntimeConfig, max_file_bytes);
    // ABI 3's struct had only 4-byte fields.
    const MIN_ALIGN: usize = 4;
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

/// A scene's kind as the C ABI names it (`GaitSceneInfo::scene_kind`,
/// `GaitRuntimeConfig::scene_kind`, `GaitSceneDesc::scene_kind`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitSceneKind {
    /// Detected from the geometry (in `GaitSceneInfo`: never).
    #[allow(dead_code)] // named for C only: the 0 of every kind field
    Auto = 0,
    /// The camera inside an enclosing shell.
    Interior = 1,
    /// One thing seen from outside: the camera on a shell around it.
    Object = 2,
    /// A ground with things on it and no ceiling.
    Open = 3,
}

impl GaitSceneKind {
    /// The C value of `kind`.
    pub fn of(kind: SceneKind) -> u32 {
        (match kind {
            SceneKind::Interior => GaitSceneKind::Interior,
            SceneKind::Object => GaitSceneKind::Object,
            SceneKind::Open => GaitSceneKind::Open,
        }) as u32
    }
}

/// The kind a C field asks for (`None`: detect), or an error naming `what`.
pub(crate) fn scene_kind_arg(value: u32, what: &str) -> FfiResult<Option<SceneKind>> {
    match value {
        0 => Ok(None),
        1 => Ok(Some(SceneKind::Interior)),
        2 => Ok(Some(SceneKind::Object)),
        3 => Ok(Some(SceneKind::Open)),
        other => Err(FfiError::new(GaitStatus::InvalidArgument, format!("{what} is {other}: expected GAIT_SCENE_KIND_AUTO (0), _INTERIOR (1), _OBJECT (2) or _OPEN (3)"))),
    }
}

/// `value`, or `default` where the caller left 0.
fn or_default<T: PartialEq + Default>(value: T, default: T) -> T {
    if value == T::default() {
        default
    } else {
        value
    }
}

/// The load options of `c`: the importers' default for every limit left at 0.
///
/// # Safety
/// `c.asset_root`, where `c` covers it, is NULL or a NUL-terminated string.
unsafe fn load_options(c: &GaitRuntimeConfig) -> FfiResult<LoadOptions> {
    let d = LoadLimits::default();
    let limits = LoadLimits {
        max_file_bytes: or_default(c.max_file_bytes, d.max_file_bytes),
        max_triangles: or_default(c.max_triangles, d.max_triangles),
        max_instances: or_default(c.max_instances, d.max_instances),
        max_texture_bytes: or_default(c.max_texture_bytes, d.max_texture_bytes),
        max_texture_side: or_default(c.max_texture_side, d.max_texture_side),
        max_nesting_depth: or_default(c.max_nesting_depth, d.max_nesting_depth),
    };
    let root = if holds(c, std::mem::offset_of!(GaitRuntimeConfig, asset_root) + std::mem::size_of::<*const c_char>()) { c.asset_root } else { std::ptr::null() };
    // SAFETY: NULL or NUL-terminated by the caller's contract.
    let asset_root = if root.is_null() { None } else { Some(PathBuf::from(unsafe { string_arg(root, "config->asset_root") }?)) };
    Ok(LoadOptions { limits, assets: if c.allow_outside_assets != 0 { AssetAccess::Anywhere } else { AssetAccess::InsideRoot }, asset_root })
}

/// The runtime `config` describes.
///
/// # Safety
/// As [`load_options`].
unsafe fn create(config: Option<GaitRuntimeConfig>) -> FfiResult<RuntimeState> {
    let mut options = SceneOptions::default();
    if let Some(c) = config {
        let (oldest, current) = (crate::GAIT_ABI_VERSION_MIN, crate::GAIT_ABI_VERSION);
        if c.abi_version != 0 && !(oldest..=current).contains(&c.abi_version) {
            return Err(FfiError::new(GaitStatus::InvalidArgument, format!("config->abi_version is {}, this library serves headers of ABI {oldest}..={current} (or 0: the current one)", c.abi_version)));
        }
        options.aesthetic_size = or_default(c.aesthetic_size, options.aesthetic_size);
        options.clearance_m = or_default(c.clearance_m, options.clearance_m);
        // SAFETY: forwarded contract.
        options.load = unsafe { load_options(&c) }?;
        options.scene_kind = scene_kind_arg(c.scene_kind, "config->scene_kind")?;
    }
    // The host layer checks the ranges, as for every front end.
    options.env_config().map_err(FfiError::from)?;
    Ok(RuntimeState { scene_options: options })
}

/// Creates a runtime. `config` may be NULL for the defaults. On success `*out` holds the
/// new handle; the caller owns it and frees it with `gait_runtime_destroy`.
///
/// # Safety
/// `config` is NULL or points to a `GaitRuntimeConfig` whose `asset_root` is NULL or a
/// NUL-terminated string; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_runtime_create(config: *const GaitRuntimeConfig, out: *mut *mut GaitRuntime) -> GaitStatus {
    guard("gait_runtime_create", || {
        // SAFETY (both): valid or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        let config = if config.is_null() { None } else { Some(unsafe { read_struct(config, "config") }?) };
        // SAFETY: the config's strings are valid by the contract above.
        let state = unsafe { create(config) }?;
        let key = Call::new().insert(0, Object::Runtime(std::sync::Arc::new(state)))?;
        // SAFETY: checked non-null and aligned above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

/// Frees a runtime and everything created from it (scenes, builders, policies, tours,
/// shot lists). Using any of those handles afterwards returns
/// `GAIT_STATUS_INVALID_HANDLE`; a stale handle (a double free) is reported the same way,
/// NULL is `GAIT_STATUS_NULL_POINTER`.
///
/// Calls in flight on other threads that use the runtime or anything made from it: this
/// call waits until they return (a long tour takes as long as its planning). They return
/// `GAIT_STATUS_DESTROYED` and create nothing, so no handle of the runtime outlives this
/// call; calls that start meanwhile return `GAIT_STATUS_INVALID_HANDLE`.
#[no_mangle]
pub extern "C" fn gait_runtime_destroy(runtime: *mut GaitRuntime) -> GaitStatus {
    guard("gait_runtime_destroy", || handle::free(handle::key(runtime), "runtime", |o| matches!(o, Object::Runtime(_))).map(drop))
}

/// The runtime behind a handle, looked up for `call`.
pub fn runtime(call: &mut Call, ptr: *const GaitRuntime) -> FfiResult<(std::sync::Arc<RuntimeState>, u64)> {
    let key = handle::key(ptr);
    let (state, _) = call.get(key, "runtime", |o| match o {
        Object::Runtime(r) => Some(r.clone()),
        _ => None,
    })?;
    Ok((state, key))
}
