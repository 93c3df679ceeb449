//! (μ/μ_w, λ)-CMA-ES, written from N. Hansen, "The CMA Evolution Strategy: A Tutorial"
//! (arXiv:1604.00772): weighted recombination of the μ best of λ samples, cumulative
//! step-size adaptation (CSA) with the path p_σ, and the covariance matrix update that
//! combines the rank-one update along the path p_c (with the h_σ stall indicator) and the
//! rank-μ update. Default strategy parameters are those of the tutorial's Table 1 with
//! positive weights only (no active CMA); see [`StrategyParameters`].
//!
//! The eigendecomposition C = B D² Bᵀ that sampling needs is refreshed lazily, when more
//! than λ / (c₁ + c_μ) / n / 10 evaluations have passed since the last one (the tutorial's
//! rule, which keeps its cost at O(n²) per evaluation), by nalgebra's symmetric
//! eigensolver.
//!
//! Longer than 600 lines because a third of it is the tests against the tutorial's
//! reference problems (sphere, ellipsoid, Rosenbrock, n = 1 … 75); the optimizer is one
//! concept and stays one module.
//!
//! **Box bounds** (optional, per coordinate `[lo, hi]`, either side may be infinite) are
//! handled by the tutorial's simple repair-and-penalize approach: [`CmaEs::ask`] returns
//! the sampled point *clipped* into the box, which is what the caller evaluates, and
//! [`CmaEs::tell`] ranks the sample by `f(clip(x)) + w‖x − clip(x)‖²` (w =
//! [`CmaOptions::bound_penalty`]) while the distribution is updated with the unclipped
//! sample. So the objective is never evaluated outside the box, [`CmaEs::best`] always
//! lies inside it, and the penalty pulls the distribution back when it drifts out.
//!
//! **Determinism**: normal deviates come from a ChaCha8 stream seeded with
//! [`CmaOptions::seed`] through a Box–Muller transform written here, and every reduction
//! runs in a fixed order, so the same inputs and seed give a bit-identical trajectory
//! (on one platform: `ln`, `sin`, `cos` come from its libm). Only the wall-clock
//! [`CmaOptions::time_budget`] can make two runs stop at different generations.

use std::time::{Duration, Instant};

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Options of a CMA-ES run. `Default` gives the tutorial's defaults with no bounds, no
/// time budget and seed 0.
#[derive(Clone, Debug, PartialEq)]
pub struct CmaOptions {
    /// Population size λ (candidates per generation), at least 2. `None`: the tutorial's
    /// default 4 + ⌊3 ln n⌋. GAIT uses 100.
    pub popsize: Option<usize>,
    /// Seed of the ChaCha8 stream the samples are drawn from.
    pub seed: u64,
    /// Optional box `(lower, upper)`, one entry per coordinate, `lower[i] < upper[i]`;
    /// infinite entries leave that side open. See the module doc for how it is enforced.
    pub bounds: Option<(Vec<f64>, Vec<f64>)>,
    /// Weight w of the bound penalty `w‖x − clip(x)‖²`, in fitness units per squared
    /// coordinate unit; must be finite and positive. Default 1.
    pub bound_penalty: f64,
    /// Stop after this many generations. `None`: 100 + 150 (n + 3)² / √λ, the usual
    /// default of Hansen's reference codes.
    pub max_generations: Option<u64>,
    /// Stop after this many objective evaluations (checked after whole generations).
    pub max_evaluations: Option<u64>,
    /// Stop when this much wall-clock time has passed since [`CmaEs::new`] (checked after
    /// each generation).
    pub time_budget: Option<Duration>,
    /// Stop when the best fitness found is at most this value.
    pub target_fitness: Option<f64>,
    /// Stop when the best fitnesses of the last 10 + ⌈30 n / λ⌉ generations and all of
    /// the current generation's fitnesses lie within a range smaller than this
    /// (fitness units, ≥ 0). Default 1e-12.
    pub tol_fun: f64,
    /// Stop when σ·max(√C_ii, |p_c,i|) < `tol_x` for every coordinate, i.e. the search
    /// distribution is this narrow (coordinate units, ≥ 0). Default 1e-12.
    pub tol_x: f64,
    /// `Some((g, tol))`: stop when the best fitness found has improved by less than
    /// `tol` (fitness units, ≥ 0) over the last `g` (≥ 1) generations — the search has
    /// stopped paying for its evaluations. Default `None`.
    pub stagnation: Option<(u64, f64)>,
}

impl Default for CmaOptions {
    fn default() -> Self {
        Self {
            popsize: None,
            seed: 0,
            bounds: None,
            bound_penalty: 1.0,
            max_generations: None,
            max_evaluations: None,
            time_budget: None,
            target_fitness: None,
            tol_fun: 1e-12,
            tol_x: 1e-12,
            stagnation: None,
        }
    }
}

/// Why a CMA-ES run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum StopReason {
    /// The best fitness reached [`CmaOptions::target_fitness`].
    TargetReached,
    /// [`CmaOptions::max_generations`] (or its default) generations were run.
    MaxGenerations,
    /// [`CmaOptions::max_evaluations`] evaluations were spent.
    MaxEvaluations,
    /// [`CmaOptions::time_budget`] has passed.
    TimeBudget,
    /// The fitness values stagnated within [`CmaOptions::tol_fun`].
    TolFun,
    /// The best fitness improved by less than [`CmaOptions::stagnation`]'s tolerance over
    /// its generations.
    Stagnation,
    /// The search distribution became narrower than [`CmaOptions::tol_x`].
    TolX,
    /// The condition number of C exceeded 1e14: further adaptation is numerically unsound.
    ConditionCov,
    /// σ or C stopped being finite and positive.
    Numerical,
}

