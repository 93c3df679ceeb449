//! `policy.json`: what a policy was trained with (docs/architecture.md § Policies).
//!
//! ```json
//! {
//!   "format_version": 1,
//!   "algorithm": "drqv2",
//!   "observation": {
//!     "image": { "width": 84, "height": 84, "channel_order": "rgb", "pixel_scale": 1.0 },
//!     "vectors": [
//!       { "name": "pose", "shape": [5] },
//!       { "name": "t", "shape": [1] },
//!       { "name": "exclusions", "shape": [4, 7] },
//!       { "name": "recent_actions", "shape": [3, 5] }
//!     ]
//!   },
//!   "action_step_sizes": [0.25, 0.25, 0.25, 0.25, 0.25],
//!   "steps": 15,
//!   "exclusion_slots": 4,
//!   "renderer": { "observation_size": 84, "vertical_fov": 1.0471975511965976, "shading_version": 1 },
//!   "scene_fingerprint": "any",
//!   "scene_kind": "interior",
//!   "reward_version": 3,
//!   "training": { "steps": 3000000, "evaluation_return": 9.1, "date": "2026-12-12" }
//! }
//! ```
//!
//! Every field but `reward_version` (absent: 1, the reward before versions) and
//! `scene_kind` (absent: a policy bound to one scene, or to any with `"any"`) is required
//! and unknown fields are refused (a typo is an error, not a
//! silently ignored setting); a later format that adds fields raises `format_version`.
//!
//! Every count and size has a documented maximum ([`MAX_STEPS`], [`MAX_IMAGE_SIDE`],
//! [`MAX_VECTOR_INPUTS`], [`MAX_SHAPE_DIMS`], [`MAX_TEXT_BYTES`],
//! [`MAX_FINGERPRINT_BYTES`], [`MAX_TRAINING_STEPS`]): a manifest is input from wherever
//! a policy came from, and a value such as `"steps": 1000000000000` would otherwise size
//! allocations downstream (the episode buffers are `T`-long) and abort the process. Out
//! of range values are refused by [`PolicyManifest::problems`], naming the field
//! (docs/architecture.md § Hardening).

use serde::{Deserialize, Serialize};

use crate::env::{ACTION_HISTORY, EXCLUSION_FEATURES, EXCLUSION_SLOTS};

/// The manifest format this runtime reads and writes.
pub const POLICY_FORMAT_VERSION: u32 = 1;

/// The fingerprint of a multi-scene policy: it matches every scene.
pub const ANY_SCENE: &str = "any";

/// Name of the ONNX image input.
pub const IMAGE_INPUT: &str = "image";
/// Name of the ONNX pose input.
pub const POSE_INPUT: &str = "pose";
/// Name of the ONNX time input.
pub const T_INPUT: &str = "t";
/// Name of the ONNX exclusions input.
pub const EXCLUSIONS_INPUT: &str = "exclusions";
/// Name of the ONNX recent-actions input.
pub const RECENT_ACTIONS_INPUT: &str = "recent_actions";
/// Name of the ONNX action output.
pub const ACTION_OUTPUT: &str = "action";

/// Largest image side in pixels a manifest may declare (`renderer.observation_size`,
/// `observation.image.width` and `.height`).
pub const MAX_IMAGE_SIDE: u32 = 4096;

/// Most steps per episode `T` a manifest may declare (`steps`; GAIT trains with 15).
/// Episode buffers, rollouts and tours are sized by it.
pub const MAX_STEPS: usize = 1000;

/// Most entries of `observation.vectors`: the runtime provides four inputs.
pub const MAX_VECTOR_INPUTS: usize = 4;
/// Most entries in `observation.image.channels`.
pub const MAX_CHANNELS: usize = 8;

/// Most dimensions of one vector input's `shape` (the runtime's have one or two).
pub const MAX_SHAPE_DIMS: usize = 4;

/// Longest `algorithm`, `training.date` and vector input `name`, in bytes.
pub const MAX_TEXT_BYTES: usize = 256;

/// Longest `scene_fingerprint`, in bytes (a [`crate::Scene::fingerprint`] is 64 hex
/// digits).
pub const MAX_FINGERPRINT_BYTES: usize = 128;

