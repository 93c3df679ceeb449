//! Lines drawn over the 3-D view and the map: the camera domain's box, the tour's path
//! and keyframes, exclusions, the tour camera. World points go through the same view
//! and projection the renderer uses (`Camera::projection` after `Pose5::view_matrix`),
//! so a line lands on the pixels of what it marks.

use egui::{Color32, Pos2, Rect, Stroke};
use gait_runtime::export::MapProjection;
use gait_runtime::render::Camera;
use gait_runtime::{Aabb, Pose5};
use glam::{Mat4, Vec2, Vec3, Vec4};

/// Points closer to the camera than this (meters, along the view) are clipped.
const NEAR_CLIP_M: f32 = 0.01;

/// World → screen for the 3-D view at `rect` (egui points).
pub struct ViewProjection {
    view_proj: Mat4,
    rect: Rect,
}

impl ViewProjection {
    /// The projection of a view from `pose` with `vertical_fov` radians filling `rect`.
    pub fn new(pose: Pose5, vertical_fov: f32, rect: Rect) -> Self {
        let aspect = (rect.width() / rect.height().max(1.0)).max(1e-3);
        let view_proj = Camera { vertical_fov }.projection(aspect, NEAR_CLIP_M, 1000.0) * pose.view_matrix();
        Self { view_proj, rect }
    }

    fn clip(&self, p: Vec3) -> Vec4 {
        self.view_proj * p.extend(1.0)
    }

    fn to_screen(&self, c: Vec4) -> Pos2 {
        let ndc = Vec2::new(c.x, c.y) / c.w;
        Pos2::new(self.rect.left() + (ndc.x + 1.0) * 0.5 * self.rect.width(), self.rect.top() + (1.0 - ndc.y) * 0.5 * self.rect.height())
    }

    /// Where `p` lands, or `None` behind the camera.
    pub fn point(&self, p: Vec3) -> Option<Pos2> {
        let c = self.clip(p);
        (c.w > NEAR_CLIP_M).then(|| self.to_screen(c))
    }

    /// The part of segment `a`–`b` in front of the camera, on screen.
    pub fn segment(&self, a: Vec3, b: Vec3) -> Option<[Pos2; 2]> {
        let (mut ca, mut cb) = (self.clip(a), self.clip(b));
        if ca.w <= NEAR_CLIP_M && cb.w <= NEAR_CLIP_M {
            return None;
        }
        // Cut at the near plane, where w crosses NEAR_CLIP_M.
        if ca.w <= NEAR_CLIP_M {
            ca = ca + (cb - ca) * ((NEAR_CLIP_M - ca.w) / (cb.w - ca.w));
        } else if cb.w <= NEAR_CLIP_M {
            cb = cb + (ca - cb) * ((NEAR_CLIP_M - cb.w) / (ca.w - cb.w));
        }
        Some([self.to_screen(ca), self.to_screen(cb)])
    }
}

/// The 12 edges of `b`.
pub fn box_edges(b: &Aabb) -> [(Vec3, Vec3); 12] {
    let c = |i: u32| Vec3::new(if i & 1 == 0 { b.min.x } else { b.max.x }, if i & 2 == 0 { b.min.y } else { b.max.y }, if i & 4 == 0 { b.min.z } else { b.max.z });
    let pairs = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)];
    pairs.map(|(i, j)| (c(i), c(j)))
}

/// The path color at share `t` ∈ [0, 1] of the tour, as on the exported map.
pub fn path_color(t: f32) -> Color32 {
    let [r, g, b] = gait_runtime::export::path_color(t);
    Color32::from_rgb(r, g, b)
}

/// Draws `frames` as a polyline blue → red, through `project`.
pub fn draw_path(painter: &egui::Painter, frames: &[Pose5], width: f32, project: impl Fn(Vec3, Vec3) -> Option<[Pos2; 2]>) {
    let n = frames.len().max(2) as f32 - 1.0;
    for (i, pair) in frames.windows(2).enumerate() {
        if let Some(seg) = project(pair[0].position, pair[1].position) {
            painter.line_segment(seg, Stroke::new(width, path_color(i as f32 / n)));
        }
    }
}

/// World (x, z) ↔ the map widget's screen rect, through the runtime map's projection.
pub struct MapView {
    /// The map's projection (world → plan pixels).
    pub projection: MapProjection,
    /// Where the plan is drawn on screen.
    pub rect: Rect,
}

impl MapView {
    fn scale(&self) -> f32 {
        self.rect.width() / self.projection.size.0.max(1) as f32
    }

    /// Where world point `p` lands (its height ignored).
    pub fn to_screen(&self, p: Vec3) -> Pos2 {
        let px = self.projection.project(p) * self.scale();
        Pos2::new(self.rect.left() + px.x, self.rect.top() + px.y)
    }

    /// The world (x, z) under screen point `s`.
    pub fn to_world(&self, s: Pos2) -> Vec2 {
        Vec2::new(s.x - self.rect.left(), s.y - self.rect.top()) / (self.scale() * self.projection.scale) + self.projection.origin
    }

    /// Meters → screen points.
    pub fn meters(&self, m: f32) -> f32 {
        m * self.projection.scale * self.scale()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_ahead_lands_at_the_center_and_behind_is_clipped() {
        let rect = Rect::from_min_size(Pos2::new(10.0, 20.0), egui::vec2(200.0, 100.0));
        let proj = ViewProjection::new(Pose5::new(Vec3::ZERO, 0.0, 0.0), 1.0, rect);
        let c = proj.point(Vec3::new(0.0, 0.0, -5.0)).unwrap();
        assert!((c - rect.center()).length() < 1e-3, "{c:?}");
        let right = proj.point(Vec3::new(1.0, 0.5, -5.0)).unwrap();
        assert!(right.x > c.x && right.y < c.y, "+X is right, +Y is up");
        assert!(proj.point(Vec3::new(0.0, 0.0, 5.0)).is_none());
        let [a, b] = proj.segment(Vec3::new(0.0, -1.0, 5.0), Vec3::new(0.0, -1.0, -5.0)).unwrap();
        assert!(a.y.is_finite() && b.y.is_finite() && b.y > c.y);
    }

    #[test]
    fn the_map_round_trips_world_points() {
        let projection = MapProjection { origin: Vec2::new(-3.0, -2.0), scale: 50.0, size: (400, 300) };
        let map = MapView { projection, rect: Rect::from_min_size(Pos2::new(5.0, 7.0), egui::vec2(200.0, 150.0)) };
        let p = Vec3::new(1.25, 9.0, 0.5);
        let back = map.to_world(map.to_screen(p));
        assert!((back - Vec2::new(p.x, p.z)).length() < 1e-4, "{back:?}");
        assert!((map.meters(1.0) - 25.0).abs() < 1e-4);
    }
}
