//! Feeds arbitrary bytes to the reader of a user's reference shot (a `follow.json`, the
//! input of `gait references --from`) and checks what parses: one finite camera pose and
//! one keypoint set per network step, at increasing times. Any panic, or an allocation
//! the file's size does not bound, is a bug: bad input must give a `HostError`.
#![no_main]

use gait_host::imitate::{parse_follow_reference, MAX_REFERENCE_FRAMES, MAX_REFERENCE_KEYPOINTS};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(r) = parse_follow_reference(data, "fuzz.json") else { return };
    let steps = r.poses.len();
    assert!((2..=MAX_REFERENCE_FRAMES).contains(&steps));
    assert!(r.times_s.len() == steps && r.keypoints.len() == steps);
    assert!(r.times_s.windows(2).all(|w| w[1] > w[0]));
    assert!(r.poses.iter().all(|p| p.position.is_finite() && p.yaw.is_finite() && p.pitch.is_finite() && p.yaw.abs() <= std::f32::consts::PI + 1e-3));
    assert!(r.keypoints.iter().all(|k| k.len() <= MAX_REFERENCE_KEYPOINTS && k.iter().all(|v| v.is_finite())));
});
