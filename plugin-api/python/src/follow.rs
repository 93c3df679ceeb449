//! Moving subjects for Python (docs/architecture.md § Moving subjects): the `figure=` and
//! `subject_paths=` arguments of `Scene.load` as the host layer's [`SubjectSpec`]s (the
//! CLI's `--figure`, `--figure-path`, `--path-seed`, `--speed` and `--subject-path`), and
//! `Scene.suggest_follow` as a [`FollowSpec`] (the CLI's `gait follow` flags, angles in
//! radians), its answer the host's `follow.json` document and its `out=` the host's
//! `write_follow`.

use std::path::{Path, PathBuf};

use gait_host::export::{follow_document, FollowExportOptions};
use gait_host::prelude::{Gait, ShotMode, ShotSide};
use gait_host::subject::read_path_file;
use gait_host::{FigureSpec, FollowSpec, HostError, HostScene, PathSubjectSpec, SubjectSpec};
use gait_runtime::aesthetics::framing::FramingAnchor;
use gait_runtime::plan::FollowShot;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict, PyList, PyString, PyTuple};

use crate::{gait_err, gait_msg, to_py};

/// `value` (dicts, lists, tuples, numbers, strings, numpy arrays and scalars) as JSON
/// text, for the host layer's serde types: what a JSON file of the CLI holds.
fn json_text(py: Python<'_>, value: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    let tolist = py.import("operator")?.call_method1("methodcaller", ("tolist",))?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("default", tolist)?;
    kwargs.set_item("allow_nan", true)?;
    let text = py.import("json")?.call_method("dumps", (value,), Some(&kwargs)).map_err(|e| gait_msg(format!("{what}: expected a dict of numbers, strings and lists: {e}")))?;
    text.extract()
}

/// One host type from a Python dict through its JSON form; unknown keys and wrong types
/// are errors naming `what`.
fn from_dict<T: serde::de::DeserializeOwned>(py: Python<'_>, value: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    if !value.is_instance_of::<PyDict>() {
        let shown = value.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
        return Err(gait_msg(format!("{what}: expected a dict, got {shown}")));
    }
    serde_json::from_str(&json_text(py, value, what)?).map_err(|e| gait_msg(format!("{what}: {e}")))
}

