//! Status codes, the thread-local last error, and the guard that keeps panics and bad
//! arguments from crossing the C boundary.

use std::cell::RefCell;
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What a `gait_*` call returns. `GAIT_STATUS_OK` is 0; every other value comes with a
/// message from `gait_last_error`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitStatus {
    /// Success.
    Ok = 0,
    /// A required pointer argument was NULL, a NULL handle included.
    NullPointer = 1,
    /// A struct's `struct_size` is smaller than the struct's first version (or zero).
    StructSize = 2,
    /// A handle that was freed (or is being freed), never created, or of another kind.
    InvalidHandle = 3,
    /// An argument is outside its documented range (every numeric field and parameter
    /// documents one; the `GAIT_MAX_*` constants), not finite, not a value of its enum,
    /// not valid UTF-8, or a pointer is not aligned for its type. The one status for
    /// every out-of-range value.
    InvalidArgument = 4,
    /// A caller buffer is too small; the message says how large it must be.
    BufferTooSmall = 5,
    /// A scene could not be loaded or built (missing file, bad data).
    Scene = 6,
    /// A policy could not be loaded or does not fit the scene.
    Policy = 7,
    /// Rendering failed.
    Render = 8,
    /// Planning a tour, shots or a moving-subject shot failed.
    Plan = 9,
    /// A bug inside the library (a caught panic); please report the message.
    Internal = 10,
    /// A handle the call was using (its runtime, scene, policy or builder) was freed by
    /// another thread while the call ran; the call created nothing. (ABI 4)
    Destroyed = 11,
    /// An export file or folder could not be written (`gait_follow_export`: the folder
    /// is not ours, a file cannot be created or replaced); the message names the path.
    /// (ABI 7)
    Export = 12,
}

/// A failed call: its status and a message for `gait_last_error`.
#[derive(Debug)]
pub struct FfiError {
    pub status: GaitStatus,
    pub message: String,
}

impl FfiError {
    pub fn new(status: GaitStatus, message: impl Into<String>) -> Self {
        Self { status, message: message.into() }
    }
}

impl From<gait_host::HostError> for FfiError {
    /// The host layer's error with the status of its kind.
    fn from(e: gait_host::HostError) -> Self {
        use gait_host::HostError as H;
        let status = match &e {
            // Every out-of-range value is an Argument error in the host layer.
            H::Argument { .. } => GaitStatus::InvalidArgument,
            H::Scene { .. } => GaitStatus::Scene,
            H::Policy { .. } => GaitStatus::Policy,
            H::Plan { .. } | H::Follow { .. } => GaitStatus::Plan,
            H::Export { .. } => GaitStatus::Export,
        };
        Self::new(status, e.to_string())
    }
}

/// `Result` of the functions behind the C entry points.
pub type FfiResult<T = ()> = Result<T, FfiError>;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_last_error(message: &str) {
    // Interior NULs cannot be in a C string; they would cut the message short.
    let c = CString::new(message.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

/// Runs `f`, turning an error or a panic into a status and the thread's last error.
pub fn guard(name: &str, f: impl FnOnce() -> FfiResult) -> GaitStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => GaitStatus::Ok,
        Ok(Err(e)) => {
            set_last_error(&format!("{name}: {}", e.message));
            e.status
        }
        Err(payload) => {
            let msg = gait_runtime::panic::panic_message(payload.as_ref());
            set_last_error(&format!("{name}: internal error: {msg} (please report this)"));
            GaitStatus::Internal
        }
    }
}

/// The message of the most recent failed `gait_*` call on the calling thread, or an
/// empty string. Owned by the library; valid until the next failed call on this thread.
/// Never NULL.
#[no_mangle]
pub extern "C" fn gait_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// `ptr` if it is non-NULL and aligned to `align` bytes: `NullPointer` or
/// `InvalidArgument` naming the argument otherwise. A misaligned pointer is refused
/// before anything is read through it (a reference to it would be undefined behaviour).
pub fn checked_ptr<T>(ptr: *const T, align: usize, name: &str) -> FfiResult<*const T> {
    if ptr.is_null() {
        return Err(FfiError::new(GaitStatus::NullPointer, format!("`{name}` is NULL")));
    }
    if !(ptr as usize).is_multiple_of(align) {
        return Err(FfiError::new(GaitStatus::InvalidArgument, format!("`{name}` ({ptr:p}) is not aligned to {align} bytes")));
    }
    Ok(ptr)
}

/// A copy of a plain pointer argument (no `struct_size`: `GaitPose`), or `NullPointer` /
/// `InvalidArgument` (misaligned) naming the argument.
///
/// # Safety
/// `ptr` must be NULL or point to a readable `T` for the duration of the call.
pub unsafe fn arg<T: Copy>(ptr: *const T, name: &str) -> FfiResult<T> {
    let ptr = checked_ptr(ptr, std::mem::align_of::<T>(), name)?;
    // SAFETY: non-null, aligned, and readable by the caller's contract.
    Ok(unsafe { ptr.read() })
}

/// Writes `value` through an out pointer, or reports it NULL or misaligned.
///
/// # Safety
/// `out` is NULL or points to writable storage for a `T`.
pub unsafe fn write_out<T>(out: *mut T, value: T, name: &str) -> FfiResult {
    let out = checked_ptr(out, std::mem::align_of::<T>(), name)?.cast_mut();
    // SAFETY: non-null, aligned, and writable by the caller's contract.
    unsafe { out.write(value) };
    Ok(())
}

/// An `out` handle argument, checked and set to NULL, so that `*out` is NULL whenever the
/// call fails; `NullPointer` when it is NULL, `InvalidArgument` when misaligned.
///
/// # Safety
/// `out` is NULL or points to writable storage for a pointer.
pub unsafe fn out_ptr<T>(out: *mut *mut T) -> FfiResult<*mut *mut T> {
    // SAFETY: forwarded contract.
    unsafe { write_out(out, std::ptr::null_mut(), "out") }?;
    Ok(out)
}

/// A UTF-8 string from a C string argument.
///
/// # Safety
/// `ptr` must be NULL or a NUL-terminated string.
pub unsafe fn string_arg(ptr: *const c_char, name: &str) -> FfiResult<String> {
    if ptr.is_null() {
        return Err(FfiError::new(GaitStatus::NullPointer, format!("`{name}` is NULL")));
    }
    // SAFETY: non-null and NUL-terminated by the caller's contract.
    let c = unsafe { std::ffi::CStr::from_ptr(ptr) };
    c.to_str().map(str::to_owned).map_err(|_| FfiError::new(GaitStatus::InvalidArgument, format!("`{name}` is not valid UTF-8")))
}

/// A slice from a pointer and a length; NULL is allowed only for an empty slice.
///
/// # Safety
/// `ptr` must be NULL or point to `len` valid elements.
pub unsafe fn slice_arg<'a, T>(ptr: *const T, len: usize, name: &str) -> FfiResult<&'a [T]> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(FfiError::new(GaitStatus::NullPointer, format!("`{name}` is NULL but its length is {len}")));
    }
    checked_ptr(ptr, std::mem::align_of::<T>(), name)?;
    // SAFETY: the caller guarantees `len` valid elements; the pointer is aligned.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}
