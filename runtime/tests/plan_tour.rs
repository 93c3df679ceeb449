//! Tours, shots and exclusion sessions on real scenes with the real renderer (lavapipe in
//! CI). Budgets are tiny (popsize 8, a few generations, 64 px aesthetic views).

use std::sync::{Arc, Mutex};

use gait_runtime::collide::CollisionWorld;
use gait_runtime::env::{EnvConfig, EnvScene, Observation, SubjectRun};
use gait_runtime::plan::interp::{dense_path, KeyframeCurve};
use gait_runtime::plan::planner::evaluate_sequences;
use gait_runtime::plan::{suggest_shots, suggest_tour, suggest_tour_with_progress, Actor, ExclusionSession, Interpolation, PlanError, PlannerMode, PlannerOptions, PolicySearch, ShotOptions, Tour, TourConstraints, TourRequest, TourSource};
use gait_runtime::reward::{diversity, pose_distance};
use gait_runtime::scene::SceneMetadata;
use gait_runtime::render::{Outputs, RenderSettings};
use gait_runtime::{Exclusion, Pose5, RewardParts, Scene, SubjectTable};
use glam::Vec3;

mod render_support;
use render_support::box_mesh;

fn config() -> EnvConfig {
    EnvConfig { aesthetic_size: 64, observation_size: 32, ..EnvConfig::default() }
}

fn small_planner(mode: PlannerMode, generations: u64) -> PlannerOptions {
    PlannerOptions { mode, popsize: 8, sigma: 1.0, max_generations: generations, time_budget: None, seed: 3, aesthetic_size: None, stagnation_generations: None, prescreen: 1, lod_error_px: 0.0 }
}

fn builtin_room() -> Arc<EnvScene> {
    let scene = gait_importers::load_scene("builtin:room").expect("builtin:room loads");
    Arc::new(EnvScene::new(&scene, &config(), None).expect("scene uploads"))
}


/// A 6 × 2.8 × 6 m room with a 1 m cabinet in the middle.
fn room_with_cabinet() -> Scene {
    let mut s = Scene::new(SceneMetadata { name: "box room".into(), source: "test".into(), unit_scale: 1.0, warnings: vec![] });
    s.meshes.push(box_mesh(Vec3::new(-3.0, 0.0, -3.0), Vec3::new(3.0, 2.8, 3.0), true, 1, [0.7, 0.6, 0.5]));
    s.meshes.push(box_mesh(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5), false, 2, [0.2, 0.3, 0.8]));
    s
}

/// Every dense pose is a valid camera pose and every consecutive pair a valid step.
fn assert_path_valid(world: &CollisionWorld, frames: &[Pose5]) {
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(world.check_point(f.position), Ok(()), "frame {i} {f:?}");
        if i > 0 {
            assert_eq!(world.check_step(frames[i - 1].position, f.position), Ok(()), "step into frame {i}");
        }
    }
}

fn assert_tour_shape(scene: &EnvScene, tour: &Tour) {
    assert_eq!(tour.keyframes.len(), 16);
    assert_eq!(tour.rewards.len(), 15);
    assert_eq!(tour.frames.len(), 16 + 15 * 9, "9 poses between keyframes");
    assert!((tour.fps - 30.0).abs() < 1e-4 && tour.duration_s == 5.0);
    for (k, kf) in tour.keyframes.iter().enumerate() {
        assert_eq!(tour.frames[k * 10], kf.pose, "keyframe {k} is on the dense path");
        assert!((0.0..=1.0).contains(&kf.aesthetic));
    }
    let sum: f32 = tour.rewards.iter().sum();
    assert!((sum - tour.total_return).abs() < 1e-4);
    assert!(tour.discounted_return <= tour.total_return.abs() + 1e-4 || tour.total_return < 0.0);
    assert_path_valid(scene.collision(), &tour.frames);
    assert_eq!(tour.sample(0.0), tour.keyframes[0].pose);
    assert_eq!(tour.sample(5.0), tour.end_pose());
    assert_eq!(tour.sample(tour.frame_time(37)).position, tour.frames[37].position);
}

fn xorshift_sequences(seed: u32, count: usize, steps: usize) -> Vec<Vec<[f32; 5]>> {
    let mut x = seed.wrapping_mul(2654435761).max(1);
    (0..count)
        .map(|_| {
            (0..steps)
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
        })
        .collect()
}