/// The subjects of `Scene.load(figure=..., subject_paths=...)`, in the CLI's order (the
/// path subjects, then the figure):
/// - `subject_paths`: a dict `{"select", "points", "name", "times_s", "speed_mps"}` (the
///   CLI's `--subject-path` JSON), a sequence of them, or the path of such a JSON file;
/// - `figure`: a gait name ("walk", "jog", "turn", "stretch": the CLI's `--figure`, on a
///   seeded walk with seed 0) or a dict `{"gait", "path", "seed", "speed_mps",
///   "height_m", "name"}` ([`FigureSpec`], every key optional).
pub(crate) fn subject_specs(py: Python<'_>, figure: Option<&Bound<'_, PyAny>>, subject_paths: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<SubjectSpec>> {
    let mut specs = Vec::new();
    if let Some(paths) = subject_paths.filter(|p| !p.is_none()) {
        let paths: Vec<PathSubjectSpec> = if paths.is_instance_of::<PyDict>() {
            vec![from_dict(py, paths, "subject_paths")?]
        } else if paths.is_instance_of::<PyList>() || paths.is_instance_of::<PyTuple>() {
            paths.try_iter()?.enumerate().map(|(i, p)| from_dict(py, &p?, &format!("subject_paths[{i}]"))).collect::<PyResult<_>>()?
        } else if let Ok(file) = paths.extract::<PathBuf>() {
            read_path_file(&file).map_err(python_err)?
        } else {
            let shown = paths.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
            return Err(gait_msg(format!("subject_paths: expected a dict, a list of dicts or the path of a JSON file, got {shown}")));
        };
        specs.extend(paths.into_iter().map(SubjectSpec::Path));
    }
    if let Some(figure) = figure.filter(|f| !f.is_none()) {
        let spec = if figure.is_instance_of::<PyString>() {
            let name: String = figure.extract()?;
            let gait = Gait::from_name(&name).ok_or_else(|| gait_msg(format!("figure: unknown figure motion {name:?} (walk, jog, turn or stretch)")))?;
            FigureSpec { gait, ..FigureSpec::default() }
        } else {
            from_dict(py, figure, "figure")?
        };
        specs.push(SubjectSpec::Figure(spec));
    }
    Ok(specs)
}

/// The arguments of `Scene.suggest_follow`, as Python passed them.
pub(crate) struct FollowArgs {
    pub mode: String,
    pub subject: Option<String>,
    pub distance: Option<f32>,
    pub height: Option<f32>,
    pub side: String,
    pub start: f32,
    pub duration: Option<f32>,
    pub fps: Option<f32>,
    pub fov: Option<f32>,
    pub aspect: Option<f32>,
    pub orbit_rate: Option<f32>,
    pub thirds: bool,
    pub out: Option<PathBuf>,
    pub frame_width: Option<u32>,
    pub force: bool,
}

impl FollowArgs {
    /// The host layer's spec (it checks every range when the shot is planned).
    fn spec(&self) -> PyResult<FollowSpec> {
        let names = || ShotMode::ALL.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ");
        let mode = ShotMode::from_name(&self.mode).ok_or_else(|| gait_msg(format!("mode: unknown mode {:?} ({})", self.mode, names())))?;
        let side = match self.side.as_str() {
            "left" => ShotSide::Left,
            "right" => ShotSide::Right,
            other => return Err(gait_msg(format!("side: expected \"left\" or \"right\", got {other:?}"))),
        };
        if self.subject.as_deref() == Some("") {
            return Err(gait_msg("subject: empty (None takes the scene's only subject)"));
        }
        Ok(FollowSpec {
            subject: self.subject.clone(),
            mode,
            distance_m: self.distance,
            height_m: self.height,
            side,
            start_s: self.start,
            duration_s: self.duration,
            fps: self.fps,
            vertical_fov: self.fov,
            aspect: self.aspect,
            anchor: if self.thirds { FramingAnchor::Thirds } else { FramingAnchor::Center },
            orbit_rate: self.orbit_rate,
        })
    }

    /// The export options of `out=`; `frame_width` and `force` without `out` are errors
    /// naming them.
    fn export_options(&self) -> PyResult<Option<FollowExportOptions>> {
        export_options(self.out.as_ref(), self.frame_width, self.force).map_err(gait_msg)
    }
}

/// The export options of `out=`, `frame_width=` and `force=` (shared by
/// `Scene.suggest_follow` and `Scene.imitate`); `frame_width` and `force` without `out`,
/// or a width past the renderer's largest view, are a message naming the argument.
pub(crate) fn export_options(out: Option<&PathBuf>, frame_width: Option<u32>, force: bool) -> Result<Option<FollowExportOptions>, String> {
    if out.is_none() {
        return match (frame_width.is_some(), force) {
            (true, _) => Err("frame_width: given without out (the export folder)".into()),
            (_, true) => Err("force: given without out (the export folder)".into()),
            _ => Ok(None),
        };
    }
    let defaults = FollowExportOptions::default();
    let frame_width = frame_width.unwrap_or(defaults.frame_width);
    if frame_width > HostScene::MAX_VIEW_SIDE {
        return Err(format!("frame_width: {frame_width} is out of range (allowed: 0..={} pixels; 0: no frames and no MP4)", HostScene::MAX_VIEW_SIDE));
    }
    Ok(Some(FollowExportOptions { frame_width, force }))
}

/// A host argument's name as Python spells the keyword argument: `distance`, `height`,
/// `start`, `duration` and `fov` for the host's `distance_m`, `height_m`, `start_s`,
/// `duration_s` and `vertical_fov`, `subject_paths` for `subject_path`; `None` where the
/// names agree.
pub(crate) fn python_name(host_name: &str) -> Option<&'static str> {
    match host_name {
        "distance_m" => Some("distance"),
        "height_m" => Some("height"),
        "start_s" => Some("start"),
        "duration_s" => Some("duration"),
        "vertical_fov" => Some("fov"),
        "subject_path" => Some("subject_paths"),
        _ => None,
    }
}