/// Why a CMA-ES could not be set up or told a generation's results.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CmaError {
    /// The initial mean has no coordinates.
    #[error("CMA-ES initial mean is empty")]
    EmptyMean,
    /// A coordinate of the initial mean is NaN or infinite.
    #[error("CMA-ES initial mean coordinate {index} is not finite ({value})")]
    NonFiniteMean { index: usize, value: f64 },
    /// The initial step size is not finite and positive.
    #[error("CMA-ES initial step size sigma must be finite and > 0, got {0}")]
    InvalidSigma(f64),
    /// The population size is below 2.
    #[error("CMA-ES popsize must be at least 2, got {0}")]
    PopsizeTooSmall(usize),
    /// The bound vectors do not have one entry per coordinate.
    #[error("CMA-ES bounds have {lower} lower and {upper} upper entries, expected {dim}")]
    BoundsLength { lower: usize, upper: usize, dim: usize },
    /// A bound pair is NaN or not strictly increasing.
    #[error("CMA-ES bounds for coordinate {index} are invalid: lower {lower}, upper {upper} (need lower < upper, no NaN)")]
    InvalidBound { index: usize, lower: f64, upper: f64 },
    /// An option has a value outside its domain.
    #[error("CMA-ES option {name} is invalid: {value}")]
    InvalidOption { name: &'static str, value: f64 },
    /// `tell` was called without a preceding `ask`.
    #[error("CMA-ES tell called without a pending ask")]
    TellWithoutAsk,
    /// `tell` got a different number of candidates or fitness values than `ask` gave.
    #[error("CMA-ES tell expected {expected} {what}, got {got}")]
    CountMismatch { what: &'static str, expected: usize, got: usize },
    /// A candidate passed to `tell` is not the one `ask` returned at that index.
    #[error("CMA-ES tell candidate {index} differs from the one ask returned")]
    CandidateMismatch { index: usize },
}

/// The strategy parameters of the tutorial's Table 1 for dimension n and population λ
/// (positive recombination weights only).
#[derive(Clone, Debug, PartialEq)]
pub struct StrategyParameters {
    /// Dimension n.
    pub dim: usize,
    /// Population size λ.
    pub lambda: usize,
    /// Parent number μ = ⌊λ/2⌋.
    pub mu: usize,
    /// Recombination weights w_1 ≥ … ≥ w_μ > 0, summing to 1, from
    /// w'_i = ln((λ+1)/2) − ln i.
    pub weights: Vec<f64>,
    /// Variance-effective selection mass μ_eff = (Σw)² / Σw².
    pub mu_eff: f64,
    /// Learning rate of the step-size path, c_σ = (μ_eff + 2) / (n + μ_eff + 5).
    pub c_sigma: f64,
    /// Step-size damping, d_σ = 1 + 2 max(0, √((μ_eff − 1)/(n + 1)) − 1) + c_σ.
    pub d_sigma: f64,
    /// Learning rate of the covariance path, c_c = (4 + μ_eff/n) / (n + 4 + 2μ_eff/n).
    pub c_c: f64,
    /// Rank-one learning rate, c₁ = 2 / ((n + 1.3)² + μ_eff).
    pub c_1: f64,
    /// Rank-μ learning rate, c_μ = min(1 − c₁, 2 (μ_eff − 2 + 1/μ_eff) / ((n + 2)² + μ_eff)).
    pub c_mu: f64,
    /// E‖N(0, I)‖ ≈ √n (1 − 1/(4n) + 1/(21n²)).
    pub chi_n: f64,
}

impl StrategyParameters {
    /// The tutorial's defaults for dimension `dim` ≥ 1 and population `lambda` ≥ 2.
    pub fn new(dim: usize, lambda: usize) -> Self {
        let n = dim as f64;
        let mu = lambda / 2;
        let half = (lambda as f64 + 1.0) / 2.0;
        let raw: Vec<f64> = (1..=mu).map(|i| half.ln() - (i as f64).ln()).collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (n + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (n + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / n) / (n + 4.0 + 2.0 * mu_eff / n);
        let alpha_cov = 2.0;
        let c_1 = alpha_cov / ((n + 1.3).powi(2) + mu_eff);
        let c_mu = (1.0 - c_1).min(
            alpha_cov * (mu_eff - 2.0 + 1.0 / mu_eff)
                / ((n + 2.0).powi(2) + alpha_cov * mu_eff / 2.0),
        );
        let chi_n = n.sqrt() * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n));
        Self { dim, lambda, mu, weights, mu_eff, c_sigma, d_sigma, c_c, c_1, c_mu, chi_n }
    }

    /// The tutorial's default population size 4 + ⌊3 ln n⌋.
    pub fn default_popsize(dim: usize) -> usize {
        4 + (3.0 * (dim.max(1) as f64).ln()).floor() as usize
    }
}

/// Standard normal deviates: Box–Muller on a seeded ChaCha8 stream, both deviates of
/// each pair used.
#[derive(Clone, Debug)]
struct NormalSource {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl NormalSource {
    fn new(seed: u64) -> Self {
        Self { rng: ChaCha8Rng::seed_from_u64(seed), spare: None }
    }

    /// Uniform in [0, 1) with 53 random bits.
    fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // 1 − u is in (0, 1], so the logarithm is finite.
        let radius = (-2.0 * (1.0 - self.uniform()).ln()).sqrt();
        let angle = std::f64::consts::TAU * self.uniform();
        self.spare = Some(radius * angle.sin());
        radius * angle.cos()
    }
}

/// The candidates of the generation that `ask` handed out and `tell` has not consumed.
#[derive(Clone, Debug)]
struct Pending {
    /// Unclipped samples m + σ y (what the distribution update uses).
    samples: Vec<Vec<f64>>,
    /// What the caller evaluates: the samples clipped into the box; empty without bounds.
    clipped: Vec<Vec<f64>>,
}

/// What a finished [`CmaEs::run`] or [`minimize`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct CmaResult {
    /// The best point evaluated (inside the bounds, if any).
    pub best_x: Vec<f64>,
    /// Its fitness as the objective returned it (NaN counted as +∞), without penalty.
    pub best_f: f64,
    /// Generations run.
    pub generations: u64,
    /// Objective evaluations spent.
    pub evaluations: u64,
    /// Why the run stopped.
    pub stop_reason: StopReason,
    /// The distribution mean at the end.
    pub mean: Vec<f64>,
    /// The step size σ at the end.
    pub sigma: f64,
}

