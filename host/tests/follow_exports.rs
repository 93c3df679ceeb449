//! A moving-subject shot's exports read back by other readers: `follow.json`, the camera
//! animation of `follow.glb` through our glTF importer, `follow.usda` (camera and the
//! subject's animated parts) through Pixar's usd-core, and the contact sheet.

use std::path::Path;
use std::process::Command;

use gait_host::export::FollowExportOptions;
use gait_host::prelude::*;
use glam::{DVec3, Vec3};
use serde_json::Value;

fn vec3(v: &Value) -> DVec3 {
    DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap())
}

#[test]
fn follow_exports_read_back_in_other_readers() {
    let options = SceneOptions { aesthetic_size: 64, subjects: vec![SubjectSpec::Figure(FigureSpec { seed: 1, ..FigureSpec::default() })], ..SceneOptions::default() };
    let host = HostScene::load("builtin:apartment", &options).unwrap();
    let shot = host.follow(&FollowSpec { mode: ShotMode::Side, duration_s: Some(3.0), ..FollowSpec::default() }).unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("follow-exports");
    let _ = std::fs::remove_dir_all(&dir);
    let written = gait_host::write_follow(&dir, &host, &shot, &FollowExportOptions { frame_width: 48, force: false }, &mut |_, _| {}).unwrap();
    for name in ["follow.json", "follow.usda", "follow.glb", "contact_sheet.png", "frames"] {
        assert!(written.written.contains(&dir.join(name)), "{name} written: {:?}", written.written);
    }
    assert_eq!(std::fs::read_dir(dir.join("frames")).unwrap().count(), shot.frames.len());
    let frame = image::open(dir.join("frames/frame_000.png")).unwrap();
    assert_eq!((frame.width(), frame.height()), (48, 27), "16:9 frames");

    // The document: one entry per frame with the subject's 13 keypoints.
    let doc: Value = serde_json::from_slice(&std::fs::read(dir.join("follow.json")).unwrap()).unwrap();
    assert_eq!(doc["format"], "gait-follow");
    assert_eq!(doc["mode"], "side");
    assert_eq!(doc["keypoint_names"].as_array().unwrap().len(), 13);
    let frames = doc["frames"].as_array().unwrap();
    assert_eq!(frames.len(), shot.frames.len());
    assert_eq!(frames[5]["keypoints"].as_array().unwrap().len(), 13);
    assert_eq!(doc["metrics"]["cut_frames"].as_u64().unwrap() as usize, shot.metrics.cut_frames);
    // The reader of user references reads the same frames back, at 8 network steps/s.
    let reference = gait_host::imitate::parse_follow_reference(&std::fs::read(dir.join("follow.json")).unwrap(), "follow.json").unwrap();
    let span = shot.times_s[shot.times_s.len() - 1] - shot.times_s[0];
    assert_eq!(reference.poses.len(), (span * 8.0).floor() as usize + 1);
    assert!((reference.poses[0].position - shot.frames[0].position).length() < 1e-6 && reference.keypoints[3].len() == 13);

    // The glTF camera animation: our importer reads the same poses back.
    let paths = gait_importers::gltf::load_camera_paths(&dir.join("follow.glb")).unwrap();
    assert_eq!(paths[0].poses.len(), shot.frames.len());
    for (got, want) in paths[0].poses.iter().zip(&shot.frames) {
        assert!((got.position - want.position).length() < 1e-4 && (got.forward() - want.forward()).length() < 1e-4);
    }

    // USD: pxr sees the camera's frames and fields of view, and the figure's parts where
    // the subject is at each frame's time.
    let python = match std::env::var("GAIT_PYTHON") {
        Ok(p) if !p.is_empty() => p,
        _ => {
            assert!(std::env::var_os("CI").is_none(), "GAIT_PYTHON is not set: the USD export test needs a Python with usd-core");
            eprintln!("skipped: GAIT_PYTHON is not set (a Python with usd-core)");
            return;
        }
    };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/usd_reference/follow_layer.py");
    let out = Command::new(python).arg(&script).arg(dir.join("follow.usda")).arg("/GaitFollow").output().unwrap();
    assert!(out.status.success(), "follow_layer.py: {}", String::from_utf8_lossy(&out.stderr));
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["subject_name"], "figure");
    assert!((r["time_codes_per_second"].as_f64().unwrap() - 24.0).abs() < 1e-9);
    let cam = r["frames"].as_array().unwrap();
    assert_eq!(cam.len(), shot.frames.len());
    for (f, want) in cam.iter().zip(&shot.frames) {
        assert!((vec3(&f["position"]) - want.position.as_dvec3()).length() < 1e-5, "{f}");
        assert!((vec3(&f["forward"]) - want.forward().as_dvec3()).length() < 1e-5, "{f}");
        assert!((f["vertical_fov_deg"].as_f64().unwrap() - 60.0).abs() < 1e-3, "{f}");
        let h = 2.0 * ((30f64.to_radians().tan()) * 16.0 / 9.0).atan().to_degrees();
        assert!((f["horizontal_fov_deg"].as_f64().unwrap() - h).abs() < 1e-2, "{f}: the aperture has the shot's aspect");
    }
    let subject = host.subject(Some("figure")).unwrap();
    let parts = r["parts"].as_array().unwrap();
    assert_eq!(parts.len(), subject.parts.len());
    for (k, &t) in shot.times_s.iter().enumerate().step_by(7) {
        let posed = subject.posed_meshes(t);
        for (part, mesh) in parts.iter().zip(&posed) {
            let got = vec3(&part["points"][k]);
            let want: Vec3 = mesh.positions[0];
            assert!((got - want.as_dvec3()).length() < 1e-4, "part {} frame {k}: {got} vs {want}", part["name"]);
        }
    }
}
