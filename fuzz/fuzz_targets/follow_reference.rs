//! libFuzzer's `follow_reference` target: [`gait_fuzz::targets::follow_reference`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::follow_reference(data));
