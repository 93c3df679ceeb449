//! Exact camera-induced optical flow from depth, the camera's step between two frames, and
//! the inverse: the step that explains a flow (docs/architecture.md § Style imitation).
//!
//! A pixel's center is unprojected with its linear depth (meters along the view axis) into
//! the first camera, moved into the second camera, and projected again; its flow is where
//! it lands minus where it was, in pixels of its grid (x right, y down). The scene is
//! taken as static: a moving subject's pixels get the flow of a frozen subject (its own
//! motion is in the keypoint heatmaps). Pixels that see nothing (infinite depth) are
//! placed at [`SKY_DEPTH_M`], so they carry the rotation's flow.

use glam::{Mat3, Vec3};

use crate::camera::Pose5;

/// Depth given to pixels that see nothing, meters: far enough that translation does not
/// move them.
pub const SKY_DEPTH_M: f32 = 1000.0;

/// Nearest a point may be to the second camera and still get a flow, meters.
pub const NEAR_M: f32 = 0.05;

/// Largest flow component, in widths of the grid (half the image: 20 px on the feature
/// grid; the trainer clips at the same bound).
pub const FLOW_LIMIT_WIDTHS: f32 = 0.5;

/// A pinhole pixel grid: `width` × `height` pixels, the vertical field of view in
/// radians, square pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelGrid {
    /// Pixels across.
    pub width: usize,
    /// Pixels down.
    pub height: usize,
    /// Vertical field of view, radians.
    pub vertical_fov: f32,
}

impl PixelGrid {
    fn tans(&self) -> (f32, f32) {
        let ty = (self.vertical_fov * 0.5).tan();
        (ty * self.width as f32 / self.height as f32, ty)
    }

    /// Camera-space ray (−Z forward) through the center of pixel `(x, y)`, scaled to unit
    /// depth.
    fn ray(&self, x: usize, y: usize) -> Vec3 {
        let (tx, ty) = self.tans();
        let sx = (x as f32 + 0.5) / self.width as f32;
        let sy = (y as f32 + 0.5) / self.height as f32;
        Vec3::new((2.0 * sx - 1.0) * tx, (1.0 - 2.0 * sy) * ty, -1.0)
    }

    /// Pixel coordinates (continuous; pixel `(x, y)`'s center is `(x + 0.5, y + 0.5)`) of a
    /// camera-space point, `None` behind or within 1 mm of the camera's plane.
    fn project(&self, c: Vec3) -> Option<[f32; 2]> {
        if c.z > -1e-3 {
            return None;
        }
        let (tx, ty) = self.tans();
        let nx = c.x / (-c.z * tx);
        let ny = c.y / (-c.z * ty);
        Some([(0.5 + 0.5 * nx) * self.width as f32, (0.5 - 0.5 * ny) * self.height as f32])
    }

    /// Pixels in the grid.
    pub fn pixels(&self) -> usize {
        self.width * self.height
    }
}

/// A camera step `[dx, dy, dz, dyaw, dpitch]`: the translation in meters expressed in the
/// first pose's heading frame (x right, y up, z backward: yaw only, so pitch does not
/// mix into it), then the change of yaw and pitch in radians (yaw wrapped to ±π).
pub type CameraStep = [f32; 5];

