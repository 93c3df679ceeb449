//! Shots: the k best distinct single views of a scene.
//!
//! [`suggest_shots`] samples many valid poses ([`EnvScene::sample_start_pose`], seeded;
//! with a rig, poses it reaches), scores them in batches, refines the best few with a small CMA-ES over the 5-D
//! normalized pose (all refinements of a generation render in one batch; an invalid pose
//! scores a penalty), then keeps shots greedily by score (non-maximum suppression): a shot
//! is kept only if its normalized pose distance ([`crate::reward::pose_distance`]) to every
//! kept shot and to every exclusion pose is at least `min_separation`, and it is outside
//! every exclusion's radius (diversity D = 1). Seeded and deterministic.

use std::sync::Arc;

use crate::camera::{NormalizedPose, Pose5};
use crate::env::EnvScene;
use crate::plan::cmaes::{CmaEs, CmaOptions};
use crate::plan::{check_exclusions, mix_seed, PlanError};
use crate::reward::{self, Exclusion};

/// Fitness of an invalid pose during refinement (scores are in [0, 1]).
const INVALID_PENALTY: f64 = 10.0;

/// Options of [`suggest_shots`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShotOptions {
    /// Valid poses sampled and scored. Default 256.
    pub samples: usize,
    /// Best distinct samples refined by CMA-ES (0: no refinement). Default 2 k, set by
    /// `None`.
    pub refine: Option<usize>,
    /// CMA-ES population per refined shot. Default 8.
    pub popsize: usize,
    /// CMA-ES generations per refined shot. Default 6.
    pub generations: u64,
    /// CMA-ES initial step size in normalized pose units. Default 0.1.
    pub sigma: f64,
    /// Side in pixels of the scored views. Default 240 (GAIT's aesthetic size).
    pub aesthetic_size: u32,
    /// Views rendered per batch while sampling. Default 64.
    pub batch: usize,
    /// Seed of the sampling and refinement.
    pub seed: u64,
}

impl Default for ShotOptions {
    fn default() -> Self {
        Self { samples: 256, refine: None, popsize: 8, generations: 6, sigma: 0.1, aesthetic_size: 240, batch: 64, seed: 0 }
    }
}

/// One suggested view.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Shot {
    /// Camera pose (meters, radians).
    pub pose: Pose5,
    /// The same pose in normalized units.
    pub normalized: NormalizedPose,
    /// Aesthetic score ∈ [0, 1] at `aesthetic_size`.
    pub score: f32,
}

fn too_near(n: &NormalizedPose, kept: &[Shot], exclusions: &[Exclusion], min_separation: f32) -> bool {
    kept.iter().any(|s| reward::pose_distance(n, &s.normalized) < min_separation)
        || exclusions.iter().any(|e| reward::pose_distance(n, &e.pose) < min_separation)
        || reward::diversity(n, exclusions) < 1.0
}

fn nms(candidates: &[Shot], k: usize, exclusions: &[Exclusion], min_separation: f32) -> Vec<Shot> {
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    // Stable sort: ties keep sampling order, so the result is deterministic.
    order.sort_by(|&a, &b| candidates[b].score.total_cmp(&candidates[a].score));
    let mut kept: Vec<Shot> = Vec::with_capacity(k.min(candidates.len()));
    for i in order {
        if kept.len() >= k {
            break;
        }
        let c = candidates[i];
        if !too_near(&c.normalized, &kept, exclusions, min_separation) {
            kept.push(c);
        }
    }
    kept
}

