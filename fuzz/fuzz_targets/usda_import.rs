//! Feeds arbitrary bytes to the USD importer as a `.usda` file. Any panic, abort or
//! runaway allocation is a bug: malformed input must give a `UsdError`. Time-sampled
//! prims become moving subjects, sampled over their motion.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = gait_fuzz::scene_file("fuzz.usda", data);
    if let Ok(scene) = gait_importers::usd::load_with_options(&path, &gait_fuzz::options()) {
        gait_fuzz::sample_subjects(&scene);
    }
});
