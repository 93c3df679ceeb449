//! libFuzzer's `gltf_import` target: [`gait_fuzz::targets::gltf_import`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::gltf_import(data));
