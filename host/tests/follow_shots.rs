//! Moving-subject shots on builtin:apartment with the built-in figure walking room to
//! room (docs/architecture.md § Moving subjects): every mode keeps the subject in frame,
//! the camera out of geometry, and a seeded shot repeats bit for bit.

use gait_host::prelude::*;
use gait_runtime::aesthetics::framing::FrameProjection;
use gait_runtime::render::{Camera, Outputs, RenderSettings};

/// How far a keypoint may fall outside the frame, in fractions of the frame: a hand or a
/// foot at the edge in a tight room, not the subject cut in half.
const CUT_MARGIN: f32 = 0.05;

fn apartment(seed: u64) -> HostScene {
    let options = SceneOptions { aesthetic_size: 64, subjects: vec![SubjectSpec::Figure(FigureSpec { seed, ..FigureSpec::default() })], ..SceneOptions::default() };
    HostScene::load("builtin:apartment", &options).unwrap()
}

/// Checks `shot` on `host`; returns the frames with a keypoint outside the frame's
/// margin.
fn check_shot(host: &HostScene, shot: &FollowShot) -> usize {
    let world = host.stage().collision();
    let subject = host.subject(Some("figure")).unwrap();
    let r = &shot.request;
    let projection = FrameProjection { vertical_fov: r.vertical_fov, aspect: r.aspect };
    assert_eq!(shot.frames.len(), r.frame_count());
    let mut cut = 0;
    for (i, (pose, &t)) in shot.frames.iter().zip(&shot.times_s).enumerate() {
        assert!(world.check_point(pose.position).is_ok(), "{} frame {i}: camera at {} is not in free space: {:?}", r.mode.name(), pose.position, world.check_point(pose.position));
        if i > 0 {
            assert!(!world.segment_hits(shot.frames[i - 1].position, pose.position), "{} frame {i}: the camera passes through a surface", r.mode.name());
        }
        let state = subject.state_at(t);
        let out = state.keypoints.iter().any(|&k| match projection.project(pose, k) {
            Some([x, y]) => !(-CUT_MARGIN..=1.0 + CUT_MARGIN).contains(&x) || !(-CUT_MARGIN..=1.0 + CUT_MARGIN).contains(&y),
            None => true,
        });
        cut += out as usize;
    }
    cut
}

#[test]
fn every_mode_keeps_the_walking_figure_in_frame_and_the_camera_in_free_space() {
    let host = apartment(0);
    let subject = host.subject(None).unwrap();
    assert_eq!(subject.name, "figure");
    assert!(subject.duration_s() > 3.0, "the seeded walk crosses rooms: {} s", subject.duration_s());
    for mode in ShotMode::ALL {
        let shot = host.follow(&FollowSpec { mode, ..FollowSpec::default() }).unwrap_or_else(|e| panic!("{}: {e}", mode.name()));
        let cut = check_shot(&host, &shot);
        assert_eq!(cut, 0, "{}: {cut} frames with the subject cut beyond the margin", mode.name());
        let m = &shot.metrics;
        assert!(m.framing_error_p95 < 0.05, "{}: framing error p95 {}", mode.name(), m.framing_error_p95);
        assert!(m.min_subject_distance_m >= gait_runtime::plan::follow::LAST_RESORT_SUBJECT_DISTANCE_M - 1e-3, "{}: {}", mode.name(), m.min_subject_distance_m);
        assert!(m.max_speed_mps <= shot.request.max_speed_mps * 1.01, "{}: {} m/s", mode.name(), m.max_speed_mps);
        match mode {
            ShotMode::LockOff => assert!(shot.frames.iter().all(|p| p.position == shot.frames[0].position), "a lock-off does not move"),
            ShotMode::Reveal => {
                let at = shot.revealed_at.expect("a reveal reveals");
                assert!(shot.framing[0].occluded && at > 0, "a reveal starts hidden");
                assert!(shot.framing[at..].iter().all(|f| !f.occluded), "and stays on the subject once revealed");
            }
            _ => {
                let travel = shot.frames[0].position.distance(shot.frames.last().unwrap().position);
                assert!(travel > 0.5, "{}: the camera moves with the subject ({travel} m)", mode.name());
            }
        }
    }
}

#[test]
fn a_seeded_shot_repeats_bit_for_bit() {
    let spec = FollowSpec { mode: ShotMode::Orbit, ..FollowSpec::default() };
    let a = apartment(1).follow(&spec).unwrap();
    let b = apartment(1).follow(&spec).unwrap();
    let bits = |s: &FollowShot| s.frames.iter().flat_map(|p| p.to_array()).map(f32::to_bits).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    let c = apartment(2).follow(&spec).unwrap();
    assert_ne!(bits(&a), bits(&c), "another seed walks another path");
}

