//! The CMA-ES tour planner: GAIT's baseline and the runtime's answer when no policy was
//! trained for a scene.
//!
//! The objective is the environment's own undiscounted episode return Σ r_t with
//! r_t = A·S·D (−10 for an invalid move), computed by stepping a [`VecTourEnv`] of λ
//! environments together — one batched aesthetic render per step for the whole
//! population — so the planned reward is exactly the reward the environment gives.
//!
//! - [`PlannerMode::Sequence`] (GAIT's baseline) optimizes the whole action sequence,
//!   T × 5 = 75 coordinates bounded to [−1, 1], starting from the mean 0 (standing still)
//!   with step size `sigma`. One generation costs λ · T aesthetic views.
//! - [`PlannerMode::Greedy`] optimizes each step's 5-D action in turn (maximizing that
//!   step's reward given the steps already chosen), starting from the previous step's
//!   action. One generation costs λ views; `max_generations` applies to every step, so a
//!   greedy plan costs as many views as a sequence plan with the same options.
//!
//! CPU defaults (lavapipe on 2 cores): population 100 and σ = 1 as GAIT, 20 generations,
//! and the aesthetic views of the search rendered at 120 × 120 instead of the configured
//! size (the composition score is nearly resolution-independent; the final keyframes are
//! re-scored at the configured size by [`crate::plan::suggest_tour`], whose rewards are
//! then exact for the configured environment).
//!
//! Cost on lavapipe, 2 cores, release build, builtin:apartment: a sequence generation at
//! λ = 100 (1,500 views) takes 2.1 s at 120 px and 5.1 s at 240 px; a greedy generation
//! (100 views) 0.13 s. A default plan (20 generations) is therefore about 45 s.
//!
//! Measured on builtin:apartment (3 seeds, λ = 100, 10 generations, i.e. 15,000 views per
//! plan): sequence mode returned 2.5–3.6 (σ = 0.3: 4.0–4.3), about the best of 1,000
//! random sequences (2.7–3.5); greedy mode with the same budget returned 8.3–10.0. The
//! 75-D search needs far more generations than a CPU affords; the greedy 5-D searches do
//! not.
//!
//! Seeded: the same scene, start, exclusions and options give bit-identical plans, unless
//! a `time_budget` stops the search at a different generation.

use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::camera::Pose5;
use crate::env::{EnvConfig, EnvScene, EpisodeSnapshot, ResetOptions, VecTourEnv};
use crate::plan::cmaes::{CmaEs, CmaOptions, StopReason};
use crate::plan::{check_exclusions, mix_seed, PlanError, Progress, TourConstraints};
use crate::reward::Exclusion;

/// Largest accepted population (each member is one environment stepped in the batch).
pub const MAX_POPSIZE: usize = 10_000;

/// Which action space CMA-ES searches.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum PlannerMode {
    /// The whole T × 5 action sequence at once (GAIT's CMA-ES baseline).
    Sequence,
    /// One 5-D action per step, in order, each maximizing its step's reward. The
    /// default: at the same budget it returns about three times the sequence's return
    /// (docs/benchmarks.md, "Tour quality").
    #[default]
    Greedy,
}

