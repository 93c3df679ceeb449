//! Per-view culling: which triangles a view is given. Conservative: a chunk box or a
//! triangle is dropped only when it lies wholly outside one clip plane, a single-sided
//! triangle only when the eye is clearly behind it, so what is drawn gives the pixels of
//! drawing everything.
//!
//! Why on the CPU: lavapipe shades the vertices of every triangle it is given on one
//! thread, before its own clipping and face culling; a plane test here costs a few
//! nanoseconds.

use glam::{Mat4, Vec2, Vec3, Vec4};

use super::gpu_scene::{Chunk, SceneGeometry};
use super::lod::LodChoice;
use crate::aabb::Aabb;

/// How far behind a single-sided triangle's plane (meters) the eye must be for the
/// triangle to be dropped as a back face; the rasterizer decides faces nearly edge-on.
const BACK_FACE_MARGIN: f32 = 1e-3;

/// The six clip planes of a view-projection with wgpu's 0..1 depth range, as
/// `(unit normal, d)` in a `Vec4` with inside meaning `dot(n, p) + d >= 0` (d in meters).
pub(crate) struct Frustum {
    planes: [Vec4; 6],
    view_proj: Mat4,
    /// Image size in pixels.
    viewport: Vec2,
}

/// Margin in pixels around a triangle's screen box when asking whether it holds a pixel
/// center: lavapipe snaps vertices to 1/256 pixel.
const PIXEL_MARGIN: f32 = 1.0 / 64.0;

/// Least clip-space w of a vertex for its screen position to be trusted (meters in front
/// of the eye, roughly): nearer vertices keep their triangle.
const MIN_W: f32 = 1e-3;

/// How far outside a plane (meters) every corner of a triangle must lie for the triangle
/// to be dropped; keeps rounding at the clip planes from removing a visible sliver.
const TRIANGLE_MARGIN: f32 = 1e-4;

impl Frustum {
    /// Planes of `view_proj` (world → clip) for an image of `width × height` pixels.
    pub fn new(m: Mat4, width: u32, height: u32) -> Self {
        let (r0, r1, r2, r3) = (m.row(0), m.row(1), m.row(2), m.row(3));
        let unit = |p: Vec4| p / p.truncate().length().max(f32::MIN_POSITIVE);
        Self { planes: [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2].map(unit), view_proj: m, viewport: Vec2::new(width as f32, height as f32) }
    }

    /// True when `b` lies wholly inside every plane (its triangles need no own test).
    pub fn contains(&self, b: &Aabb) -> bool {
        !b.is_empty()
            && self.planes.iter().all(|p| {
                let n = p.truncate();
                let near_corner = Vec3::select(n.cmpge(Vec3::ZERO), b.min, b.max);
                n.dot(near_corner) + p.w >= 0.0
            })
    }

    /// True when the projection of the triangle with these corners covers no pixel center
    /// (so the rasterizer makes no fragment of it): its screen box lies between two
    /// adjacent centers across x or y. False for triangles reaching near the eye.
    pub fn misses_pixel_centers(&self, corners: &[Vec3; 3]) -> bool {
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for c in corners {
            let p = self.view_proj * c.extend(1.0);
            if p.w.is_nan() || p.w <= MIN_W {
                return false;
            }
            // Pixel coordinates (mirrored in y, which maps pixel centers onto centers).
            let px = (Vec2::new(p.x, p.y) / p.w * 0.5 + 0.5) * self.viewport;
            lo = lo.min(px);
            hi = hi.max(px);
        }
        // The first center k + 0.5 at or after lo (less the margin), per axis.
        let first = (lo - 0.5 - PIXEL_MARGIN).ceil() + 0.5;
        first.x > hi.x + PIXEL_MARGIN || first.y > hi.y + PIXEL_MARGIN
    }

    /// True when the triangle with these corners is certainly invisible: all three lie
    /// beyond one plane.
    pub fn excludes(&self, corners: &[Vec3; 3]) -> bool {
        self.planes.iter().any(|p| {
            let n = p.truncate();
            corners.iter().all(|c| n.dot(*c) + p.w < -TRIANGLE_MARGIN)
        })
    }

    /// False when `b` is certainly invisible.
    pub fn intersects(&self, b: &Aabb) -> bool {
        if b.is_empty() {
            return false;
        }
        self.planes.iter().all(|p| {
            let n = p.truncate();
            let far_corner = Vec3::select(n.cmpge(Vec3::ZERO), b.max, b.min);
            n.dot(far_corner) + p.w >= 0.0
        })
    }
}