fn wrap(a: f32) -> f32 {
    (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

/// The step from `a` to `b`.
pub fn step_between(a: &Pose5, b: &Pose5) -> CameraStep {
    let t = Mat3::from_rotation_y(-a.yaw) * (b.position - a.position);
    [t.x, t.y, t.z, wrap(b.yaw - a.yaw), b.pitch - a.pitch]
}

/// `a` moved by `step` (the inverse of [`step_between`]; pitch clamped as by
/// [`Pose5::new`]).
pub fn apply_step(a: &Pose5, step: &CameraStep) -> Pose5 {
    let t = Mat3::from_rotation_y(a.yaw) * Vec3::new(step[0], step[1], step[2]);
    Pose5::new(a.position + t, wrap(a.yaw + step[3]), a.pitch + step[4])
}

/// Flow of every pixel of `grid` seen from `a` with `depth` (row-major, meters; infinite:
/// nothing) when the camera moves to `b`: `[dx, dy]` pixels per pixel, row-major. A pixel
/// that lands behind the second camera or within [`NEAR_M`] of it gets zero flow, and
/// each component is clamped to ±[`FLOW_LIMIT_WIDTHS`] of the grid's width: a surface the
/// camera passes close by projects arbitrarily far out of the view (measured: 2637 px on a
/// 40 px grid), which no flow estimate would report and which would swamp an L2 loss.
pub fn camera_flow(grid: &PixelGrid, depth: &[f32], a: &Pose5, b: &Pose5) -> Vec<[f32; 2]> {
    let limit = grid.width as f32 * FLOW_LIMIT_WIDTHS;
    let to_b = b.view_matrix() * a.camera_to_world();
    let mut flow = Vec::with_capacity(grid.pixels());
    for y in 0..grid.height {
        for x in 0..grid.width {
            let d = depth.get(y * grid.width + x).copied().unwrap_or(f32::INFINITY);
            let d = if d.is_finite() && d > 0.0 { d } else { SKY_DEPTH_M };
            let p = to_b.transform_point3(grid.ray(x, y) * d);
            flow.push(match grid.project(p).filter(|_| p.z < -NEAR_M) {
                Some([u, v]) => [(u - (x as f32 + 0.5)).clamp(-limit, limit), (v - (y as f32 + 0.5)).clamp(-limit, limit)],
                None => [0.0, 0.0],
            });
        }
    }
    flow
}

/// Averages `factor` × `factor` blocks of a row-major `[dx, dy]` field on `grid` (whose
/// sides are multiples of `factor`), and scales it to the coarse grid's pixels.
pub fn downsample_flow(grid: &PixelGrid, flow: &[[f32; 2]], factor: usize) -> Vec<[f32; 2]> {
    let (w, h) = (grid.width / factor, grid.height / factor);
    let scale = 1.0 / (factor * factor * factor) as f32;
    let mut out = vec![[0.0f32; 2]; w * h];
    for y in 0..grid.height {
        for x in 0..grid.width {
            let f = flow[y * grid.width + x];
            let o = &mut out[(y / factor) * w + x / factor];
            o[0] += f[0] * scale;
            o[1] += f[1] * scale;
        }
    }
    out
}

/// The camera step from `a` that best explains `flow` (row-major `[dx, dy]` on the grid
/// `flow_grid`, which is `depth_grid` downsampled by `factor`), given the first frame's
/// `depth` on `depth_grid`: Gauss–Newton on the 5 step parameters, minimizing the squared
/// difference between `flow` and the exact flow of the step ([`camera_flow`], downsampled
/// the same way), 6 iterations from `initial` with a numerical Jacobian.
///
/// With depth known this replaces the essential matrix of the paper: the essential matrix
/// gives the rotation and the direction of translation from matched points, and a scale
/// has to be found apart; the depth makes the flow a function of the full step, scale
/// included, so the step is fitted directly (docs/architecture.md § Style imitation).
pub fn step_from_flow(depth_grid: &PixelGrid, depth: &[f32], factor: usize, flow: &[[f32; 2]], a: &Pose5, initial: CameraStep) -> CameraStep {
    let model = |s: &CameraStep| downsample_flow(depth_grid, &camera_flow(depth_grid, depth, a, &apply_step(a, s)), factor);
    let residual = |m: &[[f32; 2]]| -> Vec<f32> { m.iter().zip(flow).flat_map(|(p, q)| [p[0] - q[0], p[1] - q[1]]).collect() };
    let mut s = initial;
    // Finite-difference steps: 1 mm, and 0.01° for the angles.
    let eps = [1e-3f32, 1e-3, 1e-3, 1.7e-4, 1.7e-4];
    for _ in 0..6 {
        let r0 = residual(&model(&s));
        let mut jac: Vec<Vec<f32>> = Vec::with_capacity(5);
        for k in 0..5 {
            let mut sk = s;
            sk[k] += eps[k];
            let rk = residual(&model(&sk));
            jac.push(rk.iter().zip(&r0).map(|(a, b)| (a - b) / eps[k]).collect());
        }
        // Normal equations (JᵀJ + λ diag) δ = −Jᵀr, λ small for stability.
        let mut jtj = nalgebra::SMatrix::<f64, 5, 5>::zeros();
        let mut jtr = nalgebra::SVector::<f64, 5>::zeros();
        for i in 0..5 {
            for j in 0..5 {
                jtj[(i, j)] = jac[i].iter().zip(&jac[j]).map(|(a, b)| f64::from(*a) * f64::from(*b)).sum();
            }
            jtr[i] = jac[i].iter().zip(&r0).map(|(a, b)| f64::from(*a) * f64::from(*b)).sum();
        }
        for i in 0..5 {
            jtj[(i, i)] *= 1.0 + 1e-6;
            jtj[(i, i)] += 1e-9;
        }
        let Some(delta) = jtj.cholesky().map(|c| c.solve(&(-jtr))) else { break };
        for k in 0..5 {
            s[k] += delta[k] as f32;
        }
        if delta.iter().zip(&eps).all(|(d, e)| d.abs() < f64::from(*e) * 0.01) {
            break;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall_depth(grid: &PixelGrid, pose: &Pose5, distance: f32) -> Vec<f32> {
        // A wall facing the camera at `distance` along the view axis plus a slope, so
        // that depth varies across the image.
        let _ = pose;
        (0..grid.pixels()).map(|i| distance + 0.05 * (i % grid.width) as f32 + 0.1 * (i / grid.width) as f32).collect()
    }

    #[test]
    fn steps_round_trip() {
        let a = Pose5::new(Vec3::new(1.0, 1.5, -2.0), 2.9, 0.1);
        let b = Pose5::new(Vec3::new(1.3, 1.4, -2.2), -3.0, -0.05);
        let s = step_between(&a, &b);
        let back = apply_step(&a, &s);
        assert!(back.position.distance(b.position) < 1e-5);
        assert!(wrap(back.yaw - b.yaw).abs() < 1e-5 && (back.pitch - b.pitch).abs() < 1e-6);
        assert!(s[3].abs() < 0.5, "yaw change wraps across ±π: {}", s[3]);
    }

    #[test]
    fn flow_of_no_motion_is_zero_and_a_pan_moves_pixels_sideways() {
        let grid = PixelGrid { width: 40, height: 20, vertical_fov: 1.0 };
        let a = Pose5::new(Vec3::new(0.0, 1.5, 0.0), 0.0, 0.0);
        let depth = wall_depth(&grid, &a, 3.0);
        assert!(camera_flow(&grid, &depth, &a, &a).iter().all(|f| f[0].abs() < 1e-4 && f[1].abs() < 1e-4));
        // Turning left (positive yaw) moves the image content right.
        let b = Pose5::new(a.position, 0.05, 0.0);
        let flow = camera_flow(&grid, &depth, &a, &b);
        assert!(flow.iter().all(|f| f[0] > 0.5), "pan left moves pixels right");
        // Moving forward expands the image from its center.
        let c = Pose5::new(a.position + Vec3::new(0.0, 0.0, -0.3), 0.0, 0.0);
        let flow = camera_flow(&grid, &depth, &a, &c);
        assert!(flow[0][0] < 0.0 && flow[grid.width - 1][0] > 0.0);
    }

    #[test]
    fn the_step_is_recovered_from_its_own_flow() {
        let fine = PixelGrid { width: 80, height: 40, vertical_fov: 60f32.to_radians() };
        let a = Pose5::new(Vec3::new(0.0, 1.5, 0.0), 0.4, -0.1);
        let depth = wall_depth(&fine, &a, 2.5);
        let truth: CameraStep = [0.12, -0.03, -0.08, 0.04, -0.02];
        let flow = downsample_flow(&fine, &camera_flow(&fine, &depth, &a, &apply_step(&a, &truth)), 2);
        let got = step_from_flow(&fine, &depth, 2, &flow, &a, [0.0; 5]);
        for k in 0..5 {
            assert!((got[k] - truth[k]).abs() < 2e-3, "parameter {k}: {} vs {}", got[k], truth[k]);
        }
    }
}
