//! `gait tour`: plan a camera tour (16 keyframes, 5 s dense path) and print its keyframes.

use std::path::PathBuf;
use std::sync::Arc;

use clap::Args;
use gait_host::export::{self, TourExportOptions};
use gait_host::prelude::*;
use gait_runtime::export::tour_document;
use gait_runtime::policy::Policy;

use crate::progress;
use crate::render::parse_pose_option;

/// The CMA-ES planners `gait tour --planner` names.
#[derive(Clone, Copy, clap::ValueEnum)]
enum PlannerArg {
    Greedy,
    Sequence,
}

impl From<PlannerArg> for PlannerMode {
    fn from(p: PlannerArg) -> Self {
        match p {
            PlannerArg::Greedy => PlannerMode::Greedy,
            PlannerArg::Sequence => PlannerMode::Sequence,
        }
    }
}

/// Arguments of `gait tour`.
#[derive(Args)]
pub struct TourArgs {
    /// Scene: a .gltf/.glb/.usd[a|c|z] path or `builtin:NAME[?seed=N]` (room, apartment, office).
    #[arg(long)]
    scene: String,
    #[command(flatten)]
    load: crate::scene::LoadArgs,
    /// Role overrides: {"structure": [names], "subject": [names]} (mesh name, label or id:N).
    #[arg(long)]
    roles: Option<PathBuf>,
    /// Start pose `x,y,z,yaw,pitch`: meters and DEGREES (yaw 0 looks along -Z, +90 along
    /// -X; pitch > 0 looks up). Default: the best of --start-candidates sampled poses.
    #[arg(long, allow_hyphen_values = true)]
    start: Option<String>,
    /// Sampled start poses to choose from when --start is not given.
    #[arg(long, default_value_t = TourSpec::default().start_candidates)]
    start_candidates: usize,
    /// Seed of the start sampling and the planner (same seed, same tour).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// CMA-ES population per generation. Default: 24 on interiors, 100 (GAIT) on objects
    /// and open scenes (`TourSpec::for_kind`).
    #[arg(long)]
    popsize: Option<usize>,
    /// CMA-ES initial step size in action units. Default: 0.15 on interiors, 1.0 (GAIT)
    /// elsewhere.
    #[arg(long)]
    sigma: Option<f64>,
    /// CMA-ES generations (per step when greedy). Default: 6 on interiors, 20 (GAIT)
    /// elsewhere.
    #[arg(long)]
    generations: Option<u64>,
    /// Greedy: generations without improvement that end a step's search early (0: run
    /// every generation).
    #[arg(long, default_value_t = TourSpec::default().stagnation_generations)]
    stagnation: u64,
    /// Greedy: candidates drawn per rendered view; only the most promising by their
    /// exact smoothness and an estimated score are rendered. Default: 4 on interiors, 1
    /// (GAIT: every candidate rendered) elsewhere.
    #[arg(long)]
    prescreen: Option<usize>,
    /// Level-of-detail error bound in pixels of the search's views (the keyframes are
    /// scored at full detail). Default: the scene's (`TourSpec::for_kind`).
    #[arg(long)]
    plan_lod: Option<f32>,
    /// Wall-clock budget of the search in seconds (makes the result machine-dependent).
    #[arg(long)]
    budget_s: Option<f64>,
    /// CMA-ES planner: `greedy` optimizes one step at a time (the default: about three
    /// times the return for the same budget), `sequence` the whole 15-step sequence at
    /// once (GAIT's baseline).
    #[arg(long, value_enum, default_value = "greedy")]
    planner: PlannerArg,
    /// The same as `--planner greedy` (kept for scripts written before greedy became the
    /// default).
    #[arg(long, hide = true, conflicts_with = "planner")]
    greedy: bool,
    /// C² cubic-spline interpolation of the dense path instead of linear + slerp.
    #[arg(long)]
    smooth: bool,
    /// An object's move instead of a planned tour: orbit (half a turn, rising) or
    /// turntable (a full turn that loops). Object scenes only.
    #[arg(long = "move", value_parser = parse_move)]
    camera_move: Option<ObjectMove>,
    /// Side in pixels of the aesthetic views the final keyframes are scored at (GAIT: 240).
    #[arg(long, default_value_t = SceneOptions::default().aesthetic_size)]
    aesthetic_size: u32,
    /// Side in pixels of the aesthetic views during the search (0: same as
    /// --aesthetic-size). Default: 84 on interiors, 120 elsewhere.
    #[arg(long)]
    plan_size: Option<u32>,
    /// Print the tour as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Write every export to this folder: tour.json, tour.usda, tour.glb, keyframes/,
    /// contact_sheet.png, map.png, frames/ and tour.mp4 (with ffmpeg on PATH).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Side in pixels of the dense frames written with --out (0: no frames, no MP4).
    #[arg(long, default_value_t = gait_host::export::TourExportOptions::DEFAULT_FRAME_SIZE)]
    frame_size: u32,
    /// Write --out into a non-empty folder that holds no earlier export (no
    /// gait-export.json); files of the same names there are replaced.
    #[arg(long, requires = "out")]
    force: bool,
    /// A trained policy: a folder with policy.onnx + policy.json, or the .onnx file (its
    /// manifest beside it). Default: the built-in policy trained on this scene if there
    /// is one (builtin:room), else greedy CMA-ES: on an interior with small,
    /// pre-screened steps (population 24, 6 generations, σ 0.15, 4 candidates per
    /// rendered view, 84 px: about 4 s, 95 % of GAIT's minute-long search on held-out
    /// interiors), elsewhere GAIT's search. The interior
    /// policy (`--policy policies/interior`) is faster and returns about half as much
    /// on interiors it never saw (docs/benchmarks.md § Anytime).
    #[arg(long, conflicts_with = "no_policy")]
    policy: Option<PathBuf>,
    /// Plan with CMA-ES even where a built-in policy exists.
    #[arg(long)]
    no_policy: bool,
    /// Use the policy on a scene other than the one it was trained on (multi-scene
    /// policies); the other manifest checks still apply.
    #[arg(long, requires = "policy")]
    any_scene: bool,
    #[command(flatten)]
    rig: crate::rig::RigArgs,
}

