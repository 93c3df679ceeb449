//! The judge of object scenes (docs/architecture.md § Judge, objects): a product
//! photographer's rules for one thing seen from outside.
//!
//! score = fill^{w} · edge^{w} · exp(Σ_s w_s ln style_s / Σ_s w_s)
//!
//! - **Gates**: the object fills a good share of the frame ([`fill`]) and is not cut by
//!   the frame's edge ([`edge_cut`]).
//! - **Style**: it sits on the centre or a third ([`placement`]), shows its informative
//!   sides — a three-quarter view from slightly above shows a front, a side and the top,
//!   a straight side view one face ([`visible_sides`]) — shows its parts rather than
//!   one part hiding the rest ([`visible_parts`]), is seen from a flattering
//!   height ([`elevation`]), and is well exposed with some contrast (the interior
//!   judge's [`super::composition::exposure`] and [`super::composition::contrast`],
//!   read on the object's pixels only, since the void around it has no colour).
//!
//! Object pixels are every pixel that sees geometry, except instances made structure by
//! their name or by the host (a ground plane called `ground` or `floor`): the geometric
//! role rules are made for rooms and would call an object's largest part a shell.

use std::collections::HashSet;

use crate::roles::{Role, RoleSource};
use crate::scene::Scene;

use super::composition::{contrast_of_luma, exposure_of_luma, gated_geometric_mean, luma, smoothstep};
use super::{AestheticModel, AestheticsError, Unprojector, View, ViewNeeds};

/// Weights of the object judge's terms (gates: exponents; style: weights of the
/// geometric mean). Defaults set by eye on contact sheets of the primitives and assets
/// of the USD Working Group and our own test assets.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ObjectWeights {
    /// [`fill`] (gate). Default 1.
    pub fill: f32,
    /// [`edge_cut`] (gate). Default 1.
    pub edge: f32,
    /// [`placement`]. Default 1.
    pub placement: f32,
    /// [`visible_sides`]. Default 1.5.
    pub sides: f32,
    /// [`elevation`]. Default 1.
    pub elevation: f32,
    /// [`visible_parts`]. Default 1.5.
    pub parts: f32,
    /// Exposure of the object's pixels. Default 0.5.
    pub exposure: f32,
    /// Contrast of the object's pixels. Default 0.5.
    pub contrast: f32,
}

impl Default for ObjectWeights {
    fn default() -> Self {
        Self { fill: 1.0, edge: 1.0, placement: 1.0, sides: 1.5, elevation: 1.0, parts: 1.5, exposure: 0.5, contrast: 0.5 }
    }
}

/// Every term of one view, each in [0, 1] (`gait score`), plus what they read.
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ObjectTerms {
    pub fill: f32,
    pub edge: f32,
    pub placement: f32,
    pub sides: f32,
    pub elevation: f32,
    pub parts: f32,
    pub exposure: f32,
    pub contrast: f32,
    /// Share of the frame's pixels that see the object.
    pub object_fraction: f32,
    /// The larger side of the box around the object's pixels, as a share of that side of
    /// the frame.
    pub span: f32,
    /// Share of the frame's outermost pixels that see the object.
    pub edge_fraction: f32,
    /// Margin between the box around the object's pixels and the nearest frame edge, as
    /// a share of that side of the frame (what [`edge_cut`] scores).
    pub margin: f32,
}

/// The object judge. Needs RGB, depth and instance ids.
#[derive(Clone, Debug, Default)]
pub struct ObjectFramingModel {
    /// Term weights.
    pub weights: ObjectWeights,
    /// Instances that are not the object (structure by name or host).
    excluded: HashSet<u32>,
    /// Instances that are the object.
    parts: usize,
}

/// Fill (gate): smoothstep(0.25, 0.7, s) · area(f) · (1 − smoothstep(0.65, 0.9, f)), s the
/// object's span (the larger side of the box around its pixels, as a share of that frame
/// side), f the share of the frame's pixels it covers, and
/// area(f) = [`AREA_FLOOR`] + (1 − [`AREA_FLOOR`]) · smoothstep(0.03, [`GOOD_COVERAGE`], f).
/// A product shot shows the product large, with air around it: a speck in the void says
/// nothing, a frame filled edge to edge is a detail. The span says "large" for a compact
/// object; the area keeps a wide, flat one (a tea set laid out on a table, a chess board)
/// from being framed by its width alone, seen edge-on as a thin strip: shots that show its
/// top, from higher up, cover more of the frame. The area only weakens the gate (to
/// [`AREA_FLOOR`]), so a thin object (a pen) that cannot cover much is still framed.
pub fn fill(span: f32, object_fraction: f32) -> f32 {
    let area = AREA_FLOOR + (1.0 - AREA_FLOOR) * smoothstep(0.03, GOOD_COVERAGE, object_fraction);
    smoothstep(0.25, 0.7, span) * area * (1.0 - smoothstep(0.65, 0.9, object_fraction))
}

