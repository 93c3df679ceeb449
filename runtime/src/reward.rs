//! The GAIT reward (docs/architecture.md § Reward): r_t = A_t · S_t · D_t
//! for a valid camera, else the invalid-pose penalty. A_t is the aesthetic score (see
//! `aesthetics`), S_t the temporal smoothness of the action sequence times the motion
//! term ([`motion`]), and D_t the diversity with respect to exclusion poses. All poses
//! and actions here are in normalized units (see [`crate::camera::NormalizedPose`]).

/// Version of the reward's definition: the built-in judge's terms and default weights,
/// S, D and B. A policy's manifest records the version it was trained on, and a policy
/// trained on another one is refused. 1: the first reward (no motion term, a judge
/// blind to roles); 2: the motion term and the role-aware judge; 3: the motion term
/// scores the motion the camera made ([`realized_action`]), not the one it was told to
/// make, so pushing against the domain's side no longer counts as moving.
pub const REWARD_VERSION: u32 = 3;

/// Default [`motion`] threshold: an action of norm at least 0.2 (in action units, each
/// component in [−1, 1]) counts as moving.
pub const DEFAULT_MIN_MOTION: f32 = 0.2;

/// Reward of an invalid camera (outside the domain, inside or too close to geometry, or a
/// step through geometry): GAIT's B = −10.
pub const INVALID_REWARD: f32 = -10.0;

/// How many previous actions the smoothness term looks back over.
pub const SMOOTHNESS_HISTORY: usize = 3;

/// Lower bound of the smoothness kernel widths c_i, so that standing still (‖a‖ ≈ 0) is
/// still judged against a finite width.
const MIN_KERNEL_WIDTH: f32 = 0.1;

fn sq_dist(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

fn norm(a: &[f32]) -> f32 {
    a.iter().map(|x| x * x).sum::<f32>().sqrt()
}

/// One smoothness part over a slice range of the action (translation or rotation):
/// (min_i g_i + mean_i g_i) / 2 with g_i = exp(−‖a − a_i‖² / (2 c_i²)),
/// c_i = max(‖a_i‖ · width_scale, 0.1).
fn smoothness_part(action: &[f32], previous: &[&[f32]], width_scale: f32) -> f32 {
    let mut min = f32::INFINITY;
    let mut sum = 0.0;
    for prev in previous {
        let c = (norm(prev) * width_scale).max(MIN_KERNEL_WIDTH);
        let g = (-sq_dist(action, prev) / (2.0 * c * c)).exp();
        min = min.min(g);
        sum += g;
    }
    (min + sum / previous.len() as f32) / 2.0
}

/// The motion term M(a) = min(1, ‖a‖ / `min_motion`) ∈ [0, 1] of an action (in action
/// units): 0 for a camera that stands still, 1 once it translates or rotates by at least
/// `min_motion`. GAIT's smoothness "will penalize the agent when a_t is close to zero",
/// but its kernel gives repeated zero actions S = 1; this factor makes that intent hold.
/// A pure pan or a pure dolly is motion: only translation *and* rotation both near zero
/// are penalized. `min_motion` ≤ 0 turns the term off (M = 1). The environment passes
/// the [`realized_action`] of the step, not the commanded one: a camera parked in a
/// corner of the domain and pushing into it stands still.
pub fn motion(action: &[f32; 5], min_motion: f32) -> f32 {
    if min_motion <= 0.0 {
        return 1.0;
    }
    (norm(action) / min_motion).min(1.0)
}

/// The action that would have moved the camera from `from` to `to` (normalized poses)
/// with no clamp: (to − from) / `action_scale`, the yaw difference wrapped. Equal to the
/// commanded action unless the domain's sides, the pitch limit or a rig cut the move
/// short; what [`motion`] scores since reward version 3.
pub fn realized_action(from: &[f32; 5], to: &[f32; 5], action_scale: &[f32; 5]) -> [f32; 5] {
    let mut a = [0.0f32; 5];
    for k in 0..5 {
        let d = if k == 3 { wrap_unit(to[k] - from[k]) } else { to[k] - from[k] };
        a[k] = d / action_scale[k].max(f32::EPSILON);
    }
    a
}

/// Temporal smoothness S_t ∈ [0, 1] of `action` given up to [`SMOOTHNESS_HISTORY`]
/// previous actions, most recent first (extra entries are ignored), without the motion
/// term (the environment multiplies it by [`motion`]). 1 when there is no previous
/// action. Translation (components 0..3, c_i = ‖a_{t−i}‖/2) and rotation (components
/// 3..5, c_i = ‖a_{t−i}‖) are scored separately and averaged.
pub fn smoothness(action: &[f32; 5], previous: &[[f32; 5]]) -> f32 {
    let previous = &previous[..previous.len().min(SMOOTHNESS_HISTORY)];
    if previous.is_empty() {
        return 1.0;
    }
    let trans: Vec<&[f32]> = previous.iter().map(|p| &p[..3]).collect();
    let rot: Vec<&[f32]> = previous.iter().map(|p| &p[3..]).collect();
    let t = smoothness_part(&action[..3], &trans, 0.5);
    let r = smoothness_part(&action[3..], &rot, 1.0);
    (t + r) / 2.0
}

/// An exclusion: a normalized pose the camera should stay away from, and its radius in
/// normalized units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Exclusion {
    /// Normalized pose `[x, y, z, yaw/π, pitch/(π/2)]`.
    pub pose: [f32; 5],
    /// Radius d_j > 0 in normalized pose units (GAIT trains with U[0.3, 1.3]).
    pub radius: f32,
}

