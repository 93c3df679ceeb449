//! libFuzzer's `ply_import` target: [`gait_fuzz::targets::ply_import`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::ply_import(data));
