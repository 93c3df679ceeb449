//! libFuzzer's `urdf_rig` target: [`gait_fuzz::targets::urdf_rig`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::urdf_rig(data));
