//! CPU state after a tract inference.
//!
//! tract's hand-written x86-64 kernels return with the upper halves of the AVX registers
//! still in use (no `vzeroupper`). Until something clears them, every SSE instruction on
//! that thread — most of the crate's scalar float code, and that of threads it spawns,
//! which inherit the register state — pays a state-transition penalty: measured here,
//! the composition score's depth term took 8.4 ms instead of 0.35 ms per 240² view after
//! one policy forward. Every tract run in the crate therefore goes through [`run`].

use tract_onnx::prelude::*;

/// Runs `plan` on `inputs`, then clears the upper AVX register state.
pub(crate) fn run(plan: &std::sync::Arc<TypedRunnableModel>, inputs: TVec<TValue>) -> TractResult<TVec<TValue>> {
    let outputs = plan.run(inputs);
    clear_upper_avx_state();
    outputs
}

/// Clears the upper halves of the AVX registers where the CPU has them (`vzeroupper`);
/// nothing elsewhere.
fn clear_upper_avx_state() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX (checked just above).
        unsafe { zero_upper() }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}

#[cfg(all(test, target_arch = "x86_64"))]
pub(crate) mod tests {
    use std::arch::x86_64::{__cpuid, __cpuid_count, _xgetbv};

    /// Whether the upper AVX register halves are in use on this thread (XINUSE bit 2 via
    /// `xgetbv(1)`); `None` where the CPU cannot tell.
    pub(crate) fn upper_avx_state_in_use() -> Option<bool> {
        // XGETBV with ECX = 1 exists when CPUID.(EAX=0DH, ECX=1):EAX[2] is set.
        if __cpuid(0).eax < 0xD || __cpuid_count(0xD, 1).eax & 0b100 == 0 || !std::arch::is_x86_feature_detected!("xsave") {
            return None;
        }
        // SAFETY: XSAVE and XGETBV with ECX = 1 are supported (checked above).
        let in_use = unsafe { xinuse() };
        Some(in_use & 0b100 != 0)
    }

    #[target_feature(enable = "xsave")]
    fn xinuse() -> u64 {
        // SAFETY: the caller checked that XGETBV accepts ECX = 1.
        unsafe { _xgetbv(1) }
    }
}
