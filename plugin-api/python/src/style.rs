//! `gait.StyleModel`: a trained camera-style network (`style_model.onnx` +
//! `style_model.json`) run by the runtime with tract (docs/architecture.md § Style
//! imitation), so the trainer checks its export against PyTorch through the very code
//! that runs it.

use std::path::PathBuf;
use std::sync::Arc;

use gait_runtime::imitate::{ModelError, StyleModel as RuntimeStyleModel, FEATURE_CHANNELS, FEATURE_HEIGHT, FEATURE_WIDTH, FLOW_CHANNELS, KEYPOINT_CHANNELS};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyAny;

use crate::{to_py, GaitError};

/// A model error as the Python exception of its kind: bad input (shapes, values, style
/// columns, an unknown style) → ValueError; a file that cannot be read → OSError
/// (FileNotFoundError when missing); a bad manifest or network, a failed run →
/// GaitError. The message is the runtime's, naming the file or argument.
fn model_err(e: ModelError) -> PyErr {
    let message = gait_host::error_chain(&e);
    match &e {
        ModelError::BadInput(_) | ModelError::UnknownStyle { .. } => PyValueError::new_err(message),
        ModelError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        ModelError::Io { .. } => PyOSError::new_err(message),
        _ => GaitError::new_err(message),
    }
}

/// A trained style network (style_model.onnx + style_model.json).
#[pyclass(frozen, module = "gait._gait")]
pub struct StyleModel {
    model: Arc<RuntimeStyleModel>,
}

impl StyleModel {
    /// The loaded network, shared (`Scene.imitate(model=...)` runs it without a copy).
    pub(crate) fn shared(&self) -> Arc<RuntimeStyleModel> {
        self.model.clone()
    }
}

#[pymethods]
impl StyleModel {
    /// The model folder holding style_model.onnx and style_model.json.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let model = py.detach(|| RuntimeStyleModel::load_dir(&path)).map_err(model_err)?;
        Ok(Self { model: Arc::new(model) })
    }

    /// The styles of the `style` columns, by name (kebab-case), in column order.
    #[getter]
    fn styles(&self) -> Vec<String> {
        self.model.manifest().styles.iter().map(|s| s.name().to_string()).collect()
    }

    /// M: past steps the network reads.
    #[getter]
    fn past_steps(&self) -> usize {
        self.model.manifest().past_steps
    }

    /// N: future steps it predicts.
    #[getter]
    fn future_steps(&self) -> usize {
        self.model.manifest().future_steps
    }

    /// The manifest (style_model.json) as a dict.
    #[getter]
    fn manifest<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, self.model.manifest())
    }

    /// One forward pass: `past` float32 (B, M, 18, 20, 40), `style` integers (B,), each
    /// item's style column. Returns (flow (B, N, 2, 20, 40) feature pixels, keypoints
    /// (B, N, 13, 20, 40), step (B, N, 5) meters and radians).
    fn predict<'py>(&self, py: Python<'py>, past: &Bound<'py, PyAny>, style: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let m = self.model.manifest();
        let numpy = py.import("numpy")?;
        let past = numpy.call_method1("ascontiguousarray", (past, "float32")).map_err(|e| PyValueError::new_err(format!("past: not convertible to a float32 array: {e}")))?;
        let past = past.cast_into::<PyArrayDyn<f32>>().map_err(|e| PyValueError::new_err(format!("past: {e}")))?;
        let shape = past.shape().to_vec();
        let want = [m.past_steps, FEATURE_CHANNELS, FEATURE_HEIGHT, FEATURE_WIDTH];
        if shape.len() != 5 || shape[0] == 0 || shape[1..] != want {
            return Err(PyValueError::new_err(format!("past: expected shape (B, {}, {}, {}, {}) with B ≥ 1, got {shape:?}", want[0], want[1], want[2], want[3])));
        }
        let batch = shape[0];
        let columns = style_columns(py, style, batch)?;
        let values: Vec<f32> = past.readonly().as_slice().map_err(|e| PyValueError::new_err(format!("past: {e}")))?.to_vec();
        let model = self.model.clone();
        let p = py.detach(move || model.predict(&values, &columns)).map_err(model_err)?;
        let n = p.future_steps;
        let (h, w) = (FEATURE_HEIGHT, FEATURE_WIDTH);
        let flow = PyArray1::from_vec(py, p.flow).reshape([batch, n, FLOW_CHANNELS, h, w])?.into_any();
        let keypoints = PyArray1::from_vec(py, p.keypoints).reshape([batch, n, KEYPOINT_CHANNELS, h, w])?.into_any();
        let steps: Vec<f32> = p.steps.iter().flatten().copied().collect();
        let step = PyArray1::from_vec(py, steps).reshape([batch, n, 5])?.into_any();
        Ok((flow, keypoints, step))
    }

    fn __repr__(&self) -> String {
        format!("StyleModel(styles={:?}, past_steps={}, future_steps={})", self.styles(), self.past_steps(), self.future_steps())
    }
}

/// The `style` argument: B integer style columns (any integer dtype, no negatives; the
/// runtime checks the upper bound).
fn style_columns(py: Python<'_>, style: &Bound<'_, PyAny>, batch: usize) -> PyResult<Vec<usize>> {
    let numpy = py.import("numpy")?;
    let arr = numpy.call_method1("asarray", (style,)).map_err(|e| PyValueError::new_err(format!("style: not convertible to an array: {e}")))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind != "i" && kind != "u" {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(PyValueError::new_err(format!("style: expected integer style columns of shape ({batch},), got dtype {dtype}")));
    }
    let arr = numpy.call_method1("ascontiguousarray", (arr, "int64"))?.cast_into::<PyArrayDyn<i64>>().map_err(|e| PyValueError::new_err(format!("style: {e}")))?;
    if arr.shape() != [batch] {
        return Err(PyValueError::new_err(format!("style: expected shape ({batch},), one style column per past item, got {:?}", arr.shape())));
    }
    let ro = arr.readonly();
    let values = ro.as_slice().map_err(|e| PyValueError::new_err(format!("style: {e}")))?;
    values.iter().enumerate().map(|(i, &v)| usize::try_from(v).map_err(|_| PyValueError::new_err(format!("style: item {i} is {v}, a negative style column")))).collect()
}