/// Largest `training.steps` (informative, but still a count: 10¹⁵ frames is far beyond
/// any training run).
pub const MAX_TRAINING_STEPS: u64 = 1_000_000_000_000_000;

/// `text` cut to at most `MAX_SHOWN` characters for an error message.
fn shown(text: &str) -> String {
    const MAX_SHOWN: usize = 40;
    match text.char_indices().nth(MAX_SHOWN) {
        Some((i, _)) => format!("{:?}…", &text[..i]),
        None => format!("{text:?}"),
    }
}

/// The vector inputs the runtime can feed, with their shapes per observation (batch
/// dimension excluded).
pub fn known_vector_inputs() -> [(&'static str, Vec<usize>); 4] {
    [
        (POSE_INPUT, vec![5]),
        (T_INPUT, vec![1]),
        (EXCLUSIONS_INPUT, vec![EXCLUSION_SLOTS, EXCLUSION_FEATURES]),
        (RECENT_ACTIONS_INPUT, vec![ACTION_HISTORY, 5]),
    ]
}

/// Order of the color planes of the image input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ChannelOrder {
    /// Red, green, blue (the renderer's order).
    Rgb,
    /// Blue, green, red.
    Bgr,
}

/// The image input `image` `[B, 3, height, width]`, channel-planar (NCHW), rows top to
/// bottom, each value `byte · pixel_scale` of the renderer's sRGB-encoded bytes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageSpec {
    /// Width in pixels; equals `renderer.observation_size`.
    pub width: u32,
    /// Height in pixels; equals `renderer.observation_size`.
    pub height: u32,
    /// Order of the three planes.
    pub channel_order: ChannelOrder,
    /// Factor applied to each 0..255 byte (1.0: the ONNX input is in [0, 255],
    /// docs/architecture.md § Policies; the network normalizes inside). Dimensionless,
    /// positive.
    pub pixel_scale: f32,
    /// What the image's planes show, in order. This runtime observes
    /// [`OBSERVED_CHANNELS`] (colour); a policy trained on other channels (depth, the
    /// roles' subject/structure mask) is refused, naming them. Absent in manifests
    /// written before channels were recorded, which means colour.
    #[serde(default = "observed_channels")]
    pub channels: Vec<ObservationChannel>,
}

/// What one or more planes of an observation image show.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObservationChannel {
    /// The rendered colour, three planes in `channel_order`.
    Rgb,
    /// Linear depth in meters, one plane.
    Depth,
    /// The roles' mask: subject, structure or nothing per pixel, one plane.
    Mask,
}

impl ObservationChannel {
    /// The manifest's name of the channel.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rgb => "rgb",
            Self::Depth => "depth",
            Self::Mask => "mask",
        }
    }
}

/// The channels this runtime's observations hold.
pub const OBSERVED_CHANNELS: &[ObservationChannel] = &[ObservationChannel::Rgb];

fn observed_channels() -> Vec<ObservationChannel> {
    OBSERVED_CHANNELS.to_vec()
}

/// One vector input of the policy.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VectorSpec {
    /// ONNX input name: one of `pose` (normalized pose, 5 values), `t` (t / T, 1 value),
    /// `exclusions` (4 slots × normalized pose, current distance, radius), `recent_actions`
    /// (the last 3 actions, most recent first).
    pub name: String,
    /// Shape per observation, batch dimension excluded: `[5]`, `[1]`, `[4, 7]`, `[3, 5]`.
    pub shape: Vec<usize>,
}

/// What the policy observes. The ONNX graph's inputs are, in this order, `image` and then
/// the vector inputs in the order of `vectors`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationSpec {
    /// The view image.
    pub image: ImageSpec,
    /// The vector inputs, in ONNX input order after `image`.
    pub vectors: Vec<VectorSpec>,
}

/// The renderer settings the observations were rendered with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RendererSpec {
    /// Side in pixels of the square observation image (the environment's
    /// `observation_size`).
    pub observation_size: u32,
    /// Vertical field of view in radians.
    pub vertical_fov: f32,
    /// [`crate::render::SHADING_VERSION`] of the renderer used in training.
    pub shading_version: u32,
}

