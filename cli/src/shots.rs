//! `gait shots`: the k best distinct single views of a scene.

use std::sync::Arc;

use anyhow::{bail, Context};
use std::path::PathBuf;

use clap::Args;
use gait_runtime::env::{EnvConfig, EnvScene};
use gait_runtime::plan::{suggest_shots, ShotOptions};
use serde_json::json;

use crate::export;
use crate::progress;

/// Arguments of `gait shots`.
#[derive(Args)]
pub struct ShotsArgs {
    /// Scene: a .gltf/.glb/.usd[a|c|z] path or `builtin:NAME[?seed=N]` (room, apartment, office).
    #[arg(long)]
    scene: String,
    /// Role overrides: {"structure": [names], "subject": [names]} (mesh name, label or id:N).
    #[arg(long)]
    roles: Option<PathBuf>,
    /// Number of shots.
    #[arg(short = 'k', long = "count", default_value_t = 5)]
    k: usize,
    /// Minimum normalized pose distance between shots (position in domain units [-1, 1],
    /// yaw/pi, pitch/(pi/2)).
    #[arg(long, default_value_t = 0.5)]
    min_separation: f32,
    /// Valid poses sampled and scored.
    #[arg(long, default_value_t = 256)]
    samples: usize,
    /// CMA-ES generations refining each of the best 2k samples (0: no refinement).
    #[arg(long, default_value_t = 6)]
    generations: u64,
    /// Side in pixels of the scored views.
    #[arg(long, default_value_t = 240)]
    aesthetic_size: u32,
    /// Seed of the sampling and refinement.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Write shots.json, shots/shot_NN.png and contact_sheet.png to this folder.
    #[arg(long)]
    out: Option<std::path::PathBuf>,
}

pub fn run(args: ShotsArgs) -> anyhow::Result<()> {
    let scene = crate::scene::load(&args.scene, args.roles.as_deref())?;
    if args.aesthetic_size == 0 {
        bail!("--aesthetic-size must be positive");
    }
    let config = EnvConfig { aesthetic_size: args.aesthetic_size, ..EnvConfig::default() };
    let env_scene = Arc::new(EnvScene::new(&scene, &config, None).with_context(|| format!("cannot prepare scene {}", args.scene))?);
    let options = ShotOptions { samples: args.samples, generations: args.generations, aesthetic_size: args.aesthetic_size, seed: args.seed, ..ShotOptions::default() };
    let spinner = progress::spinner("suggesting shots");
    let shots = suggest_shots(&env_scene, args.k, &[], args.min_separation, &options);
    spinner.finish_and_clear();
    let shots = shots.with_context(|| format!("cannot suggest shots of {}", args.scene))?;
    let report = json!({
        "scene": args.scene,
        "units": { "position": "m", "angles": "rad" },
        "min_separation": args.min_separation,
        "shots": shots,
    });
    let written = match &args.out {
        Some(dir) => export::write_shots(dir, &args.scene, &env_scene, args.aesthetic_size, &report, &shots)?,
        None => Vec::new(),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!("{} shots of {} (min separation {} normalized)", shots.len(), args.scene, args.min_separation);
    println!("{:>3}  {:>8} {:>8} {:>8} {:>7} {:>6}  {:>6}", "#", "x m", "y m", "z m", "yaw°", "pitch°", "score");
    for (i, s) in shots.iter().enumerate() {
        let [x, y, z, yaw, pitch] = s.pose.to_array();
        println!("{:>3}  {x:>8.3} {y:>8.3} {z:>8.3} {:>7.1} {:>6.1}  {:>6.3}", i + 1, yaw.to_degrees(), pitch.to_degrees(), s.score);
    }
    if shots.len() < args.k {
        println!("(only {} distinct valid views found among {} samples)", shots.len(), args.samples);
    }
    for path in &written {
        println!("wrote {}", path.display());
    }
    Ok(())
}
