//! Learned camera styles for Python (docs/architecture.md § Style imitation and § Moving
//! subjects in the C ABI and Python): `Scene.imitate` as the host layer's [`ImitateSpec`]
//! run with a style model (a folder, a `gait.StyleModel` or the built-in one), its answer
//! the `follow.json` document with the "style" and "imitation" keys of `gait imitate
//! --json` and its `out=` the host's `write_follow`; `gait.write_references` and
//! `gait.write_user_references` as the host's reference writers (`gait references`, with
//! and without `--from`).
//!
//! Errors: a bad argument (a folder holding no valid model included) is a ValueError
//! naming the keyword argument (a wrong type a TypeError), a missing file or model folder
//! a FileNotFoundError, a reference folder or file that cannot be written an OSError, a
//! scene that cannot be loaded, a shot that cannot be made or an `out=` export that
//! cannot be written a GaitError (as `suggest_follow`'s); the messages are the host
//! layer's.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use gait_host::imitate::{load_style_model, style_model, ImitateSpec, ReferenceSetSpec, MAX_REFERENCES};
use gait_host::prelude::Gait;
use gait_host::{FigureSpec, HostError, HostScene, SubjectSpec};
use gait_runtime::imitate::{StepMotion, Style, StyleModel as RuntimeStyleModel};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyAny;

use crate::follow::{export_options, python_name, shot_document, write_exports};
use crate::style::StyleModel;
use crate::{gait_err, to_py};

/// Every style's name, for messages.
fn style_names() -> String {
    Style::ALL.map(|s| s.name()).join(", ")
}

/// The style called `name`; an unknown name is a ValueError naming `what`.
fn parse_style(name: &str, what: &str) -> PyResult<Style> {
    Style::from_name(name).ok_or_else(|| PyValueError::new_err(format!("{what}: unknown style {name:?} ({})", style_names())))
}