/// How the policy was trained (informative; not checked).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingInfo {
    /// Environment steps (frames) of training.
    pub steps: u64,
    /// Mean undiscounted episode return of the final evaluation (sum of r_t over T steps).
    pub evaluation_return: f64,
    /// When training finished, as written by the trainer (ISO 8601 recommended,
    /// e.g. `2026-12-12` or `2026-12-12T21:30:00Z`).
    pub date: String,
}

/// The manifest `policy.json` beside `policy.onnx` (docs/architecture.md § Policies).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyManifest {
    /// Manifest format version; this runtime reads [`POLICY_FORMAT_VERSION`].
    pub format_version: u32,
    /// Training algorithm, e.g. `drqv2` or `curl` (informative).
    pub algorithm: String,
    /// The ONNX inputs.
    pub observation: ObservationSpec,
    /// Step size per action component in normalized pose units (x, y, z, yaw/π,
    /// pitch/(π/2)): an action of 1 moves this much along that axis. The environment's
    /// `action_scale`.
    pub action_step_sizes: [f32; 5],
    /// Steps per episode T (frames = T + 1).
    pub steps: usize,
    /// Exclusion slots in the observation (4).
    pub exclusion_slots: usize,
    /// Renderer settings of the observations.
    pub renderer: RendererSpec,
    /// [`crate::Scene::fingerprint`] (lowercase hex) of the scene the policy was trained
    /// on, or [`ANY_SCENE`] for a multi-scene policy.
    pub scene_fingerprint: String,
    /// The kind of scene a multi-scene policy was trained for (`"interior"`): it serves
    /// every scene detected as that kind ([`crate::scene_kind`]) and is refused on the
    /// others. Requires `scene_fingerprint` [`ANY_SCENE`]; absent for a policy bound to
    /// one scene (and in manifests written before scene kinds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene_kind: Option<crate::SceneKind>,
    /// [`crate::reward::REWARD_VERSION`] of the reward the policy was trained on. Absent
    /// in manifests written before reward versions existed, which means version 1.
    #[serde(default = "first_reward_version")]
    pub reward_version: u32,
    /// Training record.
    pub training: TrainingInfo,
}

fn first_reward_version() -> u32 {
    1
}

impl PolicyManifest {
    /// The input names in ONNX input order: `image`, then the vectors.
    pub fn input_names(&self) -> Vec<&str> {
        std::iter::once(IMAGE_INPUT).chain(self.observation.vectors.iter().map(|v| v.name.as_str())).collect()
    }

    /// True for a multi-scene policy ([`ANY_SCENE`]).
    pub fn is_any_scene(&self) -> bool {
        self.scene_fingerprint.trim().eq_ignore_ascii_case(ANY_SCENE)
    }

