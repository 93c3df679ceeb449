//! libFuzzer's `c_abi_structs` target: [`gait_fuzz::targets::c_abi_structs`] under coverage instrumentation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gait_fuzz::targets::c_abi_structs(data));
