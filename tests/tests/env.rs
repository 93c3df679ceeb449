//! The GAIT environment on real scenes with the real renderer (lavapipe in CI).

use std::sync::Arc;

use gait_runtime::collide::Invalid;
use gait_runtime::env::{EnvConfig, EnvScene, ResetOptions, TourEnv, VecTourEnv};
use gait_runtime::reward::INVALID_REWARD;
use gait_runtime::scene::{Material, Mesh, SceneMetadata};
use gait_runtime::render::{Outputs, RenderSettings, Renderer};
use gait_runtime::{Exclusion, Pose5, Scene};
use glam::Vec3;

const LIVING_ROOM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/scenes/living-room/furnished_living_room.gltf");

fn load(spec: &str) -> Scene {
    gait_importers::load_scene(spec).unwrap_or_else(|e| panic!("{spec}: {e}"))
}

/// A closed box with faces pointing inward (a room) or outward (a solid).
fn box_mesh(min: Vec3, max: Vec3, inward: bool, id: u32, color: [f32; 3]) -> Mesh {
    let c = |i: usize| Vec3::new(if i & 1 == 0 { min.x } else { max.x }, if i & 2 == 0 { min.y } else { max.y }, if i & 4 == 0 { min.z } else { max.z });
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for q in quads {
        let base = positions.len() as u32;
        positions.extend(q.iter().map(|&i| c(i)));
        let mut tris = [[0, 1, 2], [0, 2, 3]];
        if inward {
            tris.iter_mut().for_each(|t| t.swap(1, 2));
        }
        indices.extend(tris.iter().flatten().map(|&k| base + k));
    }
    let mut m = Mesh { name: format!("box{id}"), label: if inward { "wall".into() } else { "cabinet".into() }, instance_id: id, positions, normals: vec![], uvs: vec![], indices, material: Material::from_color(color) };
    m.compute_normals();
    m
}

fn room_with_cabinet() -> Scene {
    let mut s = Scene::new(SceneMetadata { name: "box room".into(), source: "test".into(), unit_scale: 1.0, warnings: vec![] });
    s.meshes.push(box_mesh(Vec3::new(-3.0, 0.0, -3.0), Vec3::new(3.0, 2.8, 3.0), true, 1, [0.7, 0.6, 0.5]));
    s.meshes.push(box_mesh(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5), false, 2, [0.2, 0.3, 0.8]));
    s
}

fn actions(seed: u32, n: usize) -> Vec<[f32; 5]> {
    // A fixed pseudo-random action sequence (xorshift), independent of any crate.
    let mut x = seed.wrapping_mul(2654435761).max(1);
    (0..n)
        .map(|_| {
            let mut a = [0.0; 5];
            for v in &mut a {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                *v = (x as f32 / u32::MAX as f32) * 2.0 - 1.0;
            }
            a
        })
        .collect()
}

#[test]
fn an_episode_has_the_gait_shape_and_replays_bit_for_bit() {
    let scene = load("builtin:apartment?seed=3");
    let run = || {
        let mut env = TourEnv::new(&scene, EnvConfig::default(), None).unwrap();
        let obs = env.reset(ResetOptions { seed: Some(11), ..Default::default() }).unwrap();
        assert_eq!(obs.image.len(), 84 * 84 * 3);
        assert_eq!(obs.t, 0.0);
        assert_eq!(obs.recent_actions, [[0.0; 5]; 3]);
        let mut trace = vec![(obs.image.clone(), 0.0f32)];
        for (k, a) in actions(5, 15).into_iter().enumerate() {
            let r = env.step(a).unwrap();
            assert_eq!(r.done, k == 14, "done only after T = 15 steps");
            assert!((r.observation.t - (k + 1) as f32 / 15.0).abs() < 1e-6);
            assert_eq!(r.observation.recent_actions[0], a.map(|v| v.clamp(-1.0, 1.0)));
            assert!(r.observation.pose.iter().all(|v| (-1.0..=1.0).contains(v)));
            if r.parts.valid {
                assert!((0.0..=1.0).contains(&r.parts.aesthetic) && (0.0..=1.0).contains(&r.parts.smoothness));
                assert_eq!(r.reward, r.parts.aesthetic * r.parts.smoothness * r.parts.diversity);
            } else {
                assert_eq!(r.reward, INVALID_REWARD);
            }
            trace.push((r.observation.image, r.reward));
        }
        assert!(env.step([0.0; 5]).is_err(), "stepping after the end needs a reset");
        trace
    };
    let a = run();
    assert_eq!(a, run(), "same seed and actions give identical images and rewards");
    assert!(a.iter().any(|(_, r)| *r > 0.0), "some step earns a positive reward");
}

