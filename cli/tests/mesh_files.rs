//! OBJ (with its MTL), STL and PLY files load as scenes through the CLI: `gait info
//! --json` on the test data under tests/data/meshes reports their meshes and triangles,
//! their bounds in +Y-up meters and the object kind.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

fn info(file: &str) -> Value {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes").join(file);
    let out = Command::new(env!("CARGO_BIN_EXE_gait")).args(["info", "--json", "--scene"]).arg(&scene).output().expect("gait runs");
    assert!(out.status.success(), "{file}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{file}: {e}"))
}

fn assert_bounds(file: &str, info: &Value, min: [f64; 3], max: [f64; 3]) {
    let got = |k: &str| -> Vec<f64> { info["bounds"][k].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect() };
    for (k, want) in [("min", min), ("max", max)] {
        let g = got(k);
        assert!(g.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-5), "{file}: bounds {k} {g:?}, expected {want:?}");
    }
}

#[test]
fn obj_stl_and_ply_scenes_load_through_the_cli() {
    let table = info("table.obj");
    assert_eq!((table["meshes"].as_u64(), table["triangles"].as_u64(), table["materials"].as_u64()), (Some(5), Some(60), Some(2)), "{table}");
    assert_bounds("table.obj", &table, [-0.8, 0.0, -0.45], [0.8, 0.76, 0.45]);
    // STL is read +Z up: the bracket's 0.15 m plate stands up along +Y.
    let bracket = info("bracket.stl");
    assert_eq!(bracket["triangles"].as_u64(), Some(24), "{bracket}");
    assert_bounds("bracket.stl", &bracket, [0.0, 0.0, -0.1], [0.2, 0.15, 0.0]);
    let pyramid = info("pyramid.ply");
    assert_eq!(pyramid["triangles"].as_u64(), Some(6), "{pyramid}");
    assert_bounds("pyramid.ply", &pyramid, [-0.5, 0.0, -0.5], [0.5, 0.8, 0.5]);
    for (file, info) in [("table.obj", &table), ("bracket.stl", &bracket), ("pyramid.ply", &pyramid)] {
        assert_eq!(info["kind"]["kind"], "object", "{file}: {info}");
    }
}

/// From a folder above it, an OBJ still reads the MTL beside it.
#[test]
fn an_obj_below_the_working_directory_reads_its_mtl_beside_it() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data");
    let out = Command::new(env!("CARGO_BIN_EXE_gait")).current_dir(&data).args(["info", "--json", "--scene", "meshes/table.obj"]).output().expect("gait runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let info: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(info["materials"].as_u64(), Some(2), "{info}");
    assert_eq!(info["warnings"].as_array().map(Vec::len), Some(0), "{info}");
}
