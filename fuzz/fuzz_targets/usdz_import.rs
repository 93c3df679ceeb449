//! Feeds arbitrary bytes to the USD importer as a `.usdz` file. Any panic, abort or
//! runaway allocation is a bug: malformed input must give a `UsdError`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = gait_fuzz::scene_file("fuzz.usdz", data);
    let _ = gait_importers::usd::load_with_options(&path, &gait_fuzz::options());
});
