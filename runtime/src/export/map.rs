//! The top-down map of a tour (the GAIT paper's Figure 4): the scene's floor plan seen
//! from above with the ceiling cut away, the dense path colored from start (blue) to
//! end (red), each keyframe as a dot with a tick along its view direction, and the
//! exclusion poses as orange rings.
//!
//! Image axes: world +X to the right, world +Z down, so yaw 0 (looking along −Z) points
//! up the image and positive yaw turns counter-clockwise, as seen from above.

use glam::{Vec2, Vec3};
use image::{Rgb, RgbImage};

use super::font::{draw_text, put, GLYPH_SIZE};
use crate::camera::Pose5;
use crate::plan::Tour;
use crate::domain::CameraDomain;
use crate::scene::Scene;

/// Options of [`top_down_map`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapOptions {
    /// Pixels along the scene's longer horizontal side. Default 768.
    pub size: u32,
    /// Geometry above this height (meters) is cut away; `None`: 5 cm above the camera
    /// domain's top, which removes the ceiling of an indoor scene.
    pub cut_height: Option<f32>,
}

impl Default for MapOptions {
    fn default() -> Self {
        Self { size: 768, cut_height: None }
    }
}

const BACKGROUND: [u8; 3] = [250, 250, 250];
const WALL: [u8; 3] = [40, 40, 46];
/// Color of the start keyframe's dot.
pub const START_COLOR: [u8; 3] = [20, 170, 60];
const EXCLUSION: [u8; 3] = [245, 140, 20];
const MARGIN_M: f32 = 0.3;
const LEGEND: &str = "top view: +x right, +z down. blue->red: path; green: start; ticks: view direction";

/// Where world points land on a [`top_down_map`]: pixel = (xz − origin) · scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapProjection {
    /// World (x, z) in meters at pixel (0, 0).
    pub origin: Vec2,
    /// Pixels per meter.
    pub scale: f32,
    /// Width and height in pixels of the plan (the legend strip lies below it).
    pub size: (u32, u32),
}

impl MapProjection {
    /// The projection [`top_down_map`] uses: the scene's bounds and the tour's path,
    /// plus a 0.3 m margin, with the longer side `options.size` pixels.
    pub fn new(scene: &Scene, domain: &CameraDomain, tour: &Tour, options: &MapOptions) -> Self {
        Self::covering(scene, domain, &tour.frames, options)
    }

    /// The projection of a map of `scene` that also covers the camera poses `poses`
    /// (none: the scene's bounds, or the domain's for an empty scene).
    pub fn covering(scene: &Scene, domain: &CameraDomain, poses: &[Pose5], options: &MapOptions) -> Self {
        let mut bounds = scene.bounds();
        for f in poses {
            bounds = bounds.including(f.position);
        }
        if bounds.is_empty() {
            bounds = domain.bounds();
        }
        let extent = Vec2::new(bounds.size().x, bounds.size().z) + 2.0 * MARGIN_M;
        let scale = options.size.clamp(64, 8192) as f32 / extent.max_element().max(1e-3);
        let size = ((extent.x * scale).ceil().max(1.0) as u32, (extent.y * scale).ceil().max(1.0) as u32);
        Self { origin: Vec2::new(bounds.min.x, bounds.min.z) - MARGIN_M, scale, size }
    }

    /// The pixel of world point `p` (its y is ignored).
    pub fn project(&self, p: Vec3) -> Vec2 {
        (Vec2::new(p.x, p.z) - self.origin) * self.scale
    }
}

/// Draws the map of `tour` over `scene`, whose camera domain is `domain` (meters), as
/// [`MapProjection::new`] places it, with a one-line legend below.
pub fn top_down_map(scene: &Scene, domain: &CameraDomain, tour: &Tour, options: &MapOptions) -> RgbImage {
    let frame = MapProjection::new(scene, domain, tour, options);
    let (w, h) = frame.size;
    let scale = frame.scale;
    let legend_h = GLYPH_SIZE + 8;
    let mut image = RgbImage::from_pixel(w.max(super::text_width(LEGEND, 1) + 8), h + legend_h, Rgb(BACKGROUND));

    let box_ = domain.bounds();
    let cut = options.cut_height.unwrap_or(box_.max.y + 0.05);
    draw_floor_plan(&mut image, scene, &frame, w, h, scene.bounds().min.y, cut);

    for e in &tour.exclusions {
        let p = domain.pose(e.pose);
        let r = exclusion_ring_m(domain, e.radius) * scale;
        ring(&mut image, frame.project(p.position), r, 2.0, EXCLUSION);
        draw_disc(&mut image, frame.project(p.position), 3.0, EXCLUSION);
    }

    if let Some(track) = &tour.rig {
        draw_rig(&mut image, &frame, tour, track);
    }
    // The dense path, blue to red.
    let n = tour.frames.len().max(2) as f32 - 1.0;
    for (i, pair) in tour.frames.windows(2).enumerate() {
        draw_line(&mut image, frame.project(pair[0].position), frame.project(pair[1].position), 1.5, path_color(i as f32 / n));
    }
    // Keyframes: a tick along the view direction, a dot, the index; the start last, on top.
    let tick = (0.35 * scale).clamp(8.0, 40.0);
    for (k, kf) in tour.keyframes.iter().enumerate().rev() {
        let p = frame.project(kf.pose.position);
        let f = kf.pose.forward();
        let dir = Vec2::new(f.x, f.z).try_normalize().unwrap_or(Vec2::NEG_Y);
        draw_line(&mut image, p, p + dir * tick, 1.5, [20, 20, 20]);
        let (radius, color) = if k == 0 { (6.0, START_COLOR) } else { (4.0, [20, 20, 20]) };
        draw_disc(&mut image, p, radius, color);
        draw_text(&mut image, (p.x + 6.0) as i64, (p.y + 4.0) as i64, &k.to_string(), 1, [60, 60, 200]);
    }
    draw_text(&mut image, 4, (h + 4) as i64, LEGEND, 1, [60, 60, 60]);
    image
}

