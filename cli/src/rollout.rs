//! `gait rollout`: runs GAIT episodes with a random or a scripted policy and prints every
//! step's reward parts, so a user can watch the reward at work.

use anyhow::Context;
use clap::{Args, ValueEnum};
use gait_runtime::env::{EnvConfig, EnvScene, ResetOptions, StepResult, VecTourEnv};
use gait_runtime::Pose5;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Arguments of `gait rollout`.
#[derive(Args)]
pub struct RolloutArgs {
    /// Scene: a glTF or USD path, or `builtin:NAME[?seed=N]`.
    #[arg(long, default_value = "builtin:room")]
    scene: String,
    #[command(flatten)]
    load: crate::scene::LoadArgs,
    /// Who picks the actions.
    #[arg(long, value_enum, default_value_t = Policy::Random)]
    policy: Policy,
    /// Episodes, stepped together in one batch (T = 15 steps each).
    #[arg(long, default_value_t = 1)]
    episodes: usize,
    /// Seed of start poses and random actions; the same seed replays the same rollout.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object per step instead of a table row.
    #[arg(long)]
    json: bool,
}

/// The policies `gait rollout` can run.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Policy {
    /// Uniform actions in [−1, 1]⁵ from random valid starts.
    Random,
    /// Stand near the center at eye height, look across the room and pan slowly left.
    Pan,
}

/// Yaw action of the `pan` policy: 0.2 × the 45° step size = 9° per step.
pub const PAN_YAW_ACTION: f32 = 0.2;
/// Eye height of the `pan` policy's start, meters above the camera domain's floor.
const PAN_EYE_HEIGHT_M: f32 = 1.5;

/// The `pan` policy's start: the free point nearest the domain's center at eye height,
/// looking level along `yaw` (radians).
pub fn pan_start(scene: &EnvScene, yaw: f32) -> Option<Pose5> {
    let d = scene.domain().bounds();
    let mut center = d.center();
    center.y = (d.min.y + PAN_EYE_HEIGHT_M).min(d.max.y);
    let p = scene.collision().nearest_free_point(center, 1.5)?;
    Some(Pose5::new(p, yaw, 0.0))
}

pub fn run(args: RolloutArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.episodes > 0, "--episodes must be at least 1");
    let scene = crate::scene::load(&args.scene, &args.load, None)?;
    let config = EnvConfig::default();
    let shared = std::sync::Arc::new(EnvScene::new(&scene, &config, None).with_context(|| format!("cannot set up the environment on {}", args.scene))?);
    let mut env = VecTourEnv::with_scene(shared.clone(), args.episodes, config)?;
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let resets: Vec<(usize, ResetOptions)> = (0..args.episodes)
        .map(|i| {
            let start = match args.policy {
                Policy::Random => Ok(None),
                Policy::Pan => {
                    let yaw = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
                    pan_start(&shared, yaw).map(Some).with_context(|| format!("{}: no free point within 1.5 m of the room's center", args.scene))
                }
            }?;
            Ok((i, ResetOptions { start, seed: Some(args.seed.wrapping_add(i as u64)), ..Default::default() }))
        })
        .collect::<anyhow::Result<_>>()?;
    env.reset_some(&resets)?;
    if !args.json {
        println!("| episode | t | reward | A | S | D | valid | pose x, y, z (m), yaw, pitch (deg) |");
        println!("| ---: | ---: | ---: | ---: | ---: | ---: | --- | --- |");
    }
    let mut returns = vec![0.0f32; env.len()];
    let mut invalid_steps = 0usize;
    for t in 1..=env.config().steps {
        let actions: Vec<[f32; 5]> = (0..env.len())
            .map(|_| match args.policy {
                Policy::Random => [(); 5].map(|_| rng.random_range(-1.0f32..=1.0)),
                Policy::Pan => [0.0, 0.0, 0.0, PAN_YAW_ACTION, 0.0],
            })
            .collect();
        for (i, r) in env.step(&actions)?.iter().enumerate() {
            returns[i] += r.reward;
            invalid_steps += usize::from(!r.parts.valid);
            print_step(i, t, r, args.json);
        }
    }
    let mean = returns.iter().sum::<f32>() / returns.len() as f32;
    let steps = env.len() * env.config().steps;
    if args.json {
        println!("{}", serde_json::json!({ "returns": returns, "mean_return": mean, "invalid_steps": invalid_steps, "steps": steps }));
    } else {
        println!();
        println!("mean undiscounted return over {} episode(s): {mean:.3}; invalid steps: {invalid_steps} of {steps}", returns.len());
    }
    Ok(())
}

fn print_step(episode: usize, t: usize, r: &StepResult, json: bool) {
    let p = r.pose;
    let reason = r.invalid.map(|why| format!("{why:?}"));
    if json {
        let line = serde_json::json!({
            "episode": episode, "t": t, "reward": r.reward,
            "aesthetic": r.parts.aesthetic, "smoothness": r.parts.smoothness, "diversity": r.parts.diversity,
            "valid": r.parts.valid, "invalid_reason": reason,
            "pose": [p.position.x, p.position.y, p.position.z, p.yaw.to_degrees(), p.pitch.to_degrees()],
        });
        println!("{line}");
    } else {
        let valid = reason.unwrap_or_else(|| "yes".into());
        println!(
            "| {episode} | {t} | {:+.3} | {:.3} | {:.3} | {:.3} | {valid} | {:.2}, {:.2}, {:.2}, {:.1}, {:.1} |",
            r.reward, r.parts.aesthetic, r.parts.smoothness, r.parts.diversity, p.position.x, p.position.y, p.position.z, p.yaw.to_degrees(), p.pitch.to_degrees()
        );
    }
}
