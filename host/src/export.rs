//! File exports of a result, one folder each: [`write_tour`] (`tour.json`, `tour.usda`,
//! `tour.glb`, `keyframes/`, `contact_sheet.png`, `map.png`, `frames/`, `tour.mp4`) and
//! [`write_shots`] (`shots.json`, `shots/`, `contact_sheet.png`); the file list is in
//! docs/tours.md. Every front end that writes exports calls these, so the folders are alike.
//!
//! The folder must be new, empty, or hold an earlier export of ours (its
//! `gait-export.json`), unless forced; files are replaced by rename (a symlink at a
//! destination is replaced, not followed), and numbered images an earlier, longer export
//! left are removed (docs/architecture.md § Hardening). Nothing here prints: progress
//! goes to the caller's callback, and what a front end may want to say (no ffmpeg) is in
//! the returned [`TourExport`].

use std::error::Error;
use std::path::{Path, PathBuf};

use gait_importers::gltf::camera_glb;
use serde::{Deserialize, Serialize};
use gait_importers::usd::camera_layer::{follow_layer, tour_camera_layer, CameraLayerOptions};
use gait_runtime::env::{EnvConfig, EnvScene};
use gait_runtime::export::{self, contact_sheet, top_down_map, write_atomic, write_png, ExportFolder, MapOptions, Mp4Outcome, SheetCell, EXPORT_MARKER};
use gait_runtime::aesthetics::framing::{FrameFraming, FrameProjection};
use gait_runtime::plan::{FollowShot, Shot, Tour};
use gait_runtime::render::{Camera, Outputs, RenderSettings, Views};
use gait_runtime::Pose5;

use crate::error::{error_chain, HostError};
use crate::HostScene;

/// What [`write_tour`] writes besides the JSON, USD and glTF files and the images.
#[derive(Clone, Debug)]
pub struct TourExportOptions {
    /// Side in pixels of the dense frames; 0 skips the frames and the MP4. Default
    /// [`TourExportOptions::DEFAULT_FRAME_SIZE`].
    pub frame_size: u32,
    /// Write into a non-empty folder that holds no earlier export of ours. Default false.
    pub force: bool,
}

impl TourExportOptions {
    /// The dense frames' default side in pixels.
    pub const DEFAULT_FRAME_SIZE: u32 = 256;
}

impl Default for TourExportOptions {
    fn default() -> Self {
        Self { frame_size: Self::DEFAULT_FRAME_SIZE, force: false }
    }
}

/// The `shots.json` document of `shots` planned on `host` with `min_separation`
/// (normalized units), with the preset names when they are preset shots.
pub fn shots_report(host: &HostScene, min_separation: f32, shots: &[Shot], presets: &[&str]) -> serde_json::Value {
    let mut report = serde_json::json!({
        "scene": host.source(),
        "units": { "position": "m", "angles": "rad" },
        "min_separation": min_separation,
        "shots": shots,
    });
    if !presets.is_empty() {
        report["presets"] = serde_json::json!(presets);
    }
    report
}

/// What [`write_tour`] wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TourExport {
    /// The files and folders written, in order (the list the folder's marker holds).
    pub written: Vec<PathBuf>,
    /// The folder of the dense frames, when they were written (`frame_size` > 0).
    pub frames: Option<PathBuf>,
    /// The video, when it was written.
    pub mp4: Option<PathBuf>,
    /// The frames were written but `ffmpeg` is not on PATH, so there is no video; a
    /// front end may say so.
    pub no_ffmpeg: bool,
}

/// `e` and its sources on one line, less a leading `PATH: ` when `path` is the one the
/// message names already.
fn cause_text(path: &Path, e: &dyn Error) -> String {
    let chain = error_chain(e);
    match chain.strip_prefix(&format!("{}: ", path.display())) {
        Some(rest) => rest.to_string(),
        None => chain,
    }
}

/// Maps an error writing `path` to [`HostError::Export`] naming `path`.
fn at<E: Error>(path: &Path) -> impl FnOnce(E) -> HostError + '_ {
    move |e| HostError::export(path.display().to_string(), cause_text(path, &e))
}

