//! Camera styles learned from reference shots: the Seq2Seq ConvLSTM imitation of
//! "Learning to Film from Professional Human Motion Videos" (Huang et al., CVPR 2019) on
//! our renderer (docs/architecture.md § Style imitation).
//!
//! - [`reference`]: reference shots, a camera path paired with a subject's motion; the
//!   generator of labelled styles (the parametric shot modes with a human operator's
//!   timing, easing, overshoot and hand-held wobble).
//! - [`features`]: what the network sees of each step, rendered: 13 keypoint heatmaps, a
//!   downsampled background image and the exact optical flow, 40 × 20 each.
//! - [`flow`]: exact camera-induced flow from depth and the camera's step, and the step
//!   recovered from a flow.
//! - [`model`]: the trained network (`style_model.onnx` + `style_model.json`), run with
//!   tract.
//! - [`rollout`]: [`imitate`], a shot driven by the network's predicted motion, with the
//!   runtime's collision checks and smoothing.
//!
//! Units: meters, radians, +Y up; flows in pixels of the 40 × 20 feature grid (x right,
//! y down).

pub mod features;
pub mod flow;
pub mod model;
pub mod reference;
pub mod rollout;

pub use features::{FeatureSequence, FeatureRenderer};
pub use flow::{apply_step, camera_flow, step_between, step_from_flow, CameraStep, PixelGrid};
pub use model::{ModelError, Prediction, StyleModel, StyleModelManifest};
pub use reference::{reference_shot, OperatorVariation, ReferenceShot, Style};
pub use rollout::{imitate, ImitateError, ImitateRequest, ImitationShot, StepMotion};

/// Feature maps' width, pixels.
pub const FEATURE_WIDTH: usize = 40;
/// Feature maps' height, pixels.
pub const FEATURE_HEIGHT: usize = 20;
/// Keypoint heatmap channels (the built-in figure's 13 keypoints, in
/// [`crate::subject::KEYPOINT_NAMES`] order).
pub const KEYPOINT_CHANNELS: usize = 13;
/// Background channels (RGB in [0, 1]).
pub const BACKGROUND_CHANNELS: usize = 3;
/// Flow channels (dx, dy in feature pixels).
pub const FLOW_CHANNELS: usize = 2;
/// Channels per step: keypoints, then background, then flow (18, as in the paper).
pub const FEATURE_CHANNELS: usize = KEYPOINT_CHANNELS + BACKGROUND_CHANNELS + FLOW_CHANNELS;
/// First background channel.
pub const BACKGROUND_CHANNEL: usize = KEYPOINT_CHANNELS;
/// First flow channel.
pub const FLOW_CHANNEL: usize = KEYPOINT_CHANNELS + BACKGROUND_CHANNELS;
/// Network steps per second: a step is 3 frames of a 24 fps shot.
pub const STEP_HZ: f32 = 8.0;
/// Past steps the network reads (M = 8: one second, one stride of the figure's walk and
/// an operator's reaction time).
pub const PAST_STEPS: usize = 8;
/// Future steps it predicts (N = 8: one second ahead, the horizon over which a style's
/// move is recognisable; the rollout replans every step).
pub const FUTURE_STEPS: usize = 8;
/// Features are rendered at this multiple of the feature grid and averaged down, so the
/// background is antialiased and the flow is the mean of the finer pixels' flows.
pub const RENDER_SCALE: usize = 2;
/// Gaussian σ of a keypoint heatmap, feature pixels.
pub const HEATMAP_SIGMA_PX: f32 = 1.0;

/// Names of the 18 feature channels, in order.
pub fn channel_names() -> Vec<String> {
    let mut names: Vec<String> = crate::subject::KEYPOINT_NAMES.iter().map(|k| format!("heatmap:{k}")).collect();
    names.extend(["background:r", "background:g", "background:b", "flow:x", "flow:y"].map(String::from));
    names
}
