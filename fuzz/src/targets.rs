//! The fuzz targets' bodies: one function per parser and per C struct a host fills in,
//! each taking one input. libFuzzer's binaries (`fuzz/fuzz_targets/`) call them under
//! coverage instrumentation; the smoke test (`fuzz/tests/smoke.rs`) replays the corpora
//! through them in the test profile (CONTRIBUTING.md § Fuzz). Any panic is a bug:
//! malformed input must give the parser's error.

use std::path::Path;

use gait_host::imitate::{parse_follow_reference, MAX_REFERENCE_FRAMES, MAX_REFERENCE_KEYPOINTS};
use gait_host::subject::{add_subjects, parse_path_specs, SubjectSpec};
use gait_importers::gltf;
use gait_importers::urdf::{rig_from_str, RigOptions};
use gait_runtime::rig::{IkOptions, IkTarget};

pub use crate::c_abi_structs::c_abi_structs;
use crate::{options, sample_subjects, scene_file, small_room, split_files};

/// A target: its name (the libFuzzer binary's) and its body.
pub type Target = (&'static str, fn(&[u8]));

/// Every target, by the name of its libFuzzer binary.
pub const TARGETS: [Target; 14] = [
    ("c_abi_structs", c_abi_structs),
    ("dae_import", dae_import),
    ("follow_reference", follow_reference),
    ("gltf_external", gltf_external),
    ("gltf_import", gltf_import),
    ("obj_import", obj_import),
    ("ply_import", ply_import),
    ("policy_manifest", policy_manifest),
    ("stl_import", stl_import),
    ("subject_path", subject_path),
    ("urdf_rig", urdf_rig),
    ("usda_import", usda_import),
    ("usdc_import", usdc_import),
    ("usdz_import", usdz_import),
];

/// Bytes as a mesh file named `name` in the scratch scene folder, loaded as a scene.
fn mesh_file(name: &str, data: &[u8]) {
    let _ = gait_importers::mesh_file::load_with_options(&scene_file(name, data), &options());
}

/// Bytes as an STL file (binary or ASCII).
pub fn stl_import(data: &[u8]) {
    mesh_file("fuzz.stl", data);
}

/// Bytes as a PLY file (ASCII or binary).
pub fn ply_import(data: &[u8]) {
    mesh_file("fuzz.ply", data);
}

/// Bytes as a COLLADA file.
pub fn dae_import(data: &[u8]) {
    mesh_file("fuzz.dae", data);
}

/// An OBJ with its MTL and a texture: the input split at each [`crate::FILE_SEPARATOR`]
/// into `fuzz.obj`, `fuzz.mtl` and `t.png` beside it, so `mtllib` and `map_Kd` lines
/// reach the files (and `../outside.bin` the asset root).
pub fn obj_import(data: &[u8]) {
    let mut parts = split_files(data).into_iter();
    let obj = parts.next().unwrap_or_default();
    scene_file("fuzz.mtl", parts.next().unwrap_or_default());
    scene_file("t.png", parts.next().unwrap_or_default());
    mesh_file("fuzz.obj", obj);
}

/// Bytes as a glTF / GLB (JSON, or GLB when they start with the `glTF` magic) and wrapped
/// as the JSON chunk of a well-formed GLB container. Animated nodes become moving
/// subjects, sampled over their motion.
pub fn gltf_import(data: &[u8]) {
    if let Ok(scene) = gltf::load_from_slice(data, None, "fuzz.gltf") {
        sample_subjects(&scene);
    }
    if !data.starts_with(b"glTF") && data.len() < u32::MAX as usize - 64 {
        let _ = gltf::load_from_slice(&as_glb_json_chunk(data), None, "fuzz.glb");
    }
}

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

/// A glTF with external files: the input split at each [`crate::FILE_SEPARATOR`] into
/// the JSON document, a buffer file `a.bin` and an image file `t.png` beside it, so URIs
/// that name those, `../outside.bin` or absolute paths reach the asset resolver. A read
/// outside the scene's folder must be refused.
pub fn gltf_external(data: &[u8]) {
    let mut parts = split_files(data).into_iter();
    let json = parts.next().unwrap_or_default();
    scene_file("a.bin", parts.next().unwrap_or_default());
    scene_file("t.png", parts.next().unwrap_or_default());
    let path = scene_file("fuzz.gltf", json);
    let _ = gltf::load_with_options(&path, &options());
}

/// Bytes as a `.usda` file; time-sampled prims become moving subjects, sampled over
/// their motion.
pub fn usda_import(data: &[u8]) {
    let path = scene_file("fuzz.usda", data);
    if let Ok(scene) = gait_importers::usd::load_with_options(&path, &options()) {
        sample_subjects(&scene);
    }
}

/// Bytes as a `.usdc` (crate) file.
pub fn usdc_import(data: &[u8]) {
    let path = scene_file("fuzz.usdc", data);
    let _ = gait_importers::usd::load_with_options(&path, &options());
}

/// Bytes as a `.usdz` package.
pub fn usdz_import(data: &[u8]) {
    let path = scene_file("fuzz.usdz", data);
    let _ = gait_importers::usd::load_with_options(&path, &options());
}

/// Text as a policy manifest, then its consistency checks.
pub fn policy_manifest(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(manifest) = gait_runtime::policy::parse_manifest(text, Path::new("fuzz.manifest.json")) {
        let _ = manifest.problems();
        let _ = manifest.input_names();
    }
}

/// Text as a URDF rig (urdf-rs, then our tree, limit and axis checks); the camera of any
/// rig that loads is solved. Meshes resolve only inside an empty folder, so nothing
/// outside is read.
pub fn urdf_rig(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let dir = crate::scratch_dir().join("urdf-empty");
    let _ = std::fs::create_dir_all(&dir);
    if let Ok(rig) = rig_from_str(text, &dir.join("fuzz.urdf"), &RigOptions::default()) {
        let q = vec![0.1; rig.dof_count()];
        let (pose, _) = rig.camera_pose(&q);
        let _ = rig.link_transforms(&q);
        let _ = rig.solve(&IkTarget { pose, level: true }, None, &IkOptions { restarts: 1, max_iterations: 10, ..IkOptions::default() });
    }
}

/// Bytes as a `gait follow --subject-path` JSON file, applied to a small room (a box
/// moved along the path, or the figure on a path it names), every subject sampled over
/// its motion.
pub fn subject_path(data: &[u8]) {
    let Ok(specs) = parse_path_specs(data) else { return };
    let mut scene = small_room();
    let specs: Vec<SubjectSpec> = specs.into_iter().map(SubjectSpec::Path).collect();
    if add_subjects(&mut scene, "fuzz", &specs).is_ok() {
        sample_subjects(&scene);
    }
}

/// Bytes as a user's reference shot (a `follow.json`, the input of `gait references
/// --from`); what parses must be one finite camera pose and one keypoint set per network
/// step, at increasing times, with no allocation the file's size does not bound.
pub fn follow_reference(data: &[u8]) {
    let Ok(r) = parse_follow_reference(data, "fuzz.json") else { return };
    let steps = r.poses.len();
    assert!((2..=MAX_REFERENCE_FRAMES).contains(&steps));
    assert!(r.times_s.len() == steps && r.keypoints.len() == steps);
    assert!(r.times_s.windows(2).all(|w| w[1] > w[0]));
    assert!(r.poses.iter().all(|p| p.position.is_finite() && p.yaw.is_finite() && p.pitch.is_finite() && p.yaw.abs() <= std::f32::consts::PI + 1e-3));
    assert!(r.keypoints.iter().all(|k| k.len() <= MAX_REFERENCE_KEYPOINTS && k.iter().all(|v| v.is_finite())));
}