/// Share of the frame's pixels from which an object is large enough in [`fill`] (the
/// product photographer's "at least a sixth of the frame").
pub const GOOD_COVERAGE: f32 = 0.15;
/// What [`fill`]'s area factor keeps of the gate for an object covering nearly nothing.
pub const AREA_FLOOR: f32 = 0.3;

/// Edge cut (gate): smoothstep(0, 0.04, m), m the margin between the box around the
/// object's pixels and the nearest frame edge, as a share of that side of the frame (0
/// when the object touches the edge). An object cut by the frame is a crop, not a product
/// shot, however little of it is cut (the tip of a spout, a handle): a product keeps air
/// on every side, 4 % of the frame or more.
pub fn edge_cut(margin: f32) -> f32 {
    smoothstep(0.0, 0.04, margin)
}

/// Placement: exp(−d² / (2 · 0.1²)), d from the object pixels' centroid (frame in
/// [0, 1]²) to the nearest of the centre, the two thirds on the middle row and the four
/// thirds intersections. Objects are framed centred or on a third; anywhere else looks
/// accidental. 0 without object pixels.
pub fn placement(centroid: Option<(f32, f32)>) -> f32 {
    let Some((cx, cy)) = centroid else { return 0.0 };
    const T: [f32; 3] = [1.0 / 3.0, 0.5, 2.0 / 3.0];
    let best = T.iter().flat_map(|&x| T.iter().map(move |&y| (x, y))).filter(|&(x, y)| (x, y) == (0.5, 0.5) || x != 0.5).map(|(x, y)| (cx - x).powi(2) + (cy - y).powi(2)).fold(f32::INFINITY, f32::min);
    (-best / (2.0 * 0.1 * 0.1)).exp()
}

/// Visible sides: 0.25 + 0.75 · min(1, H / ln 3), H the entropy of the object's surface
/// orientations (normals from depth, facing the camera) binned into facing left, facing
/// right, facing up, facing down and facing the camera. A three-quarter view from
/// slightly above shows a front, a side and the top (H = ln 3); a straight front or side
/// view shows one face (H = 0). `shares` are the bins' pixel counts.
pub fn visible_sides(shares: [u32; 5]) -> f32 {
    let total: u32 = shares.iter().sum();
    if total == 0 {
        return 0.25;
    }
    let h: f32 = shares.iter().filter(|&&c| c > 0).map(|&c| c as f32 / total as f32).map(|p| -p * p.ln()).sum();
    0.25 + 0.75 * (h / 3f32.ln()).min(1.0)
}

/// Visible parts: for an object of n ≥ 2 instances, 0.4 + 0.6 · min(1, H / ln min(n, 4)),
/// H the entropy of the visible instances' pixel shares; 1 for a one-piece object. Seen
/// end-on, a row of parts hides behind its first one (H near 0); seen from the side or
/// three-quarter, the parts share the frame.
pub fn visible_parts(areas: &[u32], parts: usize) -> f32 {
    if parts < 2 {
        return 1.0;
    }
    let total: u32 = areas.iter().sum();
    if total == 0 {
        return 0.4;
    }
    let h: f32 = areas.iter().filter(|&&c| c > 0).map(|&c| c as f32 / total as f32).map(|p| -p * p.ln()).sum();
    0.4 + 0.6 * (h / (parts.min(4) as f32).ln()).min(1.0)
}

/// Elevation, from the camera's pitch in radians: 0.25 + 0.75 · exp(−((θ + 20°) / s)²),
/// s = 35° looking down and 20° looking up. Products are shot from slightly above (20°
/// down is best, level is good, straight down is a plan view), rarely from below, where
/// the object looms and shows its underside.
pub fn elevation(pitch: f32) -> f32 {
    let deg = pitch.to_degrees() + 20.0;
    let s = if deg > 20.0 { 20.0 } else { 35.0 };
    0.25 + 0.75 * (-(deg / s).powi(2)).exp()
}