/// The failure to prepare `dir` for an export of `kind` (`tour`, `shots`).
fn folder_error<'a, E: Error>(dir: &'a Path, kind: &str) -> impl FnOnce(E) -> HostError + 'a {
    let what = format!("the {kind} export to {}", dir.display());
    move |e| HostError::export(what, cause_text(dir, &e))
}

/// Writes each view to `dir/PREFIX_NN.png`, after removing the `PREFIX_NN.png` an
/// earlier export left there.
fn write_views(views: &Views, dir: &Path, prefix: &str) -> Result<(), HostError> {
    export::prepare_subdir(dir).map_err(at(dir))?;
    export::clear_numbered(dir, prefix, "png").map_err(at(dir))?;
    for i in 0..views.count {
        let path = dir.join(format!("{prefix}_{i:02}.png"));
        let rgb = views.rgb_of(i).unwrap_or(&[]).to_vec();
        let image = image::RgbImage::from_raw(views.width, views.height, rgb).ok_or_else(|| HostError::export(path.display().to_string(), "the renderer returned a short buffer"))?;
        write_png(&path, &image).map_err(at(&path))?;
    }
    Ok(())
}

/// Renders `poses` as square `size`-pixel color views for the images in `dir`
/// (`what`: `keyframes`, `shots`).
fn render(env_scene: &EnvScene, poses: &[Pose5], size: u32, dir: &Path, what: &str) -> Result<Views, HostError> {
    env_scene.renderer().render(poses, &RenderSettings::square(size, Outputs::COLOR)).map_err(|e| HostError::export(dir.display().to_string(), format!("cannot render the {what}: {}", error_chain(&e))))
}

fn sheet_cells<'a>(views: &'a Views, captions: &'a [String]) -> Vec<SheetCell<'a>> {
    captions.iter().enumerate().map(|(i, caption)| SheetCell { rgb: views.rgb_of(i).unwrap_or(&[]), width: views.width, height: views.height, caption }).collect()
}

/// The stage frame of the camera layer `path`: a USD scene's own axes and units, else
/// +Y-up meters.
fn camera_layer_options(scene_spec: &str, path: &Path) -> Result<CameraLayerOptions, HostError> {
    let scene_path = Path::new(scene_spec);
    let is_usd = scene_path.extension().and_then(|e| e.to_str()).is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "usd" | "usda" | "usdc" | "usdz"));
    let mut options = if is_usd {
        let units = gait_importers::usd::read_stage_units(scene_path).map_err(|e| HostError::export(path.display().to_string(), format!("cannot read the scene's axes and units: {}", error_chain(&e))))?;
        CameraLayerOptions::for_stage(&units)
    } else {
        CameraLayerOptions::default()
    };
    options.doc = format!("GAIT camera tour of {scene_spec}; sublayer it over the scene.");
    Ok(options)
}

