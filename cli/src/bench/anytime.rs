//! `gait bench anytime`: tour quality against wall-clock time (docs/benchmarks.md
//! § Anytime). Every planner runs on every scene at several wall-clock budgets; the
//! reference is unbounded greedy CMA-ES at GAIT's population (100) and 20 generations
//! per step. The table gives, per planner and budget, the mean return over the scenes,
//! its share of the reference's, the aesthetic score A, the keyframes below the floor,
//! the distinct subjects seen and the seconds actually spent; the plot draws mean return
//! against mean seconds, one line per planner.
//!
//! The budgets are caps (`TourSpec::time_budget_s`, split over the steps): each step
//! runs at least one CMA-ES generation, so a cap below the time of 15 generations is
//! overrun, and the seconds column says by how much.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use gait_host::prelude::*;
use gait_runtime::aesthetics::{CompositionModel, CompositionWeights};
use gait_runtime::export::{draw_disc, draw_line, draw_text, text_width};
use glam::Vec2;
use gait_runtime::plan::TourConstraints;
use gait_runtime::Policy;
use std::sync::Arc;
use image::{Rgb, RgbImage};

use super::quality::{measure, TourQuality};

/// The living room the benchmark holds out, relative to the repository's root.
const LIVING_ROOM: &str = "../shared/scenes/living-room/furnished_living_room.gltf";

