//! Structs that grow: how the library reads and writes a caller's struct whose
//! `struct_size` may be that of an older or a newer header (docs/architecture.md
//! § Hardening).
//!
//! Only `struct_size` is read first (a `u32` at offset 0, after the NULL and alignment
//! checks). Then exactly `min(struct_size, sizeof)` bytes are copied, so nothing past the
//! caller's struct is read or written:
//! - an input from an older header gets the zero default (zero means "the default" in
//!   every input field) for every field past its size; a newer header's extra fields are
//!   not read;
//! - an output is filled up to `min(struct_size, sizeof)` bytes, and `struct_size` is
//!   set to that number, so the caller sees how much the library filled.
//!
//! A field added later must start at or after the previous version's `sizeof` (never in
//! its tail padding), or an old caller's padding bytes would be read as the new field;
//! `tests/c_api.rs` checks the offsets of every released version. A pointer field past
//! the first version is read only when `struct_size` covers all of it ([`holds`]): a
//! `struct_size` that cuts through it would leave a pointer of mixed bytes.

use crate::error::{checked_ptr, FfiError, FfiResult, GaitStatus};

/// A `#[repr(C)]` struct of the C ABI that starts with `uint32_t struct_size`.
///
/// # Safety
/// The implementor is `#[repr(C)]`, its first field is the `u32` `struct_size`, it is at
/// least 4 bytes, and every bit pattern is a valid value of it (integers, floats, raw
/// pointers and arrays of them; enums are passed as `u32`), all zeros included.
pub unsafe trait Versioned: Copy {
    /// The C name, for messages.
    const NAME: &'static str;
    /// Bytes of the struct's first version (its fields' end): a smaller `struct_size`
    /// is refused with `GAIT_STATUS_STRUCT_SIZE`.
    const MIN_SIZE: usize;
    /// The alignment every version shares (the first version's): a pointer less aligned
    /// is refused. The library copies bytes, so this is all it relies on.
    const MIN_ALIGN: usize = std::mem::align_of::<Self>();
}

/// The caller's `struct_size`, after the NULL and alignment checks, once it is at least
/// [`Versioned::MIN_SIZE`].
///
/// # Safety
/// `ptr` is NULL or points to at least 4 readable bytes.
unsafe fn struct_size<T: Versioned>(ptr: *const T, name: &str) -> FfiResult<usize> {
    let ptr = checked_ptr(ptr, T::MIN_ALIGN, name)?;
    // SAFETY: non-null and 4-aligned (MIN_ALIGN ≥ 4: struct_size is a u32); the first 4
    // bytes are the caller's struct_size.
    let size = unsafe { ptr.cast::<u32>().read() } as usize;
    if size < T::MIN_SIZE {
        return Err(FfiError::new(
            GaitStatus::StructSize,
            format!("{name}->struct_size is {size}; this library reads {} of {} bytes or more (set it to sizeof({}))", T::NAME, T::MIN_SIZE, T::NAME),
        ));
    }
    Ok(size)
}

/// A copy of the caller's input struct: its first `min(struct_size, sizeof)` bytes over
/// all-zero defaults.
///
/// # Safety
/// `ptr` is NULL or points to `struct_size` readable bytes.
pub unsafe fn read_struct<T: Versioned>(ptr: *const T, name: &str) -> FfiResult<T> {
    // SAFETY: forwarded contract.
    let size = unsafe { struct_size(ptr, name) }?;
    let n = size.min(std::mem::size_of::<T>());
    let mut value = std::mem::MaybeUninit::<T>::zeroed();
    // SAFETY: `ptr` holds `size ≥ n` readable bytes; `value` has `sizeof(T) ≥ n` bytes.
    unsafe { std::ptr::copy_nonoverlapping(ptr.cast::<u8>(), value.as_mut_ptr().cast::<u8>(), n) };
    // SAFETY: every bit pattern is a valid T (the trait's contract).
    Ok(unsafe { value.assume_init() })
}

/// Whether the caller's struct that [`read_struct`] copied into `value` holds the bytes
/// up to `end` (a field's offset plus its size): a field its `struct_size` does not cover
/// whole keeps its default.
pub fn holds<T: Versioned>(value: &T, end: usize) -> bool {
    // SAFETY: struct_size is the u32 at offset 0 of T (the trait's contract).
    let size = unsafe { std::ptr::from_ref(value).cast::<u32>().read() } as usize;
    size >= end
}

/// A caller's output struct, checked before the library computes what goes in it.
pub struct OutStruct<T> {
    ptr: *mut T,
    size: usize,
}

impl<T: Versioned> OutStruct<T> {
    /// Checks `ptr` (NULL, alignment, `struct_size`).
    ///
    /// # Safety
    /// `ptr` is NULL or points to `struct_size` writable bytes that stay valid until
    /// [`OutStruct::write`].
    pub unsafe fn new(ptr: *mut T, name: &str) -> FfiResult<Self> {
        // SAFETY: forwarded contract.
        let size = unsafe { struct_size(ptr.cast_const(), name) }?;
        Ok(Self { ptr, size })
    }

    /// Writes the first `min(struct_size, sizeof)` bytes of `value`, its `struct_size`
    /// set to that number: what the library filled.
    pub fn write(self, mut value: T) {
        let n = self.size.min(std::mem::size_of::<T>());
        // SAFETY: struct_size is the u32 at offset 0 of T (the trait's contract).
        unsafe { std::ptr::from_mut(&mut value).cast::<u32>().write(n as u32) };
        // SAFETY: the caller's struct holds `size ≥ n` writable bytes (checked in `new`).
        unsafe { std::ptr::copy_nonoverlapping(std::ptr::from_ref(&value).cast::<u8>(), self.ptr.cast::<u8>(), n) };
    }
}
