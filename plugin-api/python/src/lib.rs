//! The native half of the Python package `gait` (module `gait._gait`): scenes (with
//! moving subjects), rendering to numpy arrays, policies, tours, shots, shots of a moving
//! subject, exclusion control, trained camera-style networks, learned-style shots and
//! their reference sets, and the batched environment core that `gait.TourEnv` /
//! `gait.VecTourEnv` wrap with the Gymnasium API.
//!
//! Long calls (rendering, planning, stepping) release the GIL. Every error becomes
//! `gait.GaitError` with the runtime's message, which names the file or argument (a
//! style model's or a learned-style shot's bad input is a ValueError and an unreadable
//! file an OSError: `style.rs`, `imitate.rs`).

mod env;
mod follow;
mod imitate;
mod scene;
mod style;

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::types::PyAny;

use gait_runtime::Pose5;

pyo3::create_exception!(gait, GaitError, PyRuntimeError, "A failure of the GAIT runtime; the message names the file or argument and the cause.");

/// Any error as a `GaitError`.
pub(crate) fn gait_err(e: impl std::error::Error) -> PyErr {
    GaitError::new_err(gait_host::error_chain(&e))
}

/// A `GaitError` from a message.
pub(crate) fn gait_msg(message: impl Into<String>) -> PyErr {
    GaitError::new_err(message.into())
}

/// Makes the process safe for the renderer's device before the first scene reaches it:
/// `gait._host_process.prepare_renderer` pre-loads the libraries that bring their own
/// LLVM (triton), so the system LLVM that Mesa's GL driver makes global cannot capture
/// their symbols (docs/architecture.md § Hardening). Runs the Python hook once per
/// process; later calls cost an atomic load.
pub(crate) fn prepare_renderer(py: Python<'_>) -> PyResult<()> {
    use std::sync::atomic::{AtomicBool, Ordering};
    static PREPARED: AtomicBool = AtomicBool::new(false);
    if !PREPARED.load(Ordering::Acquire) {
        py.import("gait._host_process")?.call_method0("prepare_renderer")?;
        PREPARED.store(true, Ordering::Release);
    }
    Ok(())
}

/// `obj` as a C-contiguous float32 numpy array (converted by numpy when needed).
pub(crate) fn f32_array<'py>(py: Python<'py>, obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let numpy = py.import("numpy")?;
    let arr = numpy.call_method1("ascontiguousarray", (obj, "float32")).map_err(|e| gait_msg(format!("{what}: not convertible to a float32 array: {e}")))?;
    Ok(arr.cast_into::<PyArrayDyn<f32>>().map_err(|e| gait_msg(format!("{what}: {e}")))?)
}

/// Reads an (N, 5) pose array (meters, radians) into poses.
pub(crate) fn poses_arg(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Pose5>> {
    let arr = f32_array(py, obj, what)?;
    let shape = arr.shape().to_vec();
    let rows = match shape.as_slice() {
        [5] => 1,
        [n, 5] => *n,
        _ => return Err(gait_msg(format!("{what}: expected shape (N, 5) of x, y, z, yaw, pitch; got {shape:?}"))),
    };
    let ro = arr.readonly();
    let data = ro.as_slice().map_err(|e| gait_msg(format!("{what}: {e}")))?;
    // Each row by the host layer's pose rule, the error naming the row.
    (0..rows)
        .map(|i| gait_host::HostScene::pose_arg("pose", [data[i * 5], data[i * 5 + 1], data[i * 5 + 2], data[i * 5 + 3], data[i * 5 + 4]]).map_err(|e| gait_msg(format!("{what}: row {i}: {}", gait_host::error_chain(&e)))))
        .collect()
}

/// A pose tuple argument, checked by the host layer's pose rule (finite, |pitch| ≤ 89°,
/// refused rather than clamped).
pub(crate) fn pose_tuple(p: (f32, f32, f32, f32, f32), what: &'static str) -> PyResult<Pose5> {
    gait_host::HostScene::pose_arg(what, [p.0, p.1, p.2, p.3, p.4]).map_err(gait_err)
}

/// A serializable value as Python objects (through JSON: dicts, lists, floats, str).
pub(crate) fn to_py<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(gait_err)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The observation and action layout of the environment and the policies (docs/
/// architecture.md § The MDP), so `gait.envs` and the trainer read the runtime's sizes
/// instead of restating them.
fn observation_layout(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    use gait_runtime::env::{EnvConfig, ACTION_HISTORY, EXCLUSION_FEATURES, EXCLUSION_SLOTS};
    let d = PyDict::new(py);
    let defaults = EnvConfig::default();
    d.set_item("image_channels", 3)?;
    d.set_item("observation_size", defaults.observation_size)?;
    d.set_item("pose_dim", 5)?;
    d.set_item("t_dim", 1)?;
    d.set_item("exclusion_slots", EXCLUSION_SLOTS)?;
    d.set_item("exclusion_features", EXCLUSION_FEATURES)?;
    d.set_item("action_history", ACTION_HISTORY)?;
    d.set_item("action_dim", 5)?;
    d.set_item("action_scale", defaults.action_scale.to_vec())?;
    d.set_item("steps", defaults.steps)?;
    Ok(d)
}

/// The native module.
#[pymodule]
fn _gait(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("VERTICAL_FOV", gait_runtime::render::DEFAULT_VERTICAL_FOV)?;
    m.add("SHADING_VERSION", gait_runtime::render::SHADING_VERSION)?;
    m.add("REWARD_VERSION", gait_runtime::reward::REWARD_VERSION)?;
    m.add("POLICY_FORMAT_VERSION", gait_runtime::policy::POLICY_FORMAT_VERSION)?;
    m.add("OBSERVATION_LAYOUT", observation_layout(m.py())?)?;
    m.add("GaitError", m.py().get_type::<GaitError>())?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<scene::Policy>()?;
    m.add_class::<style::StyleModel>()?;
    m.add_class::<env::VecEnvCore>()?;
    m.add_function(wrap_pyfunction!(scene::suggest_tour, m)?)?;
    m.add_function(wrap_pyfunction!(scene::suggest_shots, m)?)?;
    m.add_function(wrap_pyfunction!(imitate::write_references, m)?)?;
    m.add_function(wrap_pyfunction!(imitate::write_user_references, m)?)?;
    m.add_function(wrap_pyfunction!(scene::camera_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(scene::focal_length, m)?)?;
    m.add_function(wrap_pyfunction!(scene::adapter_name, m)?)?;
    Ok(())
}
