//! Shots in a learned style (docs/architecture.md § Style imitation) with the built-in
//! style model on builtin:apartment, a scene its training set never held: every style
//! keeps the camera in free space and the subject in the frame, repeats bit for bit, and
//! differs from the other styles; bad requests are refused by name.

use gait_host::imitate::{style_model, ImitateSpec};
use gait_host::prelude::*;
use gait_runtime::aesthetics::framing::FrameProjection;
use gait_runtime::imitate::{StepMotion, Style};

fn apartment(seed: u64) -> HostScene {
    let options = SceneOptions { aesthetic_size: 64, subjects: vec![SubjectSpec::Figure(FigureSpec { seed, ..FigureSpec::default() })], ..SceneOptions::default() };
    HostScene::load("builtin:apartment", &options).unwrap()
}

#[test]
fn every_style_films_the_walk_in_free_space_with_the_subject_in_frame() {
    let host = apartment(3);
    let model = style_model(None).unwrap();
    let world = host.stage().collision();
    let subject = host.subject(None).unwrap();
    let mut paths = Vec::new();
    for style in Style::ALL {
        let spec = ImitateSpec { duration_s: Some(4.0), ..ImitateSpec::new(style) };
        let made = host.imitate(&spec, &model).unwrap();
        let shot = &made.shot;
        assert_eq!(shot.frames.len(), (4.0f32 * 24.0) as usize + 1, "{}", style.name());
        assert_eq!(made.steps.len(), 33);
        let projection = FrameProjection { vertical_fov: shot.request.vertical_fov, aspect: shot.request.aspect };
        let mut in_frame = 0;
        for (i, (pose, &t)) in shot.frames.iter().zip(&shot.times_s).enumerate() {
            assert!(pose.position.is_finite() && pose.yaw.is_finite() && pose.pitch.is_finite());
            assert!(world.check_point(pose.position).is_ok(), "{} frame {i} at {} is not in free space", style.name(), pose.position);
            if i > 0 {
                assert!(!world.segment_hits(shot.frames[i - 1].position, pose.position), "{} frame {i} passes through a surface", style.name());
            }
            let center = subject.state_at(t).center();
            in_frame += projection.project(pose, center).is_some_and(|[x, y]| (0.0..=1.0).contains(&x) && (0.0..=1.0).contains(&y)) as usize;
        }
        assert!(in_frame * 10 >= shot.frames.len() * 9, "{}: the subject's center is in frame in {in_frame} of {} frames", style.name(), shot.frames.len());
        assert!(shot.metrics.max_speed_mps <= 3.5, "{}: {} m/s", style.name(), shot.metrics.max_speed_mps);
        paths.push(made.steps.clone());
        if style == Style::Orbit {
            let again = host.imitate(&spec, &model).unwrap();
            assert_eq!(again.shot.frames, made.shot.frames, "a learned shot repeats bit for bit");
            let regressed = host.imitate(&ImitateSpec { motion: StepMotion::Regressed, ..spec.clone() }, &model).unwrap();
            assert_ne!(regressed.steps, made.steps, "the regressed steps are another motion");
        }
    }
    // The styles are different moves after the warm start.
    for a in 0..paths.len() {
        for b in a + 1..paths.len() {
            let end = |p: &Vec<Pose5>| p.last().unwrap().position;
            assert!(end(&paths[a]).distance(end(&paths[b])) > 0.05, "{} and {} end at the same place", Style::ALL[a].name(), Style::ALL[b].name());
        }
    }
}

#[test]
fn bad_requests_and_models_are_refused_by_name() {
    let host = apartment(1);
    let model = style_model(None).unwrap();
    let e = host.imitate(&ImitateSpec { framing_assist: Some(2.0), ..ImitateSpec::new(Style::Side) }, &model).unwrap_err().to_string();
    assert!(e.contains("framing_assist"), "{e}");
    let e = host.imitate(&ImitateSpec { duration_s: Some(0.5), ..ImitateSpec::new(Style::Side) }, &model).unwrap_err().to_string();
    assert!(e.contains("duration_s"), "{e}");
    let e = host.imitate(&ImitateSpec { subject: Some("dog".into()), ..ImitateSpec::new(Style::Side) }, &model).unwrap_err().to_string();
    assert!(e.contains("dog"), "{e}");
    let missing = std::path::Path::new("no-such-style-model");
    let e = style_model(Some(missing)).err().unwrap().to_string();
    assert!(e.contains("no-such-style-model"), "{e}");
}
