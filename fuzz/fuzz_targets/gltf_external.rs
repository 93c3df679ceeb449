//! A glTF with external files: the input is split at each [`gait_fuzz::FILE_SEPARATOR`]
//! into the JSON document, a buffer file `a.bin` and an image file `t.png` beside it, so
//! URIs that name those, `../outside.bin` or absolute paths reach the asset resolver. Any
//! panic is a bug; a read outside the scene's folder must be refused.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut parts = gait_fuzz::split_files(data).into_iter();
    let json = parts.next().unwrap_or_default();
    gait_fuzz::scene_file("a.bin", parts.next().unwrap_or_default());
    gait_fuzz::scene_file("t.png", parts.next().unwrap_or_default());
    let path = gait_fuzz::scene_file("fuzz.gltf", json);
    let _ = gait_importers::gltf::load_with_options(&path, &gait_fuzz::options());
});