/// Writes every export of `tour` (planned on `host` with the settings `config`, as
/// [`HostTour`](crate::HostTour) holds them) into the folder `dir` (created if missing;
/// new, empty, an earlier export of ours, or anything when `options.force`): `tour.json`
/// (the tour document, naming the scene by [`HostScene::source`]), `tour.usda`, `tour.glb`,
/// with a rig `rig.json` and `rig.csv` (the joints of every frame),
/// `keyframes/keyframe_NN.png`, `contact_sheet.png`, `map.png` (the rig drawn on it), and unless
/// `options.frame_size` is 0 `frames/frame_NNN.png` and `tour.mp4` (with `ffmpeg` on
/// PATH). Over an earlier export, its dense frames and video are removed first, so none
/// describe another tour.
///
/// `progress(done, total)` counts the dense frames rendered: called with 0 before the
/// first and after each batch. Returns what was written; an error names the file or
/// folder.
pub fn write_tour(dir: &Path, host: &HostScene, tour: &Tour, config: &EnvConfig, options: &TourExportOptions, progress: &mut dyn FnMut(usize, usize)) -> Result<TourExport, HostError> {
    let (scene_spec, scene, env_scene) = (host.source(), host.scene(), host.stage());
    let folder = export::prepare_export_dir(dir, "tour", options.force).map_err(folder_error(dir, "tour"))?;
    let mut out = TourExport::default();
    let domain = env_scene.domain();

    let path = dir.join("tour.json");
    let document = export::tour_document(scene_spec, &scene.fingerprint(), &domain, config, tour);
    let text = serde_json::to_string_pretty(&document).map_err(at(&path))?;
    write_atomic(&path, text.as_bytes()).map_err(at(&path))?;
    out.written.push(path);

    let path = dir.join("tour.usda");
    let layer = tour_camera_layer(tour, &camera_layer_options(scene_spec, &path)?).map_err(at(&path))?;
    write_atomic(&path, layer.as_bytes()).map_err(at(&path))?;
    out.written.push(path);

    let path = dir.join("tour.glb");
    write_atomic(&path, &camera_glb(&tour.frames, tour.fps, None)).map_err(at(&path))?;
    out.written.push(path);

    let (rig_json, rig_csv) = (dir.join("rig.json"), dir.join("rig.csv"));
    match &tour.rig {
        Some(track) => {
            let document = serde_json::json!({
                "format": "gait-rig-track",
                "version": 1,
                "units": { "joints": "per joint: rad (revolute, continuous) or m (prismatic)", "time": "s", "base": "x, y, z in m (+Y up), yaw in rad about +Y" },
                "fps": tour.fps,
                "frame_times": (0..track.frames.len()).map(|i| tour.frame_time(i)).collect::<Vec<f32>>(),
                "track": track,
            });
            let text = serde_json::to_string_pretty(&document).map_err(at(&rig_json))?;
            write_atomic(&rig_json, text.as_bytes()).map_err(at(&rig_json))?;
            write_atomic(&rig_csv, track.to_csv(tour.fps).as_bytes()).map_err(at(&rig_csv))?;
            out.written.push(rig_json);
            out.written.push(rig_csv);
        }
        None if folder == ExportFolder::Previous => {
            // An earlier export's joints belong to another tour.
            for path in [&rig_json, &rig_csv] {
                remove_if_present(path).map_err(|e| HostError::export(format!("the tour export to {}", dir.display()), format!("cannot remove the earlier export's {}: {e}", path.display())))?;
            }
        }
        None => {}
    }

    let kdir = dir.join("keyframes");
    let keyframes = render(env_scene, &tour.keyframe_poses(), config.aesthetic_size, &kdir, "keyframes")?;
    write_views(&keyframes, &kdir, "keyframe")?;
    out.written.push(kdir);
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
    write_png(&path, &contact_sheet(&title, &sheet_cells(&keyframes, &captions), 4)).map_err(at(&path))?;
    out.written.push(path);

    let path = dir.join("map.png");
    write_png(&path, &top_down_map(scene, &domain, tour, &MapOptions::default())).map_err(at(&path))?;
    out.written.push(path);

    let fdir = dir.join("frames");
    let mp4 = dir.join("tour.mp4");
    if folder == ExportFolder::Previous {
        // What an earlier export wrote and this one may not write again (no frames, or
        // no ffmpeg) must not stay behind, describing another tour.
        export::clear_numbered(&fdir, "frame", "png").map_err(at(&fdir))?;
        remove_if_present(&mp4).map_err(|e| HostError::export(format!("the tour export to {}", dir.display()), format!("cannot remove the earlier export's {}: {e}", mp4.display())))?;
    }
    if options.frame_size > 0 {
        export::prepare_subdir(&fdir).map_err(at(&fdir))?;
        progress(0, tour.frames.len());
        let files = export::render_frames(env_scene.renderer(), &tour.frames, options.frame_size, &fdir, progress).map_err(at(&fdir))?;
        out.written.push(fdir.clone());
        out.frames = Some(fdir.clone());
        match export::encode_mp4(&fdir, files.len(), tour.fps, &mp4).map_err(at(&mp4))? {
            Mp4Outcome::Written { .. } => {
                out.written.push(mp4.clone());
                out.mp4 = Some(mp4);
            }
            Mp4Outcome::NoFfmpeg => out.no_ffmpeg = true,
        }
    }
    let marker = dir.join(EXPORT_MARKER);
    export::finish_export_dir(dir, "tour", &out.written).map_err(at(&marker))?;
    Ok(out)
}

