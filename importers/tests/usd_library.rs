//! A USD asset library in the standard layout (tests/usd_reference/asset_library.py writes
//! it with usd-core): components that reference `../geo/`, a shot that references
//! `../../assets/`. Named as the asset root (what the working directory gives when the
//! host runs from the library's root folder: cli/tests/hardening_usd.rs), the library
//! loads with usd-core's triangle count per mesh; a layer outside it stays refused, and
//! under the default root (the shot's folder) so does the library.
//!
//! Needs `GAIT_PYTHON` = a Python with usd-core; skipped without it, except under CI.

mod usd_core;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use gait_importers::{usd, AssetError, LoadOptions};

fn triangles_per_mesh(scene: &gait_runtime::Scene) -> BTreeMap<String, usize> {
    let mut got = BTreeMap::new();
    for m in &scene.meshes {
        *got.entry(m.name.clone()).or_default() += m.indices.len() / 3;
    }
    got
}

#[test]
fn an_asset_library_loads_from_its_root_with_usd_cores_counts() {
    let Some(python) = usd_core::python() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = std::env::temp_dir().join(format!("gait-usd-library-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(&python).arg(root.join("tests/usd_reference/asset_library.py")).arg(&out).status().expect("running GAIT_PYTHON");
    assert!(status.success(), "asset_library.py failed: {status}");
    let expected: BTreeMap<String, BTreeMap<String, usize>> = serde_json::from_str(&std::fs::read_to_string(out.join("expected.json")).unwrap()).unwrap();
    let library = out.join("library");
    let options = LoadOptions { asset_root: Some(library.clone()), ..LoadOptions::default() };
    assert_eq!(expected.len(), 3);
    for (file, meshes) in &expected {
        let scene = usd::load_with_options(&library.join(file), &options).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(&triangles_per_mesh(&scene), meshes, "{file}: triangles per mesh here (left) and by usd-core (right)");
        assert!(scene.metadata.warnings.is_empty(), "{file}: {:?}", scene.metadata.warnings);
    }
    // The shot composes a floor, the table's five boxes and two chairs of two.
    assert_eq!(expected["shots/s010/s010.usda"].len(), 1 + 5 + 2 * 2);

    // A layer outside the library is refused by name, though the library is the root.
    let escape = library.join("shots/s010/escape.usda");
    let msg = usd::load_with_options(&escape, &options).unwrap_err().to_string();
    assert!(msg.contains("escape.usda") && msg.contains("\"../../../outside.usda\"") && msg.contains("outside the asset root"), "{msg}");

    // Under the default root (the shot's own folder: the temp folder is not under the
    // working directory) the library's components are outside.
    let shot = library.join("shots/s010/s010.usda");
    match usd::load_with_options(&shot, &LoadOptions::default()) {
        Err(usd::UsdError::Asset(AssetError::OutsideRoot { asset, .. })) => assert!(asset.starts_with("../../assets/"), "{asset}"),
        Err(e) => panic!("expected an asset outside the root, got: {e}"),
        Ok(_) => panic!("the library loaded under the shot's own folder as its root"),
    }
    std::fs::remove_dir_all(&out).ok();
}
