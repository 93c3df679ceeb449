//! `gait bench soak`: many tours in one process, to show that memory stays flat
//! (docs/architecture.md § Hardening). Every tour is small (a few CMA-ES candidates at a
//! small judge size); what is measured is what a long-lived host accumulates per
//! request: the resident set after the first 1,000 tours against after the last.

use std::time::Instant;

use clap::Args;
use gait_host::prelude::*;

/// Arguments of `gait bench soak`.
#[derive(Args)]
pub struct SoakBenchArgs {
    /// Scene to plan on.
    #[arg(long, default_value = "builtin:room")]
    scene: String,
    /// Tours planned, one after another.
    #[arg(long, default_value_t = 10_000)]
    tours: u64,
    /// Print the resident set every this many tours.
    #[arg(long, default_value_t = 1_000)]
    every: u64,
    /// Side in pixels of the judge's views (small: the soak measures memory, not taste).
    #[arg(long, default_value_t = 16)]
    aesthetic_size: u32,
    /// CMA-ES population per step.
    #[arg(long, default_value_t = 4)]
    popsize: usize,
}

/// `VmRSS` and `VmHWM` of this process in MiB (Linux; `None` elsewhere).
fn resident_mib() -> Option<(f64, f64)> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| -> Option<f64> {
        let line = status.lines().find(|l| l.starts_with(name))?;
        let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kib / 1024.0)
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

pub fn run(args: SoakBenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.every > 0, "--every must be at least 1");
    let options = SceneOptions { aesthetic_size: args.aesthetic_size, ..SceneOptions::default() };
    let scene = HostScene::load(&args.scene, &options)?;
    let spec = |seed: u64| TourSpec {
        seed,
        policy: PolicyChoice::Planner,
        popsize: args.popsize,
        generations: 1,
        start_candidates: 1,
        plan_size: args.aesthetic_size,
        frames_between: 1,
        remember: false,
        ..TourSpec::default()
    };
    println!("| tours | resident MiB | peak MiB | tours/s |");
    println!("|---:|---:|---:|---:|");
    let start = Instant::now();
    let mut at_first_mark = None;
    let mut last = None;
    for i in 1..=args.tours {
        scene.tour(&spec(i))?;
        if i % args.every == 0 || i == args.tours {
            let (rss, hwm) = resident_mib().unwrap_or((f64::NAN, f64::NAN));
            println!("| {i} | {rss:.1} | {hwm:.1} | {:.1} |", i as f64 / start.elapsed().as_secs_f64());
            at_first_mark.get_or_insert(rss);
            last = Some(rss);
        }
    }
    if let (Some(first), Some(last)) = (at_first_mark, last) {
        println!();
        println!("resident set after {} tours is {:+.1} % of the one after {}", args.tours, (last / first - 1.0) * 100.0, args.every.min(args.tours));
    }
    Ok(())
}
