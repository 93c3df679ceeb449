//! Aesthetic scoring of rendered views (docs/architecture.md § Judge). An
//! [`AestheticModel`] scores a batch of views in [0, 1]; the reward's A_t is that score.
//!
//! - [`composition::CompositionModel`] (default, built in): computational-aesthetics
//!   terms on the renderer's RGB, depth and instance-id buffers.
//! - [`onnx::OnnxAesthetics`]: any ONNX image-aesthetics model with a sidecar JSON.
//! - [`framing`]: the per-frame framing of a moving subject, from geometry (no pixels).

pub mod composition;
pub mod framing;
pub mod object;
pub mod onnx;

pub use composition::{CompositionModel, CompositionTerms, CompositionWeights};
pub use object::{ObjectFramingModel, ObjectTerms, ObjectWeights};
pub use onnx::{OnnxAesthetics, OnnxAestheticsSpec};

/// One rendered view as an aesthetic model reads it. Rows top to bottom.
#[derive(Clone, Copy, Debug)]
pub struct View<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// sRGB-encoded RGB8, `width * height * 3` bytes.
    pub rgb: &'a [u8],
    /// Linear depth in meters along the view axis, `width * height` values; pixels that
    /// see nothing hold a non-finite value or 0. `None` when not rendered.
    pub depth: Option<&'a [f32]>,
    /// Instance id per pixel, 0 where nothing is seen. `None` when not rendered.
    pub ids: Option<&'a [u32]>,
    /// Camera pitch in radians (positive up), for the level-horizon term.
    pub pitch: f32,
    /// Vertical field of view in radians, to turn depths into surfaces.
    pub vertical_fov: f32,
}

impl<'a> View<'a> {
    /// View `i` of a rendered batch, seen from a camera at `pitch` radians.
    pub fn of(views: &'a crate::render::Views, i: usize, pitch: f32) -> Self {
        View { width: views.width, height: views.height, rgb: views.rgb_of(i).unwrap_or(&[]), depth: views.depth_of(i), ids: views.ids_of(i), pitch, vertical_fov: views.vertical_fov }
    }
}

/// Turns a view's pixels and depths into camera-space points (meters; −Z forward, +Y
/// up, +X right), for terms that read surfaces from depth.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Unprojector {
    w: usize,
    h: usize,
    tx: f32,
    ty: f32,
}

impl Unprojector {
    /// `None` without a usable field of view or a view under 2 × 2 pixels.
    pub(crate) fn new(v: &View<'_>) -> Option<Self> {
        let (w, h) = (v.width as usize, v.height as usize);
        if w < 2 || h < 2 || !(v.vertical_fov > 0.0) {
            return None;
        }
        let ty = (v.vertical_fov * 0.5).tan();
        Some(Self { w, h, tx: ty * w as f32 / h as f32, ty })
    }

    /// The camera-space point of pixel (x, y) at depth `d`.
    pub(crate) fn point(&self, x: usize, y: usize, d: f32) -> glam::Vec3 {
        let u = 2.0 * (x as f32 + 0.5) / self.w as f32 - 1.0;
        let vv = 1.0 - 2.0 * (y as f32 + 0.5) / self.h as f32;
        glam::Vec3::new(d * u * self.tx, d * vv * self.ty, -d)
    }
}

/// Which render outputs a model needs, so callers render only those.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ViewNeeds {
    /// Needs depth.
    pub depth: bool,
    /// Needs instance ids.
    pub ids: bool,
}

/// Why views could not be scored.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum AestheticsError {
    /// A buffer's length does not match the view size.
    #[error("view {view}: {buffer} has {got} values, expected {expected} for {width}x{height}")]
    BufferSize { view: usize, buffer: &'static str, got: usize, expected: usize, width: u32, height: u32 },
    /// A learned model failed on a view.
    #[error("view {view}: aesthetics model failed: {message}")]
    Model { view: usize, message: String },
    /// The model needs a buffer the caller did not render.
    #[error("view {view}: the model needs the {buffer} buffer")]
    MissingBuffer { view: usize, buffer: &'static str },
}

/// Scores batches of views in [0, 1], higher is better.
pub trait AestheticModel: Send + Sync {
    /// The render outputs besides RGB that [`AestheticModel::score`] reads.
    fn needs(&self) -> ViewNeeds;
    /// One score in [0, 1] per view, in order.
    fn score(&self, views: &[View<'_>]) -> Result<Vec<f32>, AestheticsError>;
    /// The terms behind one view's score, as a JSON object (`gait score`); buffers
    /// checked by the caller. Default: an empty object (a learned model has no terms).
    fn terms_json(&self, _view: &View<'_>) -> serde_json::Value {
        serde_json::json!({})
    }
}

/// Scores `views` one by one with `score_one` (index, view), each view's buffers checked
/// against `needs` first: the body of every model's [`AestheticModel::score`].
pub(crate) fn score_each(views: &[View<'_>], needs: ViewNeeds, mut score_one: impl FnMut(usize, &View<'_>) -> Result<f32, AestheticsError>) -> Result<Vec<f32>, AestheticsError> {
    views
        .iter()
        .enumerate()
        .map(|(i, v)| {
            v.check(i, needs)?;
            score_one(i, v)
        })
        .collect()
}

impl View<'_> {
    /// Checks buffer sizes against the view size; `index` names the view in errors.
    pub fn check(&self, index: usize, needs: ViewNeeds) -> Result<(), AestheticsError> {
        let n = self.width as usize * self.height as usize;
        let size = |buffer: &'static str, got: usize, expected: usize| {
            if got == expected {
                Ok(())
            } else {
                Err(AestheticsError::BufferSize { view: index, buffer, got, expected, width: self.width, height: self.height })
            }
        };
        size("rgb", self.rgb.len(), n * 3)?;
        match self.depth {
            Some(d) => size("depth", d.len(), n)?,
            None if needs.depth => return Err(AestheticsError::MissingBuffer { view: index, buffer: "depth" }),
            None => {}
        }
        match self.ids {
            Some(d) => size("ids", d.len(), n)?,
            None if needs.ids => return Err(AestheticsError::MissingBuffer { view: index, buffer: "ids" }),
            None => {}
        }
        Ok(())
    }
}
