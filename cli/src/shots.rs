//! `gait shots`: the k best distinct single views of a scene.

use std::path::PathBuf;

use clap::Args;
use gait_host::export;
use gait_host::prelude::*;

use crate::progress;

/// Arguments of `gait shots`.
#[derive(Args)]
pub struct ShotsArgs {
    /// Scene: a .gltf/.glb/.usd[a|c|z] path or `builtin:NAME[?seed=N]` (room, apartment, office).
    #[arg(long)]
    scene: String,
    #[command(flatten)]
    load: crate::scene::LoadArgs,
    /// Role overrides: {"structure": [names], "subject": [names]} (mesh name, label or id:N).
    #[arg(long)]
    roles: Option<PathBuf>,
    /// Number of shots (1..=64).
    #[arg(short = 'k', long = "count", default_value_t = ShotSpec::default().k)]
    k: usize,
    /// Minimum normalized pose distance between shots (position in domain units [-1, 1],
    /// yaw/pi, pitch/(pi/2)).
    #[arg(long, default_value_t = ShotSpec::default().min_separation)]
    min_separation: f32,
    /// Valid poses sampled and scored.
    #[arg(long, default_value_t = ShotSpec::default().samples)]
    samples: usize,
    /// CMA-ES generations refining each of the best 2k samples (0: no refinement).
    #[arg(long, default_value_t = ShotSpec::default().generations)]
    generations: u64,
    /// Side in pixels of the scored views.
    #[arg(long, default_value_t = SceneOptions::default().aesthetic_size)]
    aesthetic_size: u32,
    /// Preset shots of an object scene instead of the k best: hero, front, side or top
    /// (repeatable, or comma-separated; `all` for the four).
    #[arg(long, value_delimiter = ',', value_parser = parse_preset, conflicts_with = "rig")]
    preset: Vec<Vec<ShotPreset>>,
    /// Seed of the sampling and refinement.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Write shots.json, shots/shot_NN.png and contact_sheet.png to this folder (new,
    /// empty, or an earlier export: see --force).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Write --out into a non-empty folder that holds no earlier export (no
    /// gait-export.json); files of the same names there are replaced.
    #[arg(long, requires = "out")]
    force: bool,
    #[command(flatten)]
    rig: crate::rig::RigArgs,
}

fn parse_preset(s: &str) -> Result<Vec<ShotPreset>, String> {
    if s.eq_ignore_ascii_case("all") {
        return Ok(ShotPreset::ALL.to_vec());
    }
    ShotPreset::from_name(s).map(|p| vec![p]).ok_or_else(|| format!("unknown preset {s:?} (hero, front, side, top or all)"))
}

pub fn run(args: ShotsArgs) -> anyhow::Result<()> {
    let options = SceneOptions { aesthetic_size: args.aesthetic_size, ..args.load.scene_options(args.roles.as_deref())? };
    let host = HostScene::load(&args.scene, &options)?;
    let spec = ShotSpec { rig: args.rig.spec()?, k: args.k, min_separation: args.min_separation, samples: args.samples, generations: args.generations, seed: args.seed, remember: false };
    let presets: Vec<ShotPreset> = args.preset.iter().flatten().copied().collect();
    let spinner = progress::spinner("suggesting shots");
    let (shots, names) = if presets.is_empty() {
        (host.shots(&spec), Vec::new())
    } else {
        match host.preset_shots(&presets) {
            Ok(list) => (Ok(list.iter().map(|(_, s)| *s).collect()), list.iter().map(|(p, _)| p.name()).collect()),
            Err(e) => (Err(e), Vec::new()),
        }
    };
    spinner.finish_and_clear();
    let shots: Vec<Shot> = shots?;
    let report = export::shots_report(&host, args.min_separation, &shots, &names);
    let written = match &args.out {
        Some(dir) => export::write_shots(dir, &host, args.aesthetic_size, &report, &shots, args.force)?,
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
        println!("{:>3}  {x:>8.3} {y:>8.3} {z:>8.3} {:>7.1} {:>6.1}  {:>6.3}  {}", i + 1, yaw.to_degrees(), pitch.to_degrees(), s.score, names.get(i).copied().unwrap_or(""));
    }
    if presets.is_empty() && shots.len() < args.k {
        println!("(only {} distinct valid views found among {} samples)", shots.len(), args.samples);
    }
    for path in &written {
        println!("wrote {}", path.display());
    }
    Ok(())
}