/// Options of the CMA-ES planner.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlannerOptions {
    /// Sequence or greedy search. Default [`PlannerMode::Greedy`].
    pub mode: PlannerMode,
    /// Population λ per generation, 2 to [`MAX_POPSIZE`]. Default 100 (GAIT).
    pub popsize: usize,
    /// Initial CMA-ES step size in action units (actions lie in [−1, 1]). Default 1.0 (GAIT).
    pub sigma: f64,
    /// Generations (per step in greedy mode), at least 1. Default 20.
    pub max_generations: u64,
    /// Wall-clock limit of the whole search (greedy: split evenly over the steps). A
    /// budget makes the result depend on the machine's speed. Default none.
    pub time_budget: Option<Duration>,
    /// Seed of the CMA-ES sample streams.
    pub seed: u64,
    /// Side in pixels of the aesthetic views during the search; `None` uses the
    /// environment's `aesthetic_size`. Default `Some(120)`.
    pub aesthetic_size: Option<u32>,
    /// Greedy mode: a step's search ends once its best ranked reward has improved by
    /// less than [`STAGNATION_TOLERANCE`] over this many generations (CMA-ES's
    /// [`StopReason::Stagnation`](super::cmaes::StopReason::Stagnation)), trading tour
    /// quality for time: each step's result steers every later one. Default `None`
    /// (every generation runs).
    #[serde(default)]
    pub stagnation_generations: Option<u64>,
    /// Greedy mode: candidates CMA-ES draws per view it renders, 1 to
    /// [`MAX_PRESCREEN`]. Above 1, each generation renders only the `popsize`
    /// candidates with the highest estimated reward ([`VecTourEnv::preview`], the
    /// pre-screening of [`search_step`]); the views and their count are unchanged.
    /// Default 1 (GAIT: every candidate rendered).
    #[serde(default = "no_prescreen")]
    pub prescreen: usize,
    /// Level-of-detail error bound in pixels of the search's views
    /// ([`RenderSettings::lod_error_px`](crate::render::RenderSettings::lod_error_px)):
    /// dense scenes render faster, and the final rollout still scores every keyframe at
    /// full detail. Default 0 (full detail, GAIT).
    #[serde(default)]
    pub lod_error_px: f32,
}

/// Largest [`PlannerOptions::prescreen`].
pub const MAX_PRESCREEN: usize = 64;

fn no_prescreen() -> usize {
    1
}

/// Improvement of a greedy step's best ranked reward (reward units; r ∈ [0, 1] per step)
/// below which generations count as stagnant.
pub const STAGNATION_TOLERANCE: f64 = 1e-3;

impl Default for PlannerOptions {
    fn default() -> Self {
        Self { mode: PlannerMode::Greedy, popsize: 100, sigma: 1.0, max_generations: 20, time_budget: None, seed: 0, aesthetic_size: Some(120), stagnation_generations: None, prescreen: 1, lod_error_px: 0.0 }
    }
}

impl PlannerOptions {
    /// Checks the ranges of the options.
    pub fn validate(&self) -> Result<(), PlanError> {
        if !(2..=MAX_POPSIZE).contains(&self.popsize) {
            return Err(PlanError::BadOption { name: "popsize", reason: format!("must be in 2..={MAX_POPSIZE}, got {}", self.popsize) });
        }
        if !(self.sigma.is_finite() && self.sigma > 0.0) {
            return Err(PlanError::BadOption { name: "sigma", reason: format!("must be finite and > 0, got {}", self.sigma) });
        }
        if self.max_generations == 0 {
            return Err(PlanError::BadOption { name: "max_generations", reason: "must be at least 1".into() });
        }
        if self.aesthetic_size == Some(0) {
            return Err(PlanError::BadOption { name: "aesthetic_size", reason: "must be positive".into() });
        }
        if !(self.lod_error_px.is_finite() && self.lod_error_px >= 0.0) {
            return Err(PlanError::BadOption { name: "lod_error_px", reason: format!("must be finite and >= 0 pixels, got {}", self.lod_error_px) });
        }
        if !(1..=MAX_PRESCREEN).contains(&self.prescreen) {
            return Err(PlanError::BadOption { name: "prescreen", reason: format!("must be in 1..={MAX_PRESCREEN}, got {}", self.prescreen) });
        }
        if self.stagnation_generations == Some(0) {
            return Err(PlanError::BadOption { name: "stagnation_generations", reason: "must be at least 1 (None turns it off)".into() });
        }
        Ok(())
    }
}

