//! `gait bench`: renderer, collision, environment, aesthetics, tour latency, the judge
//! against labelled views, and tour quality, each printed as a markdown table.

use std::time::Instant;

use anyhow::Context;
use clap::{Args, Subcommand};
use gait_runtime::collide::CollisionWorld;
use gait_runtime::env::{EnvConfig, EnvScene, ResetOptions, VecTourEnv};
use gait_runtime::render::{Outputs, RenderSettings, RenderTimings, Renderer, RendererOptions, Views};
use gait_runtime::{Pose5, Scene};
use glam::Vec3;

mod anytime;
mod follow;
mod ik;
mod imitate;
mod judge;
mod quality;
mod soak;

/// Arguments of `gait bench`.
#[derive(Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    what: BenchWhat,
}

#[derive(Subcommand)]
enum BenchWhat {
    /// Views per second of the batch renderer, split into upload, draw and readback, plus
    /// the CPU time per call (all threads; on a CPU adapter the rendering itself).
    Render(RenderBenchArgs),
    /// Collision queries per second (point validity and step segments) and build time.
    Collide(CollideBenchArgs),
    /// Environment steps per second of `VecTourEnv` (both batched renders, aesthetics,
    /// validity and reward), random actions.
    Env(EnvBenchArgs),
    /// The composition score at lower aesthetic resolutions against 240×240: time per view
    /// and rank agreement (Spearman ρ) over random valid poses.
    Aesthetics(AestheticsBenchArgs),
    /// Latency of `suggest_tour` with the shipped policies (or a given one): p50 / p95
    /// over N requests, each a 15-step rollout with one observation render, one
    /// aesthetic render and one policy forward per step, plus the dense path.
    Tour(TourBenchArgs),
    /// The judge against views labelled by eye: pairwise agreement and Spearman ρ per
    /// split (tuning scenes, held-out scenes) and on the top-scored half.
    Judge(judge::JudgeBenchArgs),
    /// Tour quality of every planner and the policy on the built-in scenes and given
    /// files: mean and minimum A, keyframes below the floor, subject coverage, distinct
    /// subjects, path length, jerk, planning seconds.
    Quality(quality::QualityBenchArgs),
    /// Tour quality against wall-clock time: every planner at budgets of 0.5 to 30 s on
    /// held-out scenes against unbounded greedy CMA-ES at λ = 100; a table and a plot.
    Anytime(anytime::AnytimeBenchArgs),
    /// Inverse kinematics of a URDF rig: µs per pose, warm (from the previous frame's
    /// joints) and cold, and the share solved within 1 mm and 0.1°.
    Ik(ik::IkBenchArgs),
    /// Moving-subject shots of every mode with the built-in figure walking seeded paths:
    /// framing error, cut and occluded frames, jerk, clearance, planning time.
    Follow(follow::FollowBenchArgs),
    /// The learned camera styles against their parametric modes, constant velocity and
    /// the follow controller on held-out scenes: flow AEE, step error, framing, jerk,
    /// style recognition.
    Imitate(imitate::ImitateBenchArgs),
    /// Memory over many tours in one process: the resident set every N tours (goal:
    /// flat after the first thousand).
    Soak(soak::SoakBenchArgs),
}

/// Arguments of `gait bench tour`.
#[derive(Args)]
struct TourBenchArgs {
    /// A policy folder (policy.onnx + policy.json) to time on `--scene`; without it,
    /// every shipped policy on the scene it was trained on.
    #[arg(long)]
    policy: Option<std::path::PathBuf>,
    /// Scene to plan on with `--policy`.
    #[arg(long, default_value = "builtin:room")]
    scene: String,
    /// Requests timed (after 3 untimed warm-up requests).
    #[arg(long, default_value_t = 100)]
    requests: usize,
    /// Start candidates sampled per request; 0 gives each request a start pose.
    #[arg(long, value_delimiter = ',', default_value = "0,32")]
    start_candidates: Vec<usize>,
    /// Side in pixels of the views the keyframes are scored at (GAIT: 240).
    #[arg(long, default_value_t = 240)]
    aesthetic_size: u32,
    /// Also time the tours without the repair of keyframes that break the constraints
    /// (the score floor, exclusions), to show what the repairs cost.
    #[arg(long)]
    without_repair: bool,
}

/// Arguments of `gait bench aesthetics`.
#[derive(Args)]
struct AestheticsBenchArgs {
    /// Scenes to measure (repeatable): paths or `builtin:NAME[?seed=N]`.
    #[arg(long, default_value = "builtin:apartment")]
    scene: Vec<String>,
    /// Square sizes in pixels; the first is the reference.
    #[arg(long, value_delimiter = ',', default_value = "240,160,120,84")]
    sizes: Vec<u32>,
    /// Random valid poses scored at every size.
    #[arg(long, default_value_t = 256)]
    views: usize,
}