#[test]
fn cmaes_tour_beats_random_sequences_with_the_same_budget() {
    let scene = builtin_room();
    let request = TourRequest { start_candidates: 4, seed: 1, planner: small_planner(PlannerMode::Sequence, 4), constraints: TourConstraints::NONE, ..TourRequest::default() };
    let tour = suggest_tour(&scene, &config(), &request, None).unwrap();
    assert_tour_shape(&scene, &tour);
    assert_eq!(tour.source, TourSource::CmaEsSequence);
    let stats = tour.planning.as_ref().unwrap();
    assert_eq!(stats.evaluations, 32);
    assert_eq!(stats.planned_return, tour.total_return, "the replay at the planning size gives the planned return exactly");
    let random = evaluate_sequences(&scene, &config(), tour.keyframes[0].pose, &[], &xorshift_sequences(9, 32, 15)).unwrap();
    let best_random = random.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    assert!(tour.total_return >= best_random, "CMA-ES {} vs best of 32 random {best_random}", tour.total_return);
    // The reported discounted return follows its definition.
    let disc: f32 = tour.rewards.iter().enumerate().map(|(t, r)| 0.99f32.powi(t as i32) * r).sum();
    assert!((disc - tour.discounted_return).abs() < 1e-4);
}

#[test]
fn greedy_mode_plans_step_by_step() {
    let scene = builtin_room();
    let request = TourRequest { start_candidates: 2, seed: 5, planner: small_planner(PlannerMode::Greedy, 2), interpolation: Interpolation::Smooth, constraints: TourConstraints::NONE, ..TourRequest::default() };
    let tour = suggest_tour(&scene, &config(), &request, None).unwrap();
    assert_tour_shape(&scene, &tour);
    assert_eq!(tour.source, TourSource::CmaEsGreedy);
    let stats = tour.planning.as_ref().unwrap();
    assert_eq!(stats.evaluations, 15 * 2 * 8);
    assert_eq!(stats.planned_return, tour.total_return);
    assert!(tour.rewards.iter().all(|&r| r >= 0.0), "greedy never takes an invalid step when a valid one was sampled: {:?}", tour.rewards);
}

/// A progress callback that breaks stops planning at once, with `Cancelled`, in both
/// planner modes and in a policy rollout.
#[test]
fn a_progress_callback_cancels_planning() {
    use std::ops::ControlFlow;
    let scene = builtin_room();
    for mode in [PlannerMode::Greedy, PlannerMode::Sequence] {
        let request = TourRequest { start_candidates: 2, seed: 5, planner: small_planner(mode, 4), ..TourRequest::default() };
        let mut calls = 0;
        let result = suggest_tour_with_progress(&scene, &config(), &request, None, &mut |_| {
            calls += 1;
            if calls == 3 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
        });
        assert!(matches!(result, Err(PlanError::Cancelled)), "{mode:?}: {result:?}");
        assert_eq!(calls, 3, "{mode:?}: no report after the cancel");
    }
    struct Still;
    impl Actor for Still {
        fn act(&self, obs: &[Observation]) -> Result<Vec<[f32; 5]>, Box<dyn std::error::Error + Send + Sync>> {
            Ok(vec![[0.0; 5]; obs.len()])
        }
    }
    let request = TourRequest { start_candidates: 2, seed: 5, ..TourRequest::default() };
    let result = suggest_tour_with_progress(&scene, &config(), &request, Some(&Still), &mut |p| if p.done >= 2 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) });
    assert!(matches!(result, Err(PlanError::Cancelled)), "{result:?}");
}

#[test]
fn seeded_tours_are_bit_identical() {
    let scene = builtin_room();
    let request = TourRequest { start_candidates: 3, seed: 2, planner: small_planner(PlannerMode::Sequence, 2), constraints: TourConstraints::NONE, ..TourRequest::default() };
    let a = suggest_tour(&scene, &config(), &request, None).unwrap();
    let b = suggest_tour(&scene, &config(), &request, None).unwrap();
    assert_eq!(a.keyframes, b.keyframes);
    assert_eq!(a.frames, b.frames);
    assert_eq!(a.rewards, b.rewards);
    let other = TourRequest { planner: PlannerOptions { seed: 4, ..request.planner.clone() }, ..request.clone() };
    let c = suggest_tour(&scene, &config(), &other, None).unwrap();
    assert_ne!(a.keyframes, c.keyframes, "another planner seed gives another tour");
}

/// Follows a fixed script and records what it saw.
struct Scripted {
    actions: Vec<[f32; 5]>,
    seen: Mutex<Vec<(f32, usize)>>,
    extra: bool,
}

impl Actor for Scripted {
    fn act(&self, observations: &[Observation]) -> Result<Vec<[f32; 5]>, Box<dyn std::error::Error + Send + Sync>> {
        let mut seen = self.seen.lock().unwrap();
        let mut out = Vec::new();
        for o in observations {
            seen.push((o.t, o.image.len()));
            let step = (o.t * 15.0).round() as usize;
            out.push(*self.actions.get(step).ok_or("script ran out")?);
        }
        if self.extra {
            out.push([0.0; 5]);
        }
        Ok(out)
    }
}

