//! Learned camera styles as hosts ask for them (docs/architecture.md § Style imitation):
//! a shot in a style ([`ImitateSpec`], [`HostScene::imitate`]), the reference shots a
//! style network is trained on ([`ReferenceSetSpec`], [`write_references`]), and the
//! style models a host may load ([`load_style_model`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use gait_runtime::export::{npy_f32, write_atomic};
use gait_runtime::imitate::features::keypoints_at;
use gait_runtime::imitate::{channel_names, imitate, reference_shot, step_between, FeatureRenderer, ImitateError, ImitateRequest, ImitationShot, StepMotion, Style, StyleModel};
use gait_runtime::imitate::{FEATURE_CHANNELS, FEATURE_HEIGHT, FEATURE_WIDTH, STEP_HZ};
use gait_runtime::Subject;

use crate::subject::{FigureSpec, SubjectSpec};
use crate::export::FollowFrameRecord;
use crate::{error_chain, HostError, HostScene, SceneOptions};

/// A learned-style shot. `None` fields take the defaults of [`ImitateRequest::new`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImitateSpec {
    /// The subject's name; `None` takes the scene's only subject.
    #[serde(default)]
    pub subject: Option<String>,
    /// The style.
    pub style: Style,
    /// Subject clock time of the first frame, seconds. Default 0.
    #[serde(default)]
    pub start_s: f32,
    /// Length, seconds. Default: the subject's motion, 2 to 10 s.
    #[serde(default)]
    pub duration_s: Option<f32>,
    /// Frames per second. Default 24.
    #[serde(default)]
    pub fps: Option<f32>,
    /// Vertical field of view, radians. Default 60°.
    #[serde(default)]
    pub vertical_fov: Option<f32>,
    /// Width / height. Default 16 / 9.
    #[serde(default)]
    pub aspect: Option<f32>,
    /// Where each step's motion comes from. Default the predicted flow.
    #[serde(default)]
    pub motion: StepMotion,
    /// Share of the aim's framing error corrected per step, 0..1. Default 0.3.
    #[serde(default)]
    pub framing_assist: Option<f32>,
    /// Share of the offset from the style's parametric plan corrected per step while the
    /// subject is seen, 0..1. Default 0.1 (0.5 while it is hidden; 0 and 0: the network
    /// alone).
    #[serde(default)]
    pub path_assist: Option<f32>,
}

impl ImitateSpec {
    /// A spec for `style` with every default.
    pub fn new(style: Style) -> Self {
        Self { subject: None, style, start_s: 0.0, duration_s: None, fps: None, vertical_fov: None, aspect: None, motion: StepMotion::Flow, framing_assist: None, path_assist: None }
    }

    /// The runtime request for `subject`, checked.
    pub fn to_request(&self, subject: &Subject) -> Result<ImitateRequest, HostError> {
        let mut r = ImitateRequest::new(self.style, subject);
        r.start_s = self.start_s;
        r.duration_s = self.duration_s.unwrap_or_else(|| crate::follow::default_shot_duration(subject, self.start_s));
        r.fps = self.fps.unwrap_or(r.fps);
        r.vertical_fov = self.vertical_fov.unwrap_or(r.vertical_fov);
        r.aspect = self.aspect.unwrap_or(r.aspect);
        r.motion = self.motion;
        r.framing_assist = self.framing_assist.unwrap_or(r.framing_assist);
        if let Some(p) = self.path_assist {
            // One knob for hosts: the hidden share keeps its ratio to the seen one, and
            // 0 turns the plan's guidance off entirely.
            r.hidden_path_assist = if p == 0.0 { 0.0 } else { (p * r.hidden_path_assist / r.path_assist).min(1.0) };
            r.path_assist = p;
        }
        let invalid = |e: ImitateError| match e {
            ImitateError::BadRequest { field, reason } => HostError::argument(field, reason),
            ImitateError::Follow(gait_runtime::plan::FollowError::BadRequest { field, reason }) => HostError::argument(field, reason),
            other => HostError::argument("imitate", other.to_string()),
        };
        r.validate().map_err(invalid)?;
        r.parametric(subject).validate().map_err(|e| invalid(ImitateError::Follow(e)))?;
        Ok(r)
    }
}