/// The rig seen from above: its links (parent joint to child joint) at every keyframe,
/// faint, and at the start, dark; its base as a square.
fn draw_rig(image: &mut RgbImage, frame: &MapProjection, tour: &Tour, track: &crate::plan::RigTrack) {
    let rig = &track.model;
    let stride = tour.frames_between + 1;
    let pose_at = |f: usize| track.frames.get(f).map(|q| rig.link_transforms(q));
    let bones = |links: &[glam::Affine3A]| -> Vec<(Vec2, Vec2)> {
        rig.joints.iter().map(|j| (frame.project(Vec3::from(links[j.parent].translation)), frame.project(Vec3::from(links[j.child].translation)))).collect()
    };
    for k in (1..tour.keyframes.len()).rev() {
        if let Some(links) = pose_at(k * stride) {
            for (a, b) in bones(&links) {
                draw_line(image, a, b, 1.0, RIG_FAINT);
            }
        }
    }
    if let Some(links) = pose_at(0) {
        for (a, b) in bones(&links) {
            draw_line(image, a, b, 2.0, RIG_COLOR);
        }
    }
    let base = frame.project(Vec3::new(track.base[0], track.base[1], track.base[2]));
    for dy in -5i64..=5 {
        for dx in -5i64..=5 {
            put(image, base.x.round() as i64 + dx, base.y.round() as i64 + dy, RIG_COLOR);
        }
    }
}

/// The rig at the start and its base.
const RIG_COLOR: [u8; 3] = [30, 110, 60];
/// The rig at the other keyframes.
const RIG_FAINT: [u8; 3] = [150, 190, 160];

/// The color of a tour's path at share `t` ∈ [0, 1] of its frames: blue at the start,
/// red at the end (the exported map and the viewer draw paths with it).
pub fn path_color(t: f32) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    [(30.0 + 200.0 * t) as u8, (90.0 - 50.0 * t) as u8, (220.0 - 180.0 * t) as u8]
}

/// The radius in meters of the ring that shows an exclusion of `radius` normalized pose
/// units on a map: the radius scaled by the mean of the domain's x and z half sizes (the
/// normalized units stretch each axis differently; a ring shows their mean).
pub fn exclusion_ring_m(domain: &CameraDomain, radius: f32) -> f32 {
    let half = domain.bounds().size() * 0.5;
    radius * 0.5 * (half.x + half.z)
}

/// The floor plan of `scene` alone (no path, no legend), as [`top_down_map`] draws it
/// under a tour, and its projection: the viewer's map, on which it draws tours live.
pub fn floor_plan(scene: &Scene, domain: &CameraDomain, options: &MapOptions) -> (RgbImage, MapProjection) {
    let frame = MapProjection::covering(scene, domain, &[], options);
    let (w, h) = frame.size;
    let mut image = RgbImage::from_pixel(w, h, Rgb(BACKGROUND));
    let cut = options.cut_height.unwrap_or(domain.bounds().max.y + 0.05);
    draw_floor_plan(&mut image, scene, &frame, w, h, scene.bounds().min.y, cut);
    (image, frame)
}