#[test]
fn an_actor_is_rolled_out_in_the_environment() {
    let scene = builtin_room();
    let actions: Vec<[f32; 5]> = (0..15).map(|t| [0.3, 0.0, if t < 7 { 0.2 } else { -0.2 }, 0.15, 0.0]).collect();
    let actor = Scripted { actions: actions.clone(), seen: Mutex::new(Vec::new()), extra: false };
    let request = TourRequest { start_candidates: 4, seed: 8, interpolation: Interpolation::Smooth, constraints: TourConstraints::NONE, ..TourRequest::default() };
    let tour = suggest_tour(&scene, &config(), &request, Some(&actor)).unwrap();
    assert_tour_shape(&scene, &tour);
    assert_eq!(tour.source, TourSource::Policy);
    assert!(tour.planning.is_none());
    let seen = actor.seen.lock().unwrap().clone();
    assert_eq!(seen.len(), 15, "one observation per step");
    for (t, (ot, len)) in seen.iter().enumerate() {
        assert!((ot - t as f32 / 15.0).abs() < 1e-6);
        assert_eq!(*len, 32 * 32 * 3, "the configured observation size");
    }
    for (kf, a) in tour.keyframes[1..].iter().zip(&actions) {
        assert_eq!(kf.action, Some(*a));
    }
    // A wrong answer and a failing actor are errors, not panics.
    let bad = Scripted { actions: actions.clone(), seen: Mutex::new(Vec::new()), extra: true };
    assert!(matches!(suggest_tour(&scene, &config(), &request, Some(&bad)), Err(PlanError::BadAction { step: 0, .. })));
    let short = Scripted { actions: actions[..3].to_vec(), seen: Mutex::new(Vec::new()), extra: false };
    let err = suggest_tour(&scene, &config(), &request, Some(&short)).unwrap_err();
    assert!(matches!(err, PlanError::Actor { step: 3, .. }), "{err}");
    assert!(err.to_string().contains("script ran out"), "{err}");
}

/// Policy plus search: each proposed step is refined by a small CMA-ES, the tour counts
/// exactly the views the searches rendered, the same seed gives the same tour bit for
/// bit, and the refined tour returns at least what the policy's steps alone return.
#[test]
fn a_search_refines_each_step_a_policy_proposes() {
    let scene = builtin_room();
    // A policy that always drifts down and to the left: poor steps to improve on.
    let actions: Vec<[f32; 5]> = (0..15).map(|_| [-0.4, -0.3, 0.0, 0.2, -0.5]).collect();
    let actor = || Scripted { actions: actions.clone(), seen: Mutex::new(Vec::new()), extra: false };
    let search = PolicySearch { popsize: 6, generations: 2, sigma: 0.3, aesthetic_size: 32 };
    let base = TourRequest { start_candidates: 4, seed: 5, constraints: TourConstraints::NONE, ..TourRequest::default() };
    let alone = suggest_tour(&scene, &config(), &base, Some(&actor())).unwrap();
    let request = TourRequest { policy_search: Some(search), ..base.clone() };
    let refined = suggest_tour(&scene, &config(), &request, Some(&actor())).unwrap();
    assert_tour_shape(&scene, &refined);
    assert_eq!(refined.source, TourSource::Policy);
    let planning = refined.planning.as_ref().expect("a searched tour reports its search");
    assert_eq!(planning.evaluations, search.evaluations(15));
    assert_eq!(planning.evaluations, 6 * 2 * 15);
    assert!(planning.views <= planning.evaluations && planning.views == refined.views.search && planning.views > 0);
    assert_eq!(planning.generations, 2 * 15);
    // Kept only where better, step by step: the refined return is not below the policy's.
    assert!(refined.total_return >= alone.total_return - 1e-4, "{} < {}", refined.total_return, alone.total_return);
    assert!(refined.keyframes[1..].iter().zip(&actions).any(|(k, a)| k.action != Some(*a)), "the search changed some step");
    let again = suggest_tour(&scene, &config(), &request, Some(&actor())).unwrap();
    assert_eq!(again.keyframes, refined.keyframes);
    assert_eq!(again.total_return.to_bits(), refined.total_return.to_bits());
    let bad = TourRequest { policy_search: Some(PolicySearch { popsize: 1, ..search }), ..base };
    let err = suggest_tour(&scene, &config(), &bad, Some(&actor())).unwrap_err();
    assert!(err.to_string().contains("policy_search.popsize"), "{err}");
}