/// Arguments of `gait bench anytime`.
#[derive(Args)]
pub struct AnytimeBenchArgs {
    /// Scenes (repeatable): paths or `builtin:NAME[?seed=N]`. Default: seed 900000 of
    /// every built-in kind (seeds no policy was trained or tuned on), and the furnished
    /// living room when `../shared/scenes` is there.
    #[arg(long)]
    scene: Vec<String>,
    /// Wall-clock budgets in seconds (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "0.5,1,3,10,30")]
    budgets: Vec<f64>,
    /// Planners (comma-separated): `greedy-100` (λ = 100, σ = 1), `greedy-16` (λ = 16,
    /// σ = 1), each at every budget; once each, taking the time they take: `default`
    /// (what `gait tour` runs with no options: `HostScene::default_tour_spec`, on an
    /// interior λ = 24, 6 generations per step, σ = 0.15, 4 candidates per rendered
    /// view, at 84 px: a fixed 2,160 candidate views),
    /// `policy` (the built-in policy for the scene or its kind, alone) and
    /// `policy+search` (that policy, each step refined by `PolicySearch::default()`: the
    /// same 2,160 views).
    #[arg(long, value_delimiter = ',', default_value = "greedy-100,greedy-16,default,policy,policy+search")]
    planners: Vec<String>,
    /// The reference's population (GAIT's 100; smaller only to try the benchmark out).
    #[arg(long, default_value_t = TourSpec::default().popsize)]
    reference_popsize: usize,
    /// The reference's generations per step.
    #[arg(long, default_value_t = TourSpec::default().generations)]
    reference_generations: u64,
    /// Tour seeds (comma-separated; the same for every planner): each scene is toured
    /// once per seed.
    #[arg(long, value_delimiter = ',', default_value = "0")]
    seeds: Vec<u64>,
    /// Write anytime.md (the tables), anytime.json and anytime.png (the plot) here.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One tour's numbers, with what made it.
#[derive(serde::Serialize)]
struct Run {
    scene: String,
    seed: u64,
    planner: String,
    /// The cap in seconds (`None`: unbounded).
    budget_s: Option<f64>,
    total_return: f32,
    mean_a: f32,
    min_a: f32,
    below_floor: usize,
    subjects: usize,
    /// Most consecutive keyframes on one main subject.
    longest_run: u32,
    seconds: f64,
}

/// Runs of one planner at one budget, averaged over the scenes.
#[derive(serde::Serialize)]
struct Row {
    planner: String,
    budget_s: Option<f64>,
    mean_return: f32,
    /// Mean return over the reference's, in percent.
    of_reference: f32,
    /// The least per-scene return over the reference's on that scene, in percent.
    worst_of_reference: f32,
    mean_a: f32,
    min_a: f32,
    below_floor: f32,
    subjects: f32,
    /// The longest run of keyframes on one subject over the group's tours.
    longest_run: u32,
    seconds: f64,
}

/// The reference planner's label (ASCII: the plot's font has no Greek).
const REFERENCE: &str = "greedy-100 unbounded";

fn spec_for(planner: &str, budget: Option<f64>, seed: u64, host: &HostScene) -> anyhow::Result<Option<TourSpec>> {
    let base = TourSpec { seed, policy: PolicyChoice::Planner, time_budget_s: budget, ..TourSpec::default() };
    // The built-in policy for the scene or its kind (the interior policy on any interior).
    let builtin = || -> anyhow::Result<Option<Arc<Policy>>> { Ok(gait_host::bundled::policy_for(host.identity())?.map(|b| b.policy)) };
    Ok(match planner {
        "greedy-100" => Some(base),
        "greedy-16" => Some(TourSpec { popsize: 16, ..base }),
        "default" => Some(TourSpec { seed, ..host.default_tour_spec() }),
        "policy" => builtin()?.map(|p| TourSpec { policy: PolicyChoice::Policy(p), policy_search: None, time_budget_s: None, ..base }),
        "policy+search" => builtin()?.map(|p| TourSpec { policy: PolicyChoice::Policy(p), policy_search: Some(PolicySearch::default()), time_budget_s: None, ..base }),
        other => anyhow::bail!("--planners: unknown planner {other:?} (greedy-100, greedy-16, default, policy, policy+search)"),
    })
}

fn default_scenes() -> Vec<String> {
    let mut scenes: Vec<String> = ["room", "apartment", "office"].iter().map(|k| format!("builtin:{k}?seed=900000")).collect();
    if Path::new(LIVING_ROOM).is_file() {
        scenes.push(LIVING_ROOM.to_string());
    }
    scenes
}

pub fn run(args: AnytimeBenchArgs) -> anyhow::Result<()> {
    let scenes = if args.scene.is_empty() { default_scenes() } else { args.scene.clone() };
    if let Some(b) = args.budgets.iter().find(|b| !(b.is_finite() && **b > 0.0)) {
        anyhow::bail!("--budgets: {b} is not a positive number of seconds");
    }
    let floor = TourConstraints::default().score_floor;
    let mut runs: Vec<Run> = Vec::new();
    for (spec, seed) in scenes.iter().flat_map(|s| args.seeds.iter().map(move |&seed| (s, seed))) {
        let host = HostScene::load(spec, &SceneOptions::default())?;
        let model = CompositionModel::for_scene(host.scene(), CompositionWeights::default());
        let mut tour_of = |label: &str, tour_spec: &TourSpec| -> anyhow::Result<()> {
            host.exclusions().clear();
            let t0 = Instant::now();
            let tour = host.tour(tour_spec).with_context(|| format!("{label} tour of {spec}"))?.tour;
            let q: TourQuality = measure(host.stage(), &model, &tour, floor, t0.elapsed().as_secs_f64())?;
            eprintln!("{spec}: {label} at {:?} s: return {:.2} in {:.1} s", tour_spec.time_budget_s, q.total_return, q.seconds);
            runs.push(Run { scene: spec.to_string(), seed, planner: label.to_string(), budget_s: tour_spec.time_budget_s, total_return: q.total_return, mean_a: q.mean_a, min_a: q.min_a, below_floor: q.below_floor, subjects: q.subjects, longest_run: q.longest_run, seconds: q.seconds });
            Ok(())
        };
        tour_of(REFERENCE, &TourSpec { seed, policy: PolicyChoice::Planner, popsize: args.reference_popsize, generations: args.reference_generations, ..TourSpec::default() })?;
        for planner in &args.planners {
            if ["default", "policy", "policy+search"].contains(&planner.as_str()) {
                if let Some(s) = spec_for(planner, None, seed, &host)? {
                    tour_of(planner, &s)?;
                }
                continue;
            }
            for &budget in &args.budgets {
                if let Some(s) = spec_for(planner, Some(budget), seed, &host)? {
                    tour_of(planner, &s)?;
                }
            }
        }
    }
    let rows = summarize(&runs);
    let table = tables(&args, &scenes, &runs, &rows);
    println!("{table}");
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("--out {}", dir.display()))?;
        std::fs::write(dir.join("anytime.md"), &table).with_context(|| format!("writing {}", dir.join("anytime.md").display()))?;
        std::fs::write(dir.join("anytime.json"), serde_json::to_string_pretty(&serde_json::json!({ "scenes": scenes, "runs": runs, "rows": rows }))?)?;
        let path = dir.join("anytime.png");
        plot(&rows).save(&path).with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

fn summarize(runs: &[Run]) -> Vec<Row> {
    let reference = |scene: &str, seed: u64| runs.iter().find(|r| r.scene == scene && r.seed == seed && r.planner == REFERENCE).map(|r| r.total_return).unwrap_or(f32::NAN);
    let mut keys: Vec<(String, Option<f64>)> = Vec::new();
    for r in runs {
        if !keys.iter().any(|(p, b)| *p == r.planner && *b == r.budget_s) {
            keys.push((r.planner.clone(), r.budget_s));
        }
    }
    let ref_mean = mean(runs.iter().filter(|r| r.planner == REFERENCE).map(|r| r.total_return as f64)) as f32;
    keys.into_iter()
        .map(|(planner, budget_s)| {
            let group: Vec<&Run> = runs.iter().filter(|r| r.planner == planner && r.budget_s == budget_s).collect();
            let m = |f: &dyn Fn(&Run) -> f64| mean(group.iter().map(|r| f(r)));
            let mean_return = m(&|r| r.total_return as f64) as f32;
            Row {
                of_reference: 100.0 * mean_return / ref_mean,
                worst_of_reference: group.iter().map(|r| 100.0 * r.total_return / reference(&r.scene, r.seed)).fold(f32::INFINITY, f32::min),
                mean_return,
                mean_a: m(&|r| r.mean_a as f64) as f32,
                min_a: group.iter().map(|r| r.min_a).fold(f32::INFINITY, f32::min),
                below_floor: m(&|r| r.below_floor as f64) as f32,
                subjects: m(&|r| r.subjects as f64) as f32,
                longest_run: group.iter().map(|r| r.longest_run).max().unwrap_or(0),
                seconds: m(&|r| r.seconds),
                planner,
                budget_s,
            }
        })
        .collect()
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

fn budget_label(b: Option<f64>) -> String {
    b.map_or("-".to_string(), |b| format!("{b}"))
}

fn tables(args: &AnytimeBenchArgs, scenes: &[String], runs: &[Run], rows: &[Row]) -> String {
    let mut t = format!("tour quality against wall-clock time on {} scenes ({}), tour seeds {seeds:?}; reference: {REFERENCE} (λ = {popsize}, {generations} generations per step)\n\n", scenes.len(), scenes.join(", "), seeds = args.seeds, popsize = args.reference_popsize, generations = args.reference_generations);
    t.push_str("| planner | budget s | mean return | % of reference | worst scene % | mean A | min A | below floor | subjects | longest run | seconds |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for r in rows {
        t.push_str(&format!(
            "| {} | {} | {:.2} | {:.0} | {:.0} | {:.3} | {:.3} | {:.1} | {:.1} | {} | {:.1} |\n",
            r.planner,
            budget_label(r.budget_s),
            r.mean_return,
            r.of_reference,
            r.worst_of_reference,
            r.mean_a,
            r.min_a,
            r.below_floor,
            r.subjects,
            r.longest_run,
            r.seconds
        ));
    }
    t.push_str("\nper scene:\n\n| scene | seed | planner | budget s | return | mean A | min A | below floor | subjects | longest run | seconds |\n| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for r in runs {
        t.push_str(&format!("| {} | {} | {} | {} | {:.2} | {:.3} | {:.3} | {} | {} | {} | {:.1} |\n", r.scene, r.seed, r.planner, budget_label(r.budget_s), r.total_return, r.mean_a, r.min_a, r.below_floor, r.subjects, r.longest_run, r.seconds));
    }
    t
}

/// Mean return against mean seconds (log scale), one polyline per planner, the
/// reference as a dashed level; 800 × 500 pixels.
fn plot(rows: &[Row]) -> RgbImage {
    let (w, h) = (800u32, 500u32);
    let (left, right, top, bottom) = (70i64, 210i64, 40i64, 60i64);
    let mut img = RgbImage::from_pixel(w, h, Rgb([255, 255, 255]));
    let (x0, x1) = (0.2f64.log10(), 100f64.log10());
    let ymax = rows.iter().map(|r| r.mean_return).fold(1.0f32, f32::max).ceil() as f64 + 1.0;
    let px = |s: f64| left + ((s.max(0.2).log10() - x0) / (x1 - x0) * (w as i64 - left - right) as f64) as i64;
    let py = |v: f64| h as i64 - bottom - (v.max(0.0) / ymax * (h as i64 - top - bottom) as f64) as i64;
    let grey = [200, 200, 200];
    // A segment between pixel positions, `width` pixels thick.
    let line = |img: &mut RgbImage, (ax, ay): (i64, i64), (bx, by): (i64, i64), color: [u8; 3], width: i64| draw_line(img, Vec2::new(ax as f32, ay as f32), Vec2::new(bx as f32, by as f32), width as f32 * 0.5, color);
    for s in [0.5, 1.0, 3.0, 10.0, 30.0, 100.0] {
        line(&mut img, (px(s), py(0.0)), (px(s), py(ymax)), grey, 1);
        let label = format!("{s}");
        draw_text(&mut img, px(s) - text_width(&label, 1) as i64 / 2, h as i64 - bottom + 8, &label, 1, [60, 60, 60]);
    }
    let step = if ymax > 10.0 { 2.0 } else { 1.0 };
    let mut v = 0.0;
    while v <= ymax {
        line(&mut img, (px(0.2), py(v)), (px(100.0), py(v)), grey, 1);
        draw_text(&mut img, left - 8 - text_width(&format!("{v}"), 1) as i64, py(v) - 4, &format!("{v}"), 1, [60, 60, 60]);
        v += step;
    }
    draw_text(&mut img, left, 12, "mean tour return against seconds (log)", 2, [0, 0, 0]);
    draw_text(&mut img, w as i64 / 2 - 120, h as i64 - 24, "wall-clock seconds per tour", 1, [0, 0, 0]);
    const COLORS: [[u8; 3]; 6] = [[200, 40, 40], [40, 90, 200], [30, 150, 60], [200, 120, 20], [130, 50, 170], [20, 150, 160]];
    let mut planners: Vec<&str> = Vec::new();
    for r in rows {
        if !planners.contains(&r.planner.as_str()) {
            planners.push(&r.planner);
        }
    }
    for (i, p) in planners.iter().enumerate() {
        let color = if *p == REFERENCE { [0, 0, 0] } else { COLORS[i % COLORS.len()] };
        let mut pts: Vec<(f64, f64)> = rows.iter().filter(|r| r.planner == *p).map(|r| (r.seconds, r.mean_return as f64)).collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        if *p == REFERENCE {
            let y = py(pts[0].1);
            let mut x = px(0.2);
            while x < px(100.0) {
                line(&mut img, (x, y), ((x + 8).min(px(100.0)), y), color, 1);
                x += 14;
            }
        }
        for pair in pts.windows(2) {
            line(&mut img, (px(pair[0].0), py(pair[0].1)), (px(pair[1].0), py(pair[1].1)), color, 2);
        }
        for &(s, v) in &pts {
            draw_disc(&mut img, Vec2::new(px(s) as f32, py(v) as f32), 3.5, color);
        }
        let ly = top + 20 + 18 * i as i64;
        line(&mut img, (w as i64 - right + 12, ly + 4), (w as i64 - right + 32, ly + 4), color, 2);
        draw_text(&mut img, w as i64 - right + 38, ly, p, 1, [0, 0, 0]);
    }
    img
}
