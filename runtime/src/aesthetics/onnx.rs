//! Any ONNX image-aesthetics model (NIMA, the View Evaluation Net GAIT used, ...) run with
//! tract, described by a sidecar JSON next to the model.
//!
//! Sidecar (`model.json` beside `model.onnx` unless given):
//! ```json
//! { "input_width": 224, "input_height": 224, "channel_order": "rgb",
//!   "pixel_scale": 0.00392156862745098, "mean": [0.485, 0.456, 0.406],
//!   "std": [0.229, 0.224, 0.225], "output": { "kind": "distribution" } }
//! ```
//! The input is `[1, 3, H, W]` f32, channel-planar, each value
//! `(pixel · pixel_scale − mean[c]) / std[c]` on sRGB-encoded pixels resized bilinearly to
//! the input size. Output kinds: `scalar` (one value mapped from `range` [lo, hi] to
//! [0, 1]) and `distribution` (N bins over the ratings 1..N, e.g. NIMA's 10; the score is
//! the mean rating mapped to [0, 1] by (m − 1)/(N − 1)).

use std::path::{Path, PathBuf};

use serde::Deserialize;
use tract_onnx::prelude::*;

use super::{AestheticModel, AestheticsError, View, ViewNeeds};

/// Order of the color planes the model expects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ChannelOrder {
    /// Red, green, blue.
    Rgb,
    /// Blue, green, red (Caffe-era models).
    Bgr,
}

/// How the model's output becomes a score in [0, 1].
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum OutputKind {
    /// One value; `range` [lo, hi] maps to [0, 1] (clipped). Default range [0, 1].
    Scalar {
        #[serde(default = "unit_range")]
        range: [f32; 2],
    },
    /// N non-negative bin weights over the ratings 1..N.
    Distribution,
}

fn unit_range() -> [f32; 2] {
    [0.0, 1.0]
}

fn default_scale() -> f32 {
    1.0 / 255.0
}

/// The sidecar JSON of an ONNX aesthetics model.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OnnxAestheticsSpec {
    /// Model input width in pixels.
    pub input_width: u32,
    /// Model input height in pixels.
    pub input_height: u32,
    /// Channel order of the input planes.
    pub channel_order: ChannelOrder,
    /// Factor applied to 0..255 pixel values first (default 1/255).
    #[serde(default = "default_scale")]
    pub pixel_scale: f32,
    /// Per-channel mean subtracted after scaling (input channel order: R, G, B).
    #[serde(default)]
    pub mean: [f32; 3],
    /// Per-channel standard deviation divided by last (default 1).
    #[serde(default = "ones")]
    pub std: [f32; 3],
    /// Output interpretation.
    pub output: OutputKind,
}

fn ones() -> [f32; 3] {
    [1.0; 3]
}

/// Why an ONNX aesthetics model could not be loaded or run.
#[derive(Debug, thiserror::Error)]
pub enum OnnxAestheticsError {
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    /// The sidecar is not valid.
    #[error("{}: invalid aesthetics sidecar: {message}", path.display())]
    Sidecar { path: PathBuf, message: String },
    /// tract could not load or optimize the model.
    #[error("{}: cannot load the ONNX model: {message}", path.display())]
    Model { path: PathBuf, message: String },
}

/// An ONNX image-aesthetics model. Needs RGB only.
pub struct OnnxAesthetics {
    spec: OnnxAestheticsSpec,
    plan: std::sync::Arc<TypedRunnableModel>,
    path: PathBuf,
}

impl std::fmt::Debug for OnnxAesthetics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxAesthetics").field("path", &self.path).field("spec", &self.spec).finish()
    }
}

