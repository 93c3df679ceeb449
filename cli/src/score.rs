//! `gait score`: what the judge thinks of given views, with every term.

use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::Args;
use gait_host::{HostScene, SceneOptions};
use gait_runtime::Pose5;
use serde_json::json;

use crate::render::parse_pose_option;

/// Largest `--poses` file read, bytes.
const MAX_POSES_BYTES: u64 = 16 << 20;

/// Arguments of `gait score`.
#[derive(Args)]
pub struct ScoreArgs {
    /// Scene: a .gltf/.glb/.usd[a|c|z] path or `builtin:NAME[?seed=N]`.
    #[arg(long)]
    scene: String,
    #[command(flatten)]
    load: crate::scene::LoadArgs,
    /// Camera pose `x,y,z,yaw,pitch`: meters and DEGREES, as `gait render`. Repeatable.
    #[arg(long, allow_hyphen_values = true, required_unless_present = "poses")]
    pose: Vec<String>,
    /// A JSON file holding a list of `[x, y, z, yaw, pitch]` (meters, degrees).
    #[arg(long, conflicts_with = "pose")]
    poses: Option<PathBuf>,
    /// Side in pixels of the scored views (GAIT's aesthetic size: 240; 16..=4096).
    #[arg(long, default_value_t = 240)]
    size: u32,
    /// Role overrides: {"structure": [names], "subject": [names]} (mesh name, label or id:N).
    #[arg(long)]
    roles: Option<PathBuf>,
    /// Print a JSON list, one object per pose with its `pose`, `score` and `terms`.
    #[arg(long)]
    json: bool,
}

fn read_poses(path: &PathBuf) -> anyhow::Result<Vec<Pose5>> {
    use std::io::Read;
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_POSES_BYTES + 1).read_to_string(&mut text))
        .with_context(|| format!("--poses {}", path.display()))?;
    if text.len() as u64 > MAX_POSES_BYTES {
        bail!("--poses {}: larger than {MAX_POSES_BYTES} bytes", path.display());
    }
    let list: Vec<[f32; 5]> = serde_json::from_str(&text).with_context(|| format!("--poses {}: expected a JSON list of [x, y, z, yaw, pitch] (meters, degrees)", path.display()))?;
    list.iter()
        .enumerate()
        .map(|(i, v)| {
            if !v.iter().all(|x| x.is_finite()) {
                bail!("--poses {}: pose {i} {v:?} is not finite", path.display());
            }
            Ok(Pose5::new(glam::Vec3::new(v[0], v[1], v[2]), v[3].to_radians(), v[4].to_radians()))
        })
        .collect()
}

pub fn run(args: ScoreArgs) -> anyhow::Result<()> {
    let poses = match &args.poses {
        Some(path) => read_poses(path)?,
        None => args.pose.iter().map(|p| parse_pose_option("--pose", p)).collect::<anyhow::Result<_>>()?,
    };
    // The judge of the scene's kind, as the planners and the reward use it.
    let options = SceneOptions { aesthetic_size: args.size, ..args.load.scene_options(args.roles.as_deref())? };
    let host = HostScene::load(&args.scene, &options)?;
    let mut out = Vec::with_capacity(poses.len());
    for chunk in poses.chunks(64) {
        for (pose, (score, terms)) in chunk.iter().zip(host.stage().explain_poses(chunk, args.size)?) {
            out.push((*pose, score, terms));
        }
    }
    if args.json {
        let list: Vec<_> = out
            .iter()
            .map(|(p, score, terms)| {
                let [x, y, z, yaw, pitch] = p.to_array();
                json!({ "pose": [x, y, z, yaw.to_degrees(), pitch.to_degrees()], "score": score, "terms": terms })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(());
    }
    for (p, score, terms) in &out {
        let [x, y, z, yaw, pitch] = p.to_array();
        println!("pose {x:.3},{y:.3},{z:.3},{:.1},{:.1} (m, deg)  score {score:.4}", yaw.to_degrees(), pitch.to_degrees());
        let line: Vec<String> = terms.as_object().into_iter().flatten().map(|(k, v)| format!("{k} {}", v.as_f64().map_or_else(|| v.to_string(), |f| format!("{f:.3}")))).collect();
        println!("  {}", line.join("  "));
    }
    Ok(())
}