/// Arguments of `gait bench collide`.
#[derive(Args)]
struct CollideBenchArgs {
    /// Scenes to measure (repeatable): paths or `builtin:NAME[?seed=N]`.
    #[arg(long, default_value = "builtin:apartment")]
    scene: Vec<String>,
    /// Queries per kind.
    #[arg(long, default_value_t = 100_000)]
    queries: usize,
}

/// Arguments of `gait bench env`.
#[derive(Args)]
struct EnvBenchArgs {
    /// Scenes to measure (repeatable): paths or `builtin:NAME[?seed=N]`.
    #[arg(long, default_value = "builtin:apartment")]
    scene: Vec<String>,
    /// Environments stepped together.
    #[arg(long, value_delimiter = ',', default_value = "1,16,64")]
    batches: Vec<usize>,
    /// Minimum measuring time per row in seconds.
    #[arg(long, default_value_t = 2.0)]
    seconds: f64,
    /// Side in pixels of the aesthetic views (GAIT: 240).
    #[arg(long, default_value_t = 240)]
    aesthetic_size: u32,
}

/// Arguments of `gait bench render`.
#[derive(Args)]
struct RenderBenchArgs {
    /// Scenes to measure (repeatable): paths or `builtin:NAME[?seed=N]`.
    #[arg(long, default_value = "builtin:apartment")]
    scene: Vec<String>,
    /// Square image sizes in pixels. 84 renders color only (the policy observation);
    /// other sizes render color + depth + ids (what the aesthetic score reads).
    #[arg(long, value_delimiter = ',', default_value = "84,240")]
    sizes: Vec<u32>,
    /// Batch sizes (views per call).
    #[arg(long, value_delimiter = ',', default_value = "1,16,64,256")]
    batches: Vec<usize>,
    /// Minimum measuring time per row in seconds (after one warm-up call).
    #[arg(long, default_value_t = 1.0)]
    seconds: f64,
    /// Devices that render parts of each batch side by side (default: the renderer's
    /// choice, one per core up to 4 on a CPU adapter, 1 on a GPU).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=64))]
    devices: Option<u32>,
    /// Level-of-detail error bounds in pixels to measure the 84 px color rows at (0: full
    /// detail; observations use 0.5). Other sizes render at full detail, as aesthetic
    /// views do.
    #[arg(long, value_delimiter = ',', default_value = "0.5,0")]
    lod_error_px: Vec<f32>,
}

/// Deterministic poses spread over the camera domain (SplitMix64, fixed seed), eye level
/// ± a little pitch, any yaw.
fn bench_poses(scene: &Scene, n: usize) -> Vec<Pose5> {
    let d = scene.camera_domain();
    let mut state = 0x6A17_u64;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let p = d.min + (d.max - d.min) * Vec3::new(next(), next(), next());
            Pose5::new(p, (next() * 2.0 - 1.0) * std::f32::consts::PI, (next() * 2.0 - 1.0) * 0.5)
        })
        .collect()
}

