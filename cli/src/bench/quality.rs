//! `gait bench quality`: what the planners' tours look like in numbers (docs/architecture.md
//! § Planners): per tour the mean and minimum aesthetic score A, the keyframes below the
//! score floor, subject coverage, distinct subjects seen, path length, jerk, planning
//! time, and — for a second tour planned after remembering the first — the share of its
//! keyframes inside the remembered exclusion.

use std::collections::BTreeSet;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use gait_host::prelude::*;
use gait_runtime::aesthetics::{CompositionModel, CompositionWeights, View};
use gait_runtime::env::EnvScene;
use gait_runtime::plan::TourConstraints;
use gait_runtime::render::{Outputs, RenderSettings};
use gait_runtime::reward::pose_distance;

/// Arguments of `gait bench quality`.
#[derive(Args)]
pub struct QualityBenchArgs {
    /// Scenes (repeatable): paths or `builtin:NAME[?seed=N]`. Default: every built-in kind
    /// with seeds 0, 1, 2.
    #[arg(long)]
    scene: Vec<String>,
    /// Planners to run (comma-separated): sequence, greedy, policy (where a built-in
    /// policy fits the scene).
    #[arg(long, value_delimiter = ',', default_value = "sequence,greedy,policy")]
    planners: Vec<String>,
    /// CMA-ES population.
    #[arg(long, default_value_t = TourSpec::default().popsize)]
    popsize: usize,
    /// CMA-ES generations (per step for greedy).
    #[arg(long, default_value_t = TourSpec::default().generations)]
    generations: u64,
    /// Greedy: generations without improvement that end a step's search (0: off).
    #[arg(long, default_value_t = TourSpec::default().stagnation_generations)]
    stagnation: u64,
    /// Tour seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Skip the second tour after remembering the first (the exclusion column).
    #[arg(long)]
    no_exclusion_tour: bool,
}

/// The numbers of one tour.
pub(crate) struct TourQuality {
    pub(crate) total_return: f32,
    pub(crate) mean_a: f32,
    pub(crate) min_a: f32,
    pub(crate) below_floor: usize,
    pub(crate) subject_coverage: f32,
    pub(crate) subjects: usize,
    /// Most consecutive keyframes on one main subject (`Keyframe::subject`).
    pub(crate) longest_run: u32,
    pub(crate) path_m: f32,
    pub(crate) jerk: f32,
    pub(crate) seconds: f64,
}

pub(crate) fn measure(env: &EnvScene, model: &CompositionModel, tour: &Tour, floor: f32, seconds: f64) -> anyhow::Result<TourQuality> {
    let poses = tour.keyframe_poses();
    let views = env.renderer().render(&poses, &RenderSettings::square(240, Outputs { color: true, depth: true, ids: true }))?;
    let (mut coverage, mut seen) = (0.0f32, BTreeSet::new());
    for (i, p) in poses.iter().enumerate() {
        let ids = views.ids_of(i).unwrap_or(&[]);
        let v = View::of(&views, i, p.pitch);
        coverage += model.terms(&v).subject_fraction;
        seen.extend(model.subjects_in_view(ids));
    }
    let a: Vec<f32> = tour.keyframes.iter().map(|k| k.aesthetic).collect();
    let f = &tour.frames;
    let path_m = f.windows(2).map(|w| (w[1].position - w[0].position).length()).sum();
    // Mean magnitude of the third difference of the dense positions, m/s³.
    let dt = 1.0 / tour.fps.max(1e-6);
    let jerks: Vec<f32> = f.windows(4).map(|w| (w[3].position - 3.0 * w[2].position + 3.0 * w[1].position - w[0].position).length() / (dt * dt * dt)).collect();
    Ok(TourQuality {
        total_return: tour.total_return,
        mean_a: a.iter().sum::<f32>() / a.len().max(1) as f32,
        min_a: a.iter().copied().fold(f32::INFINITY, f32::min),
        below_floor: a.iter().filter(|&&x| x < floor).count(),
        subject_coverage: coverage / poses.len().max(1) as f32,
        subjects: seen.len(),
        longest_run: tour.keyframes.iter().map(|k| k.subject.length).max().unwrap_or(0),
        path_m,
        jerk: jerks.iter().sum::<f32>() / jerks.len().max(1) as f32,
        seconds,
    })
}

pub fn run(args: QualityBenchArgs) -> anyhow::Result<()> {
    let scenes = if args.scene.is_empty() {
        ["room", "apartment", "office"].iter().flat_map(|k| (0..3).map(move |s| format!("builtin:{k}?seed={s}"))).collect()
    } else {
        args.scene.clone()
    };
    let floor = TourConstraints::default().score_floor;
    println!("tour quality: {} generations (greedy steps end after {} without improvement; 0: never), popsize {}, seed {}, score floor {floor}", args.generations, args.stagnation, args.popsize, args.seed);
    println!();
    println!("| scene | planner | return | mean A | min A | below floor | subject coverage | subjects | path m | jerk m/s³ | plan s | 2nd tour in exclusion |");
    println!("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for spec in &scenes {
        let host = HostScene::load(spec, &SceneOptions::default())?;
        let model = CompositionModel::for_scene(host.scene(), CompositionWeights::default());
        for planner in &args.planners {
            let (policy, mode) = match planner.as_str() {
                "sequence" => (PolicyChoice::Planner, PlannerMode::Sequence),
                "greedy" => (PolicyChoice::Planner, PlannerMode::Greedy),
                "policy" => match host.resolve_policy(&PolicyChoice::Auto)? {
                    Some((p, _)) => (PolicyChoice::Policy(p), PlannerMode::Greedy),
                    None => continue,
                },
                other => anyhow::bail!("--planners: unknown planner {other:?} (sequence, greedy, policy)"),
            };
            let spec_of = |remember| TourSpec { seed: args.seed, policy: policy.clone(), planner: mode, popsize: args.popsize, generations: args.generations, stagnation_generations: args.stagnation, remember, ..TourSpec::default() };
            host.exclusions().clear();
            let t0 = Instant::now();
            let tour = host.tour(&spec_of(!args.no_exclusion_tour)).with_context(|| format!("{planner} tour of {spec}"))?.tour;
            let q = measure(host.stage(), &model, &tour, floor, t0.elapsed().as_secs_f64())?;
            let inside = if args.no_exclusion_tour {
                "-".to_string()
            } else {
                let excl = host.exclusions().exclusions();
                let second = host.tour(&spec_of(false))?.tour;
                let n = second.keyframes.iter().filter(|k| excl.iter().any(|e| pose_distance(&k.normalized, &e.pose) < e.radius)).count();
                format!("{:.0} %", 100.0 * n as f32 / second.keyframes.len() as f32)
            };
            println!(
                "| {spec} | {planner} | {:.2} | {:.3} | {:.3} | {} | {:.2} | {} | {:.1} | {:.1} | {:.1} | {inside} |",
                q.total_return,
                q.mean_a, q.min_a, q.below_floor, q.subject_coverage, q.subjects, q.path_m, q.jerk, q.seconds
            );
        }
    }
    Ok(())
}
