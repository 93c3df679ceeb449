//! Reference shots for style imitation (docs/architecture.md § Style imitation): the
//! generator's operator flies each style's plan in free space with human-like variation,
//! the features hold the keypoints where the camera sees them and the exact flow of the
//! camera's step, and the written set is what the trainer reads.

use gait_host::imitate::{scene_with_walk, shoot_references, write_references, ReferenceSetSpec};
use gait_runtime::imitate::flow::downsample_flow;
use gait_runtime::imitate::{camera_flow, step_between, step_from_flow, FeatureRenderer, Style, FEATURE_HEIGHT, FEATURE_WIDTH, FLOW_CHANNEL, RENDER_SCALE};

fn spec(styles: Vec<Style>) -> ReferenceSetSpec {
    ReferenceSetSpec { train_scenes: vec!["builtin:room".into()], holdout_scenes: vec![], styles, walks_per_scene: 1, duration_s: 3.0, seed: 5 }
}

#[test]
fn operators_fly_each_style_in_free_space_with_variation_and_repeat_by_seed() {
    let host = scene_with_walk("builtin:room", 2).unwrap();
    let world = host.stage().collision();
    let (refs, skipped) = shoot_references(&host, &spec(vec![Style::Orbit, Style::Follow, Style::ZoomOut]), "train", 2, 0).unwrap();
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!(refs.len(), 3);
    for r in &refs {
        let shot = r.shot.as_ref().unwrap();
        assert_eq!(shot.frames.len(), shot.plan.len());
        for (i, p) in shot.frames.iter().enumerate() {
            assert!(world.check_point(p.position).is_ok(), "{} frame {i} at {} is not in free space", r.record.style.name(), p.position);
            if i > 0 {
                assert!(!world.segment_hits(shot.frames[i - 1].position, p.position), "{} frame {i} passes through a surface", r.record.style.name());
            }
        }
        // The operator is not the plan: late, springy, hand-held; but near it.
        let deviation: f32 = shot.frames.iter().zip(&shot.plan).map(|(a, b)| a.position.distance(b.position)).sum::<f32>() / shot.frames.len() as f32;
        assert!(deviation > 0.01 && deviation < 1.0, "{}: mean deviation from the plan {deviation} m", r.record.style.name());
        assert_eq!(r.features.steps, shot.steps().0.len());
        assert_eq!(r.poses, shot.steps().0);
        assert_eq!(r.features.steps, (3.0 * 8.0) as usize + 1);
    }
    // Bit for bit again with the same seeds.
    let (again, _) = shoot_references(&host, &spec(vec![Style::Orbit, Style::Follow, Style::ZoomOut]), "train", 2, 0).unwrap();
    for (a, b) in refs.iter().zip(&again) {
        assert_eq!(a.poses, b.poses);
        assert_eq!(a.features.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), b.features.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    }
    // Another operator seed flies another path.
    let other = ReferenceSetSpec { seed: 6, ..spec(vec![Style::Orbit]) };
    let (o, _) = shoot_references(&host, &other, "train", 2, 0).unwrap();
    assert_ne!(o[0].poses, refs[0].poses);
}