/// Removes the file (or symlink) `path` if there is one.
fn remove_if_present(path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if !m.is_dir() => std::fs::remove_file(path),
        _ => Ok(()),
    }
}

/// Writes `shots.json` (`report`, as the front end built it), `shots/shot_NN.png` (each
/// of `shots`, found on `host`, rendered at `size` pixels) and a contact sheet of the
/// shots captioned with [`HostScene::source`] into `dir` (created if missing; new, empty, an earlier export of ours,
/// or anything when `force`). With no shots only the JSON is written, and the images of
/// an earlier export are removed. Returns the files and folders written; an error names
/// the file or folder.
pub fn write_shots(dir: &Path, host: &HostScene, size: u32, report: &serde_json::Value, shots: &[Shot], force: bool) -> Result<Vec<PathBuf>, HostError> {
    let (scene_spec, env_scene) = (host.source(), host.stage());
    let folder = export::prepare_export_dir(dir, "shots", force).map_err(folder_error(dir, "shots"))?;
    let marker = dir.join(EXPORT_MARKER);
    let mut written = Vec::new();
    let path = dir.join("shots.json");
    let text = serde_json::to_string_pretty(report).map_err(at(&path))?;
    write_atomic(&path, text.as_bytes()).map_err(at(&path))?;
    written.push(path);
    let poses: Vec<Pose5> = shots.iter().map(|s| s.pose).collect();
    let sdir = dir.join("shots");
    if poses.is_empty() {
        if folder == ExportFolder::Previous {
            export::clear_numbered(&sdir, "shot", "png").map_err(at(&sdir))?;
        }
        export::finish_export_dir(dir, "shots", &written).map_err(at(&marker))?;
        return Ok(written);
    }
    let views = render(env_scene, &poses, size, &sdir, "shots")?;
    write_views(&views, &sdir, "shot")?;
    written.push(sdir);
    let captions: Vec<String> = shots.iter().enumerate().map(|(i, s)| format!("{:02} A {:.3}", i + 1, s.score)).collect();
    let path = dir.join("contact_sheet.png");
    write_png(&path, &contact_sheet(&format!("{scene_spec}  {} shots", shots.len()), &sheet_cells(&views, &captions), 4.min(shots.len() as u32))).map_err(at(&path))?;
    written.push(path);
    export::finish_export_dir(dir, "shots", &written).map_err(at(&marker))?;
    Ok(written)
}

/// What [`write_follow`] writes besides the JSON, USD and glTF files and the contact sheet.
#[derive(Clone, Debug)]
pub struct FollowExportOptions {
    /// Width in pixels of the dense frames (the height follows the shot's aspect), at most
    /// [`HostScene::MAX_VIEW_SIDE`]; 0 skips the frames and the MP4. Default 384.
    pub frame_width: u32,
    /// Write into a non-empty folder that holds no earlier export of ours. Default false.
    pub force: bool,
}

impl Default for FollowExportOptions {
    fn default() -> Self {
        Self { frame_width: 384, force: false }
    }
}

/// Views on a moving-subject contact sheet.
const FOLLOW_SHEET_CELLS: usize = 12;

/// One frame of a `follow.json`: what [`follow_document`] writes and
/// [`crate::imitate::parse_follow_reference`] reads back (a user's file may leave out
/// all but `time_s` and `pose`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FollowFrameRecord {
    /// Seconds on the subject's clock.
    pub time_s: f32,
    /// The camera (meters, radians).
    pub pose: Pose5,
    /// How the frame frames the subject.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub framing: Option<FrameFraming>,
    /// The subject's center, world meters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subject_center: Option<[f32; 3]>,
    /// The subject's keypoints, world meters, in the document's `keypoint_names` order.
    #[serde(default)]
    pub keypoints: Vec<[f32; 3]>,
}

