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
}

/// Improvement of a greedy step's best ranked reward (reward units; r ∈ [0, 1] per step)
/// below which generations count as stagnant.
pub const STAGNATION_TOLERANCE: f64 = 1e-3;

impl Default for PlannerOptions {
    fn default() -> Self {
        Self { mode: PlannerMode::Greedy, popsize: 100, sigma: 1.0, max_generations: 20, time_budget: None, seed: 0, aesthetic_size: Some(120), stagnation_generations: None }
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
    /// Episodes (sequence) or single steps (greedy) evaluated.
    pub evaluations: u64,
    /// Aesthetic views rendered by the search.
    pub views: u64,
    /// Why the (last) CMA-ES stopped.
    pub stop_reason: Option<StopReason>,
    /// Wall-clock seconds of the search.
    pub seconds: f64,
}

fn planning_config(config: &EnvConfig, options: &PlannerOptions) -> EnvConfig {
    EnvConfig { aesthetic_size: options.aesthetic_size.unwrap_or(config.aesthetic_size), training_exclusions: false, ..config.clone() }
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
                Some((c, margin)) => c.ranked_reward(o.reward, &o.parts, margin),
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
    let mut views = 0u64;
    while es.stop_reason().is_none() {
        let xs = es.ask();
        let sequences: Vec<Vec<[f32; 5]>> = xs.iter().map(|x| to_actions(x)).collect();
        let returns = run_sequences(env, start, exclusions, &sequences, Some((constraints, constraints.planning_margin)))?;
        views += (sequences.len() * steps) as u64;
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
    Ok(PlanOutcome { actions, planned_return, generations: es.generation(), evaluations: es.evaluations(), views, stop_reason: es.stop_reason(), seconds: 0.0 })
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
/// generations, budget, seed and the margin above the score floor.
pub(crate) struct StepSearchOptions {
    pub sigma: f64,
    pub max_generations: u64,
    pub time_budget: Option<Duration>,
    pub seed: u64,
    pub margin: f32,
    /// Generations without improvement that end the search, if any.
    pub stagnation_generations: Option<u64>,
}

/// A CMA-ES over the 5-D action of one step from `state`, started at `mean`, ranking by
/// [`TourConstraints::ranked_reward`]; `env`'s environments are overwritten. The greedy
/// planner runs one per step, the tour rollout one to repair a step that breaks the
/// constraints.
pub(crate) fn search_step(env: &mut VecTourEnv, state: &EpisodeSnapshot, mean: &[f32; 5], o: &StepSearchOptions, constraints: &TourConstraints, progress: &mut dyn FnMut(u64) -> ControlFlow<()>) -> Result<StepSearch, PlanError> {
    let cma = CmaOptions {
        popsize: Some(env.len().max(2)),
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
    while es.stop_reason().is_none() {
        let xs = es.ask();
        for i in 0..env.len() {
            env.restore(i, state)?;
        }
        let candidates: Vec<[f32; 5]> = xs.iter().map(|x| to_actions(x)[0]).collect();
        let results = env.step_rewards(&candidates)?;
        let ranked: Vec<f32> = results.iter().map(|r| constraints.ranked_reward(r.reward, &r.parts, o.margin)).collect();
        // The generation's best (first on ties), snapshotted once.
        let top = (0..ranked.len()).fold(None, |b: Option<usize>, i| if b.is_none_or(|b| ranked[i] > ranked[b]) { Some(i) } else { b });
        if let Some(i) = top.filter(|&i| best.as_ref().is_none_or(|(b, ..)| ranked[i] > *b)) {
            if let Some(snap) = env.snapshot(i) {
                best = Some((ranked[i], results[i].reward, candidates[i], snap));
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
    Ok(StepSearch { ranked, reward, action, after, generations: es.generation(), evaluations: es.evaluations(), stop: es.stop_reason() })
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
        let o = StepSearchOptions { sigma: options.sigma, max_generations: options.max_generations, time_budget: per_step_budget, seed: mix_seed(options.seed, t as u64), margin: constraints.planning_margin, stagnation_generations: options.stagnation_generations };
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
    let views = evaluations;
    Ok(PlanOutcome { actions, planned_return: total, generations, evaluations, views, stop_reason: stop, seconds: 0.0 })
}
