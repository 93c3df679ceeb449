//! Feeds arbitrary text to the URDF rig reader (urdf-rs, then our tree, limit and axis
//! checks), and solves the camera of any rig that loads. Any panic is a bug: a bad file
//! must give a `UrdfError`. Meshes resolve only inside an empty folder, so nothing
//! outside is read.
#![no_main]


use gait_importers::urdf::{rig_from_str, RigOptions};
use gait_runtime::rig::{IkOptions, IkTarget};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let dir = std::env::temp_dir().join("gait-fuzz-urdf-empty");
    let _ = std::fs::create_dir_all(&dir);
    if let Ok(rig) = rig_from_str(text, &dir.join("fuzz.urdf"), &RigOptions::default()) {
        let q = vec![0.1; rig.dof_count()];
        let (pose, _) = rig.camera_pose(&q);
        let _ = rig.link_transforms(&q);
        let _ = rig.solve(&IkTarget { pose, level: true }, None, &IkOptions { restarts: 1, max_iterations: 10, ..IkOptions::default() });
    }
});
