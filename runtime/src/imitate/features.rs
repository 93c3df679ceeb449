//! The network's view of one step (docs/architecture.md § Style imitation): 18 maps of
//! 40 × 20, as in the paper — 13 keypoint heatmaps, the background image and the optical
//! flow — rendered by our renderer, so the flow and the keypoints are exact instead of
//! estimated.
//!
//! A step is rendered at [`RENDER_SCALE`] × the feature grid (color and depth, the
//! subject posed at the step's time) and averaged down:
//!
//! - heatmaps: a Gaussian of σ [`HEATMAP_SIGMA_PX`] at each keypoint's projection, peak 1;
//!   all zero for a keypoint behind the camera. A subject with fewer than 13 keypoints
//!   fills the first channels (a rigid subject's 8 box corners);
//! - background: sRGB / 255 averaged over each block;
//! - flow: [`camera_flow`] from the previous step's depth and the camera's step between
//!   the two, averaged over each block; zero at the first step.

use crate::aesthetics::framing::FrameProjection;
use crate::camera::Pose5;
use crate::render::{Camera, Outputs, RenderError, RenderSettings, Renderer};
use glam::Vec3;


use super::flow::{camera_flow, downsample_flow, PixelGrid};
use super::{BACKGROUND_CHANNEL, FEATURE_CHANNELS, FEATURE_HEIGHT, FEATURE_WIDTH, FLOW_CHANNEL, HEATMAP_SIGMA_PX, KEYPOINT_CHANNELS, RENDER_SCALE};

/// Values per step: channels × height × width.
pub const STEP_VALUES: usize = FEATURE_CHANNELS * FEATURE_HEIGHT * FEATURE_WIDTH;

/// Most views rendered in one call.
const VIEWS_PER_BATCH: usize = 64;

/// The keypoints of `subject` at each of `times` (what [`FeatureRenderer::sequence`]
/// draws as heatmaps).
pub fn keypoints_at(subject: &crate::subject::Subject, times: &[f32]) -> Vec<Vec<Vec3>> {
    times.iter().map(|&t| subject.state_at(t).keypoints).collect()
}

/// Features of consecutive steps, `[steps, 18, 20, 40]` row-major, with the fine depth of
/// each step (what the flow of the next one, and a step recovered from a predicted flow,
/// are computed from).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FeatureSequence {
    /// Steps.
    pub steps: usize,
    /// `steps × 18 × 20 × 40` values.
    pub data: Vec<f32>,
    /// Linear depth of each step on [`FeatureRenderer::fine_grid`], meters.
    pub depths: Vec<Vec<f32>>,
}

impl FeatureSequence {
    /// The 18 × 20 × 40 values of step `i`.
    pub fn step(&self, i: usize) -> &[f32] {
        &self.data[i * STEP_VALUES..(i + 1) * STEP_VALUES]
    }

    /// Appends one step.
    pub fn push(&mut self, values: Vec<f32>, depth: Vec<f32>) {
        debug_assert_eq!(values.len(), STEP_VALUES);
        self.data.extend(values);
        self.depths.push(depth);
        self.steps += 1;
    }
}

/// Renders features with one vertical field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeatureRenderer {
    /// Vertical field of view, radians (the shot's).
    pub vertical_fov: f32,
}

impl FeatureRenderer {
    /// The feature grid (40 × 20).
    pub fn grid(&self) -> PixelGrid {
        PixelGrid { width: FEATURE_WIDTH, height: FEATURE_HEIGHT, vertical_fov: self.vertical_fov }
    }

    /// The grid steps are rendered on ([`RENDER_SCALE`] × the feature grid).
    pub fn fine_grid(&self) -> PixelGrid {
        PixelGrid { width: FEATURE_WIDTH * RENDER_SCALE, height: FEATURE_HEIGHT * RENDER_SCALE, vertical_fov: self.vertical_fov }
    }

