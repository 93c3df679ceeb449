//! Trained GAIT policies (docs/architecture.md § Policies): `policy.onnx` +
//! `policy.json`, run with tract.
//!
//! A [`Policy`] maps a batch of [`Observation`]s to actions in [−1, 1]⁵ with one forward
//! pass. Its ONNX graph has the inputs `image` `[B, 3, H, W]` (f32, 0..255 by default,
//! channel-planar, rows top to bottom), `pose` `[B, 5]`, `t` `[B, 1]`, `exclusions`
//! `[B, 4, 7]` and `recent_actions` `[B, 3, 5]` (normalized units, as in the observation)
//! and the output `action` `[B, 5]`. The manifest ([`PolicyManifest`]) records how the
//! policy was trained; [`Policy::check_compatible`] refuses an environment that differs.
//!
//! Batch size: a graph with a symbolic batch dimension runs any batch in one forward; a
//! graph exported with a fixed batch n runs batches in chunks of n (the last one padded).
//! The symbolic plan is optimized once and not re-specialized per batch size: measured on
//! the 2-core development machine with the test network, a plan specialized for B = 1 ran
//! 0.26–0.28 ms instead of 0.57–0.63 ms and larger B gained 0–45 %, but the B = 1
//! specialization changed results in the last bits, so a batch would no longer give the
//! same actions as its single calls. With one plan it does, bit for bit.
//!
//! Inference is deterministic (the same observations give bit-identical actions), and a
//! [`Policy`] is `Send + Sync`: [`Policy::act`] takes `&self` and may run from several
//! threads at once.

mod error;
mod manifest;
mod signature;

pub use error::{Mismatch, PolicyError};

pub use manifest::{
    known_vector_inputs, ChannelOrder, ImageSpec, ObservationChannel, ObservationSpec, PolicyManifest, RendererSpec, TrainingInfo, VectorSpec, ACTION_OUTPUT, ANY_SCENE, EXCLUSIONS_INPUT, IMAGE_INPUT,
    MAX_CHANNELS, MAX_FINGERPRINT_BYTES, MAX_IMAGE_SIDE, MAX_SHAPE_DIMS, MAX_STEPS, MAX_TEXT_BYTES, MAX_TRAINING_STEPS, MAX_VECTOR_INPUTS, OBSERVED_CHANNELS, POLICY_FORMAT_VERSION, POSE_INPUT, RECENT_ACTIONS_INPUT, T_INPUT,
};

/// Largest manifest file read, bytes (a real one is a few KiB).
pub const MAX_MANIFEST_BYTES: u64 = 1 << 20;

/// Largest ONNX file read, bytes (the shipped policies are a few MiB).
pub const MAX_ONNX_BYTES: u64 = 2 << 30;

/// Reads at most `max` bytes of `path`; a longer file is refused before it is read whole
/// (docs/architecture.md § Hardening).
fn read_bounded(path: &Path, max: u64, what: &'static str) -> Result<Vec<u8>, PolicyError> {
    use std::io::Read;
    let io = |source| PolicyError::Io { path: path.to_path_buf(), source };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(max + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(PolicyError::TooLarge { path: path.to_path_buf(), what, max });
    }
    Ok(bytes)
}

use std::fmt;

use signature::{show_shape, value_info, Batch, Dim, Input, ONNX_FLOAT};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use tract_onnx::prelude::*;

use crate::env::{EnvConfig, Observation};
use crate::render::{DEFAULT_VERTICAL_FOV, SHADING_VERSION};
use crate::reward::REWARD_VERSION;
use crate::scene_kind::SceneKind;

/// What a policy is checked against about a scene ([`Policy::mismatches`]): its
/// fingerprint (for a policy bound to one scene) and its kind (for a multi-scene policy
/// trained on one kind).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneIdentity {
    /// [`crate::Scene::fingerprint`].
    pub fingerprint: String,
    /// The scene's kind ([`crate::scene_kind::detect`], or the host's override).
    pub kind: SceneKind,
}