/// The `follow.json` document of `shot` on `host`: the request, the measures, and per
/// frame its time, camera pose, framing and the subject's keypoints.
pub fn follow_document(host: &HostScene, shot: &FollowShot) -> Result<serde_json::Value, HostError> {
    let subject = host.subject(Some(&shot.subject))?;
    let frames: Vec<FollowFrameRecord> = shot
        .frames
        .iter()
        .zip(&shot.times_s)
        .zip(&shot.framing)
        .map(|((pose, &t), framing)| {
            let state = subject.state_at(t);
            FollowFrameRecord { time_s: t, pose: *pose, framing: Some(*framing), subject_center: Some(state.center().to_array()), keypoints: state.keypoints.iter().map(|k| k.to_array()).collect() }
        })
        .collect();
    Ok(serde_json::json!({
        "format": "gait-follow",
        "version": 1,
        "scene": host.source(),
        "fingerprint": host.fingerprint(),
        "units": { "position": "m", "angles": "rad", "time": "s", "screen": "fractions of the frame, x right, y down; errors in fractions of the width" },
        "subject": shot.subject,
        "keypoint_names": subject.keypoint_names(),
        "mode": shot.request.mode,
        "request": shot.request,
        "metrics": shot.metrics,
        "revealed_at": shot.revealed_at,
        "frames": frames,
    }))
}

