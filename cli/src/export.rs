//! `gait tour --out DIR` and `gait shots --out DIR`: every export of a result in one
//! folder (the file list is in the README).
//!
//! The folder must be new, empty, or hold an earlier export of ours (its
//! `gait-export.json`), unless `--force`; files are replaced by rename (a symlink at a
//! destination is replaced, not followed), and numbered images an earlier, longer export
//! left are removed (docs/architecture.md § Hardening).

use std::path::{Path, PathBuf};

use anyhow::Context;
use gait_importers::gltf::camera_glb;
use gait_importers::usd::camera_layer::{tour_camera_layer, CameraLayerOptions};
use gait_runtime::env::{EnvConfig, EnvScene};
use gait_runtime::export::{self, contact_sheet, top_down_map, write_atomic, write_png, ExportFolder, MapOptions, Mp4Outcome, SheetCell};
use gait_runtime::plan::{Shot, Tour};
use gait_runtime::render::{Outputs, RenderSettings, Views};
use gait_runtime::{Pose5, Scene};

use crate::progress;

/// What to write besides the JSON.
pub struct TourExportOptions {
    /// Side in pixels of the dense frames; 0 skips the frames and the MP4.
    pub frame_size: u32,
    /// Write into a non-empty folder that holds no earlier export of ours.
    pub force: bool,
}

/// Writes each view to `dir/PREFIX_NN.png`, after removing the `PREFIX_NN.png` an
/// earlier export left there.
fn write_views(views: &Views, dir: &Path, prefix: &str) -> anyhow::Result<()> {
    export::prepare_subdir(dir)?;
    export::clear_numbered(dir, prefix, "png")?;
    for i in 0..views.count {
        let rgb = views.rgb_of(i).unwrap_or(&[]).to_vec();
        let image = image::RgbImage::from_raw(views.width, views.height, rgb).context("the renderer returned a short buffer")?;
        write_png(&dir.join(format!("{prefix}_{i:02}.png")), &image)?;
    }
    Ok(())
}

fn render(env_scene: &EnvScene, poses: &[Pose5], size: u32) -> anyhow::Result<Views> {
    Ok(env_scene.renderer().render(poses, &RenderSettings::square(size, Outputs::COLOR))?)
}

fn sheet_cells<'a>(views: &'a Views, captions: &'a [String]) -> Vec<SheetCell<'a>> {
    captions.iter().enumerate().map(|(i, caption)| SheetCell { rgb: views.rgb_of(i).unwrap_or(&[]), width: views.width, height: views.height, caption }).collect()
}

/// The stage frame of the camera layer: a USD scene's own axes and units, else +Y-up
/// meters.
fn camera_layer_options(scene_spec: &str) -> anyhow::Result<CameraLayerOptions> {
    let path = Path::new(scene_spec);
    let is_usd = path.extension().and_then(|e| e.to_str()).is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "usd" | "usda" | "usdc" | "usdz"));
    let mut options = if is_usd { CameraLayerOptions::for_stage(&gait_importers::usd::read_stage_units(path)?) } else { CameraLayerOptions::default() };
    options.doc = format!("GAIT camera tour of {scene_spec}; sublayer it over the scene.");
    Ok(options)
}