impl SceneIdentity {
    /// The fingerprint and detected kind of `scene` (builds its collision mesh once).
    pub fn of(scene: &crate::Scene) -> Result<Self, crate::collide::CollideError> {
        Ok(Self { fingerprint: scene.fingerprint(), kind: crate::scene_kind::detect(scene)?.kind })
    }
}

/// File name of the network in a policy folder.
pub const POLICY_ONNX: &str = "policy.onnx";
/// File name of the manifest in a policy folder.
pub const POLICY_JSON: &str = "policy.json";

/// Largest difference in radians between two fields of view that still match (JSON round
/// trips of f32 values through other languages).
pub const FOV_TOLERANCE: f32 = 1e-5;

/// Largest relative difference between two action step sizes that still match.
pub const STEP_SIZE_TOLERANCE: f32 = 1e-6;

/// A trained policy ready to run.
pub struct Policy {
    manifest: PolicyManifest,
    model_path: PathBuf,
    manifest_path: PathBuf,
    inputs: Vec<Input>,
    output_index: usize,
    batch: Batch,
    plan: Arc<TypedRunnableModel>,
    allow_any_scene: bool,
}

impl fmt::Debug for Policy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Policy")
            .field("model", &self.model_path)
            .field("manifest", &self.manifest_path)
            .field("batch", &self.batch)
            .field("allow_any_scene", &self.allow_any_scene)
            .field("spec", &self.manifest)
            .finish()
    }
}

/// Reads and checks a manifest file.
pub fn read_manifest(path: &Path) -> Result<PolicyManifest, PolicyError> {
    let bytes = read_bounded(path, MAX_MANIFEST_BYTES, "policy manifest")?;
    let text = String::from_utf8(bytes).map_err(|_| PolicyError::Manifest { path: path.to_path_buf(), message: "the file is not UTF-8 text".into() })?;
    parse_manifest(&text, path)
}

/// Parses and checks manifest text; `path` names it in errors.
pub fn parse_manifest(text: &str, path: &Path) -> Result<PolicyManifest, PolicyError> {
    let bad = |message: String| PolicyError::Manifest { path: path.to_path_buf(), message };
    // The version first: a newer manifest gets "unknown version", not a field error.
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
    let version = value.get("format_version").ok_or_else(|| bad("missing field `format_version`".into()))?;
    let found = version.as_u64().ok_or_else(|| bad(format!("format_version must be a non-negative integer, got {version}")))?;
    if found != u64::from(POLICY_FORMAT_VERSION) {
        return Err(PolicyError::UnknownFormatVersion { path: path.to_path_buf(), found, supported: POLICY_FORMAT_VERSION });
    }
    let manifest: PolicyManifest = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
    let problems = manifest.problems();
    if !problems.is_empty() {
        return Err(bad(problems.join("; ")));
    }
    Ok(manifest)
}

impl Policy {
    /// Loads `policy.onnx` and `policy.json` from `dir`.
    pub fn load_dir(dir: &Path) -> Result<Self, PolicyError> {
        Self::load(&dir.join(POLICY_ONNX), Some(&dir.join(POLICY_JSON)))
    }

    /// Loads the network `onnx` and its manifest (`manifest`, or `onnx` with the extension
    /// `.json`), checks that they agree with each other and with this runtime, and
    /// optimizes the network.
    pub fn load(onnx: &Path, manifest: Option<&Path>) -> Result<Self, PolicyError> {
        let manifest_path = manifest.map(Path::to_path_buf).unwrap_or_else(|| onnx.with_extension("json"));
        let spec = read_manifest(&manifest_path)?;
        let bytes = read_bounded(onnx, MAX_ONNX_BYTES, "ONNX model")?;
        Self::from_parts(&bytes, spec, onnx, &manifest_path)
    }