/// A (μ/μ_w, λ)-CMA-ES minimizer in ask-and-tell form.
///
/// ```
/// use gait_runtime::plan::cmaes::{CmaEs, CmaOptions};
/// let mut es = CmaEs::new(vec![1.0; 4], 0.5, CmaOptions::default()).unwrap();
/// while es.stop_reason().is_none() {
///     let xs = es.ask();
///     let fs: Vec<f64> = xs.iter().map(|x| x.iter().map(|v| v * v).sum()).collect();
///     es.tell(&xs, &fs).unwrap();
/// }
/// assert!(es.best().1 < 1e-10);
/// ```
#[derive(Clone, Debug)]
pub struct CmaEs {
    params: StrategyParameters,
    options: CmaOptions,
    /// Effective generation limit (the option or its default).
    max_generations: u64,
    mean: Vec<f64>,
    sigma: f64,
    /// Covariance matrix C, n×n row-major.
    cov: Vec<f64>,
    /// Eigenvectors of C as columns, n×n row-major: `basis[i * n + k]` is component i of
    /// eigenvector k.
    basis: Vec<f64>,
    /// Square roots of C's eigenvalues (the D of C = B D² Bᵀ).
    axis_lengths: Vec<f64>,
    path_sigma: Vec<f64>,
    path_c: Vec<f64>,
    normal: NormalSource,
    pending: Option<Pending>,
    generation: u64,
    evaluations: u64,
    /// Evaluation count at the last eigendecomposition.
    eigen_evaluations: u64,
    best_x: Vec<f64>,
    best_f: f64,
    /// Best (penalized) fitness of each recent generation, oldest first, for TolFun.
    recent_best: Vec<f64>,
    /// The generation and best fitness of the last improvement by more than the
    /// stagnation tolerance.
    last_improvement: (u64, f64),
    started: Instant,
    stop: Option<StopReason>,
}

