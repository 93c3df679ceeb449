//! `gait bench imitate`: the style network against its baselines on held-out scenes
//! (docs/architecture.md § Style imitation). Per style, over references generated with
//! seeds the training set never used:
//!
//! - **AEE**: average endpoint error of the next N steps' flow, feature pixels, for the
//!   network's flow and for baselines whose steps give the flow exactly through the
//!   reference's true camera and depth at each predicted step: (a) the parametric mode
//!   that generated the style, with the reference's settings (the plan the operator
//!   flew), (b) constant velocity (the last observed step repeated), (c) the follow-shot
//!   controller (a default follow shot); and two more on that footing: the network's
//!   step (recovered from its flow) through the same geometry, and the paper's
//!   constant-velocity baseline, the last observed flow map repeated, which knows
//!   nothing of where the camera will be;
//! - **step error**: position (cm) and angle (°) error of each predicted step against the
//!   reference's, the network's step recovered from its flow and regressed, and the
//!   baselines';
//! - **closed loop**: framing error and jerk of `gait imitate` shots against the
//!   parametric shot, the follow controller and the references themselves;
//! - **recognition**: the share of windows whose best-matching style column (lowest AEE)
//!   is the reference's own style (a style-conditioned model only), and of closed-loop
//!   shots of style X on a walk whose nearest reference on that walk (mean camera
//!   distance over the frames) is the reference of style X, with the rollout's default
//!   assists and with the path assist off (the network alone after its warm start).

use std::path::PathBuf;

use clap::Args;
use gait_host::imitate::{scene_with_walk, shoot_references, style_model, GeneratedReference, ImitateSpec, ReferenceSetSpec};
use gait_host::prelude::*;
use gait_runtime::imitate::flow::downsample_flow;
use gait_runtime::imitate::{apply_step, camera_flow, step_between, step_from_flow, CameraStep, FeatureRenderer, Style, StyleModel};
use gait_runtime::imitate::{FEATURE_HEIGHT, FEATURE_WIDTH, FLOW_CHANNEL, RENDER_SCALE};
use gait_runtime::plan::{judge_path, plan_follow, FollowRequest};

/// Arguments of `gait bench imitate`.
#[derive(Args)]
pub struct ImitateBenchArgs {
    /// The style model folder (default: the built-in model).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Held-out scenes, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "builtin:apartment?seed=1,builtin:apartment?seed=2")]
    scenes: Vec<String>,
    /// Seeded walks per scene.
    #[arg(long, default_value_t = 2)]
    walks: usize,
    /// Length of each reference, seconds.
    #[arg(long, default_value_t = 8.0)]
    duration: f32,
    /// Seed of the walks and operators (the training set's generator used 0 by default).
    #[arg(long, default_value_t = 1000)]
    seed: u64,
    /// Steps between evaluated windows.
    #[arg(long, default_value_t = 4)]
    stride: usize,
    /// Skip the closed-loop shots.
    #[arg(long)]
    no_rollouts: bool,
}

#[derive(Default, Clone)]
struct Acc {
    n: f64,
    sum: f64,
}

impl Acc {
    fn add(&mut self, v: f64) {
        self.n += 1.0;
        self.sum += v;
    }
    fn mean(&self) -> f64 {
        if self.n > 0.0 {
            self.sum / self.n
        } else {
            f64::NAN
        }
    }
}

/// Per style: AEE of [network, network step through the geometry, parametric, constant
/// velocity, last flow repeated, follow]; step position and
/// angle errors of [network flow, network regressed, parametric, constant velocity,
/// follow]; closed-loop framing error and jerk of [imitate, parametric, follow,
/// reference]; recognition hits.
#[derive(Default, Clone)]
struct Row {
    references: usize,
    windows: usize,
    aee: [Acc; 6],
    pos_cm: [Acc; 5],
    ang_deg: [Acc; 5],
    framing: [Acc; 4],
    jerk: [Acc; 4],
    recognized: Acc,
    recognized_shots: [Acc; 2],
}

