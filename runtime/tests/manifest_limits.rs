//! Every count and size in a policy manifest is bounded: an out-of-range value is a
//! clear error naming the manifest file and the field, never an allocation sized by it
//! (docs/architecture.md § Hardening).

use std::path::{Path, PathBuf};

use gait_runtime::policy::{parse_manifest, Policy, PolicyError};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/policy")).join(name)
}

fn manifest() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(data("policy.json")).unwrap()).unwrap()
}

/// The error for the test manifest edited by `edit`, as text; asserts it is a manifest
/// error naming the file, and short (a huge value is not echoed back).
fn refused(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut m = manifest();
    edit(&mut m);
    let path = Path::new("somewhere/policy.json");
    let e = parse_manifest(&m.to_string(), path).expect_err("out of range values are refused");
    assert!(matches!(e, PolicyError::Manifest { .. }), "{e:?}");
    let text = e.to_string();
    assert!(text.starts_with("somewhere/policy.json: invalid policy manifest"), "{text}");
    assert!(text.len() < 600, "the message stays short: {} bytes", text.len());
    text
}

#[test]
fn the_test_manifest_itself_is_accepted() {
    parse_manifest(&manifest().to_string(), Path::new("policy.json")).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn steps_are_bounded() {
    // A trillion steps used to size episode buffers (`Vec::with_capacity(T)`) and abort.
    let e = refused(|m| m["steps"] = 1_000_000_000_000u64.into());
    assert!(e.contains("steps (T) 1000000000000 must be within 1..=1000"), "{e}");
    let e = refused(|m| m["steps"] = 1001.into());
    assert!(e.contains("steps (T) 1001"), "{e}");
    let e = refused(|m| m["steps"] = 0.into());
    assert!(e.contains("steps (T) 0"), "{e}");
    // The largest allowed value passes this check (the test manifest's other fields are fine).
    let mut m = manifest();
    m["steps"] = 1000.into();
    parse_manifest(&m.to_string(), Path::new("policy.json")).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn image_sizes_are_bounded() {
    let e = refused(|m| {
        m["renderer"]["observation_size"] = 100_000.into();
        m["observation"]["image"]["width"] = 100_000.into();
        m["observation"]["image"]["height"] = 100_000.into();
    });
    assert!(e.contains("renderer.observation_size 100000 must be within 1..=4096"), "{e}");
}

#[test]
fn lists_and_shapes_are_bounded() {
    let e = refused(|m| {
        let many: Vec<serde_json::Value> = (0..100_000).map(|_| serde_json::json!({ "name": "pose", "shape": [5] })).collect();
        m["observation"]["vectors"] = many.into();
    });
    assert!(e.contains("observation.vectors lists 100000 inputs; at most 4"), "{e}");

    let e = refused(|m| m["observation"]["vectors"][0]["shape"] = vec![5usize; 100_000].into());
    assert!(e.contains("pose has a shape of 100000 dimensions; at most 4"), "{e}");

    let e = refused(|m| m["observation"]["vectors"][0]["name"] = "p".repeat(100_000).into());
    assert!(e.contains("an input name is 100000 bytes long; at most 256"), "{e}");
}

#[test]
fn texts_and_informative_counts_are_bounded() {
    let e = refused(|m| m["algorithm"] = "a".repeat(10_000).into());
    assert!(e.contains("algorithm is 10000 bytes long; at most 256"), "{e}");
    let e = refused(|m| m["training"]["date"] = "2".repeat(300).into());
    assert!(e.contains("training.date is 300 bytes long"), "{e}");
    let e = refused(|m| m["scene_fingerprint"] = "ab".repeat(1000).into());
    assert!(e.contains("scene_fingerprint is 2000 bytes long; at most 128"), "{e}");
    let e = refused(|m| m["training"]["steps"] = u64::MAX.into());
    assert!(e.contains(&format!("training.steps {} must be at most", u64::MAX)), "{e}");
}

#[test]
fn a_policy_folder_with_an_unbounded_manifest_fails_to_load_cleanly() {
    let dir = std::env::temp_dir().join(format!("gait-manifest-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(data("policy.onnx"), dir.join("policy.onnx")).unwrap();
    let mut m = manifest();
    m["steps"] = 1_000_000_000_000u64.into();
    std::fs::write(dir.join("policy.json"), m.to_string()).unwrap();
    let e = Policy::load_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("policy.json") && e.contains("steps (T) 1000000000000"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_manifest_file_larger_than_the_limit_is_refused_before_it_is_read_whole() {
    let dir = std::env::temp_dir().join(format!("gait-manifest-size-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("policy.json");
    // Valid JSON followed by whitespace past the limit: the size alone refuses it.
    let mut text = manifest().to_string();
    text.push_str(&" ".repeat(gait_runtime::policy::MAX_MANIFEST_BYTES as usize));
    std::fs::write(&path, text).unwrap();
    let e = gait_runtime::policy::read_manifest(&path).expect_err("an oversized manifest is refused");
    assert!(matches!(e, PolicyError::TooLarge { what: "policy manifest", .. }), "{e:?}");
    assert!(e.to_string().contains("policy.json"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