/// The style model at `path` (a folder with `style_model.onnx` and `style_model.json`).
pub fn load_style_model(path: &Path) -> Result<Arc<StyleModel>, HostError> {
    StyleModel::load_dir(path).map(Arc::new).map_err(|e| HostError::argument("model", error_chain(&e)))
}

/// The style model at `path`, or the built-in one when `None`.
pub fn style_model(path: Option<&Path>) -> Result<Arc<StyleModel>, HostError> {
    match path {
        Some(p) => load_style_model(p),
        None => crate::bundled::style_model().map_err(|e| HostError::argument("model", format!("the built-in style model: {}", error_chain(&e)))),
    }
}

impl HostScene {
    /// A shot of `spec.subject` in `spec.style` as `model` learned it.
    pub fn imitate(&self, spec: &ImitateSpec, model: &StyleModel) -> Result<ImitationShot, HostError> {
        let subject = self.subject(spec.subject.as_deref())?;
        let request = spec.to_request(subject)?;
        model.style_index(request.style).map_err(|e| HostError::argument("style", error_chain(&e)))?;
        imitate(self.stage().collision(), self.stage().renderer(), subject, model, &request).map_err(|e| HostError::Scene { scene: self.source().to_string(), cause: format!("{} shot in the learned style: {}", spec.style.name(), error_chain(&e)) })
    }
}

/// `references.json`'s `format`.
pub const REFERENCES_FORMAT: &str = "gait-references";
/// Its version.
pub const REFERENCES_FORMAT_VERSION: u32 = 1;
/// Most references one call writes.
pub const MAX_REFERENCES: usize = 10_000;

/// A set of generated reference shots: the built-in figure walking seeded paths in each
/// scene, shot in each style by a seeded operator
/// ([`gait_runtime::imitate::reference_shot`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSetSpec {
    /// Scenes trained on (`builtin:room?seed=1`, files).
    pub train_scenes: Vec<String>,
    /// Scenes held out (never trained on; the evaluation reports on them).
    #[serde(default)]
    pub holdout_scenes: Vec<String>,
    /// Styles. Default all six.
    #[serde(default = "all_styles")]
    pub styles: Vec<Style>,
    /// Seeded walks per scene; each is shot once in every style. Default 2.
    #[serde(default = "default_walks")]
    pub walks_per_scene: usize,
    /// Length of each reference, seconds. Default 8.
    #[serde(default = "default_duration")]
    pub duration_s: f32,
    /// Seed of the walks and the operators. Default 0.
    #[serde(default)]
    pub seed: u64,
}

fn all_styles() -> Vec<Style> {
    Style::ALL.to_vec()
}
fn default_walks() -> usize {
    2
}
fn default_duration() -> f32 {
    8.0
}

/// One reference of a written set (an entry of `references.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceRecord {
    /// File stem: `NAME.features.npy`, `NAME.camera.npy`, `NAME.step.npy`.
    pub name: String,
    /// Its style.
    pub style: Style,
    /// The scene.
    pub scene: String,
    /// `train` or `holdout`.
    pub split: String,
    /// The walk's seed.
    pub walk_seed: u64,
    /// The operator's seed.
    pub seed: u64,
    /// Network steps.
    pub steps: usize,
}

/// A generated reference with its features, in memory (what [`write_references`] writes
/// and the evaluation reads).
pub struct GeneratedReference {
    /// Its entry.
    pub record: ReferenceRecord,
    /// The generated shot (`None` for a user's reference).
    pub shot: Option<gait_runtime::imitate::ReferenceShot>,
    /// The camera at every network step.
    pub poses: Vec<gait_runtime::Pose5>,
    /// The features of its steps.
    pub features: gait_runtime::imitate::FeatureSequence,
}

/// The scene `scene` with the built-in figure walking the seeded walk `walk_seed`.
pub fn scene_with_walk(scene: &str, walk_seed: u64) -> Result<HostScene, HostError> {
    let options = SceneOptions { subjects: vec![SubjectSpec::Figure(FigureSpec { seed: walk_seed, ..FigureSpec::default() })], ..SceneOptions::default() };
    HostScene::load(scene, &options)
}