/// What a planner run found and spent.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PlanOutcome {
    /// The best action sequence found, T actions in [−1, 1]⁵.
    pub actions: Vec<[f32; 5]>,
    /// Its undiscounted return as evaluated during the search (at the planning size).
    pub planned_return: f32,
    /// Generations run (summed over the steps in greedy mode).
    pub generations: u64,
    /// Episodes (sequence) or single steps (greedy) evaluated: with pre-screening, the
    /// ones judged from a render, not those ranked by their estimate. Without a clock or
    /// a stagnation stop, exactly `popsize × max_generations` (× T in greedy mode): the
    /// view budget.
    pub evaluations: u64,
    /// Views the search rendered (refused moves are not rendered; the batch's reset
    /// renders its start once per environment).
    pub views: u64,
    /// Why the (last) CMA-ES stopped.
    pub stop_reason: Option<StopReason>,
    /// Wall-clock seconds of the search.
    pub seconds: f64,
}

fn planning_config(config: &EnvConfig, options: &PlannerOptions) -> EnvConfig {
    EnvConfig { aesthetic_size: options.aesthetic_size.unwrap_or(config.aesthetic_size), aesthetic_lod_error_px: options.lod_error_px, training_exclusions: false, ..config.clone() }
}

fn reset_options(start: Pose5, exclusions: &[Exclusion]) -> ResetOptions {
    ResetOptions { start: Some(start), exclusions: Some(exclusions.to_vec()), seed: Some(0) }
}

/// Undiscounted returns of action sequences (each of `config.steps` actions) from `start`
/// with `exclusions`, all episodes stepped together in one [`VecTourEnv`].
pub fn evaluate_sequences(scene: &Arc<EnvScene>, config: &EnvConfig, start: Pose5, exclusions: &[Exclusion], sequences: &[Vec<[f32; 5]>]) -> Result<Vec<f32>, PlanError> {
    check_exclusions(exclusions)?;
    if sequences.is_empty() {
        return Ok(Vec::new());
    }
    if let Some(s) = sequences.iter().find(|s| s.len() != config.steps) {
        return Err(PlanError::BadOption { name: "sequences", reason: format!("each sequence needs {} actions, one has {}", config.steps, s.len()) });
    }
    let mut env = VecTourEnv::with_scene(scene.clone(), sequences.len(), EnvConfig { training_exclusions: false, ..config.clone() })?;
    run_sequences(&mut env, start, exclusions, sequences, None)
}

/// Returns of `sequences`; with `ranked`, each step counts its
/// [`TourConstraints::ranked_reward`] at that margin instead of its reward.
fn run_sequences(env: &mut VecTourEnv, start: Pose5, exclusions: &[Exclusion], sequences: &[Vec<[f32; 5]>], ranked: Option<(&TourConstraints, f32)>) -> Result<Vec<f32>, PlanError> {
    env.reset_all(&reset_options(start, exclusions))?;
    let mut returns = vec![0.0f32; sequences.len()];
    for t in 0..env.config().steps {
        let actions: Vec<[f32; 5]> = sequences.iter().map(|s| s[t]).collect();
        for (r, o) in returns.iter_mut().zip(env.step_rewards(&actions)?) {
            *r += match ranked {
                Some((c, margin)) => c.ranked_reward(o.reward, &o.parts, o.subject, margin),
                None => o.reward,
            };
        }
    }
    Ok(returns)
}

fn to_actions(x: &[f64]) -> Vec<[f32; 5]> {
    x.chunks_exact(5).map(|c| [c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32, c[4] as f32]).collect()
}

/// Plans an action sequence from `start` (a valid pose) with CMA-ES.
pub fn plan_actions(scene: &Arc<EnvScene>, config: &EnvConfig, start: Pose5, exclusions: &[Exclusion], options: &PlannerOptions, constraints: &TourConstraints) -> Result<PlanOutcome, PlanError> {
    plan_actions_with_progress(scene, config, start, exclusions, options, constraints, &mut |_| ControlFlow::Continue(()))
}

