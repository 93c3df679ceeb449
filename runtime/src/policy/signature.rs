//! The ONNX signature of a policy network: the inputs it may feed from an observation,
//! their shapes, and the graph's declared value types (docs/architecture.md § Policies).

use std::fmt;

use tract_onnx::pb;

use super::manifest::{EXCLUSIONS_INPUT, IMAGE_INPUT, POSE_INPUT, RECENT_ACTIONS_INPUT, T_INPUT};
use crate::env::{ACTION_HISTORY, EXCLUSION_FEATURES, EXCLUSION_SLOTS};

/// What the network feeds from an observation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Input {
    Image,
    Pose,
    T,
    Exclusions,
    RecentActions,
}

impl Input {
    pub(super) fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            IMAGE_INPUT => Input::Image,
            POSE_INPUT => Input::Pose,
            T_INPUT => Input::T,
            EXCLUSIONS_INPUT => Input::Exclusions,
            RECENT_ACTIONS_INPUT => Input::RecentActions,
            _ => return None,
        })
    }

    /// Shape per observation (batch excluded).
    pub(super) fn shape(self, side: usize) -> Vec<usize> {
        match self {
            Input::Image => vec![3, side, side],
            Input::Pose => vec![5],
            Input::T => vec![1],
            Input::Exclusions => vec![EXCLUSION_SLOTS, EXCLUSION_FEATURES],
            Input::RecentActions => vec![ACTION_HISTORY, 5],
        }
    }
}

/// How the graph's batch dimension is declared.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) enum Batch {
    /// Symbolic (named by the model, or unnamed): any batch size in one forward.
    Symbolic(String),
    /// Fixed size n: batches run in chunks of n.
    Fixed(usize),
}

/// A dimension of an ONNX value as declared in the graph.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) enum Dim {
    Fixed(i64),
    Param(String),
    Unknown,
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Dim::Fixed(v) => write!(f, "{v}"),
            Dim::Param(p) => write!(f, "{p}"),
            Dim::Unknown => write!(f, "?"),
        }
    }
}

/// Name, element type and declared shape (None: no shape given) of a graph input/output.
pub(super) fn value_info(v: &pb::ValueInfoProto) -> (String, Option<i32>, Option<Vec<Dim>>) {
    let tensor = match v.r#type.as_ref().and_then(|t| t.value.as_ref()) {
        Some(pb::type_proto::Value::TensorType(t)) => Some(t),
        _ => None,
    };
    let shape = tensor.and_then(|t| t.shape.as_ref()).map(|s| {
        s.dim
            .iter()
            .map(|d| match &d.value {
                Some(pb::tensor_shape_proto::dimension::Value::DimValue(v)) => Dim::Fixed(*v),
                Some(pb::tensor_shape_proto::dimension::Value::DimParam(p)) if !p.is_empty() => Dim::Param(p.clone()),
                _ => Dim::Unknown,
            })
            .collect()
    });
    (v.name.clone(), tensor.map(|t| t.elem_type), shape)
}

pub(super) fn show_shape(shape: &[Dim]) -> String {
    format!("[{}]", shape.iter().map(Dim::to_string).collect::<Vec<_>>().join(", "))
}

/// ONNX's element type code for f32.
pub(super) const ONNX_FLOAT: i32 = 1;