/// Writes every export of the moving-subject shot `shot` planned on `host` into `dir`
/// (created if missing; new, empty, an earlier export of ours, or anything when
/// `options.force`): `follow.json` ([`follow_document`]), `follow.usda` (the camera and
/// the subject's animation), `follow.glb` (the camera animation), `contact_sheet.png` (12
/// frames, the subject's box and the framing target marked), and unless
/// `options.frame_width` is 0 `frames/frame_NNN.png` and `follow.mp4` (with `ffmpeg` on
/// PATH). `progress(done, total)` counts the dense frames rendered.
pub fn write_follow(dir: &Path, host: &HostScene, shot: &FollowShot, options: &FollowExportOptions, progress: &mut dyn FnMut(usize, usize)) -> Result<TourExport, HostError> {
    if options.frame_width > HostScene::MAX_VIEW_SIDE {
        return Err(HostError::out_of_range("frame_width", options.frame_width, format!("0..={} pixels", HostScene::MAX_VIEW_SIDE)));
    }
    let folder = export::prepare_export_dir(dir, "follow", options.force).map_err(folder_error(dir, "follow"))?;
    let mut out = TourExport::default();
    let subject = host.subject(Some(&shot.subject))?;
    let request = &shot.request;

    let path = dir.join("follow.json");
    let text = serde_json::to_string_pretty(&follow_document(host, shot)?).map_err(at(&path))?;
    write_atomic(&path, text.as_bytes()).map_err(at(&path))?;
    out.written.push(path);

    let path = dir.join("follow.usda");
    let mut layer_options = camera_layer_options(host.source(), &path)?;
    layer_options.vertical_fov = request.vertical_fov;
    layer_options.aspect = request.aspect;
    layer_options.root_prim = "GaitFollow".into();
    layer_options.doc = format!("GAIT {} shot of {:?} in {}; sublayer it over the scene.", request.mode.name(), shot.subject, host.source());
    let layer = follow_layer(&shot.frames, &shot.times_s, request.fps, subject, &layer_options).map_err(at(&path))?;
    write_atomic(&path, layer.as_bytes()).map_err(at(&path))?;
    out.written.push(path);

    let path = dir.join("follow.glb");
    write_atomic(&path, &camera_glb(&shot.frames, request.fps, Some(request.vertical_fov))).map_err(at(&path))?;
    out.written.push(path);

    // Contact sheet: frames spread over the shot, the subject's box and target marked.
    let n = shot.frames.len();
    let picks: Vec<usize> = (0..FOLLOW_SHEET_CELLS.min(n)).map(|k| if FOLLOW_SHEET_CELLS.min(n) > 1 { k * (n - 1) / (FOLLOW_SHEET_CELLS.min(n) - 1) } else { 0 }).collect();
    let cell_w = 256u32;
    let cell_h = ((cell_w as f32 / request.aspect).round() as u32).max(1);
    let settings = RenderSettings { width: cell_w, height: cell_h, outputs: Outputs::COLOR, camera: Camera { vertical_fov: request.vertical_fov }, lod_error_px: 0.0 };
    let poses: Vec<Pose5> = picks.iter().map(|&i| shot.frames[i]).collect();
    let times: Vec<f32> = picks.iter().map(|&i| shot.times_s[i]).collect();
    let path = dir.join("contact_sheet.png");
    let mut views = host.stage().renderer().render_at(&poses, &times, &settings).map_err(|e| HostError::export(path.display().to_string(), format!("cannot render the contact sheet: {}", error_chain(&e))))?;
    let projection = FrameProjection { vertical_fov: request.vertical_fov, aspect: request.aspect };
    let pixels = (cell_w * cell_h * 3) as usize;
    for (k, &i) in picks.iter().enumerate() {
        let state = subject.state_at(shot.times_s[i]);
        let screen: Vec<[f32; 2]> = state.keypoints.iter().filter_map(|&p| projection.project(&shot.frames[i], p)).collect();
        if screen.is_empty() {
            continue;
        }
        let b = screen.iter().fold([f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY], |b, p| [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])]);
        let f = &shot.framing[i];
        let color = if f.occluded { [255, 60, 60] } else if f.cut { [255, 200, 0] } else { [60, 230, 90] };
        if let Some(rgb) = views.rgb.get_mut(k * pixels..(k + 1) * pixels) {
            export::mark_subject(rgb, cell_w, cell_h, b, f.target, color);
        }
    }
    let captions: Vec<String> = picks.iter().map(|&i| {
        let f = &shot.framing[i];
        format!("{:5.2}s err {:.3} vis {:.2}{}", shot.times_s[i], f.error, f.visible, if f.cut { " CUT" } else { "" })
    }).collect();
    let m = &shot.metrics;
    let title = format!("{} {} of {}  err p95 {:.3}  occl {:.2}s", host.source(), request.mode.name(), shot.subject, m.framing_error_p95, m.longest_occlusion_s);
    write_png(&path, &contact_sheet(&title, &sheet_cells(&views, &captions), 4)).map_err(at(&path))?;
    out.written.push(path);

    let fdir = dir.join("frames");
    let mp4 = dir.join("follow.mp4");
    if folder == ExportFolder::Previous {
        export::clear_numbered(&fdir, "frame", "png").map_err(at(&fdir))?;
        remove_if_present(&mp4).map_err(|e| HostError::export(format!("the follow export to {}", dir.display()), format!("cannot remove the earlier export's {}: {e}", mp4.display())))?;
    }
    if options.frame_width > 0 {
        export::prepare_subdir(&fdir).map_err(at(&fdir))?;
        progress(0, n);
        let height = ((options.frame_width as f32 / request.aspect).round() as u32).max(1);
        let settings = RenderSettings { width: options.frame_width, height, ..settings };
        let files = export::render_frames_at(host.stage().renderer(), &shot.frames, &shot.times_s, &settings, &fdir, progress).map_err(at(&fdir))?;
        out.written.push(fdir.clone());
        out.frames = Some(fdir.clone());
        match export::encode_mp4(&fdir, files.len(), request.fps, &mp4).map_err(at(&mp4))? {
            Mp4Outcome::Written { .. } => {
                out.written.push(mp4.clone());
                out.mp4 = Some(mp4);
            }
            Mp4Outcome::NoFfmpeg => out.no_ffmpeg = true,
        }
    }
    let marker = dir.join(EXPORT_MARKER);
    export::finish_export_dir(dir, "follow", &out.written).map_err(at(&marker))?;
    Ok(out)
}