impl CmaEs {
    /// A CMA-ES with initial mean `mean` and initial step size `sigma` (coordinate units;
    /// the initial covariance is σ² I). The initial mean may lie outside the bounds.
    pub fn new(mean: Vec<f64>, sigma: f64, options: CmaOptions) -> Result<Self, CmaError> {
        let dim = mean.len();
        if dim == 0 {
            return Err(CmaError::EmptyMean);
        }
        if let Some((index, &value)) = mean.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CmaError::NonFiniteMean { index, value });
        }
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(CmaError::InvalidSigma(sigma));
        }
        let lambda = options.popsize.unwrap_or_else(|| StrategyParameters::default_popsize(dim));
        if lambda < 2 {
            return Err(CmaError::PopsizeTooSmall(lambda));
        }
        if let Some((lower, upper)) = &options.bounds {
            if lower.len() != dim || upper.len() != dim {
                return Err(CmaError::BoundsLength { lower: lower.len(), upper: upper.len(), dim });
            }
            for (index, (&lo, &hi)) in lower.iter().zip(upper).enumerate() {
                if lo.is_nan() || hi.is_nan() || lo >= hi {
                    return Err(CmaError::InvalidBound { index, lower: lo, upper: hi });
                }
            }
        }
        if !(options.bound_penalty.is_finite() && options.bound_penalty > 0.0) {
            return Err(CmaError::InvalidOption { name: "bound_penalty", value: options.bound_penalty });
        }
        if options.tol_fun.is_nan() || options.tol_fun < 0.0 {
            return Err(CmaError::InvalidOption { name: "tol_fun", value: options.tol_fun });
        }
        if options.tol_x.is_nan() || options.tol_x < 0.0 {
            return Err(CmaError::InvalidOption { name: "tol_x", value: options.tol_x });
        }
        if let Some((generations, tol)) = options.stagnation {
            if generations == 0 {
                return Err(CmaError::InvalidOption { name: "stagnation generations", value: 0.0 });
            }
            if tol.is_nan() || tol < 0.0 {
                return Err(CmaError::InvalidOption { name: "stagnation tolerance", value: tol });
            }
        }
        if let Some(target) = options.target_fitness {
            if target.is_nan() {
                return Err(CmaError::InvalidOption { name: "target_fitness", value: target });
            }
        }
        let params = StrategyParameters::new(dim, lambda);
        let max_generations = options.max_generations.unwrap_or_else(|| {
            let n = dim as f64;
            (100.0 + 150.0 * (n + 3.0).powi(2) / (lambda as f64).sqrt()) as u64
        });
        let mut identity = vec![0.0; dim * dim];
        for i in 0..dim {
            identity[i * dim + i] = 1.0;
        }
        let best_x = clip_to(&mean, options.bounds.as_ref());
        Ok(Self {
            params,
            max_generations,
            sigma,
            cov: identity.clone(),
            basis: identity,
            axis_lengths: vec![1.0; dim],
            path_sigma: vec![0.0; dim],
            path_c: vec![0.0; dim],
            normal: NormalSource::new(options.seed),
            pending: None,
            generation: 0,
            evaluations: 0,
            eigen_evaluations: 0,
            best_x,
            best_f: f64::INFINITY,
            recent_best: Vec::new(),
            last_improvement: (0, f64::INFINITY),
            started: Instant::now(),
            stop: None,
            mean,
            options,
        })
    }

    /// Samples a generation: λ candidates m + σ B D z, z ~ N(0, I), each clipped into the
    /// bounds if there are any. Evaluate exactly these and pass them back to [`tell`]
    /// (`tell` rejects others). Calling `ask` again before `tell` discards the previous
    /// generation.
    ///
    /// [`tell`]: CmaEs::tell
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let n = self.params.dim;
        let mut z = vec![0.0; n];
        let mut samples = Vec::with_capacity(self.params.lambda);
        for _ in 0..self.params.lambda {
            for (zk, d) in z.iter_mut().zip(&self.axis_lengths) {
                *zk = d * self.normal.next();
            }
            let x: Vec<f64> = (0..n)
                .map(|i| {
                    let row = &self.basis[i * n..(i + 1) * n];
                    let y: f64 = row.iter().zip(&z).map(|(b, dz)| b * dz).sum();
                    self.mean[i] + self.sigma * y
                })
                .collect();
            samples.push(x);
        }
        let (out, clipped) = match &self.options.bounds {
            Some(bounds) => {
                let clipped: Vec<Vec<f64>> =
                    samples.iter().map(|x| clip_to(x, Some(bounds))).collect();
                (clipped.clone(), clipped)
            }
            None => (samples.clone(), Vec::new()),
        };
        self.pending = Some(Pending { samples, clipped });
        out
    }

    /// Reports the fitness of the candidates of the last [`ask`] (minimization; NaN is
    /// counted as +∞) and updates mean, paths, covariance and step size. Afterwards
    /// [`stop_reason`] says whether a stop criterion holds.
    ///
    /// [`ask`]: CmaEs::ask
    /// [`stop_reason`]: CmaEs::stop_reason
    pub fn tell(&mut self, candidates: &[Vec<f64>], fitness: &[f64]) -> Result<(), CmaError> {
        let lambda = self.params.lambda;
        let pending = self.pending.as_ref().ok_or(CmaError::TellWithoutAsk)?;
        if candidates.len() != lambda {
            return Err(CmaError::CountMismatch { what: "candidates", expected: lambda, got: candidates.len() });
        }
        if fitness.len() != lambda {
            return Err(CmaError::CountMismatch { what: "fitness values", expected: lambda, got: fitness.len() });
        }
        let handed_out = if pending.clipped.is_empty() { &pending.samples } else { &pending.clipped };
        if let Some(index) = (0..lambda).find(|&k| candidates[k] != handed_out[k]) {
            return Err(CmaError::CandidateMismatch { index });
        }
        let Some(pending) = self.pending.take() else {
            return Err(CmaError::TellWithoutAsk);
        };

        let evaluated = if pending.clipped.is_empty() { &pending.samples } else { &pending.clipped };
        let mut ranked_fitness = Vec::with_capacity(lambda);
        for k in 0..lambda {
            let f = if fitness[k].is_nan() { f64::INFINITY } else { fitness[k] };
            if f < self.best_f {
                self.best_f = f;
                self.best_x.clone_from(&evaluated[k]);
            }
            let penalty: f64 = pending.samples[k]
                .iter()
                .zip(&evaluated[k])
                .map(|(x, c)| (x - c) * (x - c))
                .sum();
            ranked_fitness.push(if penalty > 0.0 { f + self.options.bound_penalty * penalty } else { f });
        }
        let mut order: Vec<usize> = (0..lambda).collect();
        order.sort_by(|&a, &b| ranked_fitness[a].total_cmp(&ranked_fitness[b]));

        self.generation += 1;
        self.evaluations += lambda as u64;
        self.update_distribution(&pending.samples, &order);

        let generation_best = ranked_fitness[order[0]];
        let history = 10 + (30 * self.params.dim).div_ceil(lambda);
        self.recent_best.push(generation_best);
        if self.recent_best.len() > history {
            self.recent_best.remove(0);
        }
        let tol = self.options.stagnation.map_or(0.0, |(_, tol)| tol);
        if self.best_f < self.last_improvement.1 - tol {
            self.last_improvement = (self.generation, self.best_f);
        }
        self.stop = self.check_stop(&ranked_fitness, history);
        Ok(())
    }

    /// The tutorial's update of m, p_σ, p_c, C and σ from the samples ranked by `order`.
    fn update_distribution(&mut self, samples: &[Vec<f64>], order: &[usize]) {
        let n = self.params.dim;
        let p = &self.params;
        // Steps y_i = (x_i:λ − m) / σ of the μ selected samples.
        let steps: Vec<Vec<f64>> = order[..p.mu]
            .iter()
            .map(|&k| samples[k].iter().zip(&self.mean).map(|(x, m)| (x - m) / self.sigma).collect())
            .collect();
        let mut step_w = vec![0.0; n];
        for (w, y) in p.weights.iter().zip(&steps) {
            for (sw, yi) in step_w.iter_mut().zip(y) {
                *sw += w * yi;
            }
        }
        for (m, sw) in self.mean.iter_mut().zip(&step_w) {
            *m += self.sigma * sw;
        }

        // C^{-1/2} ⟨y⟩_w = B D⁻¹ Bᵀ ⟨y⟩_w, with the B, D the samples were drawn with.
        let mut rotated = vec![0.0; n];
        for (k, r) in rotated.iter_mut().enumerate() {
            let dot: f64 = (0..n).map(|i| self.basis[i * n + k] * step_w[i]).sum();
            *r = dot / self.axis_lengths[k];
        }
        let whitened: Vec<f64> = (0..n)
            .map(|i| {
                let row = &self.basis[i * n..(i + 1) * n];
                row.iter().zip(&rotated).map(|(b, r)| b * r).sum()
            })
            .collect();

        let cs = p.c_sigma;
        let sigma_gain = (cs * (2.0 - cs) * p.mu_eff).sqrt();
        for (ps, wv) in self.path_sigma.iter_mut().zip(&whitened) {
            *ps = (1.0 - cs) * *ps + sigma_gain * wv;
        }
        let ps_norm = norm(&self.path_sigma);
        let bias = (1.0 - (1.0 - cs).powf(2.0 * self.generation as f64)).sqrt();
        let stalled = ps_norm / bias >= (1.4 + 2.0 / (n as f64 + 1.0)) * p.chi_n;
        let h_sigma = if stalled { 0.0 } else { 1.0 };

        let cc = p.c_c;
        let c_gain = h_sigma * (cc * (2.0 - cc) * p.mu_eff).sqrt();
        for (pc, sw) in self.path_c.iter_mut().zip(&step_w) {
            *pc = (1.0 - cc) * *pc + c_gain * sw;
        }

        // C ← (1 + c₁δ(h_σ) − c₁ − c_μ Σw) C + c₁ p_c p_cᵀ + c_μ Σ w_i y_i y_iᵀ, Σw = 1.
        let delta_h = (1.0 - h_sigma) * cc * (2.0 - cc);
        let keep = 1.0 + p.c_1 * delta_h - p.c_1 - p.c_mu;
        for i in 0..n {
            for j in 0..=i {
                let mut rank_mu = 0.0;
                for (w, y) in p.weights.iter().zip(&steps) {
                    rank_mu += w * y[i] * y[j];
                }
                let value = keep * self.cov[i * n + j]
                    + p.c_1 * self.path_c[i] * self.path_c[j]
                    + p.c_mu * rank_mu;
                self.cov[i * n + j] = value;
                self.cov[j * n + i] = value;
            }
        }

        self.sigma *= ((cs / p.d_sigma) * (ps_norm / p.chi_n - 1.0)).exp();

        let interval = p.lambda as f64 / (p.c_1 + p.c_mu) / n as f64 / 10.0;
        if (self.evaluations - self.eigen_evaluations) as f64 > interval {
            self.refresh_eigen();
        }
    }

    /// Recomputes B and D from C, decomposing Bᵀ C B (C in the previous basis, nearly
    /// diagonal) so the new basis B V stays close to the old one and its axes keep their
    /// order between refreshes.
    fn refresh_eigen(&mut self) {
        let n = self.params.dim;
        self.eigen_evaluations = self.evaluations;
        let cb = mat_mul(&self.cov, &self.basis, n, false);
        let mut in_basis = mat_mul(&self.basis, &cb, n, true);
        for i in 0..n {
            for j in 0..i {
                let mean = 0.5 * (in_basis[i * n + j] + in_basis[j * n + i]);
                in_basis[i * n + j] = mean;
                in_basis[j * n + i] = mean;
            }
        }
        let (values, rotation) = symmetric_eigen(&in_basis, n);
        let largest = values.iter().cloned().fold(0.0, f64::max);
        // Round-off can leave a tiny non-positive eigenvalue; keep the axis minimal.
        let floor = largest * 1e-20;
        self.axis_lengths = values.iter().map(|&v| v.max(floor).sqrt()).collect();
        self.basis = mat_mul(&self.basis, &rotation, n, false);
    }

    fn check_stop(&self, ranked_fitness: &[f64], history: usize) -> Option<StopReason> {
        let o = &self.options;
        if o.target_fitness.is_some_and(|t| self.best_f <= t) {
            return Some(StopReason::TargetReached);
        }
        if o.max_evaluations.is_some_and(|m| self.evaluations >= m) {
            return Some(StopReason::MaxEvaluations);
        }
        if self.generation >= self.max_generations {
            return Some(StopReason::MaxGenerations);
        }
        if o.time_budget.is_some_and(|t| self.started.elapsed() >= t) {
            return Some(StopReason::TimeBudget);
        }
        let sigma_ok = self.sigma.is_finite() && self.sigma > 0.0;
        let axes_ok = self.axis_lengths.iter().all(|d| d.is_finite() && *d > 0.0);
        if !sigma_ok || !axes_ok || self.mean.iter().any(|m| !m.is_finite()) {
            return Some(StopReason::Numerical);
        }
        if o.stagnation.is_some_and(|(g, _)| self.generation - self.last_improvement.0 >= g) {
            return Some(StopReason::Stagnation);
        }
        if self.recent_best.len() >= history {
            let all = self.recent_best.iter().chain(ranked_fitness);
            let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &f| (lo.min(f), hi.max(f)));
            if hi - lo < o.tol_fun {
                return Some(StopReason::TolFun);
            }
        }
        let n = self.params.dim;
        let narrow = (0..n).all(|i| {
            let spread = self.cov[i * n + i].sqrt().max(self.path_c[i].abs());
            self.sigma * spread < o.tol_x
        });
        if narrow {
            return Some(StopReason::TolX);
        }
        let (dmin, dmax) = self
            .axis_lengths
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &d| (lo.min(d), hi.max(d)));
        if (dmax / dmin).powi(2) > 1e14 {
            return Some(StopReason::ConditionCov);
        }
        None
    }

    /// Runs generations until a stop criterion holds. `f` gets a whole generation (λ
    /// candidates, inside the bounds) and returns their fitness values in the same order,
    /// so the caller can evaluate a population in one batch.
    pub fn run<F>(&mut self, mut f: F) -> Result<CmaResult, CmaError>
    where
        F: FnMut(&[Vec<f64>]) -> Vec<f64>,
    {
        let stop_reason = loop {
            if let Some(reason) = self.stop {
                break reason;
            }
            let candidates = self.ask();
            let fitness = f(&candidates);
            self.tell(&candidates, &fitness)?;
        };
        Ok(CmaResult {
            best_x: self.best_x.clone(),
            best_f: self.best_f,
            generations: self.generation,
            evaluations: self.evaluations,
            stop_reason,
            mean: self.mean.clone(),
            sigma: self.sigma,
        })
    }

    /// The best point evaluated so far (inside the bounds) and its unpenalized fitness;
    /// before the first `tell`, the initial mean clipped into the bounds and +∞.
    pub fn best(&self) -> (&[f64], f64) {
        (&self.best_x, self.best_f)
    }

    /// The current distribution mean m.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The current step size σ (coordinate units).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Generations told so far.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Objective evaluations told so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// The stop criterion that held after the last `tell`, if any.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.stop
    }

    /// The strategy parameters in use.
    pub fn params(&self) -> &StrategyParameters {
        &self.params
    }

    /// The current covariance matrix C (n×n, row-major; the distribution's covariance is
    /// σ² C).
    pub fn covariance(&self) -> &[f64] {
        &self.cov
    }
}