/// The references of `spec` shot on one loaded scene (its only subject), one per style:
/// styles whose parametric mode finds no placement are skipped (listed in the second
/// value).
pub fn shoot_references(host: &HostScene, spec: &ReferenceSetSpec, split: &str, walk_seed: u64, first_index: usize) -> Result<(Vec<GeneratedReference>, Vec<String>), HostError> {
    let subject = host.subject(None)?;
    let world = host.stage().collision();
    let features = FeatureRenderer { vertical_fov: gait_runtime::render::DEFAULT_VERTICAL_FOV };
    let mut out = Vec::new();
    let mut skipped = Vec::new();
    for (k, &style) in spec.styles.iter().enumerate() {
        let seed = spec.seed.wrapping_mul(1_000_003).wrapping_add(walk_seed * 16 + k as u64);
        let shot = match reference_shot(world, subject, style, seed, 0.0, spec.duration_s) {
            Ok(shot) => shot,
            Err(e) => {
                skipped.push(format!("{} in {} (walk {walk_seed}): {}", style.name(), host.source(), error_chain(&e)));
                continue;
            }
        };
        let (poses, times) = shot.steps();
        let seq = features.sequence(host.stage().renderer(), &poses, &times, &keypoints_at(subject, &times)).map_err(|e| HostError::Scene { scene: host.source().into(), cause: format!("rendering reference features: {}", error_chain(&e)) })?;
        let record = ReferenceRecord { name: format!("r{:04}", first_index + out.len()), style, scene: host.source().to_string(), split: split.to_string(), walk_seed, seed, steps: seq.steps };
        out.push(GeneratedReference { record, shot: Some(shot), poses, features: seq });
    }
    Ok((out, skipped))
}

/// What [`write_references`] wrote.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReferenceSetSummary {
    /// Every reference written.
    pub references: Vec<ReferenceRecord>,
    /// Shots that could not be planned, with the reason.
    pub skipped: Vec<String>,
    /// The index file.
    pub index: PathBuf,
}

/// Writes the reference set `spec` into `dir` (created if missing): `references.json`
/// (the format, the feature grid and its channel names, the styles, every reference)
/// and per reference `NAME.features.npy` (float32 `[T, 18, 20, 40]`), `NAME.camera.npy`
/// (`[T, 5]` world poses, meters and radians) and `NAME.step.npy` (`[T, 5]` camera steps
/// from the previous step, [`gait_runtime::imitate::CameraStep`]; row 0 zero). Existing
/// files of those names are replaced; nothing else in `dir` is touched.
/// `progress(done, total)` counts walks.
pub fn write_references(dir: &Path, spec: &ReferenceSetSpec, progress: &mut dyn FnMut(usize, usize)) -> Result<ReferenceSetSummary, HostError> {
    if spec.train_scenes.is_empty() {
        return Err(HostError::argument("train_scenes", "give at least one scene to train on"));
    }
    if spec.styles.is_empty() {
        return Err(HostError::argument("styles", "give at least one style"));
    }
    let total = (spec.train_scenes.len() + spec.holdout_scenes.len()) * spec.walks_per_scene * spec.styles.len();
    if spec.walks_per_scene == 0 || total > MAX_REFERENCES {
        return Err(HostError::out_of_range("walks_per_scene", spec.walks_per_scene, format!("1 or more, with at most {MAX_REFERENCES} references in all")));
    }
    if !(spec.duration_s.is_finite() && (2.0..=60.0).contains(&spec.duration_s)) {
        return Err(HostError::out_of_range("duration_s", spec.duration_s, "2..=60 seconds"));
    }
    std::fs::create_dir_all(dir).map_err(|e| HostError::export(dir.display().to_string(), e.to_string()))?;
    let mut records = Vec::new();
    let mut skipped = Vec::new();
    let scenes: Vec<(&str, &String)> = spec.train_scenes.iter().map(|s| ("train", s)).chain(spec.holdout_scenes.iter().map(|s| ("holdout", s))).collect();
    let walks = scenes.len() * spec.walks_per_scene;
    let mut done = 0;
    for (split, scene) in scenes {
        for w in 0..spec.walks_per_scene {
            let walk_seed = spec.seed.wrapping_mul(7919).wrapping_add(w as u64);
            let host = scene_with_walk(scene, walk_seed)?;
            let (refs, skip) = shoot_references(&host, spec, split, walk_seed, records.len())?;
            skipped.extend(skip);
            for r in refs {
                write_reference(dir, &r)?;
                records.push(r.record);
            }
            done += 1;
            progress(done, walks);
        }
    }
    let index = write_index(dir, &records)?;
    Ok(ReferenceSetSummary { references: records, skipped, index })
}