/// An I/O error on `path` as the OSError of its kind, the message naming `what` (the
/// keyword argument) and the path.
fn os_err(what: &str, path: &Path, e: &std::io::Error) -> PyErr {
    let message = format!("{what}: {}: {e}", path.display());
    match e.kind() {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// `path` must exist (before the host layer reads it, so a missing file is an OSError of
/// its own kind rather than a bad argument).
fn must_exist(what: &str, path: &Path) -> PyResult<()> {
    std::fs::metadata(path).map(|_| ()).map_err(|e| os_err(what, path, &e))
}

/// An integer argument as the host's unsigned type; a negative or too large value is a
/// ValueError naming `what` (rather than pyo3's OverflowError, which names nothing).
fn unsigned<T: TryFrom<i128>>(value: i128, what: &str, allowed: impl std::fmt::Display) -> PyResult<T> {
    T::try_from(value).map_err(|_| PyValueError::new_err(format!("{what}: {value} is out of range (allowed: {allowed})")))
}

/// The host layer's error as the Python exception of its kind: a bad argument a
/// ValueError with the argument named as Python spells it (`rename`, then
/// [`python_name`]), an export folder or file that cannot be written an OSError,
/// anything else (a scene, a failed shot) a GaitError.
fn host_err(e: HostError, rename: &dyn Fn(&str, &str) -> Option<&'static str>) -> PyErr {
    match &e {
        HostError::Argument { name, reason } => {
            let python = rename(name, reason).or_else(|| python_name(name)).unwrap_or(name);
            PyValueError::new_err(format!("{python}: {reason}"))
        }
        HostError::Export { .. } => PyOSError::new_err(gait_host::error_chain(&e)),
        _ => gait_err(e),
    }
}

/// [`host_err`] renaming only what [`python_name`] renames.
fn imitate_err(e: HostError) -> PyErr {
    host_err(e, &|_, _| None)
}

/// Where `Scene.imitate(model=...)` takes its network from.
enum ModelSource {
    /// A loaded `gait.StyleModel` (its network shared, not copied).
    Loaded(Arc<RuntimeStyleModel>),
    /// A model folder (style_model.onnx + style_model.json).
    Folder(PathBuf),
    /// `None`: the built-in model (`gait_host::imitate::style_model(None)`).
    BuiltIn,
}

impl ModelSource {
    /// The `model` argument: None, a `gait.StyleModel` or a folder (str or os.PathLike);
    /// anything else is a TypeError.
    fn from_arg(model: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let Some(model) = model.filter(|m| !m.is_none()) else { return Ok(Self::BuiltIn) };
        if let Ok(loaded) = model.cast::<StyleModel>() {
            return Ok(Self::Loaded(loaded.get().shared()));
        }
        if let Ok(dir) = model.extract::<PathBuf>() {
            return Ok(Self::Folder(dir));
        }
        let shown = model.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
        Err(PyTypeError::new_err(format!("model: expected a model folder (str or os.PathLike), a gait.StyleModel or None (the built-in model), got {shown}")))
    }

    /// The network, loaded when it is a folder or the built-in one (call without the GIL).
    fn resolve(self) -> PyResult<Arc<RuntimeStyleModel>> {
        match self {
            Self::Loaded(model) => Ok(model),
            Self::Folder(dir) => {
                must_exist("model", &dir)?;
                load_style_model(&dir).map_err(imitate_err)
            }
            Self::BuiltIn => style_model(None).map_err(imitate_err),
        }
    }
}

/// The arguments of `Scene.imitate`, as Python passed them.
pub(crate) struct ImitateArgs {
    pub style: String,
    pub subject: Option<String>,
    pub start: f32,
    pub duration: Option<f32>,
    pub fps: Option<f32>,
    pub fov: Option<f32>,
    pub aspect: Option<f32>,
    pub motion: String,
    pub framing_assist: Option<f32>,
    pub path_assist: Option<f32>,
    pub out: Option<PathBuf>,
    pub frame_width: Option<u32>,
    pub force: bool,
}

impl ImitateArgs {
    /// The host layer's spec (it checks every range before a model is looked for).
    fn spec(&self) -> PyResult<ImitateSpec> {
        let style = parse_style(&self.style, "style")?;
        let motion = match self.motion.as_str() {
            "flow" => StepMotion::Flow,
            "regressed" => StepMotion::Regressed,
            other => return Err(PyValueError::new_err(format!("motion: expected \"flow\" or \"regressed\", got {other:?}"))),
        };
        if self.subject.as_deref() == Some("") {
            return Err(PyValueError::new_err("subject: empty (None takes the scene's only subject)"));
        }
        Ok(ImitateSpec {
            subject: self.subject.clone(),
            style,
            start_s: self.start,
            duration_s: self.duration,
            fps: self.fps,
            vertical_fov: self.fov,
            aspect: self.aspect,
            motion,
            framing_assist: self.framing_assist,
            path_assist: self.path_assist,
        })
    }
}

/// Makes the shot (the GIL released: the request checked by the host layer, then the
/// model loaded, then the rollout), returns the `follow.json` document as a dict with each
/// frame's "pose_tuple", "style" and "imitation" (as `gait imitate --json` prints them),
/// and with `out` writes the exports and adds "export".
pub(crate) fn imitate<'py>(py: Python<'py>, host: &HostScene, args: &ImitateArgs, model: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
    let spec = args.spec()?;
    let export = export_options(args.out.as_ref(), args.frame_width, args.force).map_err(PyValueError::new_err)?;
    let source = ModelSource::from_arg(model)?;
    let (made, model) = py.detach(|| -> PyResult<_> {
        // The host layer's checks of the request, before the model is loaded (as
        // gait_imitate does in the C ABI).
        spec.to_request(host.subject(spec.subject.as_deref()).map_err(imitate_err)?).map_err(imitate_err)?;
        let model = source.resolve()?;
        let made = host.imitate(&spec, &model).map_err(imitate_err)?;
        Ok((made, model))
    })?;
    let out = shot_document(py, host, &made.shot)?;
    // The keys cli/src/imitate.rs adds to the document.
    out.set_item("style", to_py(py, &made.style)?)?;
    let imitation = serde_json::json!({
        "model": model.path(),
        "motion": made.request.motion,
        "framing_assist": made.request.framing_assist,
        "path_assist": made.request.path_assist,
        "hidden_path_assist": made.request.hidden_path_assist,
        "warm_steps": made.warm_steps,
        "corrected_steps": made.corrected_steps,
        "steps": made.steps,
    });
    out.set_item("imitation", to_py(py, &imitation)?)?;
    if let (Some(dir), Some(options)) = (&args.out, export) {
        out.set_item("export", write_exports(py, host, &made.shot, dir, &options)?)?;
    }
    Ok(out)
}

/// Writes a reference set of generated shots into `out` (`gait references`): the
/// built-in figure walking `walks` seeded walks per scene of `train` and `holdout`, each
/// shot in every style of `styles`. `None` takes the host layer's default (walks 2,
/// duration 8 s, seed 0, all six styles). Returns the summary as a dict:
/// {"references": [{"name", "style", "scene", "split", "walk_seed", "seed", "steps"}],
/// "skipped": [reasons], "index": the references.json path}.
#[pyfunction]
#[pyo3(signature = (out, *, train, holdout = Vec::new(), styles = None, walks = None, duration = None, seed = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn write_references<'py>(py: Python<'py>, out: PathBuf, train: Vec<String>, holdout: Vec<String>, styles: Option<Vec<String>>, walks: Option<i128>, duration: Option<f32>, seed: Option<i128>) -> PyResult<Bound<'py, PyAny>> {
    crate::prepare_renderer(py)?;
    // The host's defaults for every field not given.
    let mut spec: ReferenceSetSpec = serde_json::from_value(serde_json::json!({ "train_scenes": train })).map_err(gait_err)?;
    spec.holdout_scenes = holdout;
    if let Some(styles) = styles {
        spec.styles = styles.iter().enumerate().map(|(i, s)| parse_style(s, &format!("styles[{i}]"))).collect::<PyResult<_>>()?;
    }
    if let Some(walks) = walks {
        spec.walks_per_scene = unsigned(walks, "walks", format_args!("1 or more, with at most {MAX_REFERENCES} references in all"))?;
    }
    if let Some(duration) = duration {
        spec.duration_s = duration;
    }
    if let Some(seed) = seed {
        spec.seed = unsigned(seed, "seed", format_args!("0..={}", u64::MAX))?;
    }
    let rename = |name: &str, _: &str| match name {
        "train_scenes" => Some("train"),
        "holdout_scenes" => Some("holdout"),
        "walks_per_scene" => Some("walks"),
        _ => None,
    };
    let written = py.detach(|| gait_host::imitate::write_references(&out, &spec, &mut |_, _| {})).map_err(|e| host_err(e, &rename))?;
    to_py(py, &written)
}