#[test]
fn the_renderer_draws_the_figure_where_it_is_at_each_frame() {
    let host = apartment(0);
    let shot = host.follow(&FollowSpec { mode: ShotMode::Follow, ..FollowSpec::default() }).unwrap();
    let id = host.subject(None).unwrap().instance_id;
    let settings = RenderSettings { width: 96, height: 54, outputs: Outputs::ALL, camera: Camera { vertical_fov: shot.request.vertical_fov }, lod_error_px: 0.0 };
    let i = shot.framing.iter().position(|f| f.visible == 1.0).unwrap();
    let pose = [shot.frames[i]];
    let seen = |t: f32| {
        let views = host.stage().renderer().render_at(&pose, &[t], &settings).unwrap();
        views.ids.iter().filter(|&&x| x == id).count()
    };
    assert!(seen(shot.times_s[i]) > 20, "the figure is in view at its own time");
    // Seen from the same place, the figure elsewhere on its walk covers other pixels.
    let later = host.stage().renderer().render_at(&pose, &[shot.times_s[i] + 2.0], &settings).unwrap();
    let now = host.stage().renderer().render_at(&pose, &[shot.times_s[i]], &settings).unwrap();
    assert_ne!(now.ids, later.ids);
    // Batches give each view its own time.
    let both = host.stage().renderer().render_at(&[pose[0], pose[0]], &[shot.times_s[i], shot.times_s[i] + 2.0], &settings).unwrap();
    assert_eq!(both.ids_of(0).unwrap(), &now.ids[..]);
    assert_eq!(both.ids_of(1).unwrap(), &later.ids[..]);
}

#[test]
fn bad_requests_name_what_is_wrong() {
    let host = apartment(0);
    let e = host.follow(&FollowSpec { subject: Some("car".into()), ..FollowSpec::default() }).err().unwrap().to_string();
    assert!(e.contains("\"car\"") && e.contains("\"figure\""), "{e}");
    let e = host.follow(&FollowSpec { fps: Some(0.0), ..FollowSpec::default() }).err().unwrap().to_string();
    assert!(e.starts_with("fps:"), "{e}");
    let e = host.follow(&FollowSpec { distance_m: Some(f32::NAN), ..FollowSpec::default() }).err().unwrap().to_string();
    assert!(e.starts_with("distance_m:"), "{e}");
    let empty = HostScene::load("builtin:room", &SceneOptions { aesthetic_size: 64, ..SceneOptions::default() }).unwrap();
    let e = empty.follow(&FollowSpec::default()).err().unwrap().to_string();
    assert!(e.contains("no moving subjects"), "{e}");
    let walk = SubjectSpec::Figure(FigureSpec { path: Some(vec![[1.0, 0.0, 1.0]]), ..FigureSpec::default() });
    let e = HostScene::load("builtin:room", &SceneOptions { subjects: vec![walk], ..SceneOptions::default() }).err().unwrap().to_string();
    assert!(e.contains("figure") && e.contains("2 path points"), "{e}");
}

/// A path judged after the fact (a learned shot, a reference) is held to the planner's
/// own framing: lead room ahead of the motion, headroom. A planned shot judged that way
/// scores exactly as its planner said, so the two can be compared (judged against the
/// frame's center, these planned shots erred by 0.07–0.09 of the width).
#[test]
fn a_planned_shot_judged_after_the_fact_frames_as_its_planner_reported() {
    let host = apartment(2);
    let world = host.stage().collision();
    let subject = host.subject(Some("figure")).unwrap();
    for mode in [ShotMode::Follow, ShotMode::Side, ShotMode::Orbit] {
        let shot = host.follow(&FollowSpec { mode, duration_s: Some(4.0), ..FollowSpec::default() }).unwrap();
        let judged = gait_runtime::plan::judge_path(world, subject, &shot.request, shot.frames.clone(), shot.times_s.clone(), 0.0);
        assert_eq!(judged.framing, shot.framing, "{}: judged after the fact as planned", mode.name());
        assert_eq!(judged.metrics.framing_error_mean, shot.metrics.framing_error_mean);
        let shifted = judged.framing.iter().filter(|f| (f.target[0] - 0.5).abs() > 0.02).count();
        assert!(shifted * 4 > judged.framing.len(), "{}: lead room in {shifted} of {} frames", mode.name(), judged.framing.len());
    }
}