/// Appends to `out` the vertex indices of the triangles of draw list `list` of
/// `geometry` that may be visible from `eye` through `frustum`: per mesh the level `lod`
/// chooses (full detail without one), chunks nearest first, so the depth test spares the
/// shading of what they hide (stable: equal distances keep the scene's order), triangles
/// in the scene's order within a chunk. Back faces are dropped unless `double_sided`.
/// `seen` is scratch space reused between calls.
#[allow(clippy::too_many_arguments)]
pub(crate) fn append_visible<'g>(geometry: &'g SceneGeometry, list: usize, double_sided: bool, frustum: &Frustum, eye: Vec3, lod: Option<&LodChoice>, seen: &mut Vec<(f32, bool, &'g Chunk)>, out: &mut Vec<u32>) {
    seen.clear();
    let (Some(groups), Some(chunks)) = (geometry.groups.get(list), geometry.chunks.get(list)) else { return };
    for group in groups.iter().filter(|g| frustum.intersects(&g.bounds)) {
        let level = match lod {
            Some(choice) => choice.level(group, eye),
            None => group.levels.first(),
        };
        let level_chunks = level.and_then(|l| chunks.get(l.chunks.clone())).unwrap_or(&[]);
        seen.extend(level_chunks.iter().filter(|c| frustum.intersects(&c.bounds)).map(|c| (eye.clamp(c.bounds.min, c.bounds.max).distance_squared(eye), frustum.contains(&c.bounds), c)));
    }
    seen.sort_by(|a, b| a.0.total_cmp(&b.0));
    for &(_, inside, chunk) in seen.iter() {
        for t in geometry.triangles.get(chunk.triangles.clone()).unwrap_or(&[]) {
            if !double_sided && t.plane.truncate().dot(eye) + t.plane.w < -BACK_FACE_MARGIN {
                continue;
            }
            if !inside && frustum.excludes(&t.corners) || frustum.misses_pixel_centers(&t.corners) {
                continue;
            }
            out.extend_from_slice(&t.indices);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::gpu_scene::CullTriangle;
    use super::super::lod::{LodGroup, LodLevel};
    use super::*;

    #[test]
    fn boxes_behind_the_camera_are_culled() {
        let proj = Mat4::perspective_rh(1.0, 1.0, 0.05, 100.0);
        let f = Frustum::new(proj, 64, 64);
        let ahead = Aabb::from_corners(Vec3::new(-1.0, -1.0, -6.0), Vec3::new(1.0, 1.0, -4.0));
        let behind = Aabb::from_corners(Vec3::new(-1.0, -1.0, 4.0), Vec3::new(1.0, 1.0, 6.0));
        let aside = Aabb::from_corners(Vec3::new(50.0, -1.0, -2.0), Vec3::new(51.0, 1.0, -1.0));
        assert!(f.intersects(&ahead));
        assert!(!f.intersects(&behind));
        assert!(!f.intersects(&aside));
        assert!(f.contains(&ahead) && !f.contains(&aside) && !f.contains(&behind));
        let straddling = Aabb::from_corners(Vec3::new(-100.0, -1.0, -6.0), Vec3::new(1.0, 1.0, -4.0));
        assert!(f.intersects(&straddling) && !f.contains(&straddling));
    }

    #[test]
    fn triangles_beyond_one_plane_are_excluded() {
        let f = Frustum::new(Mat4::perspective_rh(1.0, 1.0, 0.05, 100.0), 64, 64);
        let ahead = [Vec3::new(0.0, 0.0, -5.0), Vec3::new(1.0, 0.0, -5.0), Vec3::new(0.0, 1.0, -5.0)];
        let behind = ahead.map(|c| c * Vec3::new(1.0, 1.0, -1.0));
        // Corners on both sides of every plane between them: kept, though no corner is in view.
        let across = [Vec3::new(-50.0, 0.0, -5.0), Vec3::new(50.0, 0.0, -5.0), Vec3::new(0.0, 0.0, 5.0)];
        assert!(!f.excludes(&ahead));
        assert!(f.excludes(&behind));
        assert!(!f.excludes(&across));
    }

    #[test]
    fn triangles_between_pixel_centers_are_found() {
        // 10 × 10 px image, 90° field of view: at z = −1 one pixel is 0.2 m, pixel
        // centers lie at x = −0.9, −0.7, …, 0.9.
        let f = Frustum::new(Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, 0.05, 100.0), 10, 10);
        let tri = |x0: f32, x1: f32, y0: f32, y1: f32, z: f32| [Vec3::new(x0, y0, z), Vec3::new(x1, y0, z), Vec3::new(x0, y1, z)];
        // Between the centers at x = 0.1 and 0.3: no center inside, whatever its height.
        assert!(f.misses_pixel_centers(&tri(0.12, 0.28, -0.9, 0.9, -1.0)));
        // Reaching over the center at x = 0.1, y = 0.1.
        assert!(!f.misses_pixel_centers(&tri(0.05, 0.28, 0.05, 0.3, -1.0)));
        // Reaching over x = 0.1 but between the centers at y = 0.1 and 0.3.
        assert!(f.misses_pixel_centers(&tri(0.05, 0.28, 0.12, 0.28, -1.0)));
        // A corner behind the eye: its screen box means nothing, so the triangle is kept.
        assert!(!f.misses_pixel_centers(&[Vec3::new(0.12, 0.12, -1.0), Vec3::new(0.13, 0.12, -1.0), Vec3::new(0.12, 0.13, 1.0)]));
    }

    /// A grid of small quads (2 triangles each) facing +Z and −Z at z = −4 … −40, some
    /// far off to the side, in chunks of 6 triangles.
    fn quads() -> SceneGeometry {
        let mut triangles = Vec::new();
        for i in 0..60 {
            let z = -4.0 - (i % 10) as f32 * 4.0;
            let x = if i % 3 == 0 { 200.0 } else { (i % 7) as f32 - 3.0 };
            let facing_eye = i % 2 == 0;
            let c = [Vec3::new(x, 0.0, z), Vec3::new(x + 1.0, 0.0, z), Vec3::new(x + 1.0, 1.0, z), Vec3::new(x, 1.0, z)];
            for t in [[0, 1, 2], [0, 2, 3]] {
                let t = if facing_eye { t } else { [t[0], t[2], t[1]] };
                let corners = t.map(|k| c[k]);
                let n = (corners[1] - corners[0]).cross(corners[2] - corners[0]).normalize_or_zero();
                let first = triangles.len() as u32 * 3;
                triangles.push(CullTriangle { indices: [first, first + 1, first + 2], corners, plane: n.extend(-n.dot(corners[0])) });
            }
        }
        let chunks: Vec<Chunk> = (0..triangles.len()).step_by(6).map(|s| Chunk { triangles: s..(s + 6).min(triangles.len()), bounds: Aabb::from_points(triangles[s..(s + 6).min(triangles.len())].iter().flat_map(|t| t.corners)) }).collect();
        let groups = chunks.iter().enumerate().map(|(i, c): (usize, &Chunk)| LodGroup { bounds: c.bounds, levels: vec![LodLevel { error_m: 0.0, chunks: i..i + 1 }] }).collect();
        SceneGeometry { bounds: Aabb::from_points(triangles.iter().flat_map(|t| t.corners)), chunks: [chunks, Vec::new(), Vec::new(), Vec::new()], groups: [groups, Vec::new(), Vec::new(), Vec::new()], triangles, subjects: Default::default() }
    }

    #[test]
    fn only_back_faces_and_triangles_out_of_view_are_dropped() {
        let g = quads();
        let eye = Vec3::new(0.5, 0.5, 0.0);
        let view_proj = Mat4::perspective_rh(1.0, 1.0, 0.05, 100.0) * Mat4::look_to_rh(eye, Vec3::NEG_Z, Vec3::Y);
        let f = Frustum::new(view_proj, 48, 48);
        for double_sided in [false, true] {
            let (mut seen, mut out) = (Vec::new(), Vec::new());
            append_visible(&g, 0, double_sided, &f, eye, None, &mut seen, &mut out);
            let kept: Vec<usize> = out.chunks_exact(3).map(|t| t[0] as usize / 3).collect();
            for (i, t) in g.triangles.iter().enumerate() {
                let back = t.plane.truncate().dot(eye) + t.plane.w < 0.0;
                let outside = f.excludes(&t.corners);
                let tiny = f.misses_pixel_centers(&t.corners);
                let visible = (double_sided || !back) && !outside && !tiny;
                assert_eq!(kept.contains(&i), visible, "triangle {i}: back {back}, outside {outside}, tiny {tiny}, double-sided {double_sided}");
            }
            // Each kept once; in the scene's order within a chunk.
            let mut unique = kept.clone();
            unique.dedup();
            assert_eq!(unique.len(), kept.len());
            for c in &g.chunks[0] {
                let in_chunk: Vec<usize> = kept.iter().copied().filter(|i| c.triangles.contains(i)).collect();
                assert!(in_chunk.windows(2).all(|w| w[0] < w[1]));
            }
            assert!(!kept.is_empty() && kept.len() < g.triangles.len());
        }
    }
}