/// [`plan_actions`], calling `progress` after every generation (counted over all steps
/// in greedy mode); a `progress` that returns [`ControlFlow::Break`] cancels the search
/// with [`PlanError::Cancelled`].
pub fn plan_actions_with_progress(scene: &Arc<EnvScene>, config: &EnvConfig, start: Pose5, exclusions: &[Exclusion], options: &PlannerOptions, constraints: &TourConstraints, progress: &mut dyn FnMut(Progress) -> ControlFlow<()>) -> Result<PlanOutcome, PlanError> {
    options.validate()?;
    constraints.validate()?;
    check_exclusions(exclusions)?;
    let started = Instant::now();
    let cfg = planning_config(config, options);
    let mut env = VecTourEnv::with_scene(scene.clone(), options.popsize, cfg)?;
    let mut outcome = match options.mode {
        PlannerMode::Sequence => plan_sequence(&mut env, start, exclusions, options, constraints, progress)?,
        PlannerMode::Greedy => plan_greedy(&mut env, start, exclusions, options, constraints, progress)?,
    };
    outcome.seconds = started.elapsed().as_secs_f64();
    // Counted where they are rendered, so refused moves and the reset are exact.
    outcome.views = env.views_rendered();
    Ok(outcome)
}

fn plan_sequence(env: &mut VecTourEnv, start: Pose5, exclusions: &[Exclusion], options: &PlannerOptions, constraints: &TourConstraints, progress: &mut dyn FnMut(Progress) -> ControlFlow<()>) -> Result<PlanOutcome, PlanError> {
    let steps = env.config().steps;
    let dim = steps * 5;
    let cma = CmaOptions {
        popsize: Some(options.popsize),
        seed: options.seed,
        bounds: Some((vec![-1.0; dim], vec![1.0; dim])),
        max_generations: Some(options.max_generations),
        time_budget: options.time_budget,
        ..CmaOptions::default()
    };
    let mut es = CmaEs::new(vec![0.0; dim], options.sigma, cma)?;
    let mut best: Option<(f32, Vec<[f32; 5]>)> = None;
    while es.stop_reason().is_none() {
        let xs = es.ask();
        let sequences: Vec<Vec<[f32; 5]>> = xs.iter().map(|x| to_actions(x)).collect();
        let returns = run_sequences(env, start, exclusions, &sequences, Some((constraints, constraints.planning_margin)))?;
        for (r, s) in returns.iter().zip(&sequences) {
            if best.as_ref().is_none_or(|(b, _)| r > b) {
                best = Some((*r, s.clone()));
            }
        }
        let fitness: Vec<f64> = returns.iter().map(|&r| -(r as f64)).collect();
        es.tell(&xs, &fitness)?;
        if progress(Progress { unit: "generations", done: es.generation(), total: options.max_generations }).is_break() {
            return Err(PlanError::Cancelled);
        }
    }
    let (planned_return, actions) = best.unwrap_or((f32::NEG_INFINITY, vec![[0.0; 5]; steps]));
    Ok(PlanOutcome { actions, planned_return, generations: es.generation(), evaluations: es.evaluations(), views: 0, stop_reason: es.stop_reason(), seconds: 0.0 })
}

/// The best single step a [`search_step`] found.
pub(crate) struct StepSearch {
    /// Its [`TourConstraints::ranked_reward`].
    pub ranked: f32,
    /// Its reward r_t.
    pub reward: f32,
    /// The action, in [−1, 1]⁵.
    pub action: [f32; 5],
    /// The episode state after it.
    pub after: EpisodeSnapshot,
    pub generations: u64,
    pub evaluations: u64,
    pub stop: Option<StopReason>,
}