#[test]
fn a_step_observes_the_pose_it_moved_to() {
    // The observation render runs beside the aesthetic render and score: it must show
    // the new pose, as a render of its own does.
    let scene = load("builtin:room");
    let config = EnvConfig::default();
    let mut env = TourEnv::new(&scene, config.clone(), None).unwrap();
    env.reset(ResetOptions { seed: Some(5), ..Default::default() }).unwrap();
    let renderer = Renderer::new(&scene).unwrap();
    let settings = RenderSettings::square(config.observation_size, Outputs::COLOR);
    let mut moved = 0;
    for a in actions(9, 8) {
        let r = env.step(a).unwrap();
        moved += usize::from(r.invalid.is_none());
        assert_eq!(r.observation.image, renderer.render(&[r.pose], &settings).unwrap().rgb);
    }
    assert!(moved > 0, "no valid move: the test shows nothing");
}

#[test]
fn a_batch_steps_like_separate_environments() {
    let scene = load("builtin:room");
    let config = EnvConfig::default();
    let mut batch = VecTourEnv::new(&scene, 3, config.clone(), None).unwrap();
    let seeds = [1u64, 2, 3];
    let first = batch.reset_some(&seeds.iter().enumerate().map(|(i, &s)| (i, ResetOptions { seed: Some(s), ..Default::default() })).collect::<Vec<_>>()).unwrap();
    let mut singles: Vec<TourEnv> = seeds.iter().map(|_| TourEnv::new(&scene, config.clone(), None).unwrap()).collect();
    for ((env, &s), obs) in singles.iter_mut().zip(&seeds).zip(&first) {
        assert_eq!(&env.reset(ResetOptions { seed: Some(s), ..Default::default() }).unwrap(), obs);
    }
    let seqs: Vec<Vec<[f32; 5]>> = (0..3).map(|i| actions(i + 20, 4)).collect();
    for t in 0..4 {
        let step: Vec<[f32; 5]> = seqs.iter().map(|s| s[t]).collect();
        let together = batch.step(&step).unwrap();
        for (i, env) in singles.iter_mut().enumerate() {
            assert_eq!(env.step(step[i]).unwrap(), together[i], "env {i} step {t}");
        }
    }
}