/// CPU seconds (user + system, all threads) this process has used, from /proc/self/stat;
/// `None` where that file does not exist. It makes runs on a busy machine comparable.
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesized command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn run_render(args: RenderBenchArgs) -> anyhow::Result<()> {
    println!("adapter: {}", gait_runtime::render::adapter_name()?);
    println!();
    println!("| scene | triangles | size | outputs | LOD px | devices | batch | views/s | triangles/view | ms/call | upload ms | draw ms | readback ms | CPU ms/call |");
    println!("| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for spec in &args.scene {
        let scene = gait_importers::load_scene(spec).with_context(|| format!("cannot load scene {spec}"))?;
        let options = RendererOptions { devices: args.devices.map(|d| d as usize), ..Default::default() };
        let renderer = Renderer::with_options(&scene, options).with_context(|| format!("cannot upload scene {spec}"))?;
        eprintln!("{spec}: scene upload {:.3} s to {} device(s)", renderer.upload_seconds(), renderer.device_count());
        for &size in &args.sizes {
            let (outputs, label, bounds) = if size == 84 { (Outputs::COLOR, "rgb", args.lod_error_px.clone()) } else { (Outputs::ALL, "rgb+depth+ids", vec![0.0]) };
            for (lod_error_px, &batch) in bounds.iter().flat_map(|&b| args.batches.iter().map(move |n| (b, n))) {
                let settings = RenderSettings { lod_error_px, ..RenderSettings::square(size, outputs) };
                let poses = bench_poses(&scene, batch.max(1));
                let mut views = Views::default();
                renderer.render_into(&poses, &settings, &mut views)?;
                let mut sum = RenderTimings::default();
                let mut calls = 0u32;
                let t0 = Instant::now();
                let cpu0 = process_cpu_seconds();
                while calls < 3 || t0.elapsed().as_secs_f64() < args.seconds {
                    let t = renderer.render_into(&poses, &settings, &mut views)?;
                    sum.upload += t.upload;
                    sum.draw += t.draw;
                    sum.readback += t.readback;
                    sum.triangles += t.triangles;
                    calls += 1;
                }
                let per_call = t0.elapsed().as_secs_f64() / calls as f64;
                let c = calls as f64;
                let cpu = match (cpu0, process_cpu_seconds()) {
                    (Some(a), Some(b)) => format!("{:.2}", (b - a) / c * 1e3),
                    _ => "n/a".into(),
                };
                println!(
                    "| {spec} | {} | {size}×{size} | {label} | {lod_error_px} | {} | {batch} | {:.0} | {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {cpu} |",
                    scene.triangle_count(),
                    renderer.device_count(),
                    poses.len() as f64 / per_call,
                    sum.triangles as f64 / (c * poses.len() as f64),
                    per_call * 1e3,
                    sum.upload / c * 1e3,
                    sum.draw / c * 1e3,
                    sum.readback / c * 1e3
                );
            }
        }
    }
    Ok(())
}

fn run_collide(args: CollideBenchArgs) -> anyhow::Result<()> {
    println!("| scene | triangles | build ms | point query µs | step query µs | valid points |");
    println!("| --- | ---: | ---: | ---: | ---: | ---: |");
    for spec in &args.scene {
        let scene = gait_importers::load_scene(spec).with_context(|| format!("cannot load scene {spec}"))?;
        let t0 = Instant::now();
        let world = CollisionWorld::new(&scene).with_context(|| format!("cannot build the collision world of {spec}"))?;
        let build = t0.elapsed().as_secs_f64();
        let poses = bench_poses(&scene, args.queries.max(2));
        let t0 = Instant::now();
        let valid = poses.iter().filter(|p| world.check_point(p.position).is_ok()).count();
        let point = t0.elapsed().as_secs_f64() / poses.len() as f64;
        let t0 = Instant::now();
        let crossing = poses.windows(2).filter(|w| world.segment_hits(w[0].position, w[1].position)).count();
        let step = t0.elapsed().as_secs_f64() / (poses.len() - 1) as f64;
        std::hint::black_box(crossing);
        println!("| {spec} | {} | {:.1} | {:.2} | {:.2} | {:.0} % |", scene.triangle_count(), build * 1e3, point * 1e6, step * 1e6, 100.0 * valid as f64 / poses.len() as f64);
    }
    Ok(())
}

fn run_env(args: EnvBenchArgs) -> anyhow::Result<()> {
    println!("adapter: {}", gait_runtime::render::adapter_name()?);
    println!();
    println!("aesthetic views: {0}×{0}", args.aesthetic_size);
    println!();
    println!("| scene | envs | env steps/s | ms per batched step | render ms | aesthetics ms | collision ms | rest ms | CPU ms per env step |");
    println!("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for spec in &args.scene {
        let scene = gait_importers::load_scene(spec).with_context(|| format!("cannot load scene {spec}"))?;
        let config = EnvConfig { aesthetic_size: args.aesthetic_size, ..EnvConfig::default() };
        let shared = std::sync::Arc::new(EnvScene::new(&scene, &config, None).with_context(|| format!("cannot set up the environment on {spec}"))?);
        for &batch in &args.batches {
            let mut env = VecTourEnv::with_scene(shared.clone(), batch.max(1), config.clone())?;
            let actions: Vec<Vec<[f32; 5]>> = (0..15).map(|t| bench_poses(&scene, env.len()).iter().map(|p| {
                // Deterministic actions in [-1, 1] derived from the bench poses.
                let n = p.normalized(&scene.camera_domain());
                [n[0] * 0.5, n[1] * 0.2, n[2] * 0.5, n[3] * 0.3, 0.1 * (t as f32 - 7.0) / 7.0]
            }).collect()).collect();
            let mut steps = 0usize;
            let mut batched = 0usize;
            let t0 = Instant::now();
            let cpu0 = process_cpu_seconds();
            let mut seed = 0u64;
            env.take_timings();
            while batched < 15 || t0.elapsed().as_secs_f64() < args.seconds {
                env.reset_all(&ResetOptions { seed: Some(seed), ..Default::default() })?;
                seed += env.len() as u64;
                for a in &actions {
                    env.step(a)?;
                    steps += env.len();
                    batched += 1;
                }
            }
            let wall = t0.elapsed().as_secs_f64();
            let cpu = match (cpu0, process_cpu_seconds()) {
                (Some(a), Some(b)) => format!("{:.2}", (b - a) / steps as f64 * 1e3),
                _ => "n/a".into(),
            };
            // The split covers `step` only; resets (one observation render each) are in the wall time.
            let split = env.take_timings();
            let ms = |s: f64| s / split.steps.max(1) as f64 * 1e3;
            println!(
                "| {spec} | {} | {:.0} | {:.2} | {:.2} | {:.2} | {:.3} | {:.2} | {cpu} |",
                env.len(),
                steps as f64 / wall,
                wall / batched as f64 * 1e3,
                ms(split.render),
                ms(split.aesthetics),
                ms(split.collision),
                ms(split.rest())
            );
        }
    }
    Ok(())
}