/// Minimizes `f` from `mean` with step size `sigma`: [`CmaEs::new`] then [`CmaEs::run`].
pub fn minimize<F>(f: F, mean: Vec<f64>, sigma: f64, options: CmaOptions) -> Result<CmaResult, CmaError>
where
    F: FnMut(&[Vec<f64>]) -> Vec<f64>,
{
    CmaEs::new(mean, sigma, options)?.run(f)
}

fn clip_to(x: &[f64], bounds: Option<&(Vec<f64>, Vec<f64>)>) -> Vec<f64> {
    match bounds {
        Some((lower, upper)) => {
            x.iter().zip(lower).zip(upper).map(|((v, lo), hi)| v.max(*lo).min(*hi)).collect()
        }
        None => x.to_vec(),
    }
}

/// The n×n row-major product A B, or Aᵀ B when `transpose_a`.
fn mat_mul(a: &[f64], b: &[f64], n: usize, transpose_a: bool) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    for i in 0..n {
        let row = &mut out[i * n..(i + 1) * n];
        for k in 0..n {
            let aik = if transpose_a { a[k * n + i] } else { a[i * n + k] };
            for (o, bkj) in row.iter_mut().zip(&b[k * n..(k + 1) * n]) {
                *o += aik * bkj;
            }
        }
    }
    out
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Eigenvalues and eigenvectors of the symmetric n×n row-major matrix `a` (nalgebra's
/// `SymmetricEigen`: Householder tridiagonalization, then implicit symmetric QR). Returns
/// the eigenvalues (unsorted) and the eigenvectors as the columns of an n×n row-major
/// matrix.
fn symmetric_eigen(a: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let eigen = nalgebra::SymmetricEigen::new(nalgebra::DMatrix::from_row_slice(n, n, a));
    let values = eigen.eigenvalues.iter().copied().collect();
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            v[i * n + k] = eigen.eigenvectors[(i, k)];
        }
    }
    (values, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }

    fn ellipsoid(x: &[f64]) -> f64 {
        let n = x.len();
        x.iter()
            .enumerate()
            .map(|(i, v)| 10f64.powf(6.0 * i as f64 / (n - 1) as f64) * v * v)
            .sum()
    }

    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[0] * w[0] - w[1]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }

    fn batch(f: fn(&[f64]) -> f64) -> impl FnMut(&[Vec<f64>]) -> Vec<f64> {
        move |xs: &[Vec<f64>]| xs.iter().map(|x| f(x)).collect()
    }

    fn target(t: f64, seed: u64) -> CmaOptions {
        CmaOptions { target_fitness: Some(t), seed, ..CmaOptions::default() }
    }

    #[test]
    fn strategy_parameters_follow_the_tutorial_for_n10() {
        let p = StrategyParameters::new(10, StrategyParameters::default_popsize(10));
        assert_eq!(p.lambda, 10); // 4 + ⌊3 ln 10⌋ = 4 + ⌊6.91⌋
        assert_eq!(p.mu, 5);
        // Independent computation: unnormalized weights, μ_eff = (Σw)²/Σw².
        let w: Vec<f64> = (1..=5).map(|i| (5.5f64).ln() - (i as f64).ln()).collect();
        let s1: f64 = w.iter().sum();
        let s2: f64 = w.iter().map(|x| x * x).sum();
        let mu_eff = s1 * s1 / s2;
        assert!((p.mu_eff - mu_eff).abs() < 1e-12);
        assert!((p.mu_eff - 3.1672).abs() < 1e-4, "mu_eff {}", p.mu_eff);
        for (got, want) in p.weights.iter().zip(&w) {
            assert!((got - want / s1).abs() < 1e-15);
        }
        assert!(p.weights.windows(2).all(|w| w[0] > w[1]));
        let n = 10.0;
        let cs = (mu_eff + 2.0) / (n + mu_eff + 5.0);
        assert!((p.c_sigma - cs).abs() < 1e-12);
        assert!((p.d_sigma - (1.0 + cs)).abs() < 1e-12); // √((μ_eff−1)/11) < 1
        let cc = (4.0 + mu_eff / n) / (n + 4.0 + 2.0 * mu_eff / n);
        assert!((p.c_c - cc).abs() < 1e-12);
        let c1 = 2.0 / (11.3f64 * 11.3 + mu_eff);
        assert!((p.c_1 - c1).abs() < 1e-12);
        let cmu = 2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / (144.0 + mu_eff);
        assert!((p.c_mu - cmu).abs() < 1e-12);
        assert!((p.c_1 - 0.01528).abs() < 1e-5 && (p.c_mu - 0.02015).abs() < 1e-5);
        // E‖N(0,I)‖ for n = 10 is Γ(5.5)√2/Γ(5) = 3.0843.
        assert!((p.chi_n - 3.0843).abs() < 1e-3, "chi_n {}", p.chi_n);
        assert_eq!(StrategyParameters::default_popsize(75), 16);
    }

    #[test]
    fn box_muller_deviates_are_standard_normal() {
        let mut source = NormalSource::new(3);
        let count = 200_000;
        let xs: Vec<f64> = (0..count).map(|_| source.next()).collect();
        let mean = xs.iter().sum::<f64>() / count as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / count as f64;
        let within_one = xs.iter().filter(|x| x.abs() < 1.0).count() as f64 / count as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        assert!((within_one - 0.6827).abs() < 0.005, "P(|z|<1) {within_one}");
    }

    #[test]
    fn symmetric_eigen_diagonalizes_a_symmetric_matrix() {
        let n = 12;
        let mut source = NormalSource::new(9);
        let g: Vec<f64> = (0..n * n).map(|_| source.next()).collect();
        // A = G Gᵀ + diag, symmetric positive definite.
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n).map(|k| g[i * n + k] * g[j * n + k]).sum::<f64>()
                    + if i == j { 0.5 } else { 0.0 };
            }
        }
        let (values, vectors) = symmetric_eigen(&a, n);
        for k in 0..n {
            for i in 0..n {
                let av: f64 = (0..n).map(|j| a[i * n + j] * vectors[j * n + k]).sum();
                assert!((av - values[k] * vectors[i * n + k]).abs() < 1e-9, "A v = λ v fails");
            }
            for l in 0..n {
                let dot: f64 = (0..n).map(|i| vectors[i * n + k] * vectors[i * n + l]).sum();
                let want = if k == l { 1.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-12, "eigenvectors not orthonormal");
            }
        }
        let trace: f64 = (0..n).map(|i| a[i * n + i]).sum();
        assert!((values.iter().sum::<f64>() - trace).abs() < 1e-9);
        assert!(values.iter().all(|&v| v > 0.4));
    }

    #[test]
    fn sphere_n10_converges() {
        let r = minimize(batch(sphere), vec![1.0; 10], 0.5, target(1e-10, 1)).unwrap();
        assert_eq!(r.stop_reason, StopReason::TargetReached);
        assert!(r.best_f < 1e-10, "best {}", r.best_f);
        assert!((sphere(&r.best_x) - r.best_f).abs() < 1e-20);
        // CMA-ES needs ~ 1500 evaluations here; far more means adaptation is broken.
        assert!(r.evaluations < 3000, "evaluations {}", r.evaluations);
    }

    #[test]
    fn one_dimensional_problem_converges() {
        let f = |x: &[f64]| (x[0] - 3.0).powi(2);
        let r = minimize(batch(f), vec![0.0], 1.0, target(1e-12, 13)).unwrap();
        assert_eq!(r.stop_reason, StopReason::TargetReached);
        assert!((r.best_x[0] - 3.0).abs() < 1e-6);
    }

    #[test]
    fn sphere_n10_stops_on_tolerance_without_target() {
        let r = minimize(batch(sphere), vec![1.0; 10], 0.5, CmaOptions::default()).unwrap();
        assert!(matches!(r.stop_reason, StopReason::TolFun | StopReason::TolX), "{:?}", r.stop_reason);
        // TolFun 1e-12 holds once the generation's values are all below ~1e-12.
        assert!(r.best_f < 1e-12, "best {}", r.best_f);
    }

    #[test]
    fn a_search_that_stops_improving_stops_on_stagnation() {
        // A plateau: the first generation's best is never beaten.
        let flat = |x: &[f64]| if x.iter().all(|v| v.abs() < 10.0) { 1.0 } else { 2.0 };
        let options = CmaOptions { stagnation: Some((3, 1e-3)), max_generations: Some(50), ..CmaOptions::default() };
        let r = minimize(batch(flat), vec![0.0; 5], 0.5, options.clone()).unwrap();
        assert_eq!((r.stop_reason, r.generations), (StopReason::Stagnation, 4));
        // A sphere keeps improving by more than the tolerance for a while: more generations.
        let r = minimize(batch(sphere), vec![1.0; 5], 0.5, options.clone()).unwrap();
        assert_eq!(r.stop_reason, StopReason::Stagnation);
        assert!(r.generations > 4 && r.best_f < 1.0, "{} generations, best {}", r.generations, r.best_f);
        let bad = |stagnation| CmaEs::new(vec![0.0], 1.0, CmaOptions { stagnation: Some(stagnation), ..CmaOptions::default() }).err();
        assert!(matches!(bad((0, 1e-3)), Some(CmaError::InvalidOption { .. })));
        assert!(matches!(bad((3, f64::NAN)), Some(CmaError::InvalidOption { .. })));
    }

    #[test]
    fn ellipsoid_condition_1e6_n10_converges() {
        let r = minimize(batch(ellipsoid), vec![1.0; 10], 0.5, target(1e-8, 2)).unwrap();
        assert_eq!(r.stop_reason, StopReason::TargetReached, "best {}", r.best_f);
        assert!(r.best_f < 1e-8);
        // Learning the 1e6 scaling takes a few thousand evaluations, not tens of thousands.
        assert!(r.evaluations < 12_000, "evaluations {}", r.evaluations);
    }

    #[test]
    fn rosenbrock_n10_converges_from_origin() {
        let options = CmaOptions { max_generations: Some(5000), ..target(1e-8, 3) };
        let r = minimize(batch(rosenbrock), vec![0.0; 10], 0.5, options).unwrap();
        assert_eq!(r.stop_reason, StopReason::TargetReached, "best {}", r.best_f);
        assert!(r.best_x.iter().all(|v| (v - 1.0).abs() < 1e-3), "x {:?}", r.best_x);
        // Hansen reports ~6000 evaluations for 10-D Rosenbrock with default settings.
        assert!(r.evaluations < 15_000, "evaluations {}", r.evaluations);
    }

    #[test]
    fn sphere_n75_popsize100_converges() {
        let options = CmaOptions { popsize: Some(100), ..target(1e-10, 4) };
        let r = minimize(batch(sphere), vec![0.5; 75], 0.3, options).unwrap();
        assert_eq!(r.stop_reason, StopReason::TargetReached, "best {}", r.best_f);
        assert_eq!(r.evaluations, r.generations * 100);
        // About 320 generations here; a broken step-size control takes thousands.
        assert!(r.generations < 600, "generations {}", r.generations);
    }

    #[test]
    fn same_seed_same_bits_different_seed_different_path() {
        let run = |seed| {
            let options = CmaOptions { max_generations: Some(60), ..target(f64::NEG_INFINITY, seed) };
            minimize(batch(rosenbrock), vec![0.0; 6], 0.5, options).unwrap()
        };
        let (a, b, c) = (run(11), run(11), run(12));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.best_x), bits(&b.best_x));
        assert_eq!(bits(&a.mean), bits(&b.mean));
        assert_eq!(a.best_f.to_bits(), b.best_f.to_bits());
        assert_eq!(a.sigma.to_bits(), b.sigma.to_bits());
        assert_ne!(bits(&a.mean), bits(&c.mean));

        let mut e1 = CmaEs::new(vec![0.0; 6], 0.5, CmaOptions { seed: 11, ..CmaOptions::default() }).unwrap();
        let mut e2 = CmaEs::new(vec![0.0; 6], 0.5, CmaOptions { seed: 12, ..CmaOptions::default() }).unwrap();
        assert_ne!(e1.ask(), e2.ask());
    }

    #[test]
    fn bounds_are_respected_by_candidates_and_best() {
        // Unconstrained optimum at 2 in every coordinate; box [−1, 1]: optimum at the corner.
        let shifted = |x: &[f64]| x.iter().map(|v| (v - 2.0).powi(2)).sum::<f64>();
        let lower = vec![-1.0; 5];
        let upper = vec![1.0; 5];
        let options = CmaOptions {
            bounds: Some((lower.clone(), upper.clone())),
            max_generations: Some(400),
            seed: 5,
            ..CmaOptions::default()
        };
        let mut outside_seen = 0usize;
        let r = minimize(
            |xs: &[Vec<f64>]| {
                xs.iter()
                    .map(|x| {
                        outside_seen += x.iter().filter(|v| v.abs() > 1.0).count();
                        shifted(x)
                    })
                    .collect()
            },
            vec![0.0; 5],
            0.8,
            options,
        )
        .unwrap();
        assert_eq!(outside_seen, 0, "the objective was evaluated outside the box");
        assert!(r.best_x.iter().all(|v| (-1.0..=1.0).contains(v)));
        assert!((r.best_f - 5.0).abs() < 1e-6, "best {} at {:?}", r.best_f, r.best_x);
        // The penalty keeps the mean near the box even though the objective pulls out.
        assert!(r.mean.iter().all(|m| *m < 1.5), "mean {:?}", r.mean);
    }

    #[test]
    fn time_budget_stops_the_run() {
        let options = CmaOptions {
            time_budget: Some(Duration::from_millis(50)),
            tol_fun: 0.0,
            tol_x: 0.0,
            max_generations: Some(u64::MAX),
            ..CmaOptions::default()
        };
        let started = Instant::now();
        // Pure noise never converges, so only the budget can stop it.
        let mut noise = NormalSource::new(77);
        let r = minimize(
            |xs: &[Vec<f64>]| {
                std::thread::sleep(Duration::from_millis(2));
                xs.iter().map(|_| noise.next()).collect()
            },
            vec![0.0; 4],
            1.0,
            options,
        )
        .unwrap();
        assert_eq!(r.stop_reason, StopReason::TimeBudget);
        assert!(started.elapsed() < Duration::from_secs(2));
        assert!(r.generations >= 5);
    }

    #[test]
    fn nan_fitness_counts_as_worst() {
        // NaN on half the space (x₀ < 0): the run must still converge on the other half.
        let f = |x: &[f64]| if x[0] < 0.0 { f64::NAN } else { sphere(&[x[0] - 1.0, x[1]]) };
        let r = minimize(batch(f), vec![3.0, 3.0], 1.0, target(1e-10, 6)).unwrap();
        assert_eq!(r.stop_reason, StopReason::TargetReached);
        assert!(!r.best_f.is_nan() && (r.best_x[0] - 1.0).abs() < 1e-4);
    }

    #[test]
    fn limits_stop_the_run() {
        let options = CmaOptions { max_evaluations: Some(95), ..CmaOptions::default() };
        let r = minimize(batch(sphere), vec![1.0; 3], 0.5, options).unwrap();
        assert_eq!(r.stop_reason, StopReason::MaxEvaluations);
        assert_eq!(r.evaluations, 98); // λ = 7: whole generations, first count ≥ 95
        let options = CmaOptions { max_generations: Some(4), ..CmaOptions::default() };
        let r = minimize(batch(sphere), vec![1.0; 3], 0.5, options).unwrap();
        assert_eq!((r.stop_reason, r.generations), (StopReason::MaxGenerations, 4));
    }

    #[test]
    fn invalid_options_are_rejected() {
        let new = |mean: Vec<f64>, sigma: f64, o: CmaOptions| CmaEs::new(mean, sigma, o).map(|_| ());
        let d = CmaOptions::default;
        assert_eq!(new(vec![], 1.0, d()), Err(CmaError::EmptyMean));
        assert!(matches!(new(vec![0.0, f64::NAN], 1.0, d()), Err(CmaError::NonFiniteMean { index: 1, .. })));
        assert_eq!(new(vec![0.0], 0.0, d()), Err(CmaError::InvalidSigma(0.0)));
        assert_eq!(new(vec![0.0], -1.0, d()), Err(CmaError::InvalidSigma(-1.0)));
        assert!(matches!(new(vec![0.0], f64::INFINITY, d()), Err(CmaError::InvalidSigma(_))));
        assert_eq!(new(vec![0.0], 1.0, CmaOptions { popsize: Some(1), ..d() }), Err(CmaError::PopsizeTooSmall(1)));
        let bounds = |lo: Vec<f64>, hi: Vec<f64>| CmaOptions { bounds: Some((lo, hi)), ..d() };
        assert_eq!(
            new(vec![0.0; 2], 1.0, bounds(vec![0.0], vec![1.0, 1.0])),
            Err(CmaError::BoundsLength { lower: 1, upper: 2, dim: 2 })
        );
        assert_eq!(
            new(vec![0.0; 2], 1.0, bounds(vec![0.0, 1.0], vec![1.0, 1.0])),
            Err(CmaError::InvalidBound { index: 1, lower: 1.0, upper: 1.0 })
        );
        assert!(matches!(
            new(vec![0.0; 2], 1.0, bounds(vec![f64::NAN, 0.0], vec![1.0, 1.0])),
            Err(CmaError::InvalidBound { index: 0, .. })
        ));
        assert!(new(vec![0.0; 2], 1.0, bounds(vec![f64::NEG_INFINITY, 0.0], vec![1.0, f64::INFINITY])).is_ok());
        assert!(matches!(
            new(vec![0.0], 1.0, CmaOptions { bound_penalty: 0.0, ..d() }),
            Err(CmaError::InvalidOption { name: "bound_penalty", .. })
        ));
        assert!(matches!(
            new(vec![0.0], 1.0, CmaOptions { tol_fun: -1.0, ..d() }),
            Err(CmaError::InvalidOption { name: "tol_fun", .. })
        ));
        let message = CmaError::InvalidBound { index: 1, lower: 1.0, upper: 1.0 }.to_string();
        assert!(message.contains("coordinate 1"), "{message}");
    }

    #[test]
    fn tell_checks_its_arguments() {
        let mut es = CmaEs::new(vec![0.0; 3], 1.0, CmaOptions::default()).unwrap();
        assert_eq!(es.tell(&[], &[]), Err(CmaError::TellWithoutAsk));
        let xs = es.ask();
        let fs: Vec<f64> = xs.iter().map(|x| sphere(x)).collect();
        assert_eq!(
            es.tell(&xs, &fs[1..]),
            Err(CmaError::CountMismatch { what: "fitness values", expected: 7, got: 6 })
        );
        assert!(matches!(es.tell(&xs[1..], &fs[1..]), Err(CmaError::CountMismatch { .. })));
        let mut altered = xs.clone();
        altered[2][0] += 1.0;
        assert_eq!(es.tell(&altered, &fs), Err(CmaError::CandidateMismatch { index: 2 }));
        // Failed tells leave the generation pending.
        assert_eq!(es.generation(), 0);
        es.tell(&xs, &fs).unwrap();
        assert_eq!((es.generation(), es.evaluations()), (1, 7));
        assert_eq!(es.tell(&xs, &fs), Err(CmaError::TellWithoutAsk));
        let best = fs.iter().cloned().fold(f64::INFINITY, f64::min);
        assert_eq!(es.best().1, best);
    }

    #[test]
    fn lazy_eigendecomposition_tracks_the_covariance() {
        // Warm-started refreshes compose rotations; after hundreds of them B D² Bᵀ must
        // still be C and B orthonormal.
        let n = 8;
        let mut es = CmaEs::new(vec![1.0; n], 0.5, CmaOptions { seed: 10, ..CmaOptions::default() }).unwrap();
        for _ in 0..400 {
            let xs = es.ask();
            let fs: Vec<f64> = xs.iter().map(|x| rosenbrock(x)).collect();
            es.tell(&xs, &fs).unwrap();
        }
        es.refresh_eigen();
        let (b, d, c) = (&es.basis, &es.axis_lengths, &es.cov);
        let scale = (0..n).map(|i| c[i * n + i]).fold(0.0, f64::max);
        for i in 0..n {
            for j in 0..n {
                let rebuilt: f64 = (0..n).map(|k| b[i * n + k] * d[k] * d[k] * b[j * n + k]).sum();
                assert!((rebuilt - c[i * n + j]).abs() < 1e-10 * scale, "C[{i}][{j}]");
                let dot: f64 = (0..n).map(|k| b[k * n + i] * b[k * n + j]).sum();
                assert!((dot - if i == j { 1.0 } else { 0.0 }).abs() < 1e-10, "BᵀB[{i}][{j}]");
            }
        }
    }

    #[test]
    fn covariance_learns_the_ellipsoid_scaling() {
        let mut es = CmaEs::new(vec![1.0; 4], 0.5, CmaOptions { seed: 8, ..CmaOptions::default() }).unwrap();
        let scaled = |x: &[f64]| x.iter().enumerate().map(|(i, v)| 100f64.powi(i as i32) * v * v).sum::<f64>();
        for _ in 0..300 {
            let xs = es.ask();
            let fs: Vec<f64> = xs.iter().map(|x| scaled(x)).collect();
            es.tell(&xs, &fs).unwrap();
        }
        let c = es.covariance();
        // The Hessian is diag(1, 1e2, 1e4, 1e6): C should approach its inverse's shape.
        let ratio = c[0] / c[3 * 4 + 3];
        assert!(ratio > 1e4 && ratio < 1e8, "C_00 / C_33 = {ratio}");
        assert!((0..4).all(|i| (0..4).all(|j| c[i * 4 + j] == c[j * 4 + i])));
    }
}
