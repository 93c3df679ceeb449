//! `gait bench follow`: moving-subject shots of every mode on the built-in scenes (and any
//! given file) with the built-in figure walking several seeded paths; per mode the framing
//! error, cut and occluded frames, jerk, clearance and planning time, as a markdown table
//! (docs/architecture.md § Moving subjects).

use clap::Args;
use gait_host::prelude::*;

/// Arguments of `gait bench follow`.
#[derive(Args)]
pub struct FollowBenchArgs {
    /// Scenes (built-in specs or files); the figure walks a seeded path across each.
    #[arg(long, value_delimiter = ',', default_value = "builtin:room,builtin:apartment,builtin:office")]
    scenes: Vec<String>,
    /// Walking paths per scene (seeds 0, 1, …).
    #[arg(long, default_value_t = 3)]
    paths: u64,
    /// Modes (default: all eight).
    #[arg(long, value_delimiter = ',')]
    modes: Vec<String>,
    /// The figure's motion: walk or jog.
    #[arg(long, default_value = "walk")]
    figure: String,
}

#[derive(Default)]
struct Row {
    shots: usize,
    failed: usize,
    frames: usize,
    error_mean: f64,
    error_p95_worst: f32,
    p95s: Vec<f32>,
    cut: usize,
    occluded: usize,
    long_occlusions: usize,
    longest: f32,
    jerk: f64,
    clearance: f32,
    planning_per_10s: Vec<f64>,
}

pub fn run(args: FollowBenchArgs) -> anyhow::Result<()> {
    let gait = Gait::from_name(&args.figure).ok_or_else(|| anyhow::anyhow!("--figure: unknown motion {:?} (walk, jog, turn or stretch)", args.figure))?;
    let modes: Vec<ShotMode> = if args.modes.is_empty() {
        ShotMode::ALL.to_vec()
    } else {
        args.modes.iter().map(|m| ShotMode::from_name(m).ok_or_else(|| anyhow::anyhow!("--modes: unknown mode {m:?}"))).collect::<Result<_, _>>()?
    };
    let mut rows: Vec<Row> = modes.iter().map(|_| Row { clearance: f32::INFINITY, ..Row::default() }).collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("figure {}: {} path(s) on each of {}; {} mode(s); {threads} CPU threads; planning time scaled to a 10 s shot", gait.name(), args.paths, args.scenes.join(", "), modes.len());
    for scene in &args.scenes {
        for seed in 0..args.paths {
            let options = SceneOptions { subjects: vec![SubjectSpec::Figure(FigureSpec { gait, seed, ..FigureSpec::default() })], ..SceneOptions::default() };
            let host = match HostScene::load(scene, &options) {
                Ok(h) => h,
                Err(e) => {
                    eprintln!("{scene} path {seed}: {e}");
                    rows.iter_mut().for_each(|r| r.failed += 1);
                    continue;
                }
            };
            for (mode, row) in modes.iter().zip(&mut rows) {
                match host.follow(&FollowSpec { mode: *mode, ..FollowSpec::default() }) {
                    Ok(shot) => {
                        let m = &shot.metrics;
                        let n = shot.frames.len();
                        row.shots += 1;
                        row.frames += n;
                        row.error_mean += m.framing_error_mean as f64 * n as f64;
                        row.p95s.push(m.framing_error_p95);
                        row.error_p95_worst = row.error_p95_worst.max(m.framing_error_p95);
                        row.cut += m.cut_frames;
                        row.occluded += m.occluded_frames;
                        row.long_occlusions += (m.longest_occlusion_s > shot.request.framing.max_occlusion_s) as usize;
                        row.longest = row.longest.max(m.longest_occlusion_s);
                        row.jerk += m.jerk_mean as f64 * n as f64;
                        row.clearance = row.clearance.min(m.min_clearance_m);
                        row.planning_per_10s.push(m.planning_s * 10.0 / shot.request.duration_s as f64);
                    }
                    Err(e) => {
                        eprintln!("{scene} path {seed} {}: {e}", mode.name());
                        row.failed += 1;
                    }
                }
            }
        }
    }
    println!("| mode | shots | failed | error mean | error p95 (median / worst shot) | cut frames | occluded frames | shots occluded > 0.5 s | longest occlusion s | jerk mean m/s³ | min clearance m | planning s per 10 s (mean / max) |");
    println!("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for (mode, row) in modes.iter().zip(&mut rows) {
        let frames = row.frames.max(1) as f64;
        row.p95s.sort_by(f32::total_cmp);
        let median = row.p95s.get(row.p95s.len() / 2).copied().unwrap_or(f32::NAN);
        let plan_mean = row.planning_per_10s.iter().sum::<f64>() / row.planning_per_10s.len().max(1) as f64;
        let plan_max = row.planning_per_10s.iter().copied().fold(0.0f64, f64::max);
        println!(
            "| {} | {} | {} | {:.4} | {:.4} / {:.4} | {} / {} | {} | {} | {:.2} | {:.1} | {:.3} | {:.3} / {:.3} |",
            mode.name(),
            row.shots,
            row.failed,
            row.error_mean / frames,
            median,
            row.error_p95_worst,
            row.cut,
            row.frames,
            row.occluded,
            row.long_occlusions,
            row.longest,
            row.jerk / frames,
            row.clearance,
            plan_mean,
            plan_max
        );
    }
    Ok(())
}