/// Ranks of `v` (0-based, ties broken by index, which is enough for continuous scores).
fn ranks(v: &[f32]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    for (rank, &i) in order.iter().enumerate() {
        r[i] = rank as f64;
    }
    r
}

/// Spearman's rank correlation of two equally long score lists.
fn spearman(a: &[f32], b: &[f32]) -> f64 {
    let (ra, rb) = (ranks(a), ranks(b));
    let n = a.len() as f64;
    let mean = (n - 1.0) / 2.0;
    let cov: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - mean) * (y - mean)).sum();
    let var: f64 = ra.iter().map(|x| (x - mean) * (x - mean)).sum();
    if var == 0.0 { 1.0 } else { cov / var }
}

fn run_aesthetics(args: AestheticsBenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(!args.sizes.is_empty() && args.views >= 2, "need at least one size and two views");
    println!("| scene | size | ms per view (render + score) | Spearman ρ vs {0}×{0} | mean abs diff vs {0}×{0} |", args.sizes[0]);
    println!("| --- | ---: | ---: | ---: | ---: |");
    for spec in &args.scene {
        let scene = gait_importers::load_scene(spec).with_context(|| format!("cannot load scene {spec}"))?;
        let env = EnvScene::new(&scene, &EnvConfig::default(), None).with_context(|| format!("cannot set up the environment on {spec}"))?;
        let poses: Vec<Pose5> = (0..args.views as u64).filter_map(|seed| env.collision().sample_start_pose(seed)).collect();
        let mut reference: Option<Vec<f32>> = None;
        for &size in &args.sizes {
            env.score_poses(&poses[..poses.len().min(8)], size)?; // warm-up
            let t0 = Instant::now();
            let scores = env.score_poses(&poses, size)?;
            let ms = t0.elapsed().as_secs_f64() / poses.len() as f64 * 1e3;
            let r = reference.get_or_insert_with(|| scores.clone());
            let diff = r.iter().zip(&scores).map(|(a, b)| (a - b).abs() as f64).sum::<f64>() / scores.len() as f64;
            println!("| {spec} | {size}×{size} | {ms:.2} | {:.4} | {diff:.4} |", spearman(r, &scores));
        }
    }
    Ok(())
}

/// The `q`-quantile (0..=1) of sorted `v`, nearest rank.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn run_tour(args: TourBenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.requests > 0, "--requests must be at least 1");
    anyhow::ensure!(args.aesthetic_size > 0, "--aesthetic-size must be positive");
    println!("adapter: {}", gait_runtime::render::adapter_name()?);
    match &args.policy {
        Some(folder) => time_policy_tours(&args, &gait_runtime::Policy::open(folder)?, &folder.display().to_string(), &args.scene),
        None => {
            for (scene, shipped) in gait_host::bundled::all()? {
                time_policy_tours(&args, &shipped.policy, &shipped.label, scene)?;
            }
            Ok(())
        }
    }
}