/// The `k` best mutually distinct views of `scene`, best first, each at least
/// `min_separation` (normalized pose distance; e.g. 0.5) from the others and from the
/// exclusion poses, and outside every exclusion's radius. Fewer than `k` when the scene
/// does not hold that many distinct valid views among the samples.
///
/// Errors: more than 4 exclusions or a bad radius, `min_separation` negative or not
/// finite, zero samples or batch, rendering failures.
pub fn suggest_shots(scene: &Arc<EnvScene>, k: usize, exclusions: &[Exclusion], min_separation: f32, options: &ShotOptions) -> Result<Vec<Shot>, PlanError> {
    check_exclusions(exclusions)?;
    if !(min_separation.is_finite() && min_separation >= 0.0) {
        return Err(PlanError::BadOption { name: "min_separation", reason: format!("must be finite and >= 0 (normalized pose units), got {min_separation}") });
    }
    if options.samples == 0 || options.batch == 0 || options.aesthetic_size == 0 {
        return Err(PlanError::BadOption { name: "samples/batch/aesthetic_size", reason: "must be positive".into() });
    }
    if k == 0 {
        return Ok(Vec::new());
    }
    super::check_free_space(scene, options.seed)?;
    let domain = scene.domain();
    let poses: Vec<Pose5> = (0..options.samples as u64).filter_map(|i| scene.sample_start_pose(mix_seed(options.seed, 0x5407 + i)).map(|(p, _)| p)).collect();
    if poses.is_empty() {
        return Err(PlanError::NoStart);
    }
    let mut candidates = Vec::with_capacity(poses.len());
    for chunk in poses.chunks(options.batch) {
        let scores = scene.score_poses(chunk, options.aesthetic_size)?;
        candidates.extend(chunk.iter().zip(scores).map(|(p, score)| Shot { pose: *p, normalized: domain.normalize(*p), score }));
    }
    let refine = options.refine.unwrap_or(k.saturating_mul(2)).min(options.samples);
    if refine > 0 && options.generations > 0 {
        if options.popsize < 2 || !(options.sigma.is_finite() && options.sigma > 0.0) {
            return Err(PlanError::BadOption { name: "popsize/sigma", reason: format!("need popsize >= 2 and sigma > 0, got {} and {}", options.popsize, options.sigma) });
        }
        let seeds = nms(&candidates, refine, exclusions, min_separation);
        let refined = refine_shots(scene, &seeds, exclusions, options)?;
        candidates.extend(refined);
    }
    Ok(nms(&candidates, k, exclusions, min_separation))
}

/// Runs one small CMA-ES per seed shot, all generations rendered together.
fn refine_shots(scene: &EnvScene, seeds: &[Shot], exclusions: &[Exclusion], options: &ShotOptions) -> Result<Vec<Shot>, PlanError> {
    let domain = scene.domain();
    let pmax = domain.tilt_limit() as f64;
    // Yaw is left unbounded (it wraps); position and pitch stay in their ranges.
    let bounds = (vec![-1.0, -1.0, -1.0, f64::NEG_INFINITY, -pmax], vec![1.0, 1.0, 1.0, f64::INFINITY, pmax]);
    let mut runs = Vec::with_capacity(seeds.len());
    for (i, s) in seeds.iter().enumerate() {
        let cma = CmaOptions { popsize: Some(options.popsize), seed: mix_seed(options.seed, 0x5EF1 + i as u64), bounds: Some(bounds.clone()), max_generations: Some(options.generations), ..CmaOptions::default() };
        runs.push(CmaEs::new(s.normalized.iter().map(|&v| v as f64).collect(), options.sigma, cma)?);
    }
    let mut best: Vec<Shot> = seeds.to_vec();
    for _ in 0..options.generations {
        let asks: Vec<Vec<Vec<f64>>> = runs.iter_mut().map(|es| if es.stop_reason().is_none() { es.ask() } else { Vec::new() }).collect();
        let mut valid_poses = Vec::new();
        let mut slots = Vec::new();
        let mut fitness: Vec<Vec<f64>> = asks.iter().map(|xs| vec![INVALID_PENALTY; xs.len()]).collect();
        for (r, xs) in asks.iter().enumerate() {
            for (c, x) in xs.iter().enumerate() {
                let mut n = [0f32; 5];
                for (v, xv) in n.iter_mut().zip(x) {
                    *v = *xv as f32;
                }
                n[3] = reward::wrap_unit(n[3]);
                // With a rig, the pose it takes (the nearest reachable one on a head).
                if let Ok((pose, _)) = scene.check_pose(domain.pose(n)) {
                    valid_poses.push(pose);
                    slots.push((r, c, domain.normalize(pose)));
                }
            }
        }
        if valid_poses.is_empty() && asks.iter().all(|a| a.is_empty()) {
            break;
        }
        let mut scores = Vec::with_capacity(valid_poses.len());
        for chunk in valid_poses.chunks(options.batch.max(1)) {
            scores.extend(scene.score_poses(chunk, options.aesthetic_size)?);
        }
        for ((&(r, c, n), &score), pose) in slots.iter().zip(&scores).zip(&valid_poses) {
            let value = score * reward::diversity(&n, exclusions);
            fitness[r][c] = -(value as f64);
            if score > best[r].score {
                best[r] = Shot { pose: *pose, normalized: domain.normalize(*pose), score };
            }
        }
        for ((es, xs), f) in runs.iter_mut().zip(&asks).zip(&fitness) {
            if !xs.is_empty() {
                es.tell(xs, f)?;
            }
        }
    }
    Ok(best)
}