/// Distance between two normalized poses in the 5-D normalized space. The yaw component
/// wraps (yaw/π = 1 and −1 are the same heading), so the yaw difference is at most 1.
pub fn pose_distance(a: &[f32; 5], b: &[f32; 5]) -> f32 {
    let mut d = [0.0f32; 5];
    for i in 0..5 {
        d[i] = a[i] - b[i];
    }
    d[3] = wrap_unit(d[3]);
    norm(&d)
}

/// Wraps a normalized angle into [−1, 1).
pub fn wrap_unit(x: f32) -> f32 {
    (x + 1.0).rem_euclid(2.0) - 1.0
}

/// Diversity D_t = min(1, min_j ‖p − p̄_j‖ / d_j) ∈ [0, 1]; 1 without exclusions.
pub fn diversity(pose: &[f32; 5], exclusions: &[Exclusion]) -> f32 {
    exclusions
        .iter()
        .map(|e| pose_distance(pose, &e.pose) / e.radius.max(f32::EPSILON))
        .fold(1.0f32, f32::min)
}

/// The parts of one step's reward.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RewardParts {
    /// Aesthetic score A_t ∈ [0, 1] of the view.
    pub aesthetic: f32,
    /// Smoothness S_t ∈ [0, 1]: the kernel [`smoothness`] times the [`motion`] term.
    pub smoothness: f32,
    /// Diversity D_t ∈ [0, 1].
    pub diversity: f32,
    /// Whether the camera was valid; when false the reward is [`INVALID_REWARD`].
    pub valid: bool,
}

