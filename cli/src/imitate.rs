//! `gait imitate`: a shot of a moving subject in a learned camera style; `gait
//! references`: the reference shots a style network is trained on
//! (docs/architecture.md § Style imitation).

use std::path::PathBuf;

use clap::Args;
use gait_host::imitate::{write_references, ImitateSpec, ReferenceSetSpec};
use gait_host::prelude::*;
use gait_runtime::imitate::{StepMotion, Style};

use crate::follow::parse_gait;
use crate::progress;

pub fn parse_style(s: &str) -> Result<Style, String> {
    Style::from_name(s).ok_or_else(|| format!("unknown style {s:?} ({})", Style::ALL.map(|s| s.name()).join(", ")))
}


/// Arguments of `gait imitate`.
#[derive(Args)]
pub struct ImitateArgs {
    /// Scene: a .gltf/.glb/.usd[a|c|z] path or `builtin:NAME[?seed=N]`.
    #[arg(long)]
    scene: String,
    #[command(flatten)]
    load: crate::scene::LoadArgs,
    #[command(flatten)]
    subject: crate::follow::SubjectArgs,
    /// The style: follow, side, lead, orbit, zoom-out or rise.
    #[arg(long, value_parser = parse_style)]
    style: Style,
    /// A style model folder (style_model.onnx + style_model.json, from `gait-train style
    /// export` or `finetune`). Default: the built-in model.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Where each step's motion comes from: flow (recovered from the predicted flow) or
    /// regressed (the network's own step).
    #[arg(long, default_value = "flow", value_parser = ["flow", "regressed"])]
    motion: String,
    /// Share of the aim's framing error corrected per step, 0..1 (default 0.3; 0: the
    /// network's aim alone).
    #[arg(long)]
    assist: Option<f32>,
    /// Share of the offset from the style's parametric plan corrected per step, 0..1
    /// (default 0.1, and 0.5 while the subject is hidden; 0: the network alone).
    #[arg(long)]
    path_assist: Option<f32>,
    #[command(flatten)]
    timing: crate::follow::ShotTiming,
    #[command(flatten)]
    output: crate::follow::ShotOutput,
}

pub fn run(args: ImitateArgs) -> anyhow::Result<()> {
    let options = SceneOptions { subjects: args.subject.specs()?, ..args.load.scene_options(None)? };
    let host = HostScene::load(&args.scene, &options)?;
    let model = gait_host::imitate::style_model(args.model.as_deref())?;
    let spec = ImitateSpec {
        subject: args.subject.subject.clone(),
        start_s: args.timing.start,
        duration_s: args.timing.duration,
        fps: args.timing.fps,
        vertical_fov: args.timing.vertical_fov(),
        motion: if args.motion == "regressed" { StepMotion::Regressed } else { StepMotion::Flow },
        framing_assist: args.assist,
        path_assist: args.path_assist,
        ..ImitateSpec::new(args.style)
    };
    let made = host.imitate(&spec, &model)?;
    let shot = &made.shot;
    if args.output.json {
        let mut doc = gait_host::export::follow_document(&host, shot)?;
        doc["style"] = serde_json::json!(made.style);
        doc["imitation"] = serde_json::json!({ "model": model.path(), "motion": made.request.motion, "framing_assist": made.request.framing_assist, "path_assist": made.request.path_assist, "hidden_path_assist": made.request.hidden_path_assist, "warm_steps": made.warm_steps, "corrected_steps": made.corrected_steps, "steps": made.steps });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        let m = &shot.metrics;
        println!("{} style (learned) of {:?} in {}: {} frames at {} fps ({:.2} s), {} network steps ({} warm-start, {} corrected)", made.style.name(), shot.subject, host.source(), shot.frames.len(), made.request.fps, made.request.duration_s, made.steps.len(), made.warm_steps, made.corrected_steps);
        println!("framing error   mean {:.4}  p95 {:.4}  (fraction of the width)", m.framing_error_mean, m.framing_error_p95);
        println!("cut frames      {}    occluded frames {}  longest occlusion {:.2} s", m.cut_frames, m.occluded_frames, m.longest_occlusion_s);
        println!("jerk            mean {:.2}  p95 {:.2} m/s^3   top speed {:.2} m/s", m.jerk_mean, m.jerk_p95, m.max_speed_mps);
        println!("clearance       scene {:.3} m  subject {:.3} m   made in {:.2} s", m.min_clearance_m, m.min_subject_distance_m, m.planning_s);
    }
    args.output.write(&host, shot)?;
    Ok(())
}