impl ObjectFramingModel {
    /// The model for `scene`: instances that are structure by their name or by the host
    /// are not the object.
    pub fn for_scene(scene: &Scene, weights: ObjectWeights) -> Self {
        let roles = scene.roles();
        let excluded: HashSet<u32> = roles.by_instance.iter().filter(|(_, (role, source))| *role == Role::Structure && matches!(source, RoleSource::Name | RoleSource::Host)).map(|(&id, _)| id).collect();
        let ids: HashSet<u32> = scene.meshes.iter().map(|m| m.instance_id).filter(|id| *id != 0 && !excluded.contains(id)).collect();
        Self { weights, excluded, parts: ids.len() }
    }

    /// The bounds of the object's meshes (meters): the scene's bounds without the
    /// structure (a ground plane or table top the object stands on), or the scene's when
    /// everything is structure. The camera's shell is made around these
    /// (docs/architecture.md § Camera domains).
    pub fn object_bounds(&self, scene: &Scene) -> crate::Aabb {
        let object = scene.meshes.iter().filter(|m| self.is_object(m.instance_id)).fold(crate::Aabb::EMPTY, |b, m| b.union(m.bounds()));
        if object.is_empty() { scene.bounds() } else { object }
    }

    fn is_object(&self, id: u32) -> bool {
        id != 0 && !self.excluded.contains(&id)
    }

    /// All terms of one view (buffers must be checked by the caller).
    pub fn terms(&self, v: &View<'_>) -> ObjectTerms {
        let ids = v.ids.unwrap_or(&[]);
        let depth = v.depth.unwrap_or(&[]);
        let (w, h) = (v.width as usize, v.height as usize);
        let n = (w * h).max(1);
        let (mut count, mut sx, mut sy, mut edge) = (0u64, 0f64, 0f64, 0u32);
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
        let mut object_luma = Vec::new();
        let mut areas: std::collections::BTreeMap<u32, u32> = std::collections::BTreeMap::new();
        let all_luma = luma(v.rgb);
        for (i, &id) in ids.iter().enumerate() {
            if !self.is_object(id) {
                continue;
            }
            let (x, y) = (i % w.max(1), i / w.max(1));
            count += 1;
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            *areas.entry(id).or_default() += 1;
            sx += (x as f64 + 0.5) / w as f64;
            sy += (y as f64 + 0.5) / h.max(1) as f64;
            if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
                edge += 1;
            }
            if let Some(&l) = all_luma.get(i) {
                object_luma.push(l);
            }
        }
        let border = (2 * (w + h)).saturating_sub(4).max(1);
        let object_fraction = count as f32 / n as f32;
        let edge_fraction = edge as f32 / border as f32;
        let margin = if count == 0 { 0.0 } else { (x0.min(w - 1 - x1) as f32 / w as f32).min(y0.min(h - 1 - y1) as f32 / h.max(1) as f32) };
        let span = if count == 0 { 0.0 } else { ((x1 + 1 - x0) as f32 / w.max(1) as f32).max((y1 + 1 - y0) as f32 / h.max(1) as f32) };
        let centroid = (count > 0).then(|| ((sx / count as f64) as f32, (sy / count as f64) as f32));
        ObjectTerms {
            fill: fill(span, object_fraction),
            edge: edge_cut(margin),
            placement: placement(centroid),
            sides: visible_sides(self.side_counts(v, ids, depth)),
            elevation: elevation(v.pitch),
            parts: visible_parts(&areas.into_values().collect::<Vec<_>>(), self.parts),
            exposure: if object_luma.is_empty() { 0.0 } else { exposure_of_luma(&object_luma) },
            contrast: if object_luma.is_empty() { 0.0 } else { contrast_of_luma(&object_luma) },
            object_fraction,
            span,
            edge_fraction,
            margin,
        }
    }

    /// Object pixels per orientation bin of [`visible_sides`]: left, right, up, down,
    /// facing the camera.
    fn side_counts(&self, v: &View<'_>, ids: &[u32], depth: &[f32]) -> [u32; 5] {
        let mut bins = [0u32; 5];
        let (w, h) = (v.width as usize, v.height as usize);
        let Some(unproject) = Unprojector::new(v) else { return bins };
        if depth.len() != w * h || ids.len() != w * h {
            return bins;
        }
        let (sp, cp) = v.pitch.sin_cos();
        for y in 0..h - 1 {
            for x in 0..w - 1 {
                let i = y * w + x;
                let (id, d) = (ids[i], depth[i]);
                if !self.is_object(id) || !(d.is_finite() && d > 0.0) {
                    continue;
                }
                let (r, dn) = (i + 1, i + w);
                if ids[r] != id || ids[dn] != id || !(depth[r].is_finite() && depth[dn].is_finite()) {
                    continue;
                }
                let p = unproject.point(x, y, d);
                let Some(mut nrm) = (unproject.point(x + 1, y, depth[r]) - p).cross(unproject.point(x, y + 1, depth[dn]) - p).try_normalize() else { continue };
                // Facing the camera (the camera sits at the origin).
                if nrm.dot(-p) < 0.0 {
                    nrm = -nrm;
                }
                let up = nrm.y * cp - nrm.z * sp;
                let bin = if up > 0.6 {
                    2
                } else if up < -0.6 {
                    3
                } else if nrm.x < -0.35 {
                    0
                } else if nrm.x > 0.35 {
                    1
                } else {
                    4
                };
                bins[bin] += 1;
            }
        }
        bins
    }

    /// The gates' product times the style terms' weighted geometric mean.
    pub fn combine(&self, t: &ObjectTerms) -> f32 {
        let w = &self.weights;
        let gates = [(t.fill, w.fill), (t.edge, w.edge)];
        let style = [(t.placement, w.placement), (t.sides, w.sides), (t.elevation, w.elevation), (t.parts, w.parts), (t.exposure, w.exposure), (t.contrast, w.contrast)];
        gated_geometric_mean(&gates, &style)
    }
}