/// The host layer's error with its argument named as Python spells it ([`python_name`]).
pub(crate) fn python_err(e: HostError) -> PyErr {
    match &e {
        HostError::Argument { name, reason } => match python_name(name) {
            Some(python) => gait_msg(format!("{python}: {reason}")),
            None => gait_err(e),
        },
        _ => gait_err(e),
    }
}

/// Plans the shot (the GIL released), returns the `follow.json` document as a dict, each
/// frame with its "pose_tuple", and with `out` writes the exports and adds "export".
pub(crate) fn suggest_follow<'py>(py: Python<'py>, host: &HostScene, args: &FollowArgs) -> PyResult<Bound<'py, PyAny>> {
    let spec = args.spec()?;
    let export = args.export_options()?;
    let shot = py.detach(|| host.follow(&spec)).map_err(python_err)?;
    let out = shot_document(py, host, &shot)?;
    if let (Some(dir), Some(options)) = (&args.out, export) {
        out.set_item("export", write_exports(py, host, &shot, dir, &options)?)?;
    }
    Ok(out)
}

/// The `follow.json` document of `shot` (`gait_host::export::follow_document`) as a dict,
/// each frame with its "pose_tuple", and "export" None.
pub(crate) fn shot_document<'py>(py: Python<'py>, host: &HostScene, shot: &FollowShot) -> PyResult<Bound<'py, PyAny>> {
    let out = to_py(py, &follow_document(host, shot).map_err(gait_err)?)?;
    for (frame, pose) in out.get_item("frames")?.try_iter()?.zip(&shot.frames) {
        let [x, y, z, yaw, pitch] = pose.to_array();
        frame?.set_item("pose_tuple", (x, y, z, yaw, pitch))?;
    }
    out.set_item("export", py.None())?;
    Ok(out)
}

/// Writes the exports of `shot` into `dir` with `gait_host::write_follow` (the GIL
/// released) and says what was written: {"dir", "written", "frames", "mp4", "no_ffmpeg"}.
/// A folder or file that cannot be written is a GaitError.
pub(crate) fn write_exports<'py>(py: Python<'py>, host: &HostScene, shot: &FollowShot, dir: &Path, options: &FollowExportOptions) -> PyResult<Bound<'py, PyDict>> {
    let written = py.detach(|| gait_host::write_follow(dir, host, shot, options, &mut |_, _| {})).map_err(gait_err)?;
    let report = PyDict::new(py);
    report.set_item("dir", dir.to_string_lossy().into_owned())?;
    report.set_item("written", written.written.iter().map(|p| p.to_string_lossy().into_owned()).collect::<Vec<_>>())?;
    report.set_item("frames", written.frames.as_ref().map(|p| p.to_string_lossy().into_owned()))?;
    report.set_item("mp4", written.mp4.as_ref().map(|p| p.to_string_lossy().into_owned()))?;
    report.set_item("no_ffmpeg", written.no_ffmpeg)?;
    Ok(report)
}

/// The scene's moving subjects: [{"name", "instance_id", "duration_s", "keypoint_names"}].
pub(crate) fn subjects<'py>(py: Python<'py>, host: &HostScene) -> PyResult<Bound<'py, PyAny>> {
    let list: Vec<serde_json::Value> = host
        .scene()
        .subjects
        .iter()
        .map(|s| serde_json::json!({ "name": s.name, "instance_id": s.instance_id, "duration_s": s.duration_s(), "keypoint_names": s.keypoint_names() }))
        .collect();
    to_py(py, &list)
}