    /// A policy from the bytes of its ONNX file and its manifest text (a policy built
    /// into a program); `onnx` and `manifest_path` name them in errors.
    pub fn from_bytes(bytes: &[u8], manifest_text: &str, onnx: &Path, manifest_path: &Path) -> Result<Self, PolicyError> {
        let spec = parse_manifest(manifest_text, manifest_path)?;
        Self::from_parts(bytes, spec, onnx, manifest_path)
    }

    fn from_parts(bytes: &[u8], spec: PolicyManifest, onnx: &Path, manifest_path: &Path) -> Result<Self, PolicyError> {
        let manifest_path = manifest_path.to_path_buf();
        let framework = tract_onnx::onnx().with_ignore_output_shapes(true);
        let not_onnx = |message: String| PolicyError::NotOnnx { path: onnx.to_path_buf(), message };
        let proto = framework.proto_model_for_read(&mut &bytes[..]).map_err(|e| not_onnx(format!("{e:#}")))?;
        let graph = proto.graph.as_ref().ok_or_else(|| not_onnx("the file holds no graph".into()))?;
        if graph.node.is_empty() || graph.output.is_empty() {
            return Err(not_onnx("the graph has no nodes or no outputs".into()));
        }
        let interface = |message: String| PolicyError::Interface { model: onnx.to_path_buf(), manifest: manifest_path.clone(), message };

        // Inputs: the graph's, minus initializers listed as inputs (old exporters).
        let initializers: std::collections::HashSet<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
        let declared: Vec<_> = graph.input.iter().filter(|v| !initializers.contains(v.name.as_str())).map(value_info).collect();
        let expected = spec.input_names();
        let names: Vec<&str> = declared.iter().map(|(n, _, _)| n.as_str()).collect();
        if names != expected {
            let detail = match names.iter().zip(&expected).position(|(a, b)| a != b) {
                Some(i) => format!("input {i} is `{}`, the manifest expects `{}`", names[i], expected[i]),
                None => format!("the graph has {} inputs, the manifest lists {}", names.len(), expected.len()),
            };
            return Err(interface(format!("{detail} (graph inputs {names:?}, manifest inputs {expected:?})")));
        }
        let side = spec.renderer.observation_size as usize;
        let inputs: Vec<Input> = expected.iter().filter_map(|n| Input::from_name(n)).collect();
        if inputs.len() != expected.len() {
            return Err(interface(format!("unknown input among {expected:?}")));
        }
        let mut fixed_batches = Vec::new();
        let mut batch_name = None;
        for ((name, elem, shape), kind) in declared.iter().zip(&inputs) {
            if let Some(e) = elem {
                if *e != ONNX_FLOAT && *e != 0 {
                    return Err(interface(format!("input `{name}` has ONNX element type {e}, expected float (1)")));
                }
            }
            let Some(shape) = shape else { continue };
            let want = kind.shape(side);
            let ok = shape.len() == want.len() + 1 && shape[1..].iter().zip(&want).all(|(d, &w)| !matches!(d, Dim::Fixed(v) if *v != w as i64));
            if !ok {
                return Err(interface(format!("input `{name}` has shape {}, the manifest implies [B, {}]", show_shape(shape), want.iter().map(usize::to_string).collect::<Vec<_>>().join(", "))));
            }
            match &shape[0] {
                Dim::Fixed(n) if *n >= 1 => fixed_batches.push((name.clone(), *n as usize)),
                Dim::Fixed(n) => return Err(interface(format!("input `{name}` has batch dimension {n}"))),
                Dim::Param(p) => {
                    batch_name.get_or_insert_with(|| p.clone());
                }
                Dim::Unknown => {}
            }
        }
        let batch = match fixed_batches.first() {
            None => Batch::Symbolic(batch_name.unwrap_or_else(|| "B".into())),
            Some((_, n)) => {
                if let Some((other, m)) = fixed_batches.iter().find(|(_, m)| m != n) {
                    return Err(interface(format!("inputs disagree on the batch size: `{}` has {n}, `{other}` has {m}", fixed_batches[0].0)));
                }
                Batch::Fixed(*n)
            }
        };

        // Output `action` [B, 5].
        let outputs: Vec<_> = graph.output.iter().map(value_info).collect();
        let output_index = outputs.iter().position(|(n, _, _)| n == ACTION_OUTPUT).ok_or_else(|| {
            interface(format!("the graph has no output `{ACTION_OUTPUT}` (outputs {:?})", outputs.iter().map(|(n, _, _)| n.as_str()).collect::<Vec<_>>()))
        })?;
        if let (_, _, Some(shape)) = &outputs[output_index] {
            if shape.len() != 2 || matches!(shape[1], Dim::Fixed(v) if v != 5) {
                return Err(interface(format!("output `{ACTION_OUTPUT}` has shape {}, expected [B, 5]", show_shape(shape))));
            }
        }

        // Build and optimize with the runtime's input facts.
        let model_err = |e: TractError| PolicyError::Model { path: onnx.to_path_buf(), message: format!("{e:#}") };
        let dir = onnx.parent().and_then(Path::to_str);
        let parsed = framework.parse(&proto, dir).map_err(model_err)?;
        if !parsed.unresolved_inputs.is_empty() {
            return Err(PolicyError::Model { path: onnx.to_path_buf(), message: format!("unresolved inputs {:?}", parsed.unresolved_inputs) });
        }
        let mut model = parsed.model;
        let batch_dim: TDim = match &batch {
            Batch::Symbolic(name) => model.sym(name).into(),
            Batch::Fixed(n) => (*n).into(),
        };
        for (i, kind) in inputs.iter().enumerate() {
            let mut shape: TVec<TDim> = tvec![batch_dim.clone()];
            shape.extend(kind.shape(side).into_iter().map(TDim::from));
            model.set_input_fact(i, f32::fact(shape).into()).map_err(model_err)?;
        }
        let typed = model.into_optimized().map_err(model_err)?;
        let fact = typed.output_fact(output_index).map_err(model_err)?;
        if fact.datum_type != f32::datum_type() || fact.shape.rank() != 2 || fact.shape[1] != TDim::from(5) || fact.shape[0] != batch_dim {
            return Err(interface(format!("output `{ACTION_OUTPUT}` is {fact:?} for the declared inputs, expected f32 [{batch_dim}, 5]")));
        }
        let plan = typed.into_runnable().map_err(model_err)?;
        Ok(Self { manifest: spec, model_path: onnx.to_path_buf(), manifest_path, inputs, output_index, batch, plan, allow_any_scene: false })
    }