/// Options of one [`search_step`] (its population is the batch's size): step size,
/// generations, budget, seed, the margin above the score floor and the pre-screening.
pub(crate) struct StepSearchOptions {
    pub sigma: f64,
    pub max_generations: u64,
    pub time_budget: Option<Duration>,
    pub seed: u64,
    pub margin: f32,
    /// Generations without improvement that end the search, if any.
    pub stagnation_generations: Option<u64>,
    /// Candidates CMA-ES draws per rendered view ([`PlannerOptions::prescreen`]); 1
    /// renders every candidate.
    pub prescreen: usize,
}

/// A CMA-ES over the 5-D action of one step from `state`, started at `mean`, ranking by
/// [`TourConstraints::ranked_reward`]; `env`'s environments are overwritten. The greedy
/// planner runs one per step, the tour rollout one to repair a step that breaks the
/// constraints.
///
/// With `prescreen` k > 1 each generation draws k × `env.len()` candidates and renders
/// only the `env.len()` with the highest estimated reward Â · S · D: S and D are exact
/// without a render ([`VecTourEnv::preview`]), Â is a kernel regression of the A of the
/// views this search rendered (bandwidth the current step size; 1 before any). The
/// others are told their estimates. S is sharp around the previous actions and A smooth
/// in the action, so the renders go where the reward can be high (docs/architecture.md
/// § Planners). Views rendered per generation: `env.len()` either way.
pub(crate) fn search_step(env: &mut VecTourEnv, state: &EpisodeSnapshot, mean: &[f32; 5], o: &StepSearchOptions, constraints: &TourConstraints, progress: &mut dyn FnMut(u64) -> ControlFlow<()>) -> Result<StepSearch, PlanError> {
    let batch = env.len().max(1);
    let prescreen = o.prescreen.max(1);
    let cma = CmaOptions {
        popsize: Some((batch * prescreen).max(2)),
        seed: o.seed,
        bounds: Some((vec![-1.0; 5], vec![1.0; 5])),
        max_generations: Some(o.max_generations),
        time_budget: o.time_budget,
        // Fitness is the negated ranked reward, so the tolerance is in reward units.
        stagnation: o.stagnation_generations.map(|g| (g, STAGNATION_TOLERANCE)),
        ..CmaOptions::default()
    };
    let mut es = CmaEs::new(mean.iter().map(|&v| v as f64).collect(), o.sigma, cma)?;
    let mut best: Option<(f32, f32, [f32; 5], EpisodeSnapshot)> = None;
    // (action, A) of every view rendered, for the estimate Â.
    let mut seen: Vec<([f32; 5], f32)> = Vec::new();
    let mut rendered = 0u64;
    while es.stop_reason().is_none() {
        let xs = es.ask();
        let candidates: Vec<[f32; 5]> = xs.iter().map(|x| to_actions(x)[0]).collect();
        // Which candidates to render, and every candidate's ranked reward (estimated
        // for those not rendered).
        let (chosen, mut ranked): (Vec<usize>, Vec<f32>) = if prescreen > 1 {
            let bandwidth = es.sigma().max(0.05) as f32;
            let estimates: Vec<f32> = candidates.iter().map(|a| match env.preview(state, a) {
                Some((s, d)) => estimated_aesthetic(&seen, a, bandwidth) * s * d,
                None => crate::reward::INVALID_REWARD,
            }).collect();
            let mut order: Vec<usize> = (0..candidates.len()).collect();
            order.sort_by(|&a, &b| estimates[b].total_cmp(&estimates[a]).then(a.cmp(&b)));
            order.truncate(batch);
            order.sort_unstable();
            (order, estimates)
        } else {
            ((0..candidates.len()).collect(), vec![0.0; candidates.len()])
        };
        for i in 0..env.len() {
            env.restore(i, state)?;
        }
        // The batch is always full: unused environments repeat the first candidate.
        let actions: Vec<[f32; 5]> = (0..env.len()).map(|i| candidates[chosen.get(i).or(chosen.first()).copied().unwrap_or(0)]).collect();
        let results = env.step_rewards(&actions)?;
        rendered += chosen.len().min(env.len()) as u64;
        let mut top: Option<usize> = None;
        for (slot, &j) in chosen.iter().enumerate().take(env.len()) {
            let r = &results[slot];
            ranked[j] = constraints.ranked_reward(r.reward, &r.parts, r.subject, o.margin);
            if r.parts.valid {
                seen.push((candidates[j], r.parts.aesthetic));
            }
            // The generation's best rendered candidate (first on ties).
            if top.is_none_or(|t| ranked[j] > ranked[chosen[t]]) {
                top = Some(slot);
            }
        }
        if let Some(slot) = top.filter(|&slot| best.as_ref().is_none_or(|(b, ..)| ranked[chosen[slot]] > *b)) {
            if let Some(snap) = env.snapshot(slot) {
                best = Some((ranked[chosen[slot]], results[slot].reward, candidates[chosen[slot]], snap));
            }
        }
        let fitness: Vec<f64> = ranked.iter().map(|&r| -(r as f64)).collect();
        es.tell(&xs, &fitness)?;
        if progress(es.generation()).is_break() {
            return Err(PlanError::Cancelled);
        }
    }
    let Some((ranked, reward, action, after)) = best else {
        return Err(PlanError::BadOption { name: "max_generations", reason: "the search evaluated nothing".into() });
    };
    Ok(StepSearch { ranked, reward, action, after, generations: es.generation(), evaluations: rendered, stop: es.stop_reason() })
}