fn aee(a: &[[f32; 2]], b: &[[f32; 2]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| f64::from(((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt())).sum::<f64>() / a.len() as f64
}

/// Mean distance between two camera paths over their common frames, meters.
fn path_distance(a: &[Pose5], b: &[Pose5]) -> f64 {
    let n = a.len().min(b.len()).max(1);
    a.iter().zip(b).map(|(p, q)| f64::from(p.position.distance(q.position))).sum::<f64>() / n as f64
}

fn step_errors(got: &CameraStep, want: &CameraStep) -> (f64, f64) {
    let d = glam::Vec3::new(got[0] - want[0], got[1] - want[1], got[2] - want[2]).length();
    let wrap = |a: f32| (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
    let ang = (wrap(got[3] - want[3]).powi(2) + (got[4] - want[4]).powi(2)).sqrt();
    (f64::from(d) * 100.0, f64::from(ang.to_degrees()))
}

fn flow_at(features: &gait_runtime::imitate::FeatureSequence, i: usize) -> Vec<[f32; 2]> {
    let plane = FEATURE_WIDTH * FEATURE_HEIGHT;
    let s = features.step(i);
    (0..plane).map(|p| [s[FLOW_CHANNEL * plane + p], s[(FLOW_CHANNEL + 1) * plane + p]]).collect()
}

pub fn run(args: ImitateBenchArgs) -> anyhow::Result<()> {
    let model = style_model(args.model.as_deref())?;
    let manifest = model.manifest().clone();
    let (m, n) = (manifest.past_steps, manifest.future_steps);
    let styles: Vec<Style> = manifest.styles.clone();
    let spec = ReferenceSetSpec { train_scenes: args.scenes.clone(), holdout_scenes: vec![], styles: styles.clone(), walks_per_scene: args.walks, duration_s: args.duration, seed: args.seed };
    let fine = FeatureRenderer { vertical_fov: gait_runtime::render::DEFAULT_VERTICAL_FOV }.fine_grid();
    let mut rows: Vec<Row> = vec![Row::default(); styles.len()];
    let started = std::time::Instant::now();
    println!("model {} ({} styles, M = {m}, N = {n}); held-out scenes {}; {} walk(s) each, {} s references, seed {}", model.path().display(), styles.len(), args.scenes.join(", "), args.walks, args.duration, args.seed);
    for scene in &args.scenes {
        for w in 0..args.walks {
            let walk_seed = args.seed.wrapping_mul(7919).wrapping_add(w as u64);
            let host = scene_with_walk(scene, walk_seed)?;
            let (refs, skipped) = shoot_references(&host, &spec, "holdout", walk_seed, 0)?;
            for s in skipped {
                eprintln!("note: skipped {s}");
            }
            let subject = host.subject(None)?.clone();
            let world = host.stage().collision();
            // The follow controller over the same subject clock.
            let follow_request = FollowRequest { duration_s: args.duration, ..FollowRequest::new(ShotMode::Follow, &subject) };
            let follow = plan_follow(world, &subject, &follow_request).ok();
            // Closed-loop shots of the walk, with and without the path assist, by style.
            let mut made_shots: [Vec<(usize, Vec<Pose5>)>; 2] = [Vec::new(), Vec::new()];
            for r in &refs {
                let Some(shot) = &r.shot else { continue };
                let row_index = styles.iter().position(|s| *s == r.record.style).unwrap_or(0);
                let follow_steps: Option<Vec<Pose5>> = follow.as_ref().map(|f| f.frames.iter().step_by(shot.stride()).copied().collect());
                evaluate_reference(&model, r, follow_steps.as_deref(), &fine, m, n, args.stride.max(1), &mut rows[row_index])?;
                if args.no_rollouts {
                    continue;
                }
                // Closed loop: the learned style, the parametric mode, the follow
                // controller and the reference itself, judged alike.
                let row = &mut rows[row_index];
                let spec = ImitateSpec { duration_s: Some(args.duration), ..ImitateSpec::new(r.record.style) };
                let made = host.imitate(&spec, &model)?;
                made_shots[0].push((row_index, made.shot.frames.clone()));
                let alone = host.imitate(&ImitateSpec { path_assist: Some(0.0), ..spec.clone() }, &model)?;
                made_shots[1].push((row_index, alone.shot.frames));
                let request = &shot.request;
                let parametric = made.request.parametric(&subject);
                let shots = [
                    Some(made.shot.metrics),
                    plan_follow(world, &subject, &parametric).ok().map(|s| s.metrics),
                    follow.as_ref().map(|s| s.metrics),
                    Some(judge_path(world, &subject, request, shot.frames.clone(), shot.times_s.clone(), 0.0).metrics),
                ];
                for (k, metrics) in shots.iter().enumerate() {
                    if let Some(mt) = metrics {
                        row.framing[k].add(f64::from(mt.framing_error_mean));
                        row.jerk[k].add(f64::from(mt.jerk_mean));
                    }
                }
            }
            let references: Vec<(usize, &[Pose5])> = refs.iter().filter_map(|r| Some((styles.iter().position(|s| *s == r.record.style)?, r.shot.as_ref()?.frames.as_slice()))).collect();
            for (k, made) in made_shots.iter().enumerate() {
                for (style, frames) in made {
                    let nearest = references.iter().min_by(|a, b| path_distance(frames, a.1).total_cmp(&path_distance(frames, b.1))).map(|r| r.0);
                    rows[*style].recognized_shots[k].add(if nearest == Some(*style) { 1.0 } else { 0.0 });
                }
            }
        }
    }
    println!("{} references evaluated in {:.1} s", rows.iter().map(|r| r.references).sum::<usize>(), started.elapsed().as_secs_f64());
    println!();
    println!("| style | refs / windows | AEE network | AEE network step | AEE parametric | AEE const. velocity | AEE last flow | AEE follow | step error network (flow / regressed) | step error parametric | step error const. velocity | step error follow | framing error imitate / parametric / follow / reference | jerk imitate / parametric / follow / reference | recognized (windows) | recognized (shots / network alone) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (style, r) in styles.iter().zip(&rows) {
        let se = |k: usize| format!("{:.1} cm {:.2}°", r.pos_cm[k].mean(), r.ang_deg[k].mean());
        let four = |a: &[Acc; 4], p: usize| a.iter().map(|x| format!("{:.*}", p, x.mean())).collect::<Vec<_>>().join(" / ");
        println!(
            "| {} | {} / {} | {} | {} / {} | {} | {} | {} | {} | {} | {} | {} |",
            style.name(),
            r.references,
            r.windows,
            r.aee.iter().map(|a| format!("{:.3}", a.mean())).collect::<Vec<_>>().join(" | "),
            se(0),
            se(1),
            se(2),
            se(3),
            se(4),
            four(&r.framing, 4),
            four(&r.jerk, 1),
            if styles.len() > 1 { format!("{:.0} %", 100.0 * r.recognized.mean()) } else { "–".into() },
            r.recognized_shots.iter().map(|a| format!("{:.0} %", 100.0 * a.mean())).collect::<Vec<_>>().join(" / ")
        );
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn evaluate_reference(model: &StyleModel, r: &GeneratedReference, follow: Option<&[Pose5]>, fine: &gait_runtime::imitate::PixelGrid, m: usize, n: usize, stride: usize, row: &mut Row) -> anyhow::Result<()> {
    let Some(shot) = &r.shot else { return Ok(()) };
    let poses = &r.poses;
    let plan = shot.plan_steps();
    let t = r.features.steps;
    if t < m + n {
        return Ok(());
    }
    row.references += 1;
    let styles = &model.manifest().styles;
    let own = styles.iter().position(|s| *s == r.record.style).unwrap_or(0);
    let windows: Vec<usize> = (0..=t - m - n).step_by(stride).collect();
    let per = m * r.features.step(0).len();
    let mut past = Vec::with_capacity(windows.len() * per);
    for &s in &windows {
        for i in s..s + m {
            past.extend_from_slice(r.features.step(i));
        }
    }
    let prediction = model.predict(&past, &vec![own; windows.len()])?;
    // Recognition: every style column on every window.
    let recognition = if styles.len() > 1 {
        let mut all_past = Vec::with_capacity(styles.len() * past.len());
        let mut cols = Vec::new();
        for c in 0..styles.len() {
            all_past.extend_from_slice(&past);
            cols.extend(std::iter::repeat_n(c, windows.len()));
        }
        Some(model.predict(&all_past, &cols)?)
    } else {
        None
    };
    let baseline_flow = |i: usize, step: &CameraStep| downsample_flow(fine, &camera_flow(fine, &r.features.depths[i], &poses[i], &apply_step(&poses[i], step)), RENDER_SCALE);
    for (b, &s) in windows.iter().enumerate() {
        row.windows += 1;
        // The last observed step (none with a single past step).
        let cv = step_between(&poses[(s + m).saturating_sub(2)], &poses[s + m - 1]);
        let last_flow = flow_at(&r.features, s + m - 1);
        let mut best = (f64::INFINITY, usize::MAX);
        for k in 0..n {
            let j = s + m + k; // the predicted step: from j - 1 to j
            let truth = flow_at(&r.features, j);
            let truth_step = step_between(&poses[j - 1], &poses[j]);
            let predicted = prediction.flow_field(b, k);
            row.aee[0].add(aee(&predicted, &truth));
            let regressed = prediction.steps[b * n + k];
            let from_flow = step_from_flow(fine, &r.features.depths[j - 1], RENDER_SCALE, &predicted, &poses[j - 1], regressed);
            row.aee[1].add(aee(&baseline_flow(j - 1, &from_flow), &truth));
            let param_step = step_between(&plan[j - 1], &plan[j]);
            row.aee[2].add(aee(&baseline_flow(j - 1, &param_step), &truth));
            row.aee[3].add(aee(&baseline_flow(j - 1, &cv), &truth));
            row.aee[4].add(aee(&last_flow, &truth));
            let follow_step = follow.filter(|f| j < f.len()).map(|f| step_between(&f[j - 1], &f[j]));
            if let Some(fs) = &follow_step {
                row.aee[5].add(aee(&baseline_flow(j - 1, fs), &truth));
            }
            for (slot, step) in [(0usize, Some(from_flow)), (1, Some(regressed)), (2, Some(param_step)), (3, Some(cv)), (4, follow_step)] {
                if let Some(step) = step {
                    let (p, a) = step_errors(&step, &truth_step);
                    row.pos_cm[slot].add(p);
                    row.ang_deg[slot].add(a);
                }
            }
        }
        if let Some(rec) = &recognition {
            for c in 0..styles.len() {
                let item = c * windows.len() + b;
                let e: f64 = (0..n).map(|k| aee(&rec.flow_field(item, k), &flow_at(&r.features, s + m + k))).sum();
                if e < best.0 {
                    best = (e, c);
                }
            }
            row.recognized.add(if best.1 == own { 1.0 } else { 0.0 });
        }
    }
    Ok(())
}