    /// The manifest.
    pub fn manifest(&self) -> &PolicyManifest {
        &self.manifest
    }

    /// The network file it was loaded from.
    pub fn model_path(&self) -> &Path {
        &self.model_path
    }

    /// The manifest file it was loaded from.
    pub fn manifest_path(&self) -> &Path {
        &self.manifest_path
    }

    /// The graph's fixed batch size, or `None` when its batch dimension is symbolic (any
    /// batch runs in one forward).
    pub fn fixed_batch(&self) -> Option<usize> {
        match self.batch {
            Batch::Fixed(n) => Some(n),
            Batch::Symbolic(_) => None,
        }
    }

    /// Whether [`Policy::check_compatible`] skips the scene fingerprint check.
    pub fn allows_any_scene(&self) -> bool {
        self.allow_any_scene
    }

    /// Skip (true) or enforce (false, the default) the scene fingerprint in
    /// [`Policy::check_compatible`], e.g. to run a policy trained on other scenes on a new
    /// one. Every other check stays.
    pub fn set_allow_any_scene(&mut self, allow: bool) {
        self.allow_any_scene = allow;
    }

    /// Loads from a folder holding policy.onnx + policy.json ([`Policy::load_dir`]) or
    /// from the .onnx file with its manifest beside it ([`Policy::load`]).
    pub fn open(path: &Path) -> Result<Policy, PolicyError> {
        if path.is_dir() {
            Self::load_dir(path)
        } else {
            Self::load(path, None)
        }
    }