impl RewardParts {
    /// r_t = A · S · D when valid, else [`INVALID_REWARD`].
    pub fn reward(&self) -> f32 {
        if self.valid {
            self.aesthetic * self.smoothness * self.diversity
        } else {
            INVALID_REWARD
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothness_is_one_without_history_and_for_repeating_motion() {
        let a = [0.5, -0.2, 0.1, 0.3, 0.0];
        assert_eq!(smoothness(&a, &[]), 1.0);
        assert!((smoothness(&a, &[a, a, a]) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn smoothness_punishes_a_jerk_and_standing_still() {
        let steady = [0.5, 0.0, 0.0, 0.2, 0.0];
        let jerk = [-0.5, 0.0, 0.0, -0.2, 0.0];
        let hist = [steady, steady, steady];
        let s_jerk = smoothness(&jerk, &hist);
        assert!(s_jerk < 0.1, "{s_jerk}");
        // Stopping after moving: the kernel is narrow (c = max(‖a‖/2, 0.1)), so a stop scores low.
        let stop = [0.0; 5];
        let s_stop = smoothness(&stop, &hist);
        assert!(s_stop < smoothness(&[0.45, 0.0, 0.0, 0.2, 0.0], &hist));
        assert!((0.0..=1.0).contains(&s_stop));
    }

    #[test]
    fn smoothness_matches_the_formula_by_hand() {
        // One previous action: translation part g = exp(-d²/(2c²)), c = max(|a1|/2, 0.1).
        let a = [0.2, 0.0, 0.0, 0.0, 0.0];
        let p = [0.4, 0.0, 0.0, 0.0, 0.0];
        let gt = (-(0.2f32 * 0.2) / (2.0 * 0.2 * 0.2)).exp(); // c = 0.2
        let gr = 1.0; // identical rotation
        let want = (gt + gr) / 2.0; // (min+mean)/2 = g for one sample
        assert!((smoothness(&a, &[p]) - want).abs() < 1e-6);
    }

    #[test]
    fn smoothness_with_one_two_and_three_previous_actions_matches_hand_values() {
        // a = (0.3, 0.1, 0 | 0.2, −0.1); history most recent first.
        // Translation widths c = max(|a_i|/2, 0.1): c1 = 0.2, c2 = 0.15, c3 = 0.1 (|a3| = 0).
        // Rotation widths c = max(|a_i|, 0.1): c1 = 0.2, c2 = 0.1, c3 = 0.1.
        // g = exp(−d²/(2c²)); translation d² = 0.02, 0.06, 0.10; rotation d² = 0.01, 0.05, 0.05.
        // Part = (min g + mean g)/2; S = (translation + rotation)/2. Values by hand (Python):
        //   1 previous: t = 0.778801, r = 0.882497 → S = 0.830649
        //   2 previous: t = 0.579763, r = 0.282188 → S = 0.430976
        //   3 previous: t = 0.219862, r = 0.215487 → S = 0.217674
        let a = [0.3, 0.1, 0.0, 0.2, -0.1];
        let history = [[0.4, 0.0, 0.0, 0.2, 0.0], [0.2, 0.2, 0.1, 0.0, 0.0], [0.0; 5]];
        for (n, want) in [(1, 0.830_649), (2, 0.430_976), (3, 0.217_674)] {
            let got = smoothness(&a, &history[..n]);
            assert!((got - want).abs() < 1e-5, "{n} previous: {got} vs {want}");
        }
        // A fourth entry is beyond the window and changes nothing.
        let mut longer = history.to_vec();
        longer.push([1.0; 5]);
        assert_eq!(smoothness(&a, &longer), smoothness(&a, &history));
    }

    #[test]
    fn diversity_with_zero_to_four_exclusions_is_the_nearest_one_over_its_radius() {
        let pose = [0.0, 0.0, 0.0, 0.95, 0.0];
        let ex = [
            Exclusion { pose: [0.6, 0.0, 0.0, 0.95, 0.0], radius: 1.0 }, // 0.6 / 1
            Exclusion { pose: [0.0, 0.3, 0.4, 0.95, 0.0], radius: 1.0 }, // 0.5 / 1
            Exclusion { pose: [0.0, 0.0, 0.0, -0.95, 0.0], radius: 0.25 }, // yaw wraps: 0.1 / 0.25
            Exclusion { pose: [0.0, 0.0, 0.0, 0.95, 0.3], radius: 1.0 }, // 0.3 / 1
        ];
        for (n, want) in [(0, 1.0), (1, 0.6), (2, 0.5), (3, 0.4), (4, 0.3)] {
            let got = diversity(&pose, &ex[..n]);
            assert!((got - want).abs() < 1e-6, "{n} exclusions: {got} vs {want}");
        }
        // Far from every exclusion: clipped to 1.
        assert_eq!(diversity(&[-1.0, -1.0, -1.0, -0.5, -1.0], &ex), 1.0);
    }

    #[test]
    fn the_reward_is_the_product_of_the_parts_from_their_formulas() {
        let a = [0.3, 0.1, 0.0, 0.2, -0.1];
        let s = smoothness(&a, &[[0.4, 0.0, 0.0, 0.2, 0.0]]);
        let d = diversity(&[0.0; 5], &[Exclusion { pose: [0.0, 0.0, 0.5, 0.0, 0.0], radius: 1.0 }]);
        let parts = RewardParts { aesthetic: 0.7, smoothness: s, diversity: d, valid: true };
        assert!((parts.reward() - 0.7 * 0.830_649 * 0.5).abs() < 1e-5);
        // Invalid wins over any parts, even perfect ones.
        let perfect = RewardParts { aesthetic: 1.0, smoothness: 1.0, diversity: 1.0, valid: false };
        assert_eq!(perfect.reward(), -10.0);
    }

    #[test]
    fn diversity_is_clipped_distance_over_radius() {
        let e = Exclusion { pose: [0.0; 5], radius: 0.5 };
        assert_eq!(diversity(&[0.0; 5], &[]), 1.0);
        assert!((diversity(&[0.2, 0.0, 0.0, 0.0, 0.0], &[e]) - 0.4).abs() < 1e-6);
        assert_eq!(diversity(&[0.9, 0.0, 0.0, 0.0, 0.0], &[e]), 1.0);
        let near = Exclusion { pose: [0.1, 0.0, 0.0, 0.0, 0.0], radius: 1.0 };
        assert!((diversity(&[0.2, 0.0, 0.0, 0.0, 0.0], &[e, near]) - 0.1).abs() < 1e-6);
    }

    #[test]
    fn motion_penalizes_only_a_camera_that_stands_still() {
        assert_eq!(motion(&[0.0; 5], DEFAULT_MIN_MOTION), 0.0);
        assert!((motion(&[0.1, 0.0, 0.0, 0.0, 0.0], 0.2) - 0.5).abs() < 1e-6);
        assert_eq!(motion(&[0.0, 0.0, 0.0, 0.3, 0.0], 0.2), 1.0, "a pan is motion");
        assert_eq!(motion(&[0.0, 0.0, 0.5, 0.0, 0.0], 0.2), 1.0, "a dolly is motion");
        assert_eq!(motion(&[0.0; 5], 0.0), 1.0, "0 turns the term off");
        // Repeated zero actions have perfect kernel smoothness; the motion term is what
        // keeps that from paying.
        assert_eq!(smoothness(&[0.0; 5], &[[0.0; 5]; 3]), 1.0);
    }

    #[test]
    fn realized_action_is_the_move_made_with_yaw_wrapped() {
        let scale = [0.25; 5];
        let a = realized_action(&[0.0, 0.5, -0.2, 0.9, 0.1], &[0.1, 0.5, -0.2, -0.95, 0.1], &scale);
        let want = [0.4, 0.0, 0.0, 0.6, 0.0];
        for k in 0..5 {
            assert!((a[k] - want[k]).abs() < 1e-5, "{a:?}");
        }
        // Pushed against the side at x = 1: no translation was made, so no motion.
        assert_eq!(motion(&realized_action(&[1.0, 0.0, 0.0, 0.0, 0.0], &[1.0, 0.0, 0.0, 0.0, 0.0], &scale), DEFAULT_MIN_MOTION), 0.0);
    }

    #[test]
    fn yaw_distance_wraps() {
        let a = [0.0, 0.0, 0.0, 0.95, 0.0];
        let b = [0.0, 0.0, 0.0, -0.95, 0.0];
        assert!((pose_distance(&a, &b) - 0.1).abs() < 1e-5);
        assert!((wrap_unit(1.5) + 0.5).abs() < 1e-6);
    }

    #[test]
    fn invalid_reward_overrides_parts() {
        let p = RewardParts { aesthetic: 0.8, smoothness: 0.5, diversity: 0.5, valid: true };
        assert!((p.reward() - 0.2).abs() < 1e-6);
        assert_eq!(RewardParts { valid: false, ..p }.reward(), INVALID_REWARD);
    }
}