/// Writes the tour folder and returns the files written, for the summary.
pub fn write_tour(dir: &Path, scene_spec: &str, scene: &Scene, env_scene: &EnvScene, config: &EnvConfig, tour: &Tour, options: &TourExportOptions) -> anyhow::Result<Vec<PathBuf>> {
    let folder = export::prepare_export_dir(dir, "tour", options.force)?;
    let mut written = Vec::new();
    let domain = env_scene.domain();

    let path = dir.join("tour.json");
    let document = export::tour_document(scene_spec, &scene.fingerprint(), &domain, config, tour);
    write_atomic(&path, serde_json::to_string_pretty(&document)?.as_bytes())?;
    written.push(path);

    let path = dir.join("tour.usda");
    let layer = tour_camera_layer(tour, &camera_layer_options(scene_spec)?).with_context(|| format!("cannot write {}", path.display()))?;
    write_atomic(&path, layer.as_bytes())?;
    written.push(path);

    let path = dir.join("tour.glb");
    write_atomic(&path, &camera_glb(&tour.frames, tour.fps, None))?;
    written.push(path);

    let keyframes = render(env_scene, &tour.keyframe_poses(), config.aesthetic_size)?;
    let kdir = dir.join("keyframes");
    write_views(&keyframes, &kdir, "keyframe")?;
    written.push(kdir);
    let captions: Vec<String> = tour
        .keyframes
        .iter()
        .enumerate()
        .map(|(k, kf)| match kf.reward {
            Some(r) => format!("{k:02} A {:.3} r {r:+.3}{}", kf.aesthetic, if kf.invalid.is_some() { " X" } else { "" }),
            None => format!("{k:02} A {:.3} start", kf.aesthetic),
        })
        .collect();
    let title = format!("{scene_spec}  return {:.3}  ({:?})", tour.total_return, tour.source);
    let path = dir.join("contact_sheet.png");
    write_png(&path, &contact_sheet(&title, &sheet_cells(&keyframes, &captions), 4))?;
    written.push(path);

    let path = dir.join("map.png");
    write_png(&path, &top_down_map(scene, &domain, tour, &MapOptions::default()))?;
    written.push(path);

    let fdir = dir.join("frames");
    let mp4 = dir.join("tour.mp4");
    if folder == ExportFolder::Previous {
        // What an earlier export wrote and this one may not write again (no frames, or
        // no ffmpeg) must not stay behind, describing another tour.
        export::clear_numbered(&fdir, "frame", "png")?;
        remove_if_present(&mp4)?;
    }
    if options.frame_size > 0 {
        export::prepare_subdir(&fdir)?;
        let bar = progress::bar("frames", tour.frames.len() as u64);
        let files = export::render_frames(env_scene.renderer(), &tour.frames, options.frame_size, &fdir, &mut |done, _| bar.set_position(done as u64))?;
        bar.finish_and_clear();
        written.push(fdir.clone());
        match export::encode_mp4(&fdir, files.len(), tour.fps, &mp4)? {
            Mp4Outcome::Written { .. } => written.push(mp4),
            Mp4Outcome::NoFfmpeg => eprintln!("note: ffmpeg is not on PATH; no tour.mp4 (the frames are in {})", fdir.display()),
        }
    }
    export::finish_export_dir(dir, "tour", &written)?;
    Ok(written)
}

/// Removes the file (or symlink) `path` if there is one.
fn remove_if_present(path: &Path) -> anyhow::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if !m.is_dir() => std::fs::remove_file(path).with_context(|| format!("cannot remove the earlier export's {}", path.display())),
        _ => Ok(()),
    }
}

/// Writes `shots.json`, `shots/shot_NN.png` and a contact sheet of the shots into `dir`
/// (new, empty, an earlier export of ours, or anything when `force`).
pub fn write_shots(dir: &Path, scene_spec: &str, env_scene: &EnvScene, size: u32, report: &serde_json::Value, shots: &[Shot], force: bool) -> anyhow::Result<Vec<PathBuf>> {
    let folder = export::prepare_export_dir(dir, "shots", force)?;
    let mut written = Vec::new();
    let path = dir.join("shots.json");
    write_atomic(&path, serde_json::to_string_pretty(report)?.as_bytes())?;
    written.push(path);
    let poses: Vec<Pose5> = shots.iter().map(|s| s.pose).collect();
    if poses.is_empty() {
        if folder == ExportFolder::Previous {
            export::clear_numbered(&dir.join("shots"), "shot", "png")?;
        }
        export::finish_export_dir(dir, "shots", &written)?;
        return Ok(written);
    }
    let views = render(env_scene, &poses, size)?;
    let sdir = dir.join("shots");
    write_views(&views, &sdir, "shot")?;
    written.push(sdir);
    let captions: Vec<String> = shots.iter().enumerate().map(|(i, s)| format!("{:02} A {:.3}", i + 1, s.score)).collect();
    let path = dir.join("contact_sheet.png");
    write_png(&path, &contact_sheet(&format!("{scene_spec}  {} shots", shots.len()), &sheet_cells(&views, &captions), 4.min(shots.len() as u32)))?;
    written.push(path);
    export::finish_export_dir(dir, "shots", &written)?;
    Ok(written)
}
