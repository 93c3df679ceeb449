//! Tours on every built-in scene and the living room: no keyframe or dense pose is ever
//! invalid, and a session's successive tours keep away from each other.

use std::sync::Arc;

use gait_runtime::env::{EnvConfig, EnvScene};
use gait_runtime::plan::{suggest_tour, ExclusionSession, Interpolation, PlannerMode, PlannerOptions, TourConstraints, TourRequest};
use gait_runtime::reward::pose_distance;

const LIVING_ROOM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/scenes/living-room/furnished_living_room.gltf");
const SCENES: [&str; 4] = ["builtin:room", "builtin:apartment", "builtin:office", LIVING_ROOM];

/// Small views and a small search: this test is about validity, not quality.
fn config() -> EnvConfig {
    EnvConfig { aesthetic_size: 48, observation_size: 32, ..EnvConfig::default() }
}

fn request(seed: u64) -> TourRequest {
    TourRequest {
        seed,
        start_candidates: 2,
        planner: PlannerOptions { mode: PlannerMode::Sequence, popsize: 4, max_generations: 1, seed, aesthetic_size: Some(24), ..PlannerOptions::default() },
        // Alternate the two interpolations so both are covered.
        interpolation: if seed.is_multiple_of(2) { Interpolation::Linear } else { Interpolation::Smooth },
        // Validity only: no score floor and no repair searches at these tiny budgets.
        constraints: TourConstraints { score_floor: 0.0, repair: false, ..TourConstraints::default() },
        ..TourRequest::default()
    }
}

fn prepare(spec: &str) -> Arc<EnvScene> {
    let scene = gait_importers::load_scene(spec).unwrap_or_else(|e| panic!("{spec}: {e}"));
    Arc::new(EnvScene::new(&scene, &config(), None).unwrap())
}

#[test]
fn no_pose_of_fifty_seeded_tours_per_scene_is_invalid() {
    std::thread::scope(|s| {
        for spec in SCENES {
            s.spawn(move || {
                let scene = prepare(spec);
                let world = scene.collision();
                for seed in 0..50 {
                    let tour = suggest_tour(&scene, &config(), &request(seed), None).unwrap_or_else(|e| panic!("{spec} seed {seed}: {e}"));
                    assert_eq!(tour.keyframes.len(), 16);
                    for (k, kf) in tour.keyframes.iter().enumerate() {
                        assert_eq!(world.check_point(kf.pose.position), Ok(()), "{spec} seed {seed}: keyframe {k} at {:?}", kf.pose);
                    }
                    for (i, f) in tour.frames.iter().enumerate() {
                        assert_eq!(world.check_point(f.position), Ok(()), "{spec} seed {seed}: dense frame {i} at {:?}", f);
                        if i > 0 {
                            assert_eq!(world.check_step(tour.frames[i - 1].position, f.position), Ok(()), "{spec} seed {seed}: step into frame {i}");
                        }
                    }
                }
            });
        }
    });
}

#[test]
fn successive_session_tours_end_at_least_a_radius_apart() {
    for spec in ["builtin:apartment", LIVING_ROOM] {
        let scene = prepare(spec);
        let mut session = ExclusionSession::new(scene.clone(), config());
        session.remember_radius = 0.5;
        let mut ends = Vec::new();
        for seed in 0..4 {
            let tour = session.suggest_tour(&TourRequest { planner: PlannerOptions { max_generations: 2, ..request(seed).planner }, ..request(seed) }, None, true).unwrap();
            let end = scene.domain().normalize(tour.end_pose());
            // The tour keeps out of every earlier exclusion ball: D = 1 at the end.
            for (j, e) in ends.iter().enumerate() {
                let d = pose_distance(&end, e);
                assert!(d >= 0.5, "{spec}: tour {seed} ends {d:.3} from tour {j}'s end, radius 0.5");
            }
            ends.push(end);
        }
        assert_eq!(session.count(), 4);
    }
}

/// Every keyframe of seeded tours on every built-in kind is at or above the default
/// score floor: the planner ranks views below it last and the rollout repairs any left.
#[test]
fn no_keyframe_of_a_seeded_tour_falls_below_the_score_floor() {
    let floor = TourConstraints::default().score_floor;
    let config = EnvConfig { aesthetic_size: 120, observation_size: 32, ..EnvConfig::default() };
    std::thread::scope(|s| {
        for spec in ["builtin:room", "builtin:apartment", "builtin:office"] {
            let config = config.clone();
            s.spawn(move || {
                let scene = gait_importers::load_scene(spec).unwrap();
                let env = Arc::new(EnvScene::new(&scene, &config, None).unwrap());
                for seed in 0..2 {
                    let request = TourRequest { seed, planner: PlannerOptions { popsize: 32, max_generations: 5, seed, aesthetic_size: Some(96), ..PlannerOptions::default() }, ..TourRequest::default() };
                    let tour = suggest_tour(&env, &config, &request, None).unwrap();
                    for (k, kf) in tour.keyframes.iter().enumerate() {
                        assert!(kf.aesthetic >= floor, "{spec} seed {seed}: keyframe {k} scores {} < {floor} at {:?}", kf.aesthetic, kf.pose);
                    }
                }
            });
        }
    });
}

/// After a session remembers a tour, the next tour from the same seed keeps every
/// keyframe outside the remembered exclusion, at the default planning budget.
#[test]
fn the_next_tour_keeps_out_of_a_remembered_exclusion() {
    let config = EnvConfig { aesthetic_size: 120, observation_size: 32, ..EnvConfig::default() };
    std::thread::scope(|s| {
        for seed in 0..2u64 {
            let config = config.clone();
            s.spawn(move || {
                let scene = gait_importers::load_scene("builtin:apartment").unwrap();
                let env = Arc::new(EnvScene::new(&scene, &config, None).unwrap());
                let mut session = ExclusionSession::new(env.clone(), config.clone());
                let request = TourRequest { seed, planner: PlannerOptions { seed, ..PlannerOptions::default() }, ..TourRequest::default() };
                let first = session.suggest_tour(&request, None, true).unwrap();
                let excluded = session.exclusions()[0];
                let second = session.suggest_tour(&request, None, false).unwrap();
                assert_ne!(first.keyframe_poses(), second.keyframe_poses(), "seed {seed}: the same tour again");
                for (k, kf) in second.keyframes.iter().enumerate() {
                    let d = pose_distance(&kf.normalized, &excluded.pose);
                    assert!(d >= excluded.radius, "seed {seed}: keyframe {k} lies {d:.3} from the remembered end pose, inside its radius {}", excluded.radius);
                }
            });
        }
    });
}