    /// Every way the manifest is unusable by this runtime, as sentences (empty: valid).
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        let img = &self.observation.image;
        let size = self.renderer.observation_size;
        if size == 0 || size > MAX_IMAGE_SIDE {
            out.push(format!("renderer.observation_size {size} must be within 1..={MAX_IMAGE_SIDE} px"));
        }
        if img.width != size || img.height != size {
            out.push(format!("observation.image is {}x{} px but renderer.observation_size is {size} (observations are square renders)", img.width, img.height));
        }
        if img.channels.len() > MAX_CHANNELS {
            out.push(format!("observation.image.channels lists {} entries; at most {MAX_CHANNELS}", img.channels.len()));
        } else if img.channels != OBSERVED_CHANNELS {
            let names = |list: &[ObservationChannel]| list.iter().map(|c| c.name()).collect::<Vec<_>>().join(", ");
            let extra: Vec<ObservationChannel> = img.channels.iter().copied().filter(|c| !OBSERVED_CHANNELS.contains(c)).collect();
            let why = if extra.is_empty() { String::new() } else { format!(": it was trained on {}, which this runtime does not render", names(&extra)) };
            out.push(format!("observation.image.channels is [{}] but this runtime observes [{}]{why}", names(&img.channels), names(OBSERVED_CHANNELS)));
        }
        if !(img.pixel_scale.is_finite() && img.pixel_scale > 0.0) {
            out.push(format!("observation.image.pixel_scale {} must be positive and finite", img.pixel_scale));
        }
        let fov = self.renderer.vertical_fov;
        if !(fov > 0.0 && fov < std::f32::consts::PI) {
            out.push(format!("renderer.vertical_fov {fov} rad must be in (0, π)"));
        }
        if self.steps == 0 || self.steps > MAX_STEPS {
            out.push(format!("steps (T) {} must be within 1..={MAX_STEPS}", self.steps));
        }
        for (field, text) in [("algorithm", &self.algorithm), ("training.date", &self.training.date)] {
            if text.len() > MAX_TEXT_BYTES {
                out.push(format!("{field} is {} bytes long; at most {MAX_TEXT_BYTES}", text.len()));
            }
        }
        if self.training.steps > MAX_TRAINING_STEPS {
            out.push(format!("training.steps {} must be at most {MAX_TRAINING_STEPS}", self.training.steps));
        }
        if !self.training.evaluation_return.is_finite() {
            out.push(format!("training.evaluation_return {} must be finite", self.training.evaluation_return));
        }
        if self.action_step_sizes.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            out.push(format!("action_step_sizes {:?} must be positive and finite", self.action_step_sizes));
        }
        if self.exclusion_slots != EXCLUSION_SLOTS {
            out.push(format!("exclusion_slots is {} but this runtime observes {EXCLUSION_SLOTS}", self.exclusion_slots));
        }
        let fp = self.scene_fingerprint.trim();
        if self.scene_fingerprint.len() > MAX_FINGERPRINT_BYTES {
            out.push(format!("scene_fingerprint is {} bytes long; at most {MAX_FINGERPRINT_BYTES}", self.scene_fingerprint.len()));
        } else if !self.is_any_scene() && (fp.is_empty() || !fp.chars().all(|c| c.is_ascii_hexdigit())) {
            out.push(format!("scene_fingerprint {:?} must be a hex string (Scene::fingerprint) or \"{ANY_SCENE}\"", self.scene_fingerprint));
        }
        if self.scene_kind.is_some() && !self.is_any_scene() {
            out.push(format!("scene_kind {:?} is for a multi-scene policy, whose scene_fingerprint must be \"{ANY_SCENE}\"", self.scene_kind.map(|k| k.name()).unwrap_or_default()));
        }
        let known = known_vector_inputs();
        let vectors = &self.observation.vectors;
        if vectors.len() > MAX_VECTOR_INPUTS {
            // One line, not one per entry: the list may be very long.
            out.push(format!("observation.vectors lists {} inputs; at most {MAX_VECTOR_INPUTS}", vectors.len()));
            return out;
        }
        let mut seen: Vec<&str> = Vec::new();
        for v in vectors {
            if v.name.len() > MAX_TEXT_BYTES {
                out.push(format!("observation.vectors: an input name is {} bytes long; at most {MAX_TEXT_BYTES}", v.name.len()));
                continue;
            }
            match known.iter().find(|(name, _)| *name == v.name) {
                None => out.push(format!(
                    "observation.vectors: unknown input {}; the runtime provides {}",
                    shown(&v.name),
                    known.iter().map(|(n, s)| format!("{n} {s:?}")).collect::<Vec<_>>().join(", ")
                )),
                Some((name, shape)) => {
                    if v.shape.len() > MAX_SHAPE_DIMS {
                        out.push(format!("observation.vectors: {name} has a shape of {} dimensions; at most {MAX_SHAPE_DIMS} (the runtime provides {shape:?})", v.shape.len()));
                    } else if &v.shape != shape {
                        out.push(format!("observation.vectors: {name} has shape {:?} but the runtime provides {shape:?}", v.shape));
                    }
                    if seen.contains(name) {
                        out.push(format!("observation.vectors: {name} is listed twice"));
                    }
                    seen.push(*name);
                }
            }
        }
        for (name, _) in &known {
            if !seen.contains(name) {
                out.push(format!("observation.vectors: input {name} is missing"));
            }
        }
        out
    }
}
