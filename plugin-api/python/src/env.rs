//! The batched environment core behind `gait.TourEnv` and `gait.VecTourEnv`: numpy in,
//! numpy out, the GIL released while Rust steps and renders.

use gait_runtime::env::{EnvConfig, Observation, ResetOptions, StepResult, VecTourEnv, ACTION_HISTORY, EXCLUSION_FEATURES, EXCLUSION_SLOTS};
use gait_runtime::reward::Exclusion;
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict, PyList};

use crate::scene::Scene;
use crate::{f32_array, gait_err, gait_msg, pose_tuple};

/// Observations as the Gymnasium Dict space: image (B, 3, H, W) uint8 (CHW, as the
/// policy's ONNX input), pose (B, 5), t (B, 1), exclusions (B, 4, 7), recent_actions
/// (B, 3, 5), all float32.
fn observations_to_py<'py>(py: Python<'py>, obs: &[Observation], side: usize) -> PyResult<Bound<'py, PyDict>> {
    let b = obs.len();
    let pixels = side * side;
    let mut image = vec![0u8; b * 3 * pixels];
    for (i, o) in obs.iter().enumerate() {
        let dst = &mut image[i * 3 * pixels..(i + 1) * 3 * pixels];
        for (p, rgb) in o.image.chunks_exact(3).enumerate().take(pixels) {
            for c in 0..3 {
                dst[c * pixels + p] = rgb[c];
            }
        }
    }
    let out = PyDict::new(py);
    out.set_item("image", PyArray1::from_vec(py, image).reshape([b, 3, side, side])?)?;
    out.set_item("pose", PyArray1::from_vec(py, obs.iter().flat_map(|o| o.pose).collect()).reshape([b, 5])?)?;
    out.set_item("t", PyArray1::from_vec(py, obs.iter().map(|o| o.t).collect()).reshape([b, 1])?)?;
    out.set_item("exclusions", PyArray1::from_vec(py, obs.iter().flat_map(|o| o.exclusions.into_iter().flatten()).collect()).reshape([b, EXCLUSION_SLOTS, EXCLUSION_FEATURES])?)?;
    out.set_item("recent_actions", PyArray1::from_vec(py, obs.iter().flat_map(|o| o.recent_actions.into_iter().flatten()).collect()).reshape([b, ACTION_HISTORY, 5])?)?;
    Ok(out)
}

/// The inverse of [`observations_to_py`], for `Policy.act`.
pub(crate) fn observations_from_arrays(py: Python<'_>, image: &Bound<'_, PyAny>, pose: &Bound<'_, PyAny>, t: &Bound<'_, PyAny>, exclusions: &Bound<'_, PyAny>, recent_actions: &Bound<'_, PyAny>) -> PyResult<Vec<Observation>> {
    let numpy = py.import("numpy")?;
    let image = numpy.call_method1("ascontiguousarray", (image, "uint8")).map_err(|e| gait_msg(format!("image: {e}")))?;
    let image = image.cast_into::<numpy::PyArrayDyn<u8>>().map_err(|e| gait_msg(format!("image: {e}")))?;
    let shape = image.shape().to_vec();
    let [b, 3, h, w] = shape[..] else {
        return Err(gait_msg(format!("image: expected shape (B, 3, H, W), got {shape:?}")));
    };
    let pixels = h * w;
    let image: Vec<u8> = image.readonly().as_slice().map_err(|e| gait_msg(format!("image: {e}")))?.to_vec();
    let vector = |obj: &Bound<'_, PyAny>, what: &str, per: usize| -> PyResult<Vec<f32>> {
        let a = f32_array(py, obj, what)?;
        if a.len() != b * per {
            return Err(gait_msg(format!("{what}: expected {b} × {per} values, got shape {:?}", a.shape())));
        }
        Ok(a.readonly().as_slice().map_err(|e| gait_msg(format!("{what}: {e}")))?.to_vec())
    };
    let pose = vector(pose, "pose", 5)?;
    let t = vector(t, "t", 1)?;
    let excl = vector(exclusions, "exclusions", EXCLUSION_SLOTS * EXCLUSION_FEATURES)?;
    let recent = vector(recent_actions, "recent_actions", ACTION_HISTORY * 5)?;
    Ok((0..b)
        .map(|i| {
            let src = &image[i * 3 * pixels..(i + 1) * 3 * pixels];
            let mut hwc = vec![0u8; 3 * pixels];
            for p in 0..pixels {
                for c in 0..3 {
                    hwc[p * 3 + c] = src[c * pixels + p];
                }
            }
            let mut o = Observation { image: hwc, pose: [0.0; 5], t: t[i], exclusions: [[0.0; EXCLUSION_FEATURES]; EXCLUSION_SLOTS], recent_actions: [[0.0; 5]; ACTION_HISTORY] };
            o.pose.copy_from_slice(&pose[i * 5..i * 5 + 5]);
            for (s, slot) in o.exclusions.iter_mut().enumerate() {
                let k = (i * EXCLUSION_SLOTS + s) * EXCLUSION_FEATURES;
                slot.copy_from_slice(&excl[k..k + EXCLUSION_FEATURES]);
            }
            for (s, slot) in o.recent_actions.iter_mut().enumerate() {
                let k = (i * ACTION_HISTORY + s) * 5;
                slot.copy_from_slice(&recent[k..k + 5]);
            }
            o
        })
        .collect())
}

/// B environments on one scene, stepped together.
#[pyclass(module = "gait._gait")]
pub struct VecEnvCore {
    env: VecTourEnv,
    side: usize,
}

