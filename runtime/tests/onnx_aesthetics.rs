//! The ONNX aesthetics model through tract against onnxruntime's outputs for the same
//! models and images (tests/onnx_models/make_aesthetic_models.py made both).

use std::path::PathBuf;

use gait_runtime::aesthetics::onnx::{OnnxAesthetics, OnnxAestheticsError};
use gait_runtime::aesthetics::{AestheticModel, View};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/onnx")).join(name)
}

/// The same formula as `image()` in the generator script.
fn image(k: usize, size: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(size * size * 3);
    for y in 0..size {
        for x in 0..size {
            for c in 0..3 {
                out.push(((x * 13 + y * 7 + c * 50 + k * 31 + (x * y * (k + 1)) % 17) % 256) as u8);
            }
        }
    }
    out
}

#[test]
fn tract_matches_onnxruntime_for_scalar_and_distribution_outputs() {
    for kind in ["scalar", "bins"] {
        let model = OnnxAesthetics::load(&data(&format!("aesthetic_{kind}.onnx")), None).unwrap();
        let reference: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(data(&format!("reference_{kind}.json"))).unwrap()).unwrap();
        let size = reference["size"].as_u64().unwrap() as usize;
        let images: Vec<Vec<u8>> = (0..reference["images"].as_u64().unwrap() as usize).map(|k| image(k, size)).collect();
        let views: Vec<View<'_>> = images.iter().map(|rgb| View { width: size as u32, height: size as u32, rgb, depth: None, ids: None, pitch: 0.0, vertical_fov: std::f32::consts::FRAC_PI_3 }).collect();
        let scores = model.score(&views).unwrap();
        let expected: Vec<f64> = serde_json::from_value(reference["expected"].clone()).unwrap();
        assert_eq!(scores.len(), expected.len());
        for (got, want) in scores.iter().zip(&expected) {
            assert!((*got as f64 - want).abs() < 1e-5, "{kind}: tract {got} vs onnxruntime {want}");
        }
        // The images differ, so must the scores: the model is really being run.
        assert!(scores.windows(2).any(|w| (w[0] - w[1]).abs() > 1e-3), "{kind}: {scores:?}");
    }
}

#[test]
fn larger_views_are_resized_to_the_model_input() {
    let model = OnnxAesthetics::load(&data("aesthetic_bins.onnx"), None).unwrap();
    let big = image(1, 48);
    let s = model.score(&[View { width: 48, height: 48, rgb: &big, depth: None, ids: None, pitch: 0.0, vertical_fov: std::f32::consts::FRAC_PI_3 }]).unwrap();
    assert!((0.0..=1.0).contains(&s[0]));
}

#[test]
fn bad_files_are_clear_errors() {
    let dir = std::env::temp_dir().join(format!("gait-onnx-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Missing sidecar.
    let lonely = dir.join("lonely.onnx");
    std::fs::copy(data("aesthetic_scalar.onnx"), &lonely).unwrap();
    let e = OnnxAesthetics::load(&lonely, None).unwrap_err();
    assert!(matches!(e, OnnxAestheticsError::Io { .. }) && e.to_string().contains("lonely.json"), "{e}");
    // Sidecar with an unknown output kind.
    std::fs::write(dir.join("lonely.json"), r#"{"input_width":16,"input_height":16,"channel_order":"rgb","output":{"kind":"histogram"}}"#).unwrap();
    let e = OnnxAesthetics::load(&lonely, None).unwrap_err();
    assert!(matches!(e, OnnxAestheticsError::Sidecar { .. }) && e.to_string().contains("lonely.json"), "{e}");
    // A model file that is not ONNX.
    let junk = dir.join("junk.onnx");
    std::fs::write(&junk, b"this is not a protobuf").unwrap();
    std::fs::copy(data("aesthetic_scalar.json"), dir.join("junk.json")).unwrap();
    let e = OnnxAesthetics::load(&junk, None).unwrap_err();
    assert!(matches!(e, OnnxAestheticsError::Model { .. }) && e.to_string().contains("junk.onnx"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