/// Writes `references.json` for `records` into `dir`.
fn write_index(dir: &Path, records: &[ReferenceRecord]) -> Result<PathBuf, HostError> {
    let index = dir.join("references.json");
    let doc = serde_json::json!({
        "format": REFERENCES_FORMAT,
        "format_version": REFERENCES_FORMAT_VERSION,
        "step_hz": STEP_HZ,
        "feature": { "width": FEATURE_WIDTH, "height": FEATURE_HEIGHT, "channels": FEATURE_CHANNELS, "names": channel_names() },
        "styles": Style::ALL.iter().map(|s| s.name()).collect::<Vec<_>>(),
        "references": records,
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| HostError::export(index.display().to_string(), e.to_string()))?;
    write_atomic(&index, text.as_bytes()).map_err(|e| HostError::export(index.display().to_string(), error_chain(&e)))?;
    Ok(index)
}

fn write_reference(dir: &Path, r: &GeneratedReference) -> Result<(), HostError> {
    let t = r.features.steps;
    let camera: Vec<f32> = r.poses.iter().flat_map(|p| p.to_array()).collect();
    let mut steps = vec![0.0f32; 5];
    for w in r.poses.windows(2) {
        steps.extend(step_between(&w[0], &w[1]));
    }
    let files: [(&str, Vec<usize>, &[f32]); 3] = [("features", vec![t, FEATURE_CHANNELS, FEATURE_HEIGHT, FEATURE_WIDTH], &r.features.data), ("camera", vec![t, 5], &camera), ("step", vec![t, 5], &steps)];
    for (kind, shape, data) in files {
        let path = dir.join(format!("{}.{kind}.npy", r.record.name));
        write_atomic(&path, &npy_f32(&shape, data)).map_err(|e| HostError::export(path.display().to_string(), error_chain(&e)))?;
    }
    Ok(())
}


/// Most frames read from one user reference.
pub const MAX_REFERENCE_FRAMES: usize = 100_000;
/// Most keypoints per frame of a user's reference (the built-in figure has 13).
pub const MAX_REFERENCE_KEYPOINTS: usize = 64;
/// Largest user reference file read, bytes.
pub const MAX_REFERENCE_FILE_BYTES: u64 = 64 << 20;

/// A `follow.json` read and sampled at the network's step rate
/// ([`parse_follow_reference`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FollowReference {
    /// The scene as the file names it.
    pub scene: String,
    /// Seconds on the subject's clock, one per step.
    pub times_s: Vec<f32>,
    /// The camera at each step.
    pub poses: Vec<gait_runtime::Pose5>,
    /// The subject's world keypoints at each step (empty where the file has none).
    pub keypoints: Vec<Vec<glam::Vec3>>,
}

#[derive(Deserialize)]
struct FollowFile {
    scene: String,
    frames: Vec<FollowFrameRecord>,
}