/// A policy that looks ever further down: keyframes under the score floor are repaired by
/// the local search (at the planner's smaller search size, kept only where they rank
/// higher at the configured size), so fewer stay under it than without repairs.
#[test]
fn keyframes_under_the_floor_are_repaired() {
    let scene = builtin_room();
    let dive = || Scripted { actions: vec![[0.0, -0.3, 0.2, 0.0, -1.0]; 15], seen: Mutex::new(Vec::new()), extra: false };
    let planner = PlannerOptions { aesthetic_size: Some(48), ..small_planner(PlannerMode::Greedy, 1) };
    let request = TourRequest { start_candidates: 4, seed: 6, planner, ..TourRequest::default() };
    let unrepaired = TourRequest { constraints: TourConstraints { repair: false, ..TourConstraints::default() }, ..request.clone() };
    let with = suggest_tour(&scene, &config(), &request, Some(&dive())).unwrap();
    let without = suggest_tour(&scene, &config(), &unrepaired, Some(&dive())).unwrap();
    let floor = TourConstraints::default().score_floor;
    let below = |t: &Tour| t.keyframes.iter().filter(|k| k.aesthetic < floor).count();
    assert!(without.keyframes.iter().all(|k| !k.repaired));
    assert!(below(&without) > 0, "the dive goes under the floor");
    assert!(with.keyframes.iter().any(|k| k.repaired));
    assert!(below(&with) < below(&without), "{} vs {} keyframes under the floor", below(&with), below(&without));
    assert_tour_shape(&scene, &with);
}

#[test]
fn bad_requests_are_clear_errors() {
    let scene = builtin_room();
    let e = Exclusion { pose: [0.0; 5], radius: 0.5 };
    let request = TourRequest { exclusions: vec![e; 5], planner: small_planner(PlannerMode::Sequence, 1), constraints: TourConstraints::NONE, ..TourRequest::default() };
    let err = suggest_tour(&scene, &config(), &request, None).unwrap_err();
    assert!(matches!(err, PlanError::TooManyExclusions(5)));
    assert!(err.to_string().contains("at most 4"), "{err}");
    let request = TourRequest { exclusions: vec![Exclusion { radius: 0.0, ..e }], ..request };
    assert!(matches!(suggest_tour(&scene, &config(), &request, None), Err(PlanError::BadExclusion { index: 0, .. })));

    let boxed = room_with_cabinet();
    let scene = Arc::new(EnvScene::new(&boxed, &config(), None).unwrap());
    let inside = Pose5::new(Vec3::new(0.1, 0.7, 0.05), 0.0, 0.0);
    let request = TourRequest { start: Some(inside), planner: small_planner(PlannerMode::Sequence, 1), constraints: TourConstraints::NONE, ..TourRequest::default() };
    let err = suggest_tour(&scene, &config(), &request, None).unwrap_err();
    assert!(matches!(err, PlanError::InvalidStart { .. }), "{err}");
    assert!(err.to_string().contains("not a valid camera pose"), "{err}");
    let ok_start = Pose5::new(Vec3::new(-1.5, 1.5, -1.5), 0.5, 0.0);
    let request = TourRequest { start: Some(ok_start), planner: PlannerOptions { popsize: 1, ..small_planner(PlannerMode::Sequence, 1) }, constraints: TourConstraints::NONE, ..TourRequest::default() };
    let err = suggest_tour(&scene, &config(), &request, None).unwrap_err();
    assert!(err.to_string().contains("popsize"), "{err}");
    let request = TourRequest { start: Some(ok_start), planner: small_planner(PlannerMode::Sequence, 1), duration_s: f32::NAN, constraints: TourConstraints::NONE, ..TourRequest::default() };
    assert!(matches!(suggest_tour(&scene, &config(), &request, None), Err(PlanError::BadOption { name: "duration_s", .. })));
}

#[test]
fn interpolation_hits_the_keyframes_and_turns_the_short_way() {
    let deg = |d: f32| d.to_radians();
    let keys = [
        Pose5::new(Vec3::new(0.0, 1.5, 0.0), deg(170.0), 0.0),
        Pose5::new(Vec3::new(1.0, 1.5, 0.0), deg(-170.0), deg(10.0)),
        Pose5::new(Vec3::new(1.5, 1.2, -1.0), deg(-150.0), 0.0),
    ];
    for kind in [Interpolation::Linear, Interpolation::Smooth] {
        let (frames, _) = dense_path(&keys, kind, 9, None);
        assert_eq!(frames.len(), 21);
        assert_eq!(frames[0], keys[0]);
        assert_eq!(frames[10], keys[1]);
        assert_eq!(frames[20], keys[2]);
        for f in &frames[1..10] {
            assert!(f.yaw.abs() >= deg(169.0), "{kind:?}: yaw {} must pass through 180°, not 0°", f.yaw.to_degrees());
        }
        let mid = KeyframeCurve::new(&keys, kind).at(0.5).unwrap();
        assert!((mid.yaw.abs() - deg(180.0)).abs() < deg(3.0), "{kind:?}: {}", mid.yaw.to_degrees());
        assert!((mid.forward() - Pose5::new(Vec3::ZERO, deg(180.0), deg(5.0)).forward()).length() < 0.06);
    }
}

