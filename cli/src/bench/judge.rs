//! `gait bench judge`: the judge against views labelled by eye
//! (tests/data/judged_views.jsonl; docs/architecture.md § Judge).

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::Args;
use gait_runtime::aesthetics::{CompositionModel, CompositionTerms, CompositionWeights, View};
use gait_runtime::render::{Outputs, RenderSettings, Renderer};
use gait_runtime::Pose5;
use glam::Vec3;

/// Arguments of `gait bench judge`.
#[derive(Args)]
pub struct JudgeBenchArgs {
    /// The labelled views: one JSON object a line with `scene`, `pose` [x, y, z, yaw,
    /// pitch] (meters, degrees), `label` (1 bad, 2 acceptable, 3 good) and `split`
    /// ("tune" or "holdout").
    #[arg(long, default_value = "tests/data/judged_views.jsonl")]
    labels: PathBuf,
    /// Side in pixels of the scored views.
    #[arg(long, default_value_t = 240)]
    size: u32,
    /// Also print each term's own pairwise agreement per split.
    #[arg(long)]
    terms: bool,
    /// Write every view's label, split, score and terms to this JSONL file (for fitting
    /// weights on the tuning split).
    #[arg(long)]
    dump: Option<PathBuf>,
}

#[derive(serde::Deserialize)]
struct Labelled {
    scene: String,
    pose: [f32; 5],
    label: u8,
    split: String,
}

/// One scored view: its label, the judge's score and terms.
struct Judged {
    label: u8,
    split: String,
    score: f32,
    terms: CompositionTerms,
}

/// Share of differently-labelled pairs the scores order the same way (score ties count
/// half); `None` without such pairs.
pub fn pairwise_agreement(labels: &[u8], scores: &[f32]) -> Option<f64> {
    let (mut agree, mut pairs) = (0.0f64, 0u64);
    for i in 0..labels.len() {
        for j in i + 1..labels.len() {
            if labels[i] == labels[j] {
                continue;
            }
            pairs += 1;
            let (hi, lo) = if labels[i] > labels[j] { (i, j) } else { (j, i) };
            agree += match scores[hi].partial_cmp(&scores[lo]) {
                Some(std::cmp::Ordering::Greater) => 1.0,
                Some(std::cmp::Ordering::Equal) => 0.5,
                _ => 0.0,
            };
        }
    }
    (pairs > 0).then(|| agree / pairs as f64)
}

/// Ranks from 1, ties given their average rank.
fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut r = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman's ρ: the Pearson correlation of the (tie-averaged) ranks; `None` when either
/// side is constant.
pub fn spearman(a: &[f64], b: &[f64]) -> Option<f64> {
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let cov: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = ra.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = rb.iter().map(|y| (y - mb).powi(2)).sum();
    (va > 0.0 && vb > 0.0).then(|| cov / (va * vb).sqrt())
}

fn median(mut v: Vec<f32>) -> Option<f32> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f32::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 })
}

fn fmt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |x| format!("{x:.3}"))
}

fn report_row(name: &str, views: &[&Judged]) {
    let labels: Vec<u8> = views.iter().map(|v| v.label).collect();
    let scores: Vec<f32> = views.iter().map(|v| v.score).collect();
    let l64: Vec<f64> = labels.iter().map(|&l| l as f64).collect();
    let s64: Vec<f64> = scores.iter().map(|&s| s as f64).collect();
    let med = median(scores.clone()).unwrap_or(0.0);
    let top: Vec<usize> = (0..views.len()).filter(|&i| scores[i] >= med).collect();
    let tl: Vec<u8> = top.iter().map(|&i| labels[i]).collect();
    let ts: Vec<f32> = top.iter().map(|&i| scores[i]).collect();
    let (tl64, ts64): (Vec<f64>, Vec<f64>) = top.iter().map(|&i| (labels[i] as f64, scores[i] as f64)).unzip();
    let median3 = median(views.iter().filter(|v| v.label == 3).map(|v| v.score).collect());
    let bad_above = median3.map_or(0, |m| views.iter().filter(|v| v.label == 1 && v.score > m).count());
    let count = |l: u8| labels.iter().filter(|&&x| x == l).count();
    println!(
        "| {name} | {} | {}/{}/{} | {} | {} | {} | {} | {} | {} |",
        views.len(),
        count(1),
        count(2),
        count(3),
        fmt(pairwise_agreement(&labels, &scores)),
        fmt(spearman(&l64, &s64)),
        fmt(pairwise_agreement(&tl, &ts)),
        fmt(spearman(&tl64, &ts64)),
        median3.map_or_else(|| "-".into(), |m| format!("{m:.3}")),
        bad_above,
    );
}