    /// `base` with what the policy was trained with: T, action step sizes and
    /// observation size from the manifest.
    fn trained(&self, base: &EnvConfig) -> EnvConfig {
        let m = &self.manifest;
        EnvConfig { steps: m.steps, action_scale: m.action_step_sizes, observation_size: m.renderer.observation_size, ..base.clone() }
    }

    /// The environment configuration the policy was trained with: T, action step sizes
    /// and observation size from the manifest, everything else the defaults.
    pub fn env_config(&self) -> EnvConfig {
        self.trained(&EnvConfig::default())
    }

    /// The configuration a tour with this policy runs with on `scene`: `base` with the policy's training settings, once the policy
    /// is checked to fit that scene rendered at the default field of view.
    pub fn tour_config(&self, base: &EnvConfig, scene: &SceneIdentity) -> Result<EnvConfig, PolicyError> {
        let config = self.trained(base);
        self.check_compatible(scene, &config, DEFAULT_VERTICAL_FOV)?;
        Ok(config)
    }

    /// Every difference between what the policy was trained with and an environment on
    /// `scene` (its fingerprint, or for a multi-scene policy its kind), `config`, and
    /// renders with a vertical field of view of `fov` radians and this runtime's
    /// [`SHADING_VERSION`]. Empty when it fits.
    pub fn mismatches(&self, scene: &SceneIdentity, config: &EnvConfig, fov: f32) -> Vec<Mismatch> {
        let m = &self.manifest;
        let mut out = Vec::new();
        if !self.allow_any_scene && !m.is_any_scene() && !m.scene_fingerprint.trim().eq_ignore_ascii_case(scene.fingerprint.trim()) {
            out.push(Mismatch::SceneFingerprint { policy: m.scene_fingerprint.clone(), scene: scene.fingerprint.clone() });
        }
        if let Some(kind) = m.scene_kind.filter(|&k| !self.allow_any_scene && k != scene.kind) {
            out.push(Mismatch::SceneKind { policy: kind, scene: scene.kind });
        }
        if m.renderer.observation_size != config.observation_size {
            out.push(Mismatch::ObservationSize { policy: m.renderer.observation_size, env: config.observation_size });
        }
        if m.steps != config.steps {
            out.push(Mismatch::Steps { policy: m.steps, env: config.steps });
        }
        let close = |a: f32, b: f32| (a - b).abs() <= STEP_SIZE_TOLERANCE * a.abs().max(b.abs());
        if !m.action_step_sizes.iter().zip(&config.action_scale).all(|(a, b)| close(*a, *b)) {
            out.push(Mismatch::ActionStepSizes { policy: m.action_step_sizes, env: config.action_scale });
        }
        if m.renderer.shading_version != SHADING_VERSION {
            out.push(Mismatch::ShadingVersion { policy: m.renderer.shading_version, renderer: SHADING_VERSION });
        }
        if m.reward_version != REWARD_VERSION {
            out.push(Mismatch::RewardVersion { policy: m.reward_version, runtime: REWARD_VERSION });
        }
        // False for a NaN fov too.
        let fov_matches = (m.renderer.vertical_fov - fov).abs() <= FOV_TOLERANCE;
        if !fov_matches {
            out.push(Mismatch::VerticalFov { policy: m.renderer.vertical_fov, renderer: fov });
        }
        out
    }

    /// Refuses to run in an environment that differs from the policy's training (see
    /// [`Policy::mismatches`]); the error lists every difference.
    pub fn check_compatible(&self, scene: &SceneIdentity, config: &EnvConfig, fov: f32) -> Result<(), PolicyError> {
        let mismatches = self.mismatches(scene, config, fov);
        if mismatches.is_empty() {
            Ok(())
        } else {
            Err(PolicyError::Incompatible { path: self.manifest_path.clone(), mismatches })
        }
    }

