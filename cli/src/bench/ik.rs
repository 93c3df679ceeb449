//! `gait bench ik`: inverse kinematics of a URDF rig. Warm solves (from the previous
//! frame's joints, as a rig-constrained tour asks them: a random walk in joint space)
//! and cold solves (no start: random reachable poses), each timed per pose, with the
//! share solved within 1 mm and 0.1°. With `--scene`, also the planning time of the
//! default CMA-ES tour with the camera free and on the rig (the goal: within 2×).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use gait_host::prelude::*;
use gait_importers::urdf::{load_rig, Attachment, RigOptions};
use gait_runtime::rig::{IkOptions, IkTarget, Rig};
use gait_runtime::seed::SplitMix64;

/// Arguments of `gait bench ik`.
#[derive(Args)]
pub struct IkBenchArgs {
    /// The rig's URDF.
    #[arg(long)]
    rig: PathBuf,
    /// A URDF mounted on the rig's deepest link (repeatable, in order).
    #[arg(long)]
    attach: Vec<PathBuf>,
    /// The camera link (default: an optical frame, else the deepest link).
    #[arg(long)]
    camera_link: Option<String>,
    /// Poses solved per row.
    #[arg(long, default_value_t = 2000)]
    samples: usize,
    /// Also plan default CMA-ES tours on this scene, free and on the rig.
    #[arg(long)]
    scene: Option<String>,
    /// Where the rig stands for the tours: `x,y,z,yaw` (meters, degrees).
    #[arg(long, requires = "scene", allow_hyphen_values = true, default_value = "0,0,0,0")]
    rig_base: String,
    /// Tours per row (seeds 0, 1, …).
    #[arg(long, requires = "scene", default_value_t = 2)]
    seeds: u64,
}

fn random_q(rig: &Rig, rng: &mut SplitMix64) -> Vec<f32> {
    rig.dofs().iter().map(|j| {
        let (lo, hi) = (j.lower.max(-3.0), j.upper.min(3.0));
        lo + (hi - lo) * rng.unit()
    }).collect()
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted.get(((sorted.len().max(1) - 1) as f64 * q).round() as usize).copied().unwrap_or(f64::NAN)
}

pub fn run(args: IkBenchArgs) -> anyhow::Result<()> {
    let options = RigOptions { camera_link: args.camera_link.clone(), attach: args.attach.iter().map(|p| Attachment { path: p.clone(), parent_link: None, origin: glam::Affine3A::IDENTITY }).collect(), ..RigOptions::default() };
    let rig = load_rig(&args.rig, &options).with_context(|| format!("cannot load the rig {}", args.rig.display()))?;
    println!("rig {} ({} joints moving the camera on {}), {} poses per row, 1 thread", rig.name, rig.dof_count(), rig.camera_link(), args.samples);
    println!("| solve | µs p50 | µs p95 | µs mean | solved |");
    println!("| --- | ---: | ---: | ---: | ---: |");
    let ik = IkOptions::default();
    for warm in [true, false] {
        let mut rng = SplitMix64::new(7);
        let mut q = random_q(&rig, &mut rng);
        let mut times = Vec::with_capacity(args.samples);
        let mut solved = 0;
        for k in 0..args.samples {
            // Warm: the next pose a little further along a walk in joint space (about
            // 1° per joint per frame); cold: anywhere.
            let next: Vec<f32> = if warm { q.iter().map(|v| v + 0.035 * (rng.unit() * 2.0 - 1.0)).collect() } else { random_q(&rig, &mut rng) };
            let mut next = next;
            rig.clamp(&mut next);
            let (pose, _) = rig.camera_pose(&next);
            let start = warm.then_some(q.as_slice());
            let t = Instant::now();
            let answer = rig.solve(&IkTarget { pose, level: false }, start, &IkOptions { seed: k as u64, ..ik });
            times.push(t.elapsed().as_secs_f64() * 1e6);
            if let Ok(s) = answer {
                solved += 1;
                if warm {
                    q = s.q;
                }
            } else if warm {
                q = next;
            }
        }
        let mean = times.iter().sum::<f64>() / times.len().max(1) as f64;
        times.sort_by(f64::total_cmp);
        println!("| {} | {:.1} | {:.1} | {:.1} | {:.1} % |", if warm { "warm (previous frame's joints)" } else { "cold (no start)" }, percentile(&times, 0.5), percentile(&times, 0.95), mean, 100.0 * solved as f64 / args.samples.max(1) as f64);
    }
    if let Some(scene) = &args.scene {
        tours(&args, scene)?;
    }
    Ok(())
}

/// Default CMA-ES tours on `scene`, free and on the rig: wall time of the whole request
/// (start, search, final rollout, dense path), the return and the tour's duration.
fn tours(args: &IkBenchArgs, scene: &str) -> anyhow::Result<()> {
    let rig_args = crate::rig::RigArgs::for_bench(&args.rig, &args.attach, args.camera_link.as_deref(), &args.rig_base);
    let rig = rig_args.spec()?;
    let host = HostScene::load(scene, &SceneOptions::default())?;
    println!();
    println!("default CMA-ES tours on {scene}, {} seeds, rig base {}", args.seeds, args.rig_base);
    println!("| camera | request s (mean) | return (mean) | tour s (mean) |");
    println!("| --- | ---: | ---: | ---: |");
    let mut means = Vec::new();
    for rig in [None, rig] {
        let label = if rig.is_some() { "on the rig" } else { "free" };
        let (mut seconds, mut total, mut duration) = (0.0, 0.0, 0.0);
        for seed in 0..args.seeds {
            let spec = TourSpec { seed, policy: PolicyChoice::Planner, rig: rig.clone(), ..TourSpec::default() };
            let t = Instant::now();
            let tour = host.tour(&spec)?.tour;
            seconds += t.elapsed().as_secs_f64();
            total += tour.total_return as f64;
            duration += tour.duration_s as f64;
        }
        let n = args.seeds.max(1) as f64;
        println!("| {label} | {:.1} | {:.2} | {:.2} |", seconds / n, total / n, duration / n);
        means.push(seconds / n);
    }
    if let [free, rig] = means[..] {
        println!("rig / free planning time: {:.2}×", rig / free);
    }
    Ok(())
}
