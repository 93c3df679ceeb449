//! A trained style network: `style_model.onnx` + `style_model.json`, run with tract
//! (docs/architecture.md § Style imitation).
//!
//! The graph's inputs are `past` `[B, M, 18, 20, 40]` (the features of the last M steps,
//! oldest first) and `style` `[B, S]` (a one-hot row over the manifest's styles; a model of
//! one style has S = 1); its outputs are `flow` `[B, N, 2, 20, 40]` and `keypoints`
//! `[B, N, 13, 20, 40]` (the next N steps' flow and heatmap channels) and `step`
//! `[B, N, 5]` (the camera steps regressed beside the flow, [`CameraStep`] units).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use tract_onnx::prelude::*;

use super::flow::CameraStep;
use super::{Style, FEATURE_CHANNELS, FEATURE_HEIGHT, FEATURE_WIDTH, FLOW_CHANNELS, KEYPOINT_CHANNELS, STEP_HZ};

/// File name of the network in a model folder.
pub const MODEL_ONNX: &str = "style_model.onnx";
/// File name of the manifest.
pub const MODEL_JSON: &str = "style_model.json";
/// The manifest's `format`.
pub const MODEL_FORMAT: &str = "gait-style-model";
/// Manifest version this runtime reads.
pub const MODEL_FORMAT_VERSION: u32 = 1;
/// Largest manifest read, bytes.
pub const MAX_MODEL_MANIFEST_BYTES: u64 = 1 << 20;
/// Largest network read, bytes.
pub const MAX_MODEL_ONNX_BYTES: u64 = 1 << 30;
/// Most past or future steps a manifest may declare.
pub const MAX_MODEL_STEPS: usize = 64;

/// The feature grid a model reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// Pixels across (40).
    pub width: usize,
    /// Pixels down (20).
    pub height: usize,
    /// Channels (18).
    pub channels: usize,
}

/// `style_model.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StyleModelManifest {
    /// [`MODEL_FORMAT`].
    pub format: String,
    /// [`MODEL_FORMAT_VERSION`].
    pub format_version: u32,
    /// M: past steps read.
    pub past_steps: usize,
    /// N: future steps predicted.
    pub future_steps: usize,
    /// Steps per second ([`STEP_HZ`]).
    pub step_hz: f32,
    /// The feature grid.
    pub feature: FeatureSpec,
    /// The styles of the `style` input's columns, by name.
    pub styles: Vec<Style>,
    /// How it was trained (free-form: steps, references, losses, date).
    #[serde(default)]
    pub training: serde_json::Value,
}

