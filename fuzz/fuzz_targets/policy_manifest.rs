//! libFuzzer's `policy_manifest` target: [`gait_fuzz::targets::policy_manifest`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::policy_manifest(data));