#[test]
fn features_hold_the_keypoints_and_the_exact_flow_of_the_step() {
    let host = scene_with_walk("builtin:room", 1).unwrap();
    let subject = host.subject(None).unwrap();
    let (refs, _) = shoot_references(&host, &spec(vec![Style::Side]), "train", 1, 0).unwrap();
    let r = &refs[0];
    let (poses, times) = r.shot.as_ref().unwrap().steps();
    let plane = FEATURE_WIDTH * FEATURE_HEIGHT;
    let projection = gait_runtime::aesthetics::framing::FrameProjection { vertical_fov: gait_runtime::render::DEFAULT_VERTICAL_FOV, aspect: 2.0 };
    let mut peaks_checked = 0;
    for i in 0..r.features.steps {
        let step = r.features.step(i);
        // Heatmap of the head: its peak sits on the head's projection.
        let head = subject.state_at(times[i]).keypoints[0];
        if let Some([sx, sy]) = projection.project(&poses[i], head) {
            if (0.05..0.95).contains(&sx) && (0.05..0.95).contains(&sy) {
                let map = &step[..plane];
                let (best, _) = map.iter().enumerate().fold((0, f32::MIN), |b, (k, &v)| if v > b.1 { (k, v) } else { b });
                let (bx, by) = ((best % FEATURE_WIDTH) as f32 + 0.5, (best / FEATURE_WIDTH) as f32 + 0.5);
                assert!((bx - sx * FEATURE_WIDTH as f32).abs() <= 1.0 && (by - sy * FEATURE_HEIGHT as f32).abs() <= 1.0, "step {i}: peak at ({bx}, {by}), head at ({}, {})", sx * 40.0, sy * 20.0);
                assert!(map[best] > 0.5);
                peaks_checked += 1;
            }
        }
        // Background in [0, 1] and not blank.
        let bg = &step[13 * plane..16 * plane];
        assert!(bg.iter().all(|v| (0.0..=1.0).contains(v)) && bg.iter().any(|v| *v > 0.05));
    }
    assert!(peaks_checked > r.features.steps / 2, "the subject is in view most of the shot ({peaks_checked} of {})", r.features.steps);
    // The flow of the first step is zero; every later one is the exact flow of the step
    // from the previous step's depth, and the step is recovered from it.
    let flow = |i: usize| -> Vec<[f32; 2]> { let s = r.features.step(i); (0..plane).map(|p| [s[FLOW_CHANNEL * plane + p], s[(FLOW_CHANNEL + 1) * plane + p]]).collect() };
    assert!(flow(0).iter().all(|f| f == &[0.0, 0.0]));
    let fine = FeatureRenderer { vertical_fov: gait_runtime::render::DEFAULT_VERTICAL_FOV }.fine_grid();
    let mut moving = 0;
    for i in 1..r.features.steps {
        let stored = flow(i);
        let exact = downsample_flow(&fine, &camera_flow(&fine, &r.features.depths[i - 1], &poses[i - 1], &poses[i]), RENDER_SCALE);
        assert_eq!(stored, exact, "step {i}");
        let truth = step_between(&poses[i - 1], &poses[i]);
        let got = step_from_flow(&fine, &r.features.depths[i - 1], RENDER_SCALE, &stored, &poses[i - 1], [0.0; 5]);
        let dp = glam::Vec3::new(got[0] - truth[0], got[1] - truth[1], got[2] - truth[2]).length();
        assert!(dp < 0.01 && (got[3] - truth[3]).abs() < 2e-3 && (got[4] - truth[4]).abs() < 2e-3, "step {i}: recovered {got:?}, true {truth:?}");
        moving += (glam::Vec3::new(truth[0], truth[1], truth[2]).length() > 0.02) as usize;
    }
    assert!(moving > r.features.steps / 2, "a side shot moves");
}

#[test]
fn a_written_set_is_what_the_trainer_reads_and_bad_specs_are_refused_by_name() {
    let dir = std::env::temp_dir().join(format!("gait-references-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let summary = write_references(&dir, &ReferenceSetSpec { holdout_scenes: vec!["builtin:office".into()], ..spec(vec![Style::Lead, Style::Rise]) }, &mut |_, _| {}).unwrap();
    assert_eq!(summary.references.len() + summary.skipped.len(), 4, "{:?}", summary.skipped);
    assert!(summary.references.len() >= 3, "{:?}", summary.skipped);
    assert!(summary.references.iter().any(|r| r.split == "holdout") && summary.references.iter().any(|r| r.split == "train"));
    let index: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("references.json")).unwrap()).unwrap();
    assert_eq!(index["format"], "gait-references");
    assert_eq!(index["feature"]["names"].as_array().unwrap().len(), 18);
    assert_eq!(index["styles"][4], "zoom-out");
    for r in index["references"].as_array().unwrap() {
        let name = r["name"].as_str().unwrap();
        let steps = r["steps"].as_u64().unwrap() as usize;
        for (kind, shape, values) in [("features", format!("({steps}, 18, 20, 40)"), steps * 18 * 800), ("camera", format!("({steps}, 5)"), steps * 5), ("step", format!("({steps}, 5)"), steps * 5)] {
            let bytes = std::fs::read(dir.join(format!("{name}.{kind}.npy"))).unwrap();
            let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
            let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
            assert!(header.contains(&format!("'shape': {shape}")) && header.contains("'<f4'"), "{name}.{kind}: {header}");
            assert_eq!(bytes.len(), 10 + len + 4 * values);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
    let refuse = |s: ReferenceSetSpec, name: &str| {
        let e = write_references(&dir, &s, &mut |_, _| {}).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    };
    refuse(ReferenceSetSpec { train_scenes: vec![], ..spec(vec![Style::Lead]) }, "train_scenes");
    refuse(ReferenceSetSpec { styles: vec![], ..spec(vec![]) }, "styles");
    refuse(ReferenceSetSpec { duration_s: f32::NAN, ..spec(vec![Style::Lead]) }, "duration_s");
    refuse(ReferenceSetSpec { walks_per_scene: 0, ..spec(vec![Style::Lead]) }, "walks_per_scene");
    assert!(!dir.exists(), "a refused spec writes nothing");
}