pub fn run(args: JudgeBenchArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&args.labels).with_context(|| format!("--labels {}", args.labels.display()))?;
    let mut by_scene: BTreeMap<String, Vec<Labelled>> = BTreeMap::new();
    for (n, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let v: Labelled = serde_json::from_str(line).with_context(|| format!("{} line {}", args.labels.display(), n + 1))?;
        if !(1..=3).contains(&v.label) || !v.pose.iter().all(|x| x.is_finite()) {
            bail!("{} line {}: label must be 1, 2 or 3 and the pose finite", args.labels.display(), n + 1);
        }
        by_scene.entry(v.scene.clone()).or_default().push(v);
    }
    let settings = RenderSettings::square(args.size, Outputs { color: true, depth: true, ids: true });
    let mut judged = Vec::new();
    for (spec, views) in &by_scene {
        let scene = gait_importers::load_scene(spec).with_context(|| format!("cannot load scene {spec}"))?;
        let model = CompositionModel::for_scene(&scene, CompositionWeights::default());
        let renderer = Renderer::new(&scene).with_context(|| format!("cannot upload scene {spec}"))?;
        let poses: Vec<Pose5> = views.iter().map(|v| Pose5::new(Vec3::new(v.pose[0], v.pose[1], v.pose[2]), v.pose[3].to_radians(), v.pose[4].to_radians())).collect();
        for (chunk, labelled) in poses.chunks(64).zip(views.chunks(64)) {
            let r = renderer.render(chunk, &settings)?;
            for (i, (pose, l)) in chunk.iter().zip(labelled).enumerate() {
                let view = View::of(&r, i, pose.pitch);
                let terms = model.terms(&view);
                judged.push(Judged { label: l.label, split: l.split.clone(), score: model.combine(&terms), terms });
            }
        }
    }
    if let Some(path) = &args.dump {
        let lines: Vec<String> = judged.iter().map(|v| serde_json::json!({ "label": v.label, "split": v.split, "score": v.score, "terms": v.terms }).to_string()).collect();
        std::fs::write(path, lines.join("\n") + "\n").with_context(|| format!("--dump {}", path.display()))?;
    }
    println!("judge vs {} views labelled by eye ({}), scored at {} px", judged.len(), args.labels.display(), args.size);
    println!();
    println!("| split | views | labels 1/2/3 | pairwise | Spearman ρ | pairwise, top half | ρ, top half | median score of 3s | 1s above it |");
    println!("| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |");
    let splits = ["tune", "holdout"];
    for split in splits {
        report_row(split, &judged.iter().filter(|v| v.split == split).collect::<Vec<_>>());
    }
    report_row("all", &judged.iter().collect::<Vec<_>>());
    if args.terms {
        println!();
        println!("each term alone, pairwise agreement:");
        println!();
        let names: Vec<String> = serde_json::to_value(judged[0].terms)?.as_object().map(|o| o.keys().cloned().collect()).unwrap_or_default();
        println!("| term | {} |", splits.join(" | "));
        println!("| --- |{}", " ---: |".repeat(splits.len()));
        for name in names {
            let mut row = format!("| {name} |");
            for split in splits {
                let vs: Vec<&Judged> = judged.iter().filter(|v| v.split == split).collect();
                let labels: Vec<u8> = vs.iter().map(|v| v.label).collect();
                let values: Vec<f32> = vs.iter().map(|v| serde_json::to_value(v.terms).ok().and_then(|t| t[&name].as_f64()).unwrap_or(0.0) as f32).collect();
                row.push_str(&format!(" {} |", fmt(pairwise_agreement(&labels, &values))));
            }
            println!("{row}");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agreement_and_spearman_by_hand() {
        // Labels 1, 2, 3 with scores in order: every pair agrees; reversed: none.
        assert_eq!(pairwise_agreement(&[1, 2, 3], &[0.1, 0.5, 0.9]), Some(1.0));
        assert_eq!(pairwise_agreement(&[1, 2, 3], &[0.9, 0.5, 0.1]), Some(0.0));
        // One tie between differently-labelled views counts half: (1 + 0.5 + 1) / 3.
        assert!((pairwise_agreement(&[1, 2, 3], &[0.5, 0.5, 0.9]).unwrap() - 2.5 / 3.0).abs() < 1e-12);
        assert_eq!(pairwise_agreement(&[2, 2], &[0.1, 0.2]), None);
        assert!((spearman(&[1.0, 2.0, 3.0], &[10.0, 20.0, 30.0]).unwrap() - 1.0).abs() < 1e-12);
        assert!((spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]).unwrap() + 1.0).abs() < 1e-12);
        assert_eq!(ranks(&[5.0, 1.0, 5.0]), vec![2.5, 1.0, 2.5]);
    }
}