fn parse_move(s: &str) -> Result<ObjectMove, String> {
    ObjectMove::from_name(s).ok_or_else(|| format!("unknown move {s:?} (orbit or turntable)"))
}

pub fn run(args: TourArgs) -> anyhow::Result<()> {
    let options = SceneOptions { aesthetic_size: args.aesthetic_size, ..args.load.scene_options(args.roles.as_deref())? };
    let host = HostScene::load(&args.scene, &options)?;
    let policy = match (&args.policy, args.no_policy) {
        (Some(path), _) => {
            let mut p = Policy::open(path)?;
            p.set_allow_any_scene(args.any_scene);
            PolicyChoice::Policy(Arc::new(p))
        }
        (None, true) => PolicyChoice::Planner,
        (None, false) => PolicyChoice::Auto,
    };
    let base = host.default_tour_spec();
    let spec = TourSpec {
        start: args.start.as_deref().map(|t| parse_pose_option("--start", t)).transpose()?,
        start_candidates: args.start_candidates,
        seed: args.seed,
        policy,
        planner: if args.greedy { PlannerMode::Greedy } else { args.planner.into() },
        popsize: args.popsize.unwrap_or(base.popsize),
        sigma: args.sigma.unwrap_or(base.sigma),
        generations: args.generations.unwrap_or(base.generations),
        stagnation_generations: args.stagnation,
        prescreen: args.prescreen.unwrap_or(base.prescreen),
        plan_lod_error_px: args.plan_lod.unwrap_or(base.plan_lod_error_px),
        time_budget_s: args.budget_s,
        plan_size: args.plan_size.unwrap_or(base.plan_size),
        interpolation: if args.smooth { Interpolation::Smooth } else { Interpolation::Linear },
        camera_move: args.camera_move,
        rig: args.rig.spec()?,
        ..base
    };
    let bar = progress::bar("planning", 0);
    let planned = host.tour_with_progress(&spec, &mut |p| {
        bar.set_length(p.total);
        bar.set_position(p.done);
        std::ops::ControlFlow::Continue(())
    });
    bar.finish_and_clear();
    let HostTour { tour, config, policy: policy_label } = planned?;
    let written = match &args.out {
        Some(dir) => {
            let options = TourExportOptions { frame_size: args.frame_size, force: args.force };
            let bar = progress::bar("frames", 0);
            let exported = export::write_tour(dir, &host, &tour, &config, &options, &mut |done, total| {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
                if done == total {
                    bar.finish_and_clear();
                }
            });
            bar.finish_and_clear();
            let exported = exported?;
            if exported.no_ffmpeg {
                let frames = exported.frames.as_deref().unwrap_or(dir);
                eprintln!("note: ffmpeg is not on PATH; no tour.mp4 (the frames are in {})", frames.display());
            }
            exported.written
        }
        None => Vec::new(),
    };
    if args.json {
        let document = tour_document(&args.scene, host.fingerprint(), &host.stage().domain(), &config, &tour);
        println!("{}", serde_json::to_string_pretty(&document)?);
        return Ok(());
    }
    println!("tour of {} ({:?}, {} keyframes, {} dense frames, {:.1} s at {:.0} fps)", args.scene, tour.source, tour.keyframes.len(), tour.frames.len(), tour.duration_s, tour.fps);
    println!("{:>3}  {:>8} {:>8} {:>8} {:>7} {:>6}  {:>6} {:>6} {:>6} {:>8}  note", "k", "x m", "y m", "z m", "yaw°", "pitch°", "A", "S", "D", "reward");
    for (k, kf) in tour.keyframes.iter().enumerate() {
        let [x, y, z, yaw, pitch] = kf.pose.to_array();
        let (s, d, r) = match (kf.parts, kf.reward) {
            (Some(p), Some(r)) => (format!("{:.3}", p.smoothness), format!("{:.3}", p.diversity), format!("{r:.4}")),
            _ => ("-".into(), "-".into(), "-".into()),
        };
        let note = match kf.invalid {
            Some(why) => format!("refused: {why:?}"),
            None if k == 0 => "start".into(),
            None => String::new(),
        };
        println!("{k:>3}  {x:>8.3} {y:>8.3} {z:>8.3} {:>7.1} {:>6.1}  {:>6.3} {s:>6} {d:>6} {r:>8}  {note}", yaw.to_degrees(), pitch.to_degrees(), kf.aesthetic);
    }
    println!("total return {:.4} (discounted 0.99: {:.4})", tour.total_return, tour.discounted_return);
    if let Some(label) = &policy_label {
        println!("rolled out the {label}");
    }
    if let Some(p) = &tour.planning {
        let stop = p.stop_reason.map_or_else(|| "budget or generations used up".to_string(), |r| format!("stopped: {r:?}"));
        println!("planned with CMA-ES: {} generations, {} evaluations, {} views in {:.1} s ({stop})", p.generations, p.evaluations, p.views, p.seconds);
    }
    let v = &tour.views;
    println!("rendered {} views: {} start candidates, {} search, {} final rollout, {} repairs", v.total(), v.start, v.search, v.rollout, v.repair);
    if let Some(track) = &tour.rig {
        let speeds: Vec<String> = track.joints.iter().zip(&track.peak_velocity).zip(&track.velocity_limits).zip(&track.units).map(|(((name, v), limit), unit)| format!("{name} {v:.2}/{limit:.2} {unit}/s")).collect();
        println!("rig {}: joint-space path, peak speed / limit: {}", track.rig, speeds.join(", "));
        match &track.limiting_joint {
            Some(joint) => println!("rig {}: retimed from {:.2} s to {:.2} s so that {joint} stays within its velocity limit", track.rig, track.requested_duration_s, track.duration_s),
            None => println!("rig {}: the asked {:.2} s keeps every joint within its velocity limit", track.rig, track.duration_s),
        }
        if !track.straight_segments.is_empty() {
            println!("rig {}: segments {:?} follow the straight joint move (the spline would leave free space)", track.rig, track.straight_segments);
        }
        if !track.blocked_frames.is_empty() {
            println!("warning: rig {}: {} frames with the camera or a link outside free space: {:?}", track.rig, track.blocked_frames.len(), track.blocked_frames);
        }
    }
    let repaired = tour.repairs.iter().filter(|r| **r != gait_runtime::plan::SegmentRepair::None).count();
    if repaired > 0 && tour.rig.is_none() {
        println!("dense path: {repaired} of {} segments repaired to stay out of geometry", tour.repairs.len());
    }
    for path in &written {
        println!("wrote {}", path.display());
    }
    Ok(())
}