/// Â(a): the Gaussian-kernel-weighted mean of the aesthetic scores `seen` at their
/// actions, bandwidth `h` (action units); 1 (no evidence against a view) when nothing
/// was seen or every kernel weight underflows.
fn estimated_aesthetic(seen: &[([f32; 5], f32)], a: &[f32; 5], h: f32) -> f32 {
    let (mut sw, mut swa) = (0.0f32, 0.0f32);
    for (b, score) in seen {
        let d2: f32 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
        let w = (-d2 / (2.0 * h * h)).exp();
        sw += w;
        swa += w * score;
    }
    if sw > 1e-12 { swa / sw } else { 1.0 }
}

fn plan_greedy(env: &mut VecTourEnv, start: Pose5, exclusions: &[Exclusion], options: &PlannerOptions, constraints: &TourConstraints, progress: &mut dyn FnMut(Progress) -> ControlFlow<()>) -> Result<PlanOutcome, PlanError> {
    let steps = env.config().steps;
    env.reset_all(&reset_options(start, exclusions))?;
    let mut state: EpisodeSnapshot = env.snapshot(0).ok_or(PlanError::BadOption { name: "popsize", reason: "no environment".into() })?;
    let per_step_budget = options.time_budget.map(|b| b / steps as u32);
    let mut actions = Vec::with_capacity(steps);
    let (mut total, mut generations, mut evaluations) = (0.0f32, 0u64, 0u64);
    let mut stop = None;
    let mut mean = [0.0f32; 5];
    for t in 0..steps {
        let o = StepSearchOptions { sigma: options.sigma, max_generations: options.max_generations, time_budget: per_step_budget, seed: mix_seed(options.seed, t as u64), margin: constraints.planning_margin, stagnation_generations: options.stagnation_generations, prescreen: options.prescreen };
        let total_generations = steps as u64 * options.max_generations;
        let found = search_step(env, &state, &mean, &o, constraints, &mut |g| progress(Progress { unit: "generations", done: t as u64 * options.max_generations + g, total: total_generations }))?;
        generations += found.generations;
        evaluations += found.evaluations;
        stop = found.stop;
        total += found.reward;
        actions.push(found.action);
        mean = found.action;
        state = found.after;
    }
    Ok(PlanOutcome { actions, planned_return: total, generations, evaluations, views: 0, stop_reason: stop, seconds: 0.0 })
}
