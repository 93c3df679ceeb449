//! libFuzzer's `usdz_import` target: [`gait_fuzz::targets::usdz_import`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::usdz_import(data));