#[test]
fn moves_into_or_through_geometry_are_refused_with_the_penalty() {
    let scene = room_with_cabinet();
    let mut env = TourEnv::new(&scene, EnvConfig::default(), None).unwrap();
    // Camera at x = -1.5 looking +X at the cabinet; the domain is the room shrunk by 0.25 m,
    // so x spans [-2.75, 2.75] and one action of +1 moves 0.25 · 2.75 m.
    let start = Pose5::new(Vec3::new(-1.5, 0.5, 0.0), -std::f32::consts::FRAC_PI_2, 0.0);
    env.reset(ResetOptions { start: Some(start), ..Default::default() }).unwrap();
    let mut saw = None;
    for _ in 0..4 {
        let r = env.step([1.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        if !r.parts.valid {
            assert_eq!(r.reward, INVALID_REWARD);
            saw = r.invalid;
            break;
        }
    }
    assert!(matches!(saw, Some(Invalid::TooClose | Invalid::InsideGeometry | Invalid::CrossesGeometry)), "{saw:?}");
    assert!(env.pose().position.x < -0.5 - 0.15, "the camera stayed out of the cabinet: {:?}", env.pose());
    let inside = Pose5::new(Vec3::new(0.1, 0.7, 0.05), 0.0, 0.0);
    assert!(env.reset(ResetOptions { start: Some(inside), ..Default::default() }).is_err(), "a start inside the cabinet is refused");
}

#[test]
fn diversity_follows_the_exclusions() {
    let scene = room_with_cabinet();
    let mut env = TourEnv::new(&scene, EnvConfig::default(), None).unwrap();
    let start = Pose5::new(Vec3::new(-1.5, 1.5, -1.5), 0.3, 0.0);
    let n = start.normalized(&scene.camera_domain());
    let excl = Exclusion { pose: n, radius: 1.0 };
    let obs = env.reset(ResetOptions { start: Some(start), exclusions: Some(vec![excl]), seed: Some(0) }).unwrap();
    assert_eq!(obs.exclusions[0][..5], n);
    assert!(obs.exclusions[0][5].abs() < 1e-5 && obs.exclusions[0][6] == 1.0);
    assert_eq!(obs.exclusions[1], [0.0; 7]);
    let r = env.step([0.4, 0.0, 0.0, 0.0, 0.0]).unwrap();
    let d = gait_runtime::reward::pose_distance(&r.observation.pose, &n);
    assert!((r.parts.diversity - d.min(1.0)).abs() < 1e-5 && r.parts.diversity < 1.0);
    assert!(env.reset(ResetOptions { exclusions: Some(vec![excl; 5]), ..Default::default() }).is_err(), "at most 4 exclusions");
}

#[test]
fn training_exclusions_are_the_last_end_poses() {
    let scene = load("builtin:room");
    let config = EnvConfig { training_exclusions: true, steps: 2, ..EnvConfig::default() };
    let mut env = TourEnv::new(&scene, config, None).unwrap();
    let mut ends: Vec<[f32; 5]> = Vec::new();
    for ep in 0..5 {
        let obs = env.reset(ResetOptions { seed: if ep == 0 { Some(4) } else { None }, ..Default::default() }).unwrap();
        let used = ends.len().min(4);
        for (slot, end) in obs.exclusions.iter().zip(ends.iter().rev()) {
            assert_eq!(&slot[..5], &end[..]);
            assert!((0.3..=1.3).contains(&slot[6]));
        }
        assert!(obs.exclusions[used..].iter().all(|s| *s == [0.0; 7]));
        env.step([0.3, 0.0, 0.1, 0.2, 0.0]).unwrap();
        let last = env.step([0.3, 0.0, 0.1, 0.2, 0.0]).unwrap();
        ends.push(last.observation.pose);
    }
}

#[test]
fn aesthetics_rank_views_like_a_photographer() {
    let scene = load(LIVING_ROOM);
    let env = EnvScene::new(&scene, &EnvConfig::default(), None).unwrap();
    let across = Pose5::looking_along(Vec3::new(2.3, 1.4, 2.4), Vec3::new(-1.0, -0.15, -1.0)).unwrap();
    let at_wall = Pose5::new(Vec3::new(0.0, 1.4, -2.82), 0.0, 0.0);
    let void = Pose5::new(Vec3::new(0.0, 1.5, 12.0), std::f32::consts::PI, 0.0);
    let floor = Pose5::new(across.position, across.yaw, -80f32.to_radians());
    let s = env.score_poses(&[across, at_wall, void, floor], 240).unwrap();
    let [across, at_wall, void, floor] = [s[0], s[1], s[2], s[3]];
    assert!(at_wall < across, "a wall 20 cm away ({at_wall}) scores below a view across the room ({across})");
    assert!(void < 0.05, "the void scores near 0: {void}");
    assert!(floor < across, "a tilted-down view of the floor ({floor}) scores below a level one ({across})");
}

/// Mean undiscounted return and mean aesthetic score of the valid steps over `episodes`
/// seeded episodes on `shared`, with the "pan" script or with random actions.
fn mean_return_and_aesthetic(shared: &Arc<EnvScene>, episodes: usize, pan_from: Option<Vec3>) -> (f32, f32) {
    let config = EnvConfig::default();
    let mut env = VecTourEnv::with_scene(shared.clone(), episodes, config.clone()).unwrap();
    let resets: Vec<(usize, ResetOptions)> = (0..episodes)
        .map(|i| {
            // The script's start yaws go once around the circle.
            let yaw = (i as f32 / episodes as f32) * std::f32::consts::TAU - std::f32::consts::PI;
            (i, ResetOptions { start: pan_from.map(|eye| Pose5::new(eye, yaw, 0.0)), seed: Some(1000 + i as u64), ..Default::default() })
        })
        .collect();
    env.reset_some(&resets).unwrap();
    let random = actions(7, episodes * config.steps);
    let (mut total, mut aesthetic, mut valid) = (0.0f32, 0.0f32, 0usize);
    for step in random.chunks(episodes) {
        let acts = match pan_from {
            // Pan slowly: 0.2 of the 45° yaw step, 9° a step.
            Some(_) => vec![[0.0, 0.0, 0.0, 0.2, 0.0]; episodes],
            None => step.to_vec(),
        };
        for r in env.step(&acts).unwrap() {
            total += r.reward;
            if r.parts.valid {
                aesthetic += r.parts.aesthetic;
                valid += 1;
            }
        }
    }
    (total / episodes as f32, aesthetic / valid.max(1) as f32)
}

#[test]
fn standing_in_the_middle_and_panning_earns_more_than_random_actions() {
    let scene = load("builtin:room");
    let shared = Arc::new(EnvScene::new(&scene, &EnvConfig::default(), None).unwrap());
    let d = shared.domain().bounds();
    let mut center = d.center();
    center.y = (d.min.y + 1.5).min(d.max.y);
    let eye = shared.collision().nearest_free_point(center, 1.5).expect("free space near the room's center");
    let (pan_return, pan_a) = mean_return_and_aesthetic(&shared, 100, Some(eye));
    let (random_return, random_a) = mean_return_and_aesthetic(&shared, 100, None);
    eprintln!("pan: mean return {pan_return:.3}, mean A {pan_a:.3}; random: mean return {random_return:.3}, mean A {random_a:.3}");
    assert!(pan_return > random_return + 2.0, "pan {pan_return} vs random {random_return}");
    // Not only the −10 penalties: the views themselves score higher.
    assert!(pan_a > random_a, "mean A: pan {pan_a} vs random {random_a}");
}

/// The reward's motion term: a camera that never moves returns less than a slow pan from
/// the same start, on every built-in kind and the living room (the GAIT smoothness kernel
/// alone gives repeated zero actions S = 1, so without the term standing still pays).
#[test]
fn a_still_camera_returns_less_than_a_slow_pan() {
    for spec in ["builtin:room", "builtin:apartment", "builtin:office", LIVING_ROOM] {
        let scene = load(spec);
        let config = EnvConfig { aesthetic_size: 96, observation_size: 32, ..EnvConfig::default() };
        let mut env = TourEnv::new(&scene, config.clone(), None).unwrap();
        // A start that scores well, so the pan's views are worth something.
        let env_scene = env.scene().clone();
        let starts: Vec<Pose5> = (0..16).filter_map(|i| env_scene.collision().sample_start_pose(i)).collect();
        let scores = env_scene.score_poses(&starts, 96).unwrap();
        let start = starts[scores.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap().0];
        let mut episode = |action: [f32; 5]| -> f32 {
            env.reset(ResetOptions { start: Some(start), exclusions: Some(vec![]), seed: Some(0) }).unwrap();
            (0..config.steps).map(|_| env.step(action).unwrap()).map(|r| r.reward).sum()
        };
        let still = episode([0.0; 5]);
        // 0.25 of a full yaw step: 11° a step, under 3 turns in 15 steps.
        let pan = episode([0.0, 0.0, 0.0, 0.25, 0.0]);
        assert_eq!(still, 0.0, "{spec}: a still camera earns nothing");
        assert!(pan > still, "{spec}: pan {pan} vs still {still}");
    }
}

/// Reward version 3: the motion term scores the move the camera made. A camera that keeps
/// pushing into the domain's ceiling is told to move but stands still once it gets there,
/// and earns nothing for it; the steps that did climb earned their view.
#[test]
fn pushing_against_the_domain_side_is_not_motion() {
    let scene = room_with_cabinet();
    let mut env = TourEnv::new(&scene, EnvConfig::default(), None).unwrap();
    let start = Pose5::new(Vec3::new(-2.0, 1.0, -2.0), -2.4, -0.3);
    env.reset(ResetOptions { start: Some(start), exclusions: Some(vec![]), seed: Some(0) }).unwrap();
    let steps: Vec<_> = (0..8).map(|_| env.step([0.0, 1.0, 0.0, 0.0, 0.0]).unwrap()).collect();
    assert!(steps.iter().all(|r| r.parts.valid), "{:?}", steps.iter().map(|r| r.invalid).collect::<Vec<_>>());
    assert!(steps[0].reward > 0.0 && steps[0].pose.position.y > start.position.y, "the first step climbs and scores: {:?}", steps[0].parts);
    let top = steps.iter().position(|r| r.observation.pose[1] == 1.0).expect("the camera reaches the domain's top");
    assert!(top + 1 < steps.len(), "steps remain after the top is reached");
    for r in &steps[top + 1..] {
        assert_eq!(r.observation.pose, steps[top].observation.pose, "parked at the top");
        assert_eq!((r.parts.smoothness, r.reward), (0.0, 0.0), "commanded but not made: no motion");
    }
}