/// Rasterizes the upward-facing geometry below `cut` with a height buffer (the highest
/// surface wins, brighter when higher) and draws the walls (steep triangles reaching
/// within 0.5 m of the cut) as dark lines.
fn draw_floor_plan(image: &mut RgbImage, scene: &Scene, frame: &MapProjection, w: u32, h: u32, floor: f32, cut: f32) {
    let mut height = vec![f32::NEG_INFINITY; (w * h) as usize];
    let mut walls = Vec::new();
    let texture_means: Vec<[f32; 3]> = scene.textures.iter().map(|t| mean_color(&t.rgba8)).collect();
    let span = (cut - floor).max(1e-3);
    for mesh in &scene.meshes {
        let b = mesh.material.base_color;
        let tex = mesh.material.base_color_texture.and_then(|id| texture_means.get(id.0 as usize)).copied().unwrap_or([1.0; 3]);
        // Base color is linear; show it in sRGB-ish gamma.
        let color = [0, 1, 2].map(|i| (b[i] * tex[i]).clamp(0.0, 1.0).powf(1.0 / 2.2));
        for tri in mesh.indices.chunks_exact(3) {
            let Some(v) = tri.iter().map(|&i| mesh.positions.get(i as usize).copied()).collect::<Option<Vec<Vec3>>>() else {
                continue;
            };
            let normal = (v[1] - v[0]).cross(v[2] - v[0]);
            let len = normal.length();
            if !(len > 1e-12) {
                continue;
            }
            let (lo, hi) = (v[0].y.min(v[1].y).min(v[2].y), v[0].y.max(v[1].y).max(v[2].y));
            if lo > cut {
                continue;
            }
            if normal.y.abs() / len < 0.25 {
                if hi > cut - 0.5 {
                    walls.push([v[0], v[1], v[2]]);
                }
                continue;
            }
            let p = [frame.project(v[0]), frame.project(v[1]), frame.project(v[2])];
            let area = (p[1] - p[0]).perp_dot(p[2] - p[0]);
            if area.abs() < 1e-9 {
                continue;
            }
            let min = p[0].min(p[1]).min(p[2]).floor().max(Vec2::ZERO);
            let max = p[0].max(p[1]).max(p[2]).ceil().min(Vec2::new(w as f32 - 1.0, h as f32 - 1.0));
            for y in min.y as u32..=max.y.max(0.0) as u32 {
                for x in min.x as u32..=max.x.max(0.0) as u32 {
                    let q = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    let w0 = (p[1] - q).perp_dot(p[2] - q) / area;
                    let w1 = (p[2] - q).perp_dot(p[0] - q) / area;
                    let w2 = 1.0 - w0 - w1;
                    if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                        continue;
                    }
                    let y_world = w0 * v[0].y + w1 * v[1].y + w2 * v[2].y;
                    let k = (y * w + x) as usize;
                    if y_world > cut || y_world <= height[k] {
                        continue;
                    }
                    height[k] = y_world;
                    let shade = 0.55 + 0.45 * ((y_world - floor) / span).clamp(0.0, 1.0);
                    image.put_pixel(x, y, Rgb(color.map(|c| (c * shade * 255.0) as u8)));
                }
            }
        }
    }
    for t in walls {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            draw_line(image, frame.project(a), frame.project(b), 1.0, WALL);
        }
    }
}

fn mean_color(rgba8: &[u8]) -> [f32; 3] {
    let mut sum = [0u64; 3];
    let n = (rgba8.len() / 4).max(1) as f32;
    for px in rgba8.chunks_exact(4) {
        for i in 0..3 {
            sum[i] += px[i] as u64;
        }
    }
    // sRGB texels back to linear so that they multiply the linear base color.
    sum.map(|s| (s as f32 / n / 255.0).powf(2.2))
}

/// A line of half-width `radius` pixels from `a` to `b` (pixel coordinates; what falls
/// outside the image is clipped).
pub fn draw_line(image: &mut RgbImage, a: Vec2, b: Vec2, radius: f32, color: [u8; 3]) {
    let steps = (b - a).length().ceil().clamp(1.0, 20_000.0) as u32;
    for i in 0..=steps {
        draw_disc(image, a.lerp(b, i as f32 / steps as f32), radius, color);
    }
}

/// A filled disc of `radius` pixels centered at `c`.
pub fn draw_disc(image: &mut RgbImage, c: Vec2, radius: f32, color: [u8; 3]) {
    let r = radius.ceil() as i64;
    for dy in -r..=r {
        for dx in -r..=r {
            if ((dx * dx + dy * dy) as f32) <= radius * radius + 0.25 {
                put(image, c.x.round() as i64 + dx, c.y.round() as i64 + dy, color);
            }
        }
    }
}

/// A circle of `radius` pixels and line half-width `width`.
fn ring(image: &mut RgbImage, c: Vec2, radius: f32, width: f32, color: [u8; 3]) {
    let steps = (radius * std::f32::consts::TAU).ceil().clamp(8.0, 20_000.0) as u32;
    for i in 0..steps {
        let a = i as f32 / steps as f32 * std::f32::consts::TAU;
        draw_disc(image, c + Vec2::new(a.cos(), a.sin()) * radius, width * 0.5, color);
    }
}
