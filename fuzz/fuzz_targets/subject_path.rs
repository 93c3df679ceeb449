//! Feeds arbitrary bytes to the `--subject-path` JSON reader, applies what parses to a
//! small room (a box moved along the path, or the figure on a path it names) and samples
//! every subject over its motion. Any panic is a bug: bad input must give a `HostError`.
#![no_main]

use gait_host::subject::{add_subjects, parse_path_specs, SubjectSpec};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(specs) = parse_path_specs(data) else { return };
    let mut scene = gait_fuzz::small_room();
    let specs: Vec<SubjectSpec> = specs.into_iter().map(SubjectSpec::Path).collect();
    if add_subjects(&mut scene, "fuzz", &specs).is_ok() {
        gait_fuzz::sample_subjects(&scene);
    }
});
