//! `gait follow`: a shot of a moving subject (follow, side, lead, orbit, dronie, rise,
//! reveal, lock-off), printed as a summary and written as exports.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use gait_host::export::FollowExportOptions;
use gait_host::prelude::*;
use gait_host::subject::read_path_file;
use gait_runtime::aesthetics::framing::FramingAnchor;

use crate::progress;

fn parse_mode(s: &str) -> Result<ShotMode, String> {
    ShotMode::from_name(s).ok_or_else(|| format!("unknown mode {s:?} (follow, side, lead, orbit, dronie, rise, reveal or lock-off)"))
}

pub fn parse_gait(s: &str) -> Result<Gait, String> {
    Gait::from_name(s).ok_or_else(|| format!("unknown figure motion {s:?} (walk, jog, turn or stretch)"))
}

/// Floor points of `--figure-path`.
#[derive(Clone, Debug)]
struct FloorPath(Vec<[f32; 3]>);

/// `x,z;x,z;…` floor points in meters (y = 0) or `x,y,z;…`.
fn parse_points(s: &str) -> Result<FloorPath, String> {
    s.split(';')
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            let v: Vec<f32> = p.split(',').map(|x| x.trim().parse::<f32>().map_err(|e| format!("{x:?}: {e}"))).collect::<Result<_, _>>()?;
            match v.as_slice() {
                [x, z] => Ok([*x, 0.0, *z]),
                [x, y, z] => Ok([*x, *y, *z]),
                _ => Err(format!("{p:?}: expected x,z or x,y,z (meters)")),
            }
        })
        .collect::<Result<Vec<_>, _>>()
        .map(FloorPath)
}

/// Arguments of `gait follow`.
#[derive(Args)]
pub struct FollowArgs {
    /// Scene: a .gltf/.glb/.usd[a|c|z] path or `builtin:NAME[?seed=N]`.
    #[arg(long)]
    scene: String,
    #[command(flatten)]
    load: crate::scene::LoadArgs,
    #[command(flatten)]
    subject: SubjectArgs,
    /// Shot mode: follow, side, lead, orbit, dronie, rise, reveal or lock-off.
    #[arg(long, value_parser = parse_mode, default_value = "follow")]
    mode: ShotMode,
    /// Camera distance from the subject in meters (default per mode: 3; dronie's end 4.5,
    /// rise 2.5, lock-off 4).
    #[arg(long)]
    distance: Option<f32>,
    /// Camera height above the subject's floor in meters (default 1.6; side 1.4, rise's
    /// start 0.5).
    #[arg(long)]
    height: Option<f32>,
    /// Side of the subject for side, orbit, rise and dronie shots: left or right.
    #[arg(long, default_value = "left", value_parser = ["left", "right"])]
    side: String,
    #[command(flatten)]
    timing: ShotTiming,
    /// Put the subject on a third line (behind its motion) instead of the center.
    #[arg(long)]
    thirds: bool,
    #[command(flatten)]
    output: ShotOutput,
}

pub fn run(args: FollowArgs) -> anyhow::Result<()> {
    let options = SceneOptions { subjects: args.subject.specs()?, ..args.load.scene_options(None)? };
    let host = HostScene::load(&args.scene, &options)?;
    let spec = FollowSpec {
        subject: args.subject.subject.clone(),
        mode: args.mode,
        distance_m: args.distance,
        height_m: args.height,
        side: if args.side == "right" { ShotSide::Right } else { ShotSide::Left },
        start_s: args.timing.start,
        duration_s: args.timing.duration,
        fps: args.timing.fps,
        vertical_fov: args.timing.vertical_fov(),
        anchor: if args.thirds { FramingAnchor::Thirds } else { FramingAnchor::Center },
        ..FollowSpec::default()
    };
    let shot = host.follow(&spec)?;
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&gait_host::export::follow_document(&host, &shot)?)?);
    } else {
        let m = &shot.metrics;
        println!("{} shot of {:?} in {}: {} frames at {} fps ({:.2} s from t = {:.2} s)", shot.request.mode.name(), shot.subject, host.source(), shot.frames.len(), shot.request.fps, shot.request.duration_s, shot.request.start_s);
        println!("framing error   mean {:.4}  p95 {:.4}  (fraction of the width)", m.framing_error_mean, m.framing_error_p95);
        println!("cut frames      {}    occluded frames {}  longest occlusion {:.2} s{}", m.cut_frames, m.occluded_frames, m.longest_occlusion_s, shot.revealed_at.map(|i| format!("  (revealed at frame {i})")).unwrap_or_default());
        println!("jerk            mean {:.2}  p95 {:.2} m/s^3   top speed {:.2} m/s", m.jerk_mean, m.jerk_p95, m.max_speed_mps);
        println!("clearance       scene {:.3} m  subject {:.3} m", m.min_clearance_m, m.min_subject_distance_m);
        println!("framing score   {:.3}   planned in {:.3} s", m.framing_score_mean, m.planning_s);
    }
    args.output.write(&host, &shot)?;
    Ok(())
}

