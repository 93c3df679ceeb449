//! libFuzzer's `obj_import` target: [`gait_fuzz::targets::obj_import`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::obj_import(data));
