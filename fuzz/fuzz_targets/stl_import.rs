//! libFuzzer's `stl_import` target: [`gait_fuzz::targets::stl_import`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::stl_import(data));