/// Who a moving-subject shot films (`gait follow`, `gait imitate`): a subject of the
/// scene, the built-in figure added to it, or meshes moved along a path.
#[derive(Args)]
pub struct SubjectArgs {
    /// The subject to film, by name (an animated node of the file, a --subject-path
    /// subject, or `figure`). Default: the scene's only subject.
    #[arg(long)]
    pub subject: Option<String>,
    /// Add the built-in figure doing this: walk, jog, turn or stretch.
    #[arg(long, value_parser = parse_gait)]
    figure: Option<Gait>,
    /// The figure's floor path `x,z;x,z;…` (meters). Default: a walk across the scene's
    /// floor seeded by --path-seed.
    #[arg(long, requires = "figure", allow_hyphen_values = true, value_parser = parse_points)]
    figure_path: Option<FloorPath>,
    /// Seed of the figure's walk.
    #[arg(long, default_value_t = 0)]
    path_seed: u64,
    /// The figure's speed in m/s (default: walk 1.3, jog 2.6).
    #[arg(long, requires = "figure")]
    speed: Option<f32>,
    /// A JSON file moving scene meshes along a path: {"select": "car", "points":
    /// [[x,y,z],…], "times_s": […] or "speed_mps": 1.0}, or a list of them.
    #[arg(long)]
    subject_path: Option<PathBuf>,
}

impl SubjectArgs {
    /// The subjects to add to the scene.
    pub fn specs(&self) -> anyhow::Result<Vec<SubjectSpec>> {
        let mut subjects = Vec::new();
        if let Some(file) = &self.subject_path {
            subjects.extend(read_path_file(file)?.into_iter().map(SubjectSpec::Path));
        }
        if let Some(gait) = self.figure {
            subjects.push(SubjectSpec::Figure(FigureSpec { gait, path: self.figure_path.clone().map(|p| p.0), seed: self.path_seed, speed_mps: self.speed, ..FigureSpec::default() }));
        }
        Ok(subjects)
    }
}

/// When a moving-subject shot starts, how long it lasts and its lens (`gait follow`,
/// `gait imitate`).
#[derive(Args)]
pub struct ShotTiming {
    /// Subject clock time of the first frame, seconds.
    #[arg(long, default_value_t = 0.0)]
    pub start: f32,
    /// Shot length in seconds (default: the subject's motion, 2 to 10 s).
    #[arg(long)]
    pub duration: Option<f32>,
    /// Frames per second (default 24).
    #[arg(long)]
    pub fps: Option<f32>,
    /// Vertical field of view in DEGREES (default 60).
    #[arg(long)]
    fov: Option<f32>,
}

impl ShotTiming {
    /// `--fov` in radians, the host layer's unit.
    pub fn vertical_fov(&self) -> Option<f32> {
        self.fov.map(f32::to_radians)
    }
}

/// How a moving-subject shot is printed and exported (`gait follow`, `gait imitate`).
#[derive(Args)]
pub struct ShotOutput {
    /// Print the shot as JSON (the follow.json document) instead of a summary.
    #[arg(long)]
    pub json: bool,
    /// Write every export to this folder: follow.json, follow.usda, follow.glb,
    /// contact_sheet.png, frames/ and follow.mp4 (with ffmpeg on PATH).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Width in pixels of the frames written with --out (0: no frames, no MP4).
    #[arg(long, default_value_t = FollowExportOptions::default().frame_width)]
    pub frame_width: u32,
    /// Write --out into a non-empty folder that holds no earlier export.
    #[arg(long, requires = "out")]
    pub force: bool,
}

impl ShotOutput {
    /// Writes the exports of `shot` with --out (a progress bar on the terminal).
    pub fn write(&self, host: &HostScene, shot: &FollowShot) -> anyhow::Result<()> {
        let Some(dir) = &self.out else { return Ok(()) };
        let options = FollowExportOptions { frame_width: self.frame_width, force: self.force };
        let bar = progress::bar("frames", shot.frames.len() as u64);
        let written = gait_host::write_follow(dir, host, shot, &options, &mut |done, _| bar.set_position(done as u64)).with_context(|| format!("cannot export to {}", dir.display()))?;
        bar.finish_and_clear();
        if written.no_ffmpeg {
            eprintln!("note: ffmpeg is not on PATH: frames written, no follow.mp4");
        }
        if !self.json {
            println!("wrote {} files to {}", written.written.len(), dir.display());
        }
        Ok(())
    }
}
