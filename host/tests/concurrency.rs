//! Tours planned concurrently on one scene are bit-identical to the same tours planned
//! one after another (docs/architecture.md § Host layer: requests plan against a
//! snapshot of the exclusions, without holding a lock).

use gait_host::prelude::*;

/// Every keyframe pose and reward and every dense frame, as bits.
fn bits(tour: &Tour) -> Vec<u32> {
    let mut out: Vec<u32> = tour.keyframes.iter().flat_map(|k| k.pose.to_array().into_iter().chain([k.reward.unwrap_or(0.0), k.aesthetic])).map(f32::to_bits).collect();
    out.extend(tour.frames.iter().flat_map(|p| p.to_array()).map(f32::to_bits));
    out.push(tour.total_return.to_bits());
    out
}

#[test]
fn eight_concurrent_tours_equal_the_same_tours_in_sequence() {
    let scene = HostScene::load("builtin:room", &SceneOptions { aesthetic_size: 48, ..SceneOptions::default() }).unwrap();
    let spec = |seed: u64| TourSpec { seed, policy: PolicyChoice::Planner, popsize: 6, generations: 2, start_candidates: 4, plan_size: 32, frames_between: 2, ..TourSpec::default() };
    let sequential: Vec<Vec<u32>> = (0..8).map(|seed| bits(&scene.tour(&spec(seed)).unwrap().tour)).collect();
    // Distinct seeds give distinct tours, so equality below is not vacuous.
    assert_ne!(sequential[0], sequential[1]);
    let concurrent: Vec<Vec<u32>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8).map(|seed| {
            let scene = &scene;
            s.spawn(move || bits(&scene.tour(&spec(seed)).unwrap().tour))
        }).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (seed, (a, b)) in sequential.iter().zip(&concurrent).enumerate() {
        assert_eq!(a, b, "seed {seed}: the concurrent tour differs from the sequential one");
    }
}