/// Arguments of `gait references`.
#[derive(Args)]
pub struct ReferencesArgs {
    /// Folder to write references.json and the .npy arrays into (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Scenes to train on, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "builtin:room?seed=1,builtin:room?seed=2,builtin:office?seed=1,builtin:office?seed=2")]
    train: Vec<String>,
    /// Scenes held out (never trained on), comma-separated; "none" for none.
    #[arg(long, value_delimiter = ',', default_value = "builtin:apartment?seed=1")]
    holdout: Vec<String>,
    /// Styles, comma-separated (default all six).
    #[arg(long, value_delimiter = ',', value_parser = parse_style)]
    styles: Vec<Style>,
    /// Seeded walks of the built-in figure per scene; each is shot in every style.
    #[arg(long, default_value_t = 2)]
    walks: usize,
    /// Length of each reference, seconds.
    #[arg(long, default_value_t = 8.0)]
    duration: f32,
    /// Seed of the walks and the operators.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Your own reference shots instead: follow.json files (from `gait follow --out` or
    /// `gait imitate --out`, or any file of that shape), all labelled --style; the set is
    /// for `gait-train style finetune`.
    #[arg(long = "from", num_args = 1.., conflicts_with_all = ["train", "holdout", "walks"])]
    from: Vec<PathBuf>,
    /// With --from: more follow.json files, held out (the fine-tuning reports on them).
    #[arg(long, num_args = 1.., requires = "from")]
    holdout_from: Vec<PathBuf>,
    /// With --from: the built-in figure to draw in the scenes (as they were filmed).
    #[arg(long, value_parser = parse_gait, requires = "from")]
    figure: Option<Gait>,
    /// With --from and --figure: the figure's walk seed.
    #[arg(long, default_value_t = 0, requires = "figure")]
    path_seed: u64,
}

pub fn run_references(args: ReferencesArgs) -> anyhow::Result<()> {
    if !args.from.is_empty() {
        let [style] = args.styles.as_slice() else { anyhow::bail!("--from: give the one --styles NAME the references show") };
        let subjects: Vec<SubjectSpec> = args.figure.map(|gait| SubjectSpec::Figure(FigureSpec { gait, seed: args.path_seed, ..FigureSpec::default() })).into_iter().collect();
        let bar = progress::bar("references", (args.from.len() + args.holdout_from.len()) as u64);
        let summary = gait_host::imitate::write_user_references(&args.out, &args.from, &args.holdout_from, *style, &subjects, &mut |done, _| bar.set_position(done as u64))?;
        bar.finish_and_clear();
        println!("wrote {} references ({}) to {}", summary.references.len(), style.name(), summary.index.display());
        return Ok(());
    }
    let holdout: Vec<String> = args.holdout.into_iter().filter(|s| s != "none" && !s.is_empty()).collect();
    let spec = ReferenceSetSpec { train_scenes: args.train, holdout_scenes: holdout, styles: if args.styles.is_empty() { Style::ALL.to_vec() } else { args.styles }, walks_per_scene: args.walks, duration_s: args.duration, seed: args.seed };
    let bar = progress::bar("walks", ((spec.train_scenes.len() + spec.holdout_scenes.len()) * spec.walks_per_scene) as u64);
    let summary = write_references(&args.out, &spec, &mut |done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    for s in &summary.skipped {
        eprintln!("note: skipped {s}");
    }
    let count = |split: &str| summary.references.iter().filter(|r| r.split == split).count();
    println!("wrote {} references ({} train, {} holdout) to {}", summary.references.len(), count("train"), count("holdout"), summary.index.display());
    Ok(())
}