    /// Actions in [−1, 1]⁵ for a batch of observations, in order: one forward pass (or one
    /// per chunk for a fixed-batch graph). An image of the wrong size or a non-finite
    /// vector value is refused before the forward (some kernels, e.g. tract's tanh, turn
    /// NaN into finite garbage); outputs are clamped to [−1, 1], NaN or infinity in them is
    /// an error. The same observations give bit-identical actions.
    pub fn act(&self, observations: &[Observation]) -> Result<Vec<[f32; 5]>, PolicyError> {
        let side = self.manifest.renderer.observation_size as usize;
        for (index, o) in observations.iter().enumerate() {
            if o.image.len() != side * side * 3 {
                return Err(PolicyError::BadObservation { index, message: format!("image has {} bytes, the policy needs {side}×{side}×3 = {}", o.image.len(), side * side * 3) });
            }
            let vectors: [(&str, &[f32]); 4] = [(POSE_INPUT, &o.pose), (T_INPUT, std::slice::from_ref(&o.t)), (EXCLUSIONS_INPUT, o.exclusions.as_flattened()), (RECENT_ACTIONS_INPUT, o.recent_actions.as_flattened())];
            if let Some((name, values)) = vectors.iter().find(|(_, v)| !v.iter().all(|x| x.is_finite())) {
                return Err(PolicyError::BadObservation { index, message: format!("{name} holds a value that is not finite: {values:?}") });
            }
        }
        let mut actions = Vec::with_capacity(observations.len());
        match self.batch {
            Batch::Symbolic(_) => {
                if !observations.is_empty() {
                    self.forward(observations, 0, observations.len(), &mut actions)?;
                }
            }
            Batch::Fixed(n) => {
                for (k, chunk) in observations.chunks(n).enumerate() {
                    if chunk.len() == n {
                        self.forward(chunk, k * n, n, &mut actions)?;
                    } else {
                        // Pad with copies of the last observation; their actions are dropped.
                        let mut padded = chunk.to_vec();
                        padded.resize(n, chunk[chunk.len() - 1].clone());
                        let mut all = Vec::with_capacity(n);
                        self.forward(&padded, k * n, n, &mut all)?;
                        actions.extend_from_slice(&all[..chunk.len()]);
                    }
                }
            }
        }
        Ok(actions)
    }

    /// One forward of `obs` (exactly `batch` of them); `first` is the batch index of
    /// `obs[0]` for error messages.
    fn forward(&self, obs: &[Observation], first: usize, batch: usize, out: &mut Vec<[f32; 5]>) -> Result<(), PolicyError> {
        let run_err = |e: TractError| PolicyError::Run { path: self.model_path.clone(), message: format!("{e:#}") };
        let inputs: TVec<TValue> = self.inputs.iter().map(|&kind| self.input_tensor(kind, obs).map(IntoTValue::into_tvalue)).collect::<TractResult<_>>().map_err(run_err)?;
        let outputs = crate::tract_cpu::run(&self.plan, inputs).map_err(run_err)?;
        let action = outputs.get(self.output_index).ok_or_else(|| PolicyError::Run { path: self.model_path.clone(), message: format!("the plan returned {} outputs", outputs.len()) })?;
        let view = action.to_plain_array_view::<f32>().map_err(run_err)?;
        if view.shape() != [batch, 5] {
            return Err(PolicyError::Run { path: self.model_path.clone(), message: format!("output `{ACTION_OUTPUT}` has shape {:?}, expected [{batch}, 5]", view.shape()) });
        }
        let values = view.iter().copied().collect::<Vec<f32>>();
        for (i, row) in values.chunks_exact(5).enumerate() {
            let action = [row[0], row[1], row[2], row[3], row[4]];
            if !action.iter().all(|v| v.is_finite()) {
                return Err(PolicyError::NonFiniteAction { path: self.model_path.clone(), index: first + i, action });
            }
            out.push(action.map(|v| v.clamp(-1.0, 1.0)));
        }
        Ok(())
    }

