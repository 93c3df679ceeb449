//! What the `c_abi_structs` fuzz target calls (CONTRIBUTING.md § Fuzz): the C ABI's
//! reading and checking of a request struct, exactly as `gait_suggest_tour` and
//! `gait_suggest_shots` do it, without the planning that follows. Not part of the C
//! ABI.

use crate::abi::read_struct;
use crate::error::guard;
use crate::tour::{shot_spec, tour_spec};
use crate::{GaitShotsRequest, GaitStatus, GaitTourRequest};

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
        unsafe { tour_spec(&r, None) }?.to_request()?;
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
