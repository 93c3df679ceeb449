//! Why a policy could not be loaded, accepted or run, and what differs when it does not
//! fit an environment.

use std::fmt;
use std::path::PathBuf;

/// Why a policy could not be loaded, accepted or run.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A file is larger than this runtime reads for its kind.
    #[error("{}: the file holds more than the {max} bytes read for a {what}", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// What kind of file (`policy manifest`, `ONNX model`).
        what: &'static str,
        /// The most bytes read.
        max: u64,
    },
    /// The manifest is not valid JSON, misses or mistypes a field (the serde message), or
    /// holds values this runtime cannot use.
    #[error("{}: invalid policy manifest: {message}", path.display())]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The manifest is of a format version this runtime does not read.
    #[error("{}: policy manifest format version {found} is not supported (this runtime reads version {supported})", path.display())]
    UnknownFormatVersion {
        /// The manifest file.
        path: PathBuf,
        /// The version in the file.
        found: u64,
        /// The version this runtime reads.
        supported: u32,
    },
    /// The network file is not an ONNX model.
    #[error("{}: not an ONNX model: {message}", path.display())]
    NotOnnx {
        /// The network file.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
    /// The network's inputs or outputs differ from what the manifest and the runtime
    /// expect (names, order, shapes, element types).
    #[error("{}: does not match the manifest {}: {message}", model.display(), manifest.display())]
    Interface {
        /// The network file.
        model: PathBuf,
        /// The manifest file.
        manifest: PathBuf,
        /// What differs.
        message: String,
    },
    /// tract could not load or optimize the network.
    #[error("{}: cannot load the ONNX policy: {message}", path.display())]
    Model {
        /// The network file.
        path: PathBuf,
        /// What tract said.
        message: String,
    },
    /// The policy was trained for other settings than those it would run with.
    #[error("{}: the policy does not fit this environment: {}", path.display(), join(mismatches))]
    Incompatible {
        /// The manifest file.
        path: PathBuf,
        /// Every difference.
        mismatches: Vec<Mismatch>,
    },
    /// An observation does not have the shape the policy expects.
    #[error("observation {index}: {message}")]
    BadObservation {
        /// Position in the batch.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// The forward pass failed.
    #[error("{}: running the policy failed: {message}", path.display())]
    Run {
        /// The network file.
        path: PathBuf,
        /// What tract said.
        message: String,
    },
    /// The network produced NaN or infinity.
    #[error("{}: observation {index}: the policy output {action:?} is not finite", path.display())]
    NonFiniteAction {
        /// The network file.
        path: PathBuf,
        /// Position in the batch.
        index: usize,
        /// The raw output.
        action: [f32; 5],
    },
}

fn join(m: &[Mismatch]) -> String {
    let mut s = m.iter().map(Mismatch::to_string).collect::<Vec<_>>().join("; ");
    if m.iter().any(|m| matches!(m, Mismatch::SceneFingerprint { .. })) {
        s.push_str(" (a multi-scene policy may be run on a new scene with allow_any_scene)");
    }
    s
}

/// One way a policy and an environment differ ([`Policy::check_compatible`]). Each shows
/// the policy's value first.
#[derive(Clone, Debug, PartialEq)]
pub enum Mismatch {
    /// Different scene.
    SceneFingerprint {
        /// The manifest's fingerprint.
        policy: String,
        /// The scene's fingerprint.
        scene: String,
    },
    /// Trained for another kind of scene ([`crate::SceneKind`]).
    SceneKind {
        /// The manifest's `scene_kind`.
        policy: crate::SceneKind,
        /// The scene's detected kind.
        scene: crate::SceneKind,
    },
    /// Different observation image side in pixels.
    ObservationSize {
        /// The policy's.
        policy: u32,
        /// The environment's.
        env: u32,
    },
    /// Different episode length T in steps.
    Steps {
        /// The policy's.
        policy: usize,
        /// The environment's.
        env: usize,
    },
    /// Different action step sizes (normalized units per unit action).
    ActionStepSizes {
        /// The policy's.
        policy: [f32; 5],
        /// The environment's.
        env: [f32; 5],
    },
    /// Different shading model.
    ShadingVersion {
        /// The policy's.
        policy: u32,
        /// This runtime's renderer's [`SHADING_VERSION`].
        renderer: u32,
    },
    /// Trained on another definition of the reward ([`REWARD_VERSION`]).
    RewardVersion {
        /// The policy's.
        policy: u32,
        /// This runtime's.
        runtime: u32,
    },
    /// Different vertical field of view in radians.
    VerticalFov {
        /// The policy's.
        policy: f32,
        /// The renderer's.
        renderer: f32,
    },
}

fn short(fingerprint: &str) -> String {
    const SHOWN: usize = 16;
    match fingerprint.char_indices().nth(SHOWN) {
        Some((i, _)) => format!("{}…", &fingerprint[..i]),
        None => fingerprint.to_string(),
    }
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Mismatch::SceneFingerprint { policy, scene } => write!(f, "trained on scene fingerprint {}, this scene is {}", short(policy), short(scene)),
            Mismatch::SceneKind { policy, scene } => write!(f, "trained for {policy} scenes, this scene is detected as {scene} (plan it with the CMA-ES planner, or pass the scene kind if the detection is wrong)"),
            Mismatch::ObservationSize { policy, env } => write!(f, "observation size {policy} vs {env} px (policy vs environment)"),
            Mismatch::Steps { policy, env } => write!(f, "T {policy} vs {env} steps (policy vs environment)"),
            Mismatch::ActionStepSizes { policy, env } => write!(f, "action step sizes {policy:?} vs {env:?} (policy vs environment)"),
            Mismatch::ShadingVersion { policy, renderer } => write!(f, "shading version {policy} vs {renderer} (policy vs renderer)"),
            Mismatch::RewardVersion { policy, runtime } => write!(f, "trained on reward version {policy}, this runtime's reward is version {runtime} (retrain the policy on this runtime's environment)"),
            Mismatch::VerticalFov { policy, renderer } => write!(f, "fov {policy} vs {renderer} rad (policy vs renderer)"),
        }
    }
}
