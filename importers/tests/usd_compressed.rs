//! Crate files whose integer and float arrays usd-core compressed (its writer's delta
//! coding, then LZ4) load with default options and with pxr's triangle count per mesh:
//! a 222 x 222 quad grid, whose constant `faceVertexCounts` decodes from a few dozen
//! bytes to a 196 KB buffer, and index arrays and primvars that are constant, a ramp,
//! random, empty and large (tests/usd_reference/compressed_arrays.py writes them).
//!
//! Needs `GAIT_PYTHON` = a Python with usd-core; skipped without it, except under CI.

mod usd_core;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use gait_importers::{usd, LoadOptions};

#[test]
fn compressed_arrays_written_by_usd_core_load_with_its_counts() {
    let Some(python) = usd_core::python() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = std::env::temp_dir().join(format!("gait-usd-compressed-{}", std::process::id()));
    let status = Command::new(&python).arg(root.join("tests/usd_reference/compressed_arrays.py")).arg(&out).status().expect("running GAIT_PYTHON");
    assert!(status.success(), "compressed_arrays.py failed: {status}");
    let expected: BTreeMap<String, BTreeMap<String, usize>> = serde_json::from_str(&std::fs::read_to_string(out.join("expected.json")).unwrap()).unwrap();
    assert_eq!(expected.len(), 2);
    for (file, meshes) in &expected {
        let scene = usd::load_with_options(Path::new(file), &LoadOptions::default()).unwrap_or_else(|e| panic!("{file}: {e}"));
        let mut got: BTreeMap<String, usize> = BTreeMap::new();
        for m in &scene.meshes {
            *got.entry(m.name.clone()).or_default() += m.indices.len() / 3;
        }
        // A mesh of empty arrays draws nothing, whether or not it is kept as a mesh.
        got.retain(|_, n| *n > 0);
        let drawn: BTreeMap<String, usize> = meshes.iter().filter(|(_, &n)| n > 0).map(|(k, &n)| (k.clone(), n)).collect();
        assert_eq!(got, drawn, "{file}: triangles per mesh here (left) and by usd-core (right)");
        assert!(!drawn.is_empty());
    }
    std::fs::remove_dir_all(&out).ok();
}