impl AestheticModel for ObjectFramingModel {
    fn needs(&self) -> ViewNeeds {
        ViewNeeds { depth: true, ids: true }
    }

    fn score(&self, views: &[View<'_>]) -> Result<Vec<f32>, AestheticsError> {
        super::score_each(views, self.needs(), |_, v| Ok(self.combine(&self.terms(v))))
    }

    fn terms_json(&self, view: &View<'_>) -> serde_json::Value {
        serde_json::to_value(self.terms(view)).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fill_wants_the_object_large_with_air_around_it() {
        assert!(fill(0.1, 0.005) < 0.01);
        assert!(fill(0.75, 0.35) > 0.99);
        // A pen across the frame covers 3 % of it: framed, but a lesser shot than a
        // teapot's; a tea set seen edge-on (wide, 4 % of the frame) loses to its top.
        assert!((fill(0.8, 0.03) - AREA_FLOOR).abs() < 1e-6);
        assert!(fill(0.8, 0.04) < 0.5 * fill(0.7, 0.16));
        assert!(fill(1.0, 0.97) < 0.01);
        assert!(fill(0.35, 0.1) < fill(0.5, 0.2));
    }

    #[test]
    fn a_cut_object_fails_the_edge_gate() {
        assert_eq!(edge_cut(0.0), 0.0);
        assert!(edge_cut(0.02) > 0.45 && edge_cut(0.02) < 0.55);
        assert_eq!(edge_cut(0.05), 1.0);
    }

    #[test]
    fn placement_prefers_the_centre_and_the_thirds() {
        assert!(placement(Some((0.5, 0.5))) > 0.999);
        assert!(placement(Some((1.0 / 3.0, 1.0 / 3.0))) > 0.999);
        assert!(placement(Some((0.05, 0.9))) < 0.01);
        assert_eq!(placement(None), 0.0);
    }

    #[test]
    fn three_sides_beat_one_and_above_beats_below() {
        assert!((visible_sides([10, 10, 10, 0, 0]) - 1.0).abs() < 1e-6);
        assert_eq!(visible_sides([0, 0, 0, 0, 30]), 0.25);
        assert!(elevation((-20f32).to_radians()) > 0.999);
        assert!(elevation(0.0) > elevation(20f32.to_radians()));
        assert!(elevation((-30f32).to_radians()) > elevation((-80f32).to_radians()));
        assert_eq!(visible_parts(&[500], 1), 1.0);
        assert!(visible_parts(&[100, 100, 100, 100], 5) > 0.999);
        assert!(visible_parts(&[1000, 5], 5) < 0.45);
    }
}