#[test]
fn the_smooth_option_has_continuous_velocity() {
    let keys: Vec<Pose5> = [[0.0, 1.5, 0.0], [1.0, 1.6, 0.2], [1.2, 1.4, 1.2], [0.4, 1.5, 1.8], [-0.5, 1.3, 1.0]]
        .iter()
        .enumerate()
        .map(|(i, p)| Pose5::new(Vec3::from_array(*p), 0.4 * i as f32, 0.05 * i as f32))
        .collect();
    let velocity_jump = |kind| {
        let c = KeyframeCurve::new(&keys, kind);
        let h = 1e-3;
        let mut worst = 0.0f32;
        for k in 1..keys.len() - 1 {
            let u = k as f32;
            let (l, m, r) = (c.at(u - h).unwrap(), c.at(u).unwrap(), c.at(u + h).unwrap());
            let vl = (m.position - l.position) / h;
            let vr = (r.position - m.position) / h;
            let yl = (m.yaw - l.yaw) / h;
            let yr = (r.yaw - m.yaw) / h;
            worst = worst.max((vl - vr).length()).max((yl - yr).abs());
        }
        worst
    };
    let smooth = velocity_jump(Interpolation::Smooth);
    let linear = velocity_jump(Interpolation::Linear);
    assert!(smooth < 0.02, "C² spline: velocity continuous at keyframes (jump {smooth})");
    assert!(linear > 0.5, "linear interpolation has corners (jump {linear})");
}

#[test]
fn the_dense_path_goes_around_an_obstacle_instead_of_through_it() {
    let scene = room_with_cabinet();
    let world = CollisionWorld::new(&scene).unwrap();
    // Keyframes hug the cabinet (x, z ∈ [-0.5, 0.5], 1 m high) at 0.5 m height, 0.2 m off
    // its faces, then jump away: the C² spline rings into the cabinet before the jump.
    let keys: Vec<Pose5> = [[-1.6, 0.7], [-1.0, 0.7], [-0.4, 0.7], [0.2, 0.7], [0.5, 2.4], [1.2, 2.4], [1.9, 2.4], [2.2, 1.0], [1.8, -0.7], [0.8, -0.7], [-0.2, -0.7], [-0.9, -0.7], [-1.6, -0.7]]
        .iter()
        .map(|[x, z]| Pose5::new(Vec3::new(*x, 0.5, *z), 0.0, 0.0))
        .collect();
    for (i, k) in keys.iter().enumerate() {
        assert_eq!(world.check_point(k.position), Ok(()), "keyframe {i}");
        if i > 0 {
            assert_eq!(world.check_step(keys[i - 1].position, k.position), Ok(()), "keyframe step {i}");
        }
    }
    let (naive, _) = dense_path(&keys, Interpolation::Smooth, 9, None);
    let invalid = naive.iter().filter(|f| world.check_point(f.position).is_err()).count();
    assert!(invalid > 0, "the unrepaired spline must cut into the cabinet for this test to mean anything");
    let (frames, repairs) = dense_path(&keys, Interpolation::Smooth, 9, Some(&world));
    assert_path_valid(&world, &frames);
    assert!(repairs.iter().any(|r| *r != gait_runtime::plan::SegmentRepair::None), "{repairs:?}");
    for (i, k) in keys.iter().enumerate() {
        assert_eq!(frames[i * 10], *k);
    }
}

#[test]
fn shots_are_distinct_and_respect_exclusions() {
    let scene = builtin_room();
    let options = ShotOptions { samples: 48, popsize: 4, generations: 2, aesthetic_size: 64, seed: 1, ..ShotOptions::default() };
    let shots = suggest_shots(&scene, 4, &[], 0.5, &options).unwrap();
    assert_eq!(shots.len(), 4);
    assert_eq!(shots, suggest_shots(&scene, 4, &[], 0.5, &options).unwrap(), "deterministic");
    for (i, a) in shots.iter().enumerate() {
        assert_eq!(scene.collision().check_point(a.pose.position), Ok(()));
        if i > 0 {
            assert!(shots[i - 1].score >= a.score, "best first");
        }
        for b in &shots[i + 1..] {
            assert!(pose_distance(&a.normalized, &b.normalized) >= 0.5);
        }
    }
    let excl = [Exclusion { pose: shots[0].normalized, radius: 0.8 }, Exclusion { pose: shots[1].normalized, radius: 0.3 }];
    let next = suggest_shots(&scene, 3, &excl, 0.5, &options).unwrap();
    assert!(!next.is_empty());
    for s in &next {
        assert_eq!(diversity(&s.normalized, &excl), 1.0);
        assert!(excl.iter().all(|e| pose_distance(&s.normalized, &e.pose) >= e.radius.max(0.5)));
    }
    assert!(matches!(suggest_shots(&scene, 2, &[excl[0]; 5], 0.5, &options), Err(PlanError::TooManyExclusions(5))));
    assert!(suggest_shots(&scene, 2, &[], -1.0, &options).is_err());
}

