//! Feeds arbitrary bytes to the glTF importer, as they are (JSON, or GLB when they start
//! with the `glTF` magic) and wrapped as the JSON chunk of a well-formed GLB container.
//! Animated nodes become moving subjects, sampled over their motion. Any panic is a
//! bug: malformed input must give a `GltfError`.
#![no_main]

use gait_importers::gltf;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(scene) = gltf::load_from_slice(data, None, "fuzz.gltf") {
        gait_fuzz::sample_subjects(&scene);
    }
    if !data.starts_with(b"glTF") && data.len() < u32::MAX as usize - 64 {
        let _ = gltf::load_from_slice(&as_glb_json_chunk(data), None, "fuzz.glb");
    }
});

/// `json` as the JSON chunk of a GLB with an empty BIN chunk.
fn as_glb_json_chunk(json: &[u8]) -> Vec<u8> {
    let pad = (4 - json.len() % 4) % 4;
    let json_len = json.len() + pad;
    let total = 12 + 8 + json_len + 8;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json);
    out.extend(std::iter::repeat_n(b' ', pad));
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out
}
