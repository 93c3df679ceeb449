//! Feeds arbitrary text to the policy manifest parser and its consistency checks. Any
//! panic or unbounded allocation is a bug: a bad manifest must give a `PolicyError`.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(manifest) = gait_runtime::policy::parse_manifest(text, Path::new("fuzz.manifest.json")) {
        let _ = manifest.problems();
        let _ = manifest.input_names();
    }
});