#[test]
fn a_session_remembers_and_the_next_tour_differs() {
    let scene = builtin_room();
    let mut session = ExclusionSession::new(scene.clone(), config());
    // Wider than any two normalized poses are apart (≤ 4.1), so D < 1 on every step.
    session.remember_radius = 5.0;
    let start = scene.collision().sample_start_pose(17).unwrap();
    let request = TourRequest { start: Some(start), planner: small_planner(PlannerMode::Sequence, 2), constraints: TourConstraints::NONE, ..TourRequest::default() };
    let first = session.suggest_tour(&request, None, true).unwrap();
    assert!(first.keyframes[1..].iter().all(|k| k.parts.unwrap().diversity == 1.0), "no exclusions yet");
    assert_eq!(session.count(), 1);
    let remembered = session.list()[0];
    assert_eq!(remembered.pose, first.end_pose());
    let second = session.suggest_tour(&request, None, true).unwrap();
    assert_eq!(second.exclusions, vec![remembered.exclusion()]);
    assert_ne!(first.keyframes, second.keyframes, "the second tour differs");
    let mut below_one = 0;
    for k in &second.keyframes[1..] {
        let p = k.parts.unwrap();
        if p.valid {
            let want = diversity(&k.normalized, &[remembered.exclusion()]);
            assert!((p.diversity - want).abs() < 1e-6, "D reflects the first tour's end: {} vs {want}", p.diversity);
            below_one += (p.diversity < 1.0) as usize;
        }
    }
    assert!(below_one > 0, "the second tour's diversity term is below 1 within the radius of the first's end");
    assert_eq!(session.count(), 2);

    // Exclusion control.
    session.clear();
    assert_eq!(session.count(), 0);
    session.remember_radius = 0.2;
    let id = session.add(start, 0.2).unwrap();
    session.add(scene.collision().sample_start_pose(18).unwrap(), 0.2).unwrap();
    let shot_options = ShotOptions { samples: 24, generations: 0, aesthetic_size: 64, ..ShotOptions::default() };
    let shots = session.suggest_shots(3, 0.3, &shot_options, true).unwrap();
    assert_eq!(shots.len(), 3);
    assert_eq!(session.count(), 4, "the best 2 shots fill the free slots");
    let err = session.add(start, 0.5).unwrap_err();
    assert!(matches!(err, PlanError::TooManyExclusions(5)) && err.to_string().contains("at most 4"), "{err}");
    // A remembered result evicts the oldest remembered exclusion, never a manual one.
    let oldest_remembered = session.list().iter().find(|e| e.remembered).unwrap().id;
    let more = session.suggest_shots(1, 0.3, &shot_options, true).unwrap();
    assert_eq!(more.len(), 1);
    assert!(shots[..2].iter().all(|s| pose_distance(&s.normalized, &more[0].normalized) >= 0.2), "the next shot avoids the remembered ones");
    assert_eq!(session.count(), 4);
    assert!(session.list().iter().all(|e| e.id != oldest_remembered));
    assert_eq!(session.list().iter().filter(|e| !e.remembered).count(), 2);
    let removed = session.remove(id).unwrap();
    assert_eq!(removed.id, id);
    assert!(matches!(session.remove(id), Err(PlanError::UnknownExclusion(_))));
    assert_eq!(session.count(), 3);
    session.clear();
    assert_eq!(session.count(), 0);
    assert!(session.add(start, f32::NAN).is_err());
}

/// Measurement, not a check: `cargo test -p gait-runtime --test plan_tour -- --ignored
/// --nocapture`. GAIT's budget shape on builtin:apartment: CMA-ES (sequence and greedy,
/// popsize 100, 10 generations) against the best of as many random action sequences.
#[test]
#[ignore]
fn measure_cmaes_against_random_on_the_apartment() {
    let scene = gait_importers::load_scene("builtin:apartment").unwrap();
    let config = EnvConfig::default();
    let scene = Arc::new(EnvScene::new(&scene, &config, None).unwrap());
    let generations = 10;
    for seed in [1u64, 2, 3] {
        let mut returns = Vec::new();
        let mut start = None;
        for mode in [PlannerMode::Sequence, PlannerMode::Greedy] {
            let planner = PlannerOptions { mode, max_generations: generations, seed, ..PlannerOptions::default() };
            let request = TourRequest { start, seed, planner, constraints: TourConstraints::NONE, ..TourRequest::default() };
            let t0 = std::time::Instant::now();
            let tour = suggest_tour(&scene, &config, &request, None).unwrap();
            let stats = tour.planning.clone().unwrap();
            println!("seed {seed} {mode:?}: return {:.3} (planned at 120 px {:.3}), {} generations in {:.1} s ({:.2} s per generation of {} views), total {:.1} s", tour.total_return, stats.planned_return, stats.generations, stats.seconds, stats.seconds / stats.generations as f64, stats.views / stats.generations, t0.elapsed().as_secs_f64());
            start = Some(tour.keyframes[0].pose);
            returns.push(tour.total_return);
        }
        let plan_cfg = EnvConfig { aesthetic_size: 120, ..config.clone() };
        let sequences = xorshift_sequences(seed as u32 + 100, 100 * generations as usize, 15);
        let random = evaluate_sequences(&scene, &plan_cfg, start.unwrap(), &[], &sequences).unwrap();
        let (best_i, _) = random.iter().enumerate().fold((0, f32::NEG_INFINITY), |(bi, b), (i, &r)| if r > b { (i, r) } else { (bi, b) });
        let best = evaluate_sequences(&scene, &config, start.unwrap(), &[], &sequences[best_i..best_i + 1]).unwrap()[0];
        let mean = random.iter().sum::<f32>() / random.len() as f32;
        println!("seed {seed} random: best of {} {:.3} at 240 px (mean {:.3}); CMA-ES sequence {:.3}, greedy {:.3}", random.len(), best, mean, returns[0], returns[1]);
    }
}