/// Writes the user's reference shots `files` (follow.json files: `Scene.suggest_follow`
/// or `Scene.imitate` exports, `gait follow --out`, or any file of that shape), labelled
/// `style`, into `out` as a reference set for fine-tuning (`gait references --from`);
/// `holdout` more files held out; `figure` the built-in figure's gait drawn in the
/// scenes as they were filmed, on the seeded walk `path_seed`.
#[pyfunction]
#[pyo3(signature = (out, files, *, style, holdout = Vec::new(), figure = None, path_seed = 0))]
pub(crate) fn write_user_references<'py>(py: Python<'py>, out: PathBuf, files: Vec<PathBuf>, style: String, holdout: Vec<PathBuf>, figure: Option<String>, path_seed: i128) -> PyResult<Bound<'py, PyAny>> {
    crate::prepare_renderer(py)?;
    let style = parse_style(&style, "style")?;
    let path_seed: u64 = unsigned(path_seed, "path_seed", format_args!("0..={}", u64::MAX))?;
    let subjects: Vec<SubjectSpec> = match figure {
        Some(name) => {
            let gait = Gait::from_name(&name).ok_or_else(|| PyValueError::new_err(format!("figure: unknown figure motion {name:?} (walk, jog, turn or stretch)")))?;
            vec![SubjectSpec::Figure(FigureSpec { gait, seed: path_seed, ..FigureSpec::default() })]
        }
        None if path_seed != 0 => return Err(PyValueError::new_err("path_seed: given without figure (the figure whose walk it seeds)")),
        None => Vec::new(),
    };
    for (what, list) in [("files", &files), ("holdout", &holdout)] {
        for file in list {
            must_exist(what, file)?;
        }
    }
    // The host names the files `references`: a file's error names its path first, so
    // the path says which list it came from.
    let in_holdout = |reason: &str| !files.iter().any(|f| reason.starts_with(&format!("{}: ", f.display()))) && holdout.iter().any(|f| reason.starts_with(&format!("{}: ", f.display())));
    let rename = |name: &str, reason: &str| match name {
        "references" if in_holdout(reason) => Some("holdout"),
        "references" => Some("files"),
        _ => None,
    };
    let written = py.detach(|| gait_host::imitate::write_user_references(&out, &files, &holdout, style, &subjects, &mut |_, _| {})).map_err(|e| host_err(e, &rename))?;
    to_py(py, &written)
}
