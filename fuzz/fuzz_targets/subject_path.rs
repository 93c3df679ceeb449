//! libFuzzer's `subject_path` target: [`gait_fuzz::targets::subject_path`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::subject_path(data));