/// Parses a `follow.json` (what `gait follow` and `gait imitate` write, or any file of
/// that shape: `scene`, and `frames` with `time_s`, `pose` and optionally the subject's
/// world `keypoints`) and samples its camera and keypoints at the network's step rate
/// (linear between frames, yaw the short way). `origin` names the file in errors.
pub fn parse_follow_reference(bytes: &[u8], origin: &str) -> Result<FollowReference, HostError> {
    let bad = |cause: String| HostError::argument("references", format!("{origin}: {cause}"));
    if bytes.len() as u64 > MAX_REFERENCE_FILE_BYTES {
        return Err(bad(format!("larger than {MAX_REFERENCE_FILE_BYTES} bytes")));
    }
    let doc: FollowFile = serde_json::from_slice(bytes).map_err(|e| bad(format!("not a follow.json document: {e}")))?;
    let frames = &doc.frames;
    if frames.len() < 2 || frames.len() > MAX_REFERENCE_FRAMES {
        return Err(bad(format!("{} frames: expected 2 to {MAX_REFERENCE_FRAMES}", frames.len())));
    }
    let finite = |f: &FollowFrameRecord| f.time_s.is_finite() && f.pose.position.is_finite() && f.pose.yaw.is_finite() && f.pose.pitch.is_finite() && f.keypoints.iter().flatten().all(|v| v.is_finite());
    if let Some(i) = frames.iter().position(|f| !finite(f)) {
        return Err(bad(format!("frame {i} holds a value that is not finite")));
    }
    if frames[0].keypoints.len() > MAX_REFERENCE_KEYPOINTS {
        return Err(bad(format!("{} keypoints per frame: expected at most {MAX_REFERENCE_KEYPOINTS}", frames[0].keypoints.len())));
    }
    if let Some(i) = frames.iter().position(|f| f.keypoints.len() != frames[0].keypoints.len()) {
        return Err(bad(format!("frame {i} has {} keypoints, frame 0 has {}", frames[i].keypoints.len(), frames[0].keypoints.len())));
    }
    if frames.windows(2).any(|w| w[1].time_s <= w[0].time_s) {
        return Err(bad("frame times must increase".into()));
    }
    let (t0, t1) = (frames[0].time_s, frames[frames.len() - 1].time_s);
    let span = f64::from(t1) - f64::from(t0);
    if span * f64::from(STEP_HZ) >= MAX_REFERENCE_FRAMES as f64 {
        return Err(bad(format!("{span:.1} s is longer than {MAX_REFERENCE_FRAMES} network steps")));
    }
    let steps = (span * f64::from(STEP_HZ)).floor() as usize + 1;
    if steps < 2 {
        return Err(bad(format!("{span:.2} s is shorter than two network steps")));
    }
    let wrap = |a: f32| (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
    let mut out = FollowReference { scene: doc.scene.clone(), times_s: Vec::with_capacity(steps), poses: Vec::with_capacity(steps), keypoints: Vec::with_capacity(steps) };
    let mut j = 0;
    for k in 0..steps {
        let t = t0 + k as f32 / STEP_HZ;
        while j + 2 < frames.len() && frames[j + 1].time_s <= t {
            j += 1;
        }
        let (a, b) = (&frames[j], &frames[j + 1]);
        let u = ((t - a.time_s) / (b.time_s - a.time_s)).clamp(0.0, 1.0);
        out.poses.push(gait_runtime::Pose5::new(a.pose.position.lerp(b.pose.position, u), wrap(a.pose.yaw + u * wrap(b.pose.yaw - a.pose.yaw)), a.pose.pitch + u * (b.pose.pitch - a.pose.pitch)));
        out.keypoints.push(a.keypoints.iter().zip(&b.keypoints).map(|(p, q)| glam::Vec3::from(*p).lerp(glam::Vec3::from(*q), u)).collect());
        out.times_s.push(t);
    }
    Ok(out)
}

/// A user's reference shot read from a `follow.json` ([`parse_follow_reference`]),
/// labelled `style`. The scene is loaded as the file names it (relative paths against
/// the file's folder first) with `subjects` added (the subject as it was filmed, e.g.
/// the built-in figure on the same walk, so the background shows it; without it, the
/// background shows the scene alone and the heatmaps still come from the file's
/// keypoints).
pub fn reference_from_follow(path: &Path, style: Style, subjects: &[SubjectSpec], name: String) -> Result<GeneratedReference, HostError> {
    use std::io::Read;
    let bad = |cause: String| HostError::argument("references", format!("{}: {cause}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
    let mut bytes = Vec::new();
    file.take(MAX_REFERENCE_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(|e| bad(e.to_string()))?;
    let reference = parse_follow_reference(&bytes, &path.display().to_string())?;
    let scene = if reference.scene.starts_with("builtin:") || Path::new(&reference.scene).is_absolute() {
        reference.scene.clone()
    } else {
        let beside = path.parent().unwrap_or(Path::new(".")).join(&reference.scene);
        if beside.exists() { beside.display().to_string() } else { reference.scene.clone() }
    };
    let host = HostScene::load(&scene, &SceneOptions { subjects: subjects.to_vec(), ..SceneOptions::default() })?;
    let features = FeatureRenderer { vertical_fov: gait_runtime::render::DEFAULT_VERTICAL_FOV };
    let seq = features.sequence(host.stage().renderer(), &reference.poses, &reference.times_s, &reference.keypoints).map_err(|e| HostError::Scene { scene: scene.clone(), cause: format!("rendering reference features: {}", error_chain(&e)) })?;
    let record = ReferenceRecord { name, style, scene, split: "train".into(), walk_seed: 0, seed: 0, steps: seq.steps };
    Ok(GeneratedReference { record, shot: None, poses: reference.poses, features: seq })
}

/// Writes the user's references `files` (each a `follow.json`, [`reference_from_follow`])
/// labelled `style` into `dir` as a reference set, `train` but for those in `holdout`
/// (for measuring a fine-tuning), with the index of [`write_references`].
pub fn write_user_references(dir: &Path, files: &[PathBuf], holdout: &[PathBuf], style: Style, subjects: &[SubjectSpec], progress: &mut dyn FnMut(usize, usize)) -> Result<ReferenceSetSummary, HostError> {
    let total = files.len() + holdout.len();
    if files.is_empty() || total > MAX_REFERENCES {
        return Err(HostError::out_of_range("references", files.len(), format!("1..={MAX_REFERENCES} files")));
    }
    let mut records = Vec::new();
    for (i, (file, split)) in files.iter().map(|f| (f, "train")).chain(holdout.iter().map(|f| (f, "holdout"))).enumerate() {
        let mut r = reference_from_follow(file, style, subjects, format!("u{i:04}"))?;
        r.record.split = split.into();
        // Created once the first reference reads: a bad file leaves nothing behind.
        std::fs::create_dir_all(dir).map_err(|e| HostError::export(dir.display().to_string(), e.to_string()))?;
        write_reference(dir, &r)?;
        records.push(r.record);
        progress(i + 1, total);
    }
    let index = write_index(dir, &records)?;
    Ok(ReferenceSetSummary { references: records, skipped: vec![], index })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(frames: &[(f32, usize)]) -> Vec<u8> {
        let frames: Vec<_> = frames.iter().map(|&(t, keypoints)| serde_json::json!({ "time_s": t, "pose": { "position": [1.0, 1.5, t], "yaw": 3.1, "pitch": -0.1 }, "keypoints": vec![[0.0, 1.0, 2.0]; keypoints] })).collect();
        serde_json::to_vec(&serde_json::json!({ "scene": "builtin:room", "frames": frames })).unwrap()
    }

    #[test]
    fn a_follow_file_is_sampled_at_the_step_rate() {
        let r = parse_follow_reference(&doc(&[(0.0, 13), (0.5, 13), (1.0, 13)]), "a.json").unwrap();
        assert_eq!((r.scene.as_str(), r.poses.len(), r.keypoints[8].len()), ("builtin:room", 9, 13));
        assert!((r.poses[4].position.z - 0.5).abs() < 1e-6 && (r.times_s[8] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn bad_follow_files_name_the_file_and_the_cause() {
        let cases: [(Vec<u8>, &str); 6] = [
            (b"{".to_vec(), "not a follow.json document"),
            (doc(&[(0.0, 13)]), "1 frames: expected 2"),
            (doc(&[(0.0, 13), (0.0, 13)]), "frame times must increase"),
            (doc(&[(0.0, 13), (1.0, 12)]), "frame 1 has 12 keypoints, frame 0 has 13"),
            (doc(&[(0.0, 65), (1.0, 65)]), "65 keypoints per frame"),
            // Two frames an age apart would have been sampled into 10^13 steps.
            (doc(&[(0.0, 0), (1.0e12, 0)]), "longer than 100000 network steps"),
        ];
        for (bytes, cause) in cases {
            let e = parse_follow_reference(&bytes, "mine/follow.json").unwrap_err().to_string();
            assert!(e.contains("mine/follow.json") && e.contains(cause), "{cause}: {e}");
        }
    }
}