impl OnnxAesthetics {
    /// Loads `model` and its sidecar (`sidecar`, or `model` with the extension `.json`).
    pub fn load(model: &Path, sidecar: Option<&Path>) -> Result<Self, OnnxAestheticsError> {
        let sidecar_path = sidecar.map(Path::to_path_buf).unwrap_or_else(|| model.with_extension("json"));
        let text = std::fs::read_to_string(&sidecar_path).map_err(|source| OnnxAestheticsError::Io { path: sidecar_path.clone(), source })?;
        let spec: OnnxAestheticsSpec = serde_json::from_str(&text).map_err(|e| OnnxAestheticsError::Sidecar { path: sidecar_path.clone(), message: e.to_string() })?;
        let bad = |message: String| Err(OnnxAestheticsError::Sidecar { path: sidecar_path.clone(), message });
        if spec.input_width == 0 || spec.input_height == 0 || spec.input_width > 4096 || spec.input_height > 4096 {
            return bad(format!("input size {}x{} must be within 1..4096", spec.input_width, spec.input_height));
        }
        if spec.std.iter().any(|s| !s.is_finite() || *s == 0.0) || !spec.pixel_scale.is_finite() || spec.mean.iter().any(|m| !m.is_finite()) {
            return bad("pixel_scale, mean and std must be finite and std non-zero".into());
        }
        if let OutputKind::Scalar { range: [lo, hi] } = spec.output {
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return bad(format!("scalar range [{lo}, {hi}] must be increasing"));
            }
        }
        let model_err = |e: TractError| OnnxAestheticsError::Model { path: model.to_path_buf(), message: format!("{e:#}") };
        let shape = [1usize, 3, spec.input_height as usize, spec.input_width as usize];
        let plan = tract_onnx::onnx()
            .model_for_path(model)
            .map_err(model_err)?
            .with_input_fact(0, f32::fact(shape).into())
            .map_err(model_err)?
            .into_optimized()
            .map_err(model_err)?
            .into_runnable()
            .map_err(model_err)?;
        Ok(Self { spec, plan, path: model.to_path_buf() })
    }

    /// The sidecar settings.
    pub fn spec(&self) -> &OnnxAestheticsSpec {
        &self.spec
    }

    /// The model's input tensor `[1, 3, H, W]` for `view`.
    pub fn input_tensor(&self, view: &View<'_>) -> Vec<f32> {
        let (w, h) = (self.spec.input_width as usize, self.spec.input_height as usize);
        let resized = resize_bilinear(view.rgb, view.width as usize, view.height as usize, w, h);
        let plane = w * h;
        let mut out = vec![0.0f32; 3 * plane];
        for (i, px) in resized.chunks_exact(3).enumerate() {
            for c in 0..3 {
                let src = match self.spec.channel_order {
                    ChannelOrder::Rgb => c,
                    ChannelOrder::Bgr => 2 - c,
                };
                // mean/std are given in the model's channel order.
                out[c * plane + i] = (px[src] * self.spec.pixel_scale - self.spec.mean[c]) / self.spec.std[c];
            }
        }
        out
    }

    fn score_one(&self, index: usize, view: &View<'_>) -> Result<f32, AestheticsError> {
        let fail = |message: String| AestheticsError::Model { view: index, message };
        let shape = [1usize, 3, self.spec.input_height as usize, self.spec.input_width as usize];
        let input = Tensor::from_shape(&shape, &self.input_tensor(view)).map_err(|e| fail(format!("{e:#}")))?;
        let outputs = crate::tract_cpu::run(&self.plan, tvec!(input.into_tvalue())).map_err(|e| fail(format!("{e:#}")))?;
        let first = outputs.first().ok_or_else(|| fail("the model has no output".into()))?;
        let values: Vec<f32> = first.to_plain_array_view::<f32>().map_err(|e| fail(format!("output is not f32: {e:#}")))?.iter().copied().collect();
        match self.spec.output {
            OutputKind::Scalar { range: [lo, hi] } => {
                let [y] = values[..] else { return Err(fail(format!("expected one output value, got {}", values.len()))) };
                Ok(((y - lo) / (hi - lo)).clamp(0.0, 1.0))
            }
            OutputKind::Distribution => {
                let n = values.len();
                let total: f64 = values.iter().map(|&p| p as f64).sum();
                if n < 2 || values.iter().any(|p| p.is_nan() || *p < 0.0) || total <= 0.0 {
                    return Err(fail(format!("expected >= 2 non-negative bin weights, got {values:?}")));
                }
                let mean: f64 = values.iter().enumerate().map(|(i, &p)| (i + 1) as f64 * p as f64).sum::<f64>() / total;
                Ok((((mean - 1.0) / (n - 1) as f64) as f32).clamp(0.0, 1.0))
            }
        }
    }
}

impl AestheticModel for OnnxAesthetics {
    fn needs(&self) -> ViewNeeds {
        ViewNeeds { depth: false, ids: false }
    }

    fn score(&self, views: &[View<'_>]) -> Result<Vec<f32>, AestheticsError> {
        super::score_each(views, self.needs(), |i, v| self.score_one(i, v))
    }
}

/// Bilinear resize of interleaved RGB8 (`sw × sh`) to `dw × dh`, pixel centers aligned
/// (half-pixel convention), edges clamped; values stay on the 0..255 scale.
pub fn resize_bilinear(rgb: &[u8], sw: usize, sh: usize, dw: usize, dh: usize) -> Vec<f32> {
    let mut out = vec![0.0f32; dw * dh * 3];
    if sw == 0 || sh == 0 || rgb.len() < sw * sh * 3 {
        return out;
    }
    let axis = |d: usize, dn: usize, sn: usize| {
        let s = ((d as f32 + 0.5) * sn as f32 / dn as f32 - 0.5).clamp(0.0, (sn - 1) as f32);
        let i0 = s.floor() as usize;
        (i0, (i0 + 1).min(sn - 1), s - i0 as f32)
    };
    for y in 0..dh {
        let (y0, y1, fy) = axis(y, dh, sh);
        for x in 0..dw {
            let (x0, x1, fx) = axis(x, dw, sw);
            for c in 0..3 {
                let p = |xx: usize, yy: usize| rgb[(yy * sw + xx) * 3 + c] as f32;
                let top = p(x0, y0) * (1.0 - fx) + p(x1, y0) * fx;
                let bottom = p(x0, y1) * (1.0 - fx) + p(x1, y1) * fx;
                out[(y * dw + x) * 3 + c] = top * (1.0 - fy) + bottom * fy;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resize_keeps_identity_and_averages_when_halving() {
        let rgb: Vec<u8> = (0..4 * 4 * 3).map(|i| (i * 5) as u8).collect();
        let same = resize_bilinear(&rgb, 4, 4, 4, 4);
        assert!(same.iter().zip(&rgb).all(|(a, &b)| *a == b as f32));
        let half = resize_bilinear(&rgb, 4, 4, 2, 2);
        // Output pixel (0,0) sits between source pixels (0,0),(1,0),(0,1),(1,1).
        for c in 0..3 {
            let avg = [0usize, 1, 4, 5].iter().map(|&p| rgb[p * 3 + c] as f32).sum::<f32>() / 4.0;
            assert!((half[c] - avg).abs() < 1e-4);
        }
    }
}