#[test]
fn step_rewards_and_snapshots_replay_the_environment_exactly() {
    use gait_runtime::env::{ResetOptions, VecTourEnv};
    let scene = builtin_room();
    let seqs = xorshift_sequences(4, 2, 15);
    let mut a = VecTourEnv::with_scene(scene.clone(), 2, config()).unwrap();
    let mut b = VecTourEnv::with_scene(scene.clone(), 2, config()).unwrap();
    let opts = ResetOptions { seed: Some(6), ..ResetOptions::default() };
    a.reset_all(&opts).unwrap();
    b.reset_all(&opts).unwrap();
    let mut saved = None;
    let mut after = Vec::new();
    for t in 0..15 {
        let step: Vec<[f32; 5]> = seqs.iter().map(|s| s[t]).collect();
        let full = a.step(&step).unwrap();
        let lean = b.step_rewards(&step).unwrap();
        for (f, l) in full.iter().zip(&lean) {
            assert_eq!((f.reward, f.parts, f.invalid, f.pose, f.done), (l.reward, l.parts, l.invalid, l.pose, l.done));
        }
        if t == 6 {
            saved = b.snapshot(1);
        }
        if t > 6 {
            after.push((step[1], lean[1]));
        }
    }
    // Restoring env 1's state after step 7 into env 0 replays env 1's remaining steps.
    b.restore(0, saved.as_ref().unwrap()).unwrap();
    b.restore(1, saved.as_ref().unwrap()).unwrap();
    for (action, want) in after {
        let got = b.step_rewards(&[action, action]).unwrap();
        assert_eq!(got[0], want);
        assert_eq!(got[1], want);
    }
    assert!(b.restore(5, saved.as_ref().unwrap()).is_err());
}

/// The view budget: a greedy search judges exactly popsize × generations candidates a
/// step (pre-screened or not), and the tour's view count is every view the renderer drew
/// for it, counted by the renderer itself.
#[test]
fn the_search_judges_its_budget_exactly_and_the_tour_counts_every_view_it_rendered() {
    let scene = builtin_room();
    for prescreen in [1, 3] {
        let planner = PlannerOptions { prescreen, popsize: 6, ..small_planner(PlannerMode::Greedy, 2) };
        let request = TourRequest { start_candidates: 5, seed: 4, planner, ..TourRequest::default() };
        let before = scene.renderer().views_rendered();
        let tour = suggest_tour(&scene, &config(), &request, None).unwrap();
        let drawn = scene.renderer().views_rendered() - before;
        let planning = tour.planning.as_ref().unwrap();
        assert_eq!(planning.evaluations, 6 * 2 * 15, "prescreen {prescreen}");
        assert_eq!(tour.views.total(), drawn, "prescreen {prescreen}: {:?}", tour.views);
        assert_eq!(tour.views.start, 5);
        // Refused candidates are not rendered; the batch's reset renders its start twice
        // (what it is of, the observation) per environment.
        assert!(tour.views.search <= planning.evaluations + 2 * 6 && tour.views.search == planning.views);
        // The final rollout: its reset and each keyframe's view and observation, plus the
        // replays of repaired steps.
        assert!(tour.views.rollout >= 2 + 2 * 15, "{:?}", tour.views);
    }
}