    fn input_tensor(&self, kind: Input, obs: &[Observation]) -> TractResult<Tensor> {
        let side = self.manifest.renderer.observation_size as usize;
        let mut shape = vec![obs.len()];
        shape.extend(kind.shape(side));
        let data: Vec<f32> = match kind {
            Input::Image => {
                let plane = side * side;
                let spec = &self.manifest.observation.image;
                let mut data = vec![0.0f32; obs.len() * 3 * plane];
                for (o, dst) in obs.iter().zip(data.chunks_exact_mut(3 * plane)) {
                    for (i, px) in o.image.chunks_exact(3).enumerate() {
                        for c in 0..3 {
                            let src = match spec.channel_order {
                                ChannelOrder::Rgb => c,
                                ChannelOrder::Bgr => 2 - c,
                            };
                            dst[c * plane + i] = f32::from(px[src]) * spec.pixel_scale;
                        }
                    }
                }
                data
            }
            Input::Pose => obs.iter().flat_map(|o| o.pose).collect(),
            Input::T => obs.iter().map(|o| o.t).collect(),
            Input::Exclusions => obs.iter().flat_map(|o| o.exclusions.iter().flatten().copied()).collect(),
            Input::RecentActions => obs.iter().flat_map(|o| o.recent_actions.iter().flatten().copied()).collect(),
        };
        Tensor::from_shape(&shape, &data)
    }
}

/// A policy drives tours: [`crate::plan::suggest_tour`] rolls it out.
impl crate::plan::Actor for Policy {
    fn act(&self, observations: &[Observation]) -> Result<Vec<[f32; 5]>, Box<dyn std::error::Error + Send + Sync>> {
        Ok(Policy::act(self, observations)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send_sync<T: Send + Sync>() {}

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn a_forward_leaves_the_upper_avx_state_clear() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/policy");
        let policy = Policy::load_dir(&dir).unwrap_or_else(|e| panic!("{e}"));
        let size = policy.manifest().renderer.observation_size as usize;
        let obs = Observation { image: vec![128; size * size * 3], pose: [0.1, 0.2, -0.3, 0.4, 0.0], t: 0.5, exclusions: Default::default(), recent_actions: Default::default() };
        for _ in 0..3 {
            policy.act(std::slice::from_ref(&obs)).unwrap_or_else(|e| panic!("{e}"));
            match crate::tract_cpu::tests::upper_avx_state_in_use() {
                Some(in_use) => assert!(!in_use, "tract left the upper AVX register halves in use"),
                None => return,
            }
        }
    }

    #[test]
    fn policy_is_send_and_sync() {
        assert_send_sync::<Policy>();
    }

    #[test]
    fn mismatch_messages_say_what_differs() {
        let fp = Mismatch::SceneFingerprint { policy: "abcdef0123456789abcdef".into(), scene: "def".into() };
        assert_eq!(fp.to_string(), "trained on scene fingerprint abcdef0123456789…, this scene is def");
        assert!(Mismatch::ObservationSize { policy: 84, env: 96 }.to_string().contains("observation size 84 vs 96"));
        assert!(Mismatch::Steps { policy: 15, env: 10 }.to_string().contains("T 15 vs 10"));
        assert!(Mismatch::ShadingVersion { policy: 1, renderer: 2 }.to_string().contains("shading version 1 vs 2"));
    }

    #[test]
    fn manifest_problems_name_the_field() {
        let text = include_str!("../../tests/data/policy/policy.json");
        let path = Path::new("policy.json");
        let good = parse_manifest(text, path).unwrap_or_else(|e| panic!("{e}"));
        assert!(good.problems().is_empty());
        let mut bad = good.clone();
        bad.observation.vectors.swap_remove(0);
        bad.exclusion_slots = 8;
        bad.renderer.vertical_fov = 4.0;
        let p = bad.problems().join("\n");
        assert!(p.contains("pose is missing") && p.contains("exclusion_slots is 8") && p.contains("vertical_fov 4"), "{p}");
    }
}