/// Why a style model cannot be loaded or run.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A file cannot be read.
    #[error("style model {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A file is larger than the runtime reads.
    #[error("style model {path}: larger than {max} bytes")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The limit.
        max: u64,
    },
    /// The manifest is not valid or not for this runtime.
    #[error("style model manifest {path}: {message}")]
    Manifest {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The network is not ONNX, or does not have the declared interface.
    #[error("style model {path}: {message}")]
    Network {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The model has no such style.
    #[error("style model {path} knows the styles {known:?}, not {style:?}")]
    UnknownStyle {
        /// The network.
        path: PathBuf,
        /// Asked for.
        style: String,
        /// Known.
        known: Vec<String>,
    },
    /// Inputs of the wrong size or not finite.
    #[error("style model input: {0}")]
    BadInput(String),
    /// The forward pass failed or gave non-finite values.
    #[error("style model {path}: running it failed: {message}")]
    Run {
        /// The network.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

/// The network's prediction for a batch, row-major: `flow` `[B, N, 2, 20, 40]`,
/// `keypoints` `[B, N, 13, 20, 40]`, `steps` `[B, N]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Prediction {
    /// Batch size.
    pub batch: usize,
    /// Future steps N.
    pub future_steps: usize,
    /// Flow, feature pixels.
    pub flow: Vec<f32>,
    /// Heatmaps.
    pub keypoints: Vec<f32>,
    /// Regressed camera steps.
    pub steps: Vec<CameraStep>,
}

impl Prediction {
    /// The predicted `[dx, dy]` field of batch item `b`, future step `k`, row-major.
    pub fn flow_field(&self, b: usize, k: usize) -> Vec<[f32; 2]> {
        let plane = FEATURE_WIDTH * FEATURE_HEIGHT;
        let base = (b * self.future_steps + k) * FLOW_CHANNELS * plane;
        (0..plane).map(|i| [self.flow[base + i], self.flow[base + plane + i]]).collect()
    }
}

/// A loaded style network.
#[derive(Clone, Debug)]
pub struct StyleModel {
    manifest: StyleModelManifest,
    path: PathBuf,
    plan: Arc<TypedRunnableModel>,
}

fn read_bounded(path: &Path, max: u64) -> Result<Vec<u8>, ModelError> {
    use std::io::Read;
    let io = |source| ModelError::Io { path: path.to_path_buf(), source };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(max + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(ModelError::TooLarge { path: path.to_path_buf(), max });
    }
    Ok(bytes)
}

impl StyleModelManifest {
    /// Parses and checks a manifest (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Self, ModelError> {
        let bad = |message: String| ModelError::Manifest { path: path.to_path_buf(), message };
        let m: StyleModelManifest = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        if m.format != MODEL_FORMAT {
            return Err(bad(format!("format is {:?}, expected {MODEL_FORMAT:?}", m.format)));
        }
        if m.format_version != MODEL_FORMAT_VERSION {
            return Err(bad(format!("format_version {} is not {MODEL_FORMAT_VERSION}, the version this runtime reads", m.format_version)));
        }
        let want = FeatureSpec { width: FEATURE_WIDTH, height: FEATURE_HEIGHT, channels: FEATURE_CHANNELS };
        if m.feature != want {
            return Err(bad(format!("feature grid {:?} is not this runtime's {:?}", m.feature, want)));
        }
        if (m.step_hz - STEP_HZ).abs() > 1e-4 {
            return Err(bad(format!("step_hz {} is not this runtime's {STEP_HZ}", m.step_hz)));
        }
        if !(1..=MAX_MODEL_STEPS).contains(&m.past_steps) || !(1..=MAX_MODEL_STEPS).contains(&m.future_steps) {
            return Err(bad(format!("past_steps {} and future_steps {} must be in 1..={MAX_MODEL_STEPS}", m.past_steps, m.future_steps)));
        }
        if m.styles.is_empty() {
            return Err(bad("styles is empty".into()));
        }
        Ok(m)
    }
}

impl StyleModel {
    /// Loads `style_model.onnx` and `style_model.json` from `dir`.
    pub fn load_dir(dir: &Path) -> Result<Self, ModelError> {
        let manifest_path = dir.join(MODEL_JSON);
        let text = String::from_utf8(read_bounded(&manifest_path, MAX_MODEL_MANIFEST_BYTES)?).map_err(|_| ModelError::Manifest { path: manifest_path.clone(), message: "not UTF-8".into() })?;
        let manifest = StyleModelManifest::parse(&text, &manifest_path)?;
        let onnx = dir.join(MODEL_ONNX);
        let bytes = read_bounded(&onnx, MAX_MODEL_ONNX_BYTES)?;
        Self::from_parts(&bytes, manifest, &onnx)
    }

    /// A model from the bytes of its network and its manifest text (a model built into a
    /// program); `onnx` and `manifest_path` name them in errors.
    pub fn from_bytes(bytes: &[u8], manifest_text: &str, onnx: &Path, manifest_path: &Path) -> Result<Self, ModelError> {
        let manifest = StyleModelManifest::parse(manifest_text, manifest_path)?;
        Self::from_parts(bytes, manifest, onnx)
    }

    fn from_parts(bytes: &[u8], manifest: StyleModelManifest, onnx: &Path) -> Result<Self, ModelError> {
        let network = |message: String| ModelError::Network { path: onnx.to_path_buf(), message };
        let framework = tract_onnx::onnx().with_ignore_output_shapes(true);
        let proto = framework.proto_model_for_read(&mut &bytes[..]).map_err(|e| network(format!("not an ONNX model: {e:#}")))?;
        let graph = proto.graph.as_ref().ok_or_else(|| network("the file holds no graph".into()))?;
        let initializers: std::collections::HashSet<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
        let inputs: Vec<&str> = graph.input.iter().map(|v| v.name.as_str()).filter(|n| !initializers.contains(n)).collect();
        if inputs != ["past", "style"] {
            return Err(network(format!("the graph's inputs are {inputs:?}, expected [\"past\", \"style\"]")));
        }
        let outputs: Vec<&str> = graph.output.iter().map(|v| v.name.as_str()).collect();
        if outputs != ["flow", "keypoints", "step"] {
            return Err(network(format!("the graph's outputs are {outputs:?}, expected [\"flow\", \"keypoints\", \"step\"]")));
        }
        let parsed = framework.parse(&proto, onnx.parent().and_then(Path::to_str)).map_err(|e| network(format!("{e:#}")))?;
        let mut model = parsed.model;
        let b: TDim = model.sym("B").into();
        let m = &manifest;
        let past: TVec<TDim> = tvec![b.clone(), m.past_steps.into(), FEATURE_CHANNELS.into(), FEATURE_HEIGHT.into(), FEATURE_WIDTH.into()];
        let style: TVec<TDim> = tvec![b, m.styles.len().into()];
        let fail = |e: TractError| network(format!("{e:#}"));
        model.set_input_fact(0, f32::fact(past).into()).map_err(fail)?;
        model.set_input_fact(1, f32::fact(style).into()).map_err(fail)?;
        let plan = model.into_optimized().map_err(fail)?.into_runnable().map_err(fail)?;
        Ok(Self { manifest, path: onnx.to_path_buf(), plan })
    }

    /// The manifest.
    pub fn manifest(&self) -> &StyleModelManifest {
        &self.manifest
    }

    /// The network file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The column of `style` in the `style` input.
    pub fn style_index(&self, style: Style) -> Result<usize, ModelError> {
        self.manifest.styles.iter().position(|s| *s == style).ok_or_else(|| ModelError::UnknownStyle { path: self.path.clone(), style: style.name().into(), known: self.manifest.styles.iter().map(|s| s.name().to_string()).collect() })
    }

    /// One forward pass: `past` holds B × M × 18 × 20 × 40 values, `styles` the style
    /// column of each of the B items. The same inputs give bit-identical outputs.
    pub fn predict(&self, past: &[f32], styles: &[usize]) -> Result<Prediction, ModelError> {
        let m = &self.manifest;
        let per = m.past_steps * FEATURE_CHANNELS * FEATURE_HEIGHT * FEATURE_WIDTH;
        let batch = styles.len();
        if batch == 0 || past.len() != batch * per {
            return Err(ModelError::BadInput(format!("{} past values for {batch} items, expected {batch} × {per}", past.len())));
        }
        if let Some(i) = past.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::BadInput(format!("past value {i} is not finite")));
        }
        if let Some(s) = styles.iter().find(|&&s| s >= m.styles.len()) {
            return Err(ModelError::BadInput(format!("style column {s} is out of range: the model has {} styles", m.styles.len())));
        }
        let mut onehot = vec![0.0f32; batch * m.styles.len()];
        for (b, &s) in styles.iter().enumerate() {
            onehot[b * m.styles.len() + s] = 1.0;
        }
        let run = |message: String| ModelError::Run { path: self.path.clone(), message };
        let past = Tensor::from_shape(&[batch, m.past_steps, FEATURE_CHANNELS, FEATURE_HEIGHT, FEATURE_WIDTH], past).map_err(|e| run(format!("{e:#}")))?;
        let style = Tensor::from_shape(&[batch, m.styles.len()], &onehot).map_err(|e| run(format!("{e:#}")))?;
        let outputs = crate::tract_cpu::run(&self.plan, tvec![past.into_tvalue(), style.into_tvalue()]).map_err(|e| run(format!("{e:#}")))?;
        let n = m.future_steps;
        let plane = FEATURE_WIDTH * FEATURE_HEIGHT;
        let take = |i: usize, want: usize, name: &str| -> Result<Vec<f32>, ModelError> {
            let v = outputs.get(i).ok_or_else(|| run(format!("no output {name}")))?;
            let view = v.to_plain_array_view::<f32>().map_err(|e| run(format!("{e:#}")))?;
            let values: Vec<f32> = view.iter().copied().collect();
            if values.len() != want {
                return Err(run(format!("output {name} has shape {:?}, expected {want} values", view.shape())));
            }
            if values.iter().any(|x| !x.is_finite()) {
                return Err(run(format!("output {name} holds a value that is not finite")));
            }
            Ok(values)
        };
        let flow = take(0, batch * n * FLOW_CHANNELS * plane, "flow")?;
        let keypoints = take(1, batch * n * KEYPOINT_CHANNELS * plane, "keypoints")?;
        let steps = take(2, batch * n * 5, "step")?.chunks_exact(5).map(|c| [c[0], c[1], c[2], c[3], c[4]]).collect();
        Ok(Prediction { batch, future_steps: n, flow, keypoints, steps })
    }
}
