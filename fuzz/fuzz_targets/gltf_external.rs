//! libFuzzer's `gltf_external` target: [`gait_fuzz::targets::gltf_external`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::gltf_external(data));