/// The latency table and per-step split of `policy` (called `label`) on `scene_name`.
fn time_policy_tours(args: &TourBenchArgs, policy: &gait_runtime::Policy, label: &str, scene_name: &str) -> anyhow::Result<()> {
    use gait_runtime::plan::{suggest_tour, Actor, TourRequest};
    let scene = gait_importers::load_scene(scene_name).with_context(|| format!("cannot load scene {scene_name}"))?;
    let base = EnvConfig { aesthetic_size: args.aesthetic_size, ..EnvConfig::default() };
    let identity = gait_runtime::policy::SceneIdentity::of(&scene).with_context(|| format!("cannot build the collision mesh of {scene_name}"))?;
    let config = policy.tour_config(&base, &identity).with_context(|| format!("policy {label} does not fit scene {scene_name}"))?;
    let env_scene = std::sync::Arc::new(EnvScene::new(&scene, &config, None).with_context(|| format!("cannot set up the environment on {}", args.scene))?);
    let starts: Vec<Pose5> = (0..args.requests as u64 + 3).filter_map(|i| env_scene.collision().sample_start_pose(i)).collect();
    anyhow::ensure!(!starts.is_empty(), "no valid start pose in {scene_name}");
    println!();
    println!("{label} on {scene_name}: observation {0}×{0} (level-of-detail error {1} px), aesthetic {2}×{2}", config.observation_size, config.observation_lod_error_px, config.aesthetic_size);
    println!();
    println!("| start | repairs | requests | p50 ms | p95 ms | mean ms | min ms | max ms | repaired keyframes per tour |");
    println!("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    let repairs: &[bool] = if args.without_repair { &[true, false] } else { &[true] };
    for (&candidates, &repair) in args.start_candidates.iter().flat_map(|c| repairs.iter().map(move |r| (c, r))) {
        let mut times = Vec::with_capacity(args.requests);
        let mut repaired = 0usize;
        for i in 0..args.requests + 3 {
            let request = TourRequest {
                start: (candidates == 0).then(|| starts[i % starts.len()]),
                start_candidates: candidates.max(1),
                seed: i as u64,
                constraints: gait_runtime::plan::TourConstraints { repair, ..Default::default() },
                ..TourRequest::default()
            };
            let t0 = Instant::now();
            let tour = suggest_tour(&env_scene, &config, &request, Some(policy as &dyn Actor))?;
            if i >= 3 {
                times.push(t0.elapsed().as_secs_f64() * 1e3);
                repaired += tour.keyframes.iter().filter(|k| k.repaired).count();
            }
        }
        times.sort_by(f64::total_cmp);
        let mean = times.iter().sum::<f64>() / times.len().max(1) as f64;
        let label = if candidates == 0 { "given".to_string() } else { format!("best of {candidates} sampled") };
        let n = times.len();
        println!("| {label} | {} | {n} | {:.1} | {:.1} | {mean:.1} | {:.1} | {:.1} | {:.1} |", if repair { "on" } else { "off" }, quantile(&times, 0.5), quantile(&times, 0.95), times[0], times[n - 1], repaired as f64 / n as f64);
    }
    // Where a rollout's time goes: the same episodes stepped by hand.
    let (mut act, mut step, mut n) = (0.0f64, 0.0f64, 0usize);
    let mut env = gait_runtime::env::TourEnv::with_scene(env_scene.clone(), config.clone())?;
    for i in 0..args.requests.min(20) {
        let mut obs = env.reset(ResetOptions { start: Some(starts[i % starts.len()]), seed: Some(i as u64), ..Default::default() })?;
        for _ in 0..config.steps {
            let t0 = Instant::now();
            let a = policy.act(std::slice::from_ref(&obs))?;
            let t1 = Instant::now();
            obs = env.step(a[0])?.observation;
            act += (t1 - t0).as_secs_f64();
            step += t1.elapsed().as_secs_f64();
            n += 1;
        }
    }
    let split = env.take_timings();
    println!();
    println!("per step ({n} steps): policy forward {:.2} ms, environment step {:.2} ms (render {:.2}, aesthetics {:.2}, collision {:.3})", act / n as f64 * 1e3, step / n as f64 * 1e3, split.render / n as f64 * 1e3, split.aesthetics / n as f64 * 1e3, split.collision / n as f64 * 1e3);
    Ok(())
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    match args.what {
        BenchWhat::Render(a) => run_render(a),
        BenchWhat::Collide(a) => run_collide(a),
        BenchWhat::Env(a) => run_env(a),
        BenchWhat::Aesthetics(a) => run_aesthetics(a),
        BenchWhat::Tour(a) => run_tour(a),
        BenchWhat::Judge(a) => judge::run(a),
        BenchWhat::Quality(a) => quality::run(a),
        BenchWhat::Anytime(a) => anytime::run(a),
        BenchWhat::Soak(a) => soak::run(a),
        BenchWhat::Ik(a) => ik::run(a),
        BenchWhat::Follow(a) => follow::run(a),
        BenchWhat::Imitate(a) => imitate::run(a),
    }
}