    /// Features of the steps at `poses` and subject clock `times` (one per pose), the
    /// subject's world keypoints at each step in `keypoints` (empty: no heatmaps); the
    /// first step's flow is zero. The renderer draws the scene's subjects at each time.
    pub fn sequence(&self, renderer: &Renderer, poses: &[Pose5], times: &[f32], keypoints: &[Vec<Vec3>]) -> Result<FeatureSequence, RenderError> {
        let mut out = FeatureSequence::default();
        let fine = self.fine_grid();
        let settings = RenderSettings { width: fine.width as u32, height: fine.height as u32, outputs: Outputs { color: true, depth: true, ids: false }, camera: Camera { vertical_fov: self.vertical_fov }, lod_error_px: 0.0 };
        for (c, chunk) in poses.chunks(VIEWS_PER_BATCH).enumerate() {
            let t = times.get(c * VIEWS_PER_BATCH..c * VIEWS_PER_BATCH + chunk.len()).unwrap_or(&[]);
            let views = renderer.render_at(chunk, t, &settings)?;
            for (k, pose) in chunk.iter().enumerate() {
                let i = c * VIEWS_PER_BATCH + k;
                let rgb = views.rgb_of(k).unwrap_or(&[]);
                let depth = views.depth_of(k).unwrap_or(&[]).to_vec();
                let previous = (i > 0).then(|| (&poses[i - 1], out.depths[i - 1].as_slice()));
                let values = self.step_values(keypoints.get(i).map_or(&[][..], Vec::as_slice), pose, rgb, previous);
                out.push(values, depth);
            }
        }
        Ok(out)
    }

    /// Features and fine depth of one step at `pose`, subject clock `time`, with the
    /// subject's `keypoints`, after the step `previous` (its pose and fine depth; `None`:
    /// the first step).
    pub fn step(&self, renderer: &Renderer, pose: &Pose5, time: f32, keypoints: &[Vec3], previous: Option<(&Pose5, &[f32])>) -> Result<(Vec<f32>, Vec<f32>), RenderError> {
        let fine = self.fine_grid();
        let settings = RenderSettings { width: fine.width as u32, height: fine.height as u32, outputs: Outputs { color: true, depth: true, ids: false }, camera: Camera { vertical_fov: self.vertical_fov }, lod_error_px: 0.0 };
        let views = renderer.render_at(std::slice::from_ref(pose), &[time], &settings)?;
        let depth = views.depth_of(0).unwrap_or(&[]).to_vec();
        let values = self.step_values(keypoints, pose, views.rgb_of(0).unwrap_or(&[]), previous);
        Ok((values, depth))
    }

    /// The 18 maps of one rendered step.
    fn step_values(&self, keypoints: &[Vec3], pose: &Pose5, rgb: &[u8], previous: Option<(&Pose5, &[f32])>) -> Vec<f32> {
        let (w, h) = (FEATURE_WIDTH, FEATURE_HEIGHT);
        let plane = w * h;
        let mut v = vec![0.0f32; STEP_VALUES];
        {
            let projection = FrameProjection { vertical_fov: self.vertical_fov, aspect: w as f32 / h as f32 };
            let s2 = 2.0 * HEATMAP_SIGMA_PX * HEATMAP_SIGMA_PX;
            for (k, &p) in keypoints.iter().take(KEYPOINT_CHANNELS).enumerate() {
                let Some([sx, sy]) = projection.project(pose, p) else { continue };
                let (cx, cy) = (sx * w as f32, sy * h as f32);
                let map = &mut v[k * plane..(k + 1) * plane];
                for y in 0..h {
                    let dy = y as f32 + 0.5 - cy;
                    for x in 0..w {
                        let dx = x as f32 + 0.5 - cx;
                        map[y * w + x] = (-(dx * dx + dy * dy) / s2).exp();
                    }
                }
            }
        }
        let fine = self.fine_grid();
        let r = RENDER_SCALE;
        if rgb.len() == fine.pixels() * 3 {
            let scale = 1.0 / (255.0 * (r * r) as f32);
            for y in 0..fine.height {
                for x in 0..fine.width {
                    let o = (y / r) * w + x / r;
                    for c in 0..3 {
                        v[(BACKGROUND_CHANNEL + c) * plane + o] += f32::from(rgb[(y * fine.width + x) * 3 + c]) * scale;
                    }
                }
            }
        }
        if let Some((before, before_depth)) = previous {
            let flow = downsample_flow(&fine, &camera_flow(&fine, before_depth, before, pose), r);
            for (i, f) in flow.iter().enumerate() {
                v[FLOW_CHANNEL * plane + i] = f[0];
                v[(FLOW_CHANNEL + 1) * plane + i] = f[1];
            }
        }
        v
    }
}