#[pymethods]
impl VecEnvCore {
    #[new]
    #[pyo3(signature = (scene, num_envs, *, observation_size = 84, aesthetic_size = 240, training_exclusions = false, clearance = None, observation_lod_error_px = None))]
    fn new(scene: &Scene, num_envs: usize, observation_size: u32, aesthetic_size: u32, training_exclusions: bool, clearance: Option<f32>, observation_lod_error_px: Option<f32>) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(gait_msg("num_envs must be at least 1"));
        }
        let mut config = EnvConfig { observation_size, aesthetic_size, training_exclusions, ..EnvConfig::default() };
        if let Some(c) = clearance {
            config.clearance = c;
        }
        if let Some(px) = observation_lod_error_px {
            config.observation_lod_error_px = px;
        }
        let env = VecTourEnv::with_scene(scene.env().clone(), num_envs, config).map_err(gait_err)?;
        Ok(Self { env, side: observation_size as usize })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.env.len()
    }

    /// T, the steps of an episode.
    #[getter]
    fn steps(&self) -> usize {
        self.env.config().steps
    }

    /// Step size per action component in normalized units (an action of 1 moves this much).
    #[getter]
    fn action_scale(&self) -> [f32; 5] {
        self.env.config().action_scale
    }

    #[getter]
    fn observation_size(&self) -> usize {
        self.side
    }

    /// Level-of-detail error bound of the observation renders, pixels (0: full detail).
    #[getter]
    fn observation_lod_error_px(&self) -> f32 {
        self.env.config().observation_lod_error_px
    }

    /// Resets the environments `indices`; per index an optional seed, start pose (world)
    /// and exclusion list [(normalized pose (5), radius)]. Returns their observations.
    fn reset<'py>(&mut self, py: Python<'py>, indices: Vec<usize>, seeds: Vec<Option<u64>>, starts: Vec<Option<(f32, f32, f32, f32, f32)>>, exclusions: Vec<Option<Vec<(Vec<f32>, f32)>>>) -> PyResult<Bound<'py, PyDict>> {
        if seeds.len() != indices.len() || starts.len() != indices.len() || exclusions.len() != indices.len() {
            return Err(gait_msg("reset: indices, seeds, starts and exclusions must have the same length"));
        }
        let mut which = Vec::with_capacity(indices.len());
        for (k, &i) in indices.iter().enumerate() {
            if i >= self.env.len() {
                return Err(gait_msg(format!("reset: environment {i} does not exist (num_envs {})", self.env.len())));
            }
            let start = starts[k].map(|p| pose_tuple(p, "start")).transpose()?;
            let excl = match &exclusions[k] {
                None => None,
                Some(list) => Some(
                    list.iter()
                        .map(|(pose, radius)| {
                            let pose: [f32; 5] = pose.as_slice().try_into().map_err(|_| gait_msg(format!("exclusion pose needs 5 normalized values, got {}", pose.len())))?;
                            Ok(Exclusion { pose, radius: *radius })
                        })
                        .collect::<PyResult<Vec<_>>>()?,
                ),
            };
            which.push((i, ResetOptions { start, exclusions: excl, seed: seeds[k] }));
        }
        let env = &mut self.env;
        let obs = py.detach(|| env.reset_some(&which)).map_err(gait_err)?;
        observations_to_py(py, &obs, self.side)
    }

    /// Steps every environment with actions (B, 5). Returns (observations, rewards (B,),
    /// done (B,), info) where info holds "aesthetic", "smoothness", "diversity" (B,),
    /// "valid" (B,) bool, "invalid" (list of str or None) and "world_pose" (B, 5).
    fn step<'py>(&mut self, py: Python<'py>, actions: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        let a = f32_array(py, actions, "actions")?;
        let b = self.env.len();
        if a.shape() != [b, 5] {
            return Err(gait_msg(format!("actions: expected shape ({b}, 5), got {:?}", a.shape())));
        }
        let flat = a.readonly().as_slice().map_err(|e| gait_msg(format!("actions: {e}")))?.to_vec();
        let actions: Vec<[f32; 5]> = flat.chunks_exact(5).map(|c| [c[0], c[1], c[2], c[3], c[4]]).collect();
        let env = &mut self.env;
        let results: Vec<StepResult> = py.detach(|| env.step(&actions)).map_err(gait_err)?;
        let obs: Vec<Observation> = results.iter().map(|r| r.observation.clone()).collect();
        let observations = observations_to_py(py, &obs, self.side)?;
        let rewards = PyArray1::from_vec(py, results.iter().map(|r| r.reward).collect()).into_any();
        let done = PyArray1::from_vec(py, results.iter().map(|r| r.done).collect()).into_any();
        let info = PyDict::new(py);
        info.set_item("aesthetic", PyArray1::from_vec(py, results.iter().map(|r| r.parts.aesthetic).collect()))?;
        info.set_item("smoothness", PyArray1::from_vec(py, results.iter().map(|r| r.parts.smoothness).collect()))?;
        info.set_item("diversity", PyArray1::from_vec(py, results.iter().map(|r| r.parts.diversity).collect()))?;
        info.set_item("valid", PyArray1::from_vec(py, results.iter().map(|r| r.parts.valid).collect()))?;
        let invalid: Vec<Option<String>> = results.iter().map(|r| r.invalid.map(|w| format!("{w:?}"))).collect();
        info.set_item("invalid", PyList::new(py, invalid)?)?;
        info.set_item("world_pose", PyArray1::from_vec(py, results.iter().flat_map(|r| r.pose.to_array()).collect()).reshape([b, 5])?)?;
        Ok((observations, rewards, done, info))
    }

    /// Current world poses (B, 5).
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let b = self.env.len();
        let flat: Vec<f32> = (0..b).flat_map(|i| self.env.pose(i).map(|p| p.to_array()).unwrap_or([f32::NAN; 5])).collect();
        Ok(PyArray1::from_vec(py, flat).reshape([b, 5])?.into_any())
    }
}