/// Pre-screening ranks candidates by estimates, but the tour is still seeded: the same
/// request gives the same tour bit for bit, and another seed another tour.
#[test]
fn a_prescreened_search_is_deterministic() {
    let scene = builtin_room();
    let planner = PlannerOptions { prescreen: 4, popsize: 6, sigma: 0.15, ..small_planner(PlannerMode::Greedy, 2) };
    let request = TourRequest { start_candidates: 3, seed: 9, planner, ..TourRequest::default() };
    let a = suggest_tour(&scene, &config(), &request, None).unwrap();
    let b = suggest_tour(&scene, &config(), &request, None).unwrap();
    assert_eq!(a.keyframes, b.keyframes);
    assert_eq!(a.total_return.to_bits(), b.total_return.to_bits());
    assert_eq!(a.views, b.views);
    let c = suggest_tour(&scene, &config(), &TourRequest { planner: PlannerOptions { seed: 10, ..request.planner.clone() }, ..request.clone() }, None).unwrap();
    assert_ne!(a.keyframes, c.keyframes);
    let bad = TourRequest { planner: PlannerOptions { prescreen: 0, ..request.planner.clone() }, ..request };
    assert!(suggest_tour(&scene, &config(), &bad, None).unwrap_err().to_string().contains("prescreen"));
}

/// Every keyframe says what it is of: its main subject is the one its own view, rendered
/// again, shows most of, and the run counts consecutive keyframes on it. With the rule
/// at 2 (ranked below every other candidate, repaired in the rollout) fewer keyframes
/// are past it than without.
#[test]
fn keyframes_record_their_main_subject_and_the_rule_breaks_long_runs() {
    let scene_data = gait_importers::load_scene("builtin:room").unwrap();
    let table = SubjectTable::new(&scene_data.roles());
    let scene = builtin_room();
    let planner = PlannerOptions { popsize: 6, sigma: 0.15, ..small_planner(PlannerMode::Greedy, 2) };
    let request = |max_subject_run| TourRequest { start_candidates: 3, seed: 1, planner: planner.clone(), constraints: TourConstraints { max_subject_run, ..TourConstraints::default() }, ..TourRequest::default() };
    let free = suggest_tour(&scene, &config(), &request(0), None).unwrap();
    let views = scene.renderer().render(&free.keyframe_poses(), &RenderSettings::square(config().aesthetic_size, Outputs { color: true, depth: false, ids: true })).unwrap();
    let mut run = 0u32;
    for (i, k) in free.keyframes.iter().enumerate() {
        let main = table.main_subject(views.ids_of(i).unwrap());
        assert_eq!(k.subject.subject, main, "keyframe {i}");
        run = match main {
            Some(_) if i > 0 && free.keyframes[i - 1].subject.subject == main => run + 1,
            Some(_) => 1,
            None => 0,
        };
        assert_eq!(k.subject.length, run, "keyframe {i}");
    }
    let longest = |t: &Tour| t.keyframes.iter().map(|k| k.subject.length).max().unwrap();
    assert!(longest(&free) > 2, "small steps stay on one subject without the rule: {}", longest(&free));
    let ruled = suggest_tour(&scene, &config(), &request(2), None).unwrap();
    assert!(longest(&ruled) < longest(&free), "{} vs {}", longest(&ruled), longest(&free));
    let past = |t: &Tour| t.keyframes.iter().filter(|k| k.subject.length > 2).count();
    assert!(past(&ruled) < past(&free), "{} vs {} keyframes past the rule", past(&ruled), past(&free));
}

/// The subject-run rule ranks a step past it below every step within it, a step under
/// the floor below both, and 0 turns it off.
#[test]
fn a_run_past_the_rule_ranks_below_every_step_within_it() {
    let c = TourConstraints::default();
    assert_eq!(c.max_subject_run, 4);
    let good = RewardParts { aesthetic: 0.9, smoothness: 1.0, diversity: 1.0, valid: true };
    let poor = RewardParts { aesthetic: 0.55, smoothness: 0.1, diversity: 1.0, valid: true };
    let on = |length| SubjectRun { subject: Some(3), length };
    assert_eq!(c.ranked_reward(0.9, &good, on(4), 0.0), 0.9);
    assert!(c.ranked_reward(0.9, &good, on(5), 0.0) < c.ranked_reward(0.055, &poor, on(4), 0.0));
    assert!(c.ranked_reward(0.9, &good, on(6), 0.0) < c.ranked_reward(0.9, &good, on(5), 0.0), "the longer run ranks lower");
    // The floor comes first: a view under it ranks below any run, however long.
    let dark = RewardParts { aesthetic: 0.2, ..good };
    assert!(c.ranked_reward(0.2, &dark, on(1), 0.0) < c.ranked_reward(0.9, &good, on(15), 0.0));
    assert!(c.ranked_reward(0.2, &dark, on(1), 0.0) > -10.0, "and above an invalid move");
    let off = TourConstraints { max_subject_run: 0, ..c };
    assert_eq!(off.ranked_reward(0.9, &good, on(12), 0.0), 0.9);
    assert_eq!(c.ranked_reward(0.9, &good, SubjectRun::default(), 0.0), 0.9, "a view of no subject is no run");
}
