//! The built-in computational-aesthetics score (docs/architecture.md § Judge).
//!
//! Longer than 600 lines on purpose: one function per term, each with its reason, and
//! their tests, kept beside the weights that combine them so the judge reads as one page.
//!
//! Each term is its own function returning a score in [0, 1] (1 = good). They come in two
//! kinds, combined as
//!
//! score = Π_g gate_g^{w_g} · exp(Σ_s w_s ln style_s / Σ_s w_s)
//!
//! - **Gates** are what makes a view useless however well it is composed: the void
//!   ([`coverage`]), no subject in view ([`subject_coverage`]), a camera staring at the
//!   floor or ceiling ([`pitch_sanity`]), a subject right in front of the lens
//!   ([`foreground_blocker`]), a frame of bare floor or ceiling ([`bare_surfaces`]). They
//!   multiply, so none of them can be outvoted: a view of floorboards scores near 0
//!   however colourful and well exposed it is.
//! - **Style terms** are the composition rules a photographer weighs against each other
//!   (entropy, thirds, balance, depth, horizon, truncation, colour, contrast, exposure);
//!   their weighted geometric mean lets one weak rule be made up by others.
//!
//! What counts as a subject comes from the scene's roles ([`crate::roles`]): the id
//! buffer tells per pixel which instance, the roles which of those are structure.

use std::collections::{HashMap, HashSet};

use crate::roles::Role;
use crate::scene::Scene;

use super::{AestheticModel, AestheticsError, View, ViewNeeds};

/// Ids below this are counted in tables rather than hash maps.
const DENSE_IDS: usize = 1 << 20;

/// Weights of the terms. Gates are exponents (1 = full multiplicative effect, 0 = off);
/// style terms are weights in the geometric mean. The defaults were fitted by coordinate
/// search to the pairwise agreement with the views labelled by eye on the tuning scenes
/// of tests/data/judged_views.jsonl (never the held-out ones; `gait bench judge`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct CompositionWeights {
    /// Gate [`coverage`] (pixels that see nothing), default 1.0.
    pub coverage: f32,
    /// Gate [`subject_coverage`], default 1.0.
    pub subject: f32,
    /// Gate [`pitch_sanity`], default 2.0.
    pub pitch: f32,
    /// Gate [`foreground_blocker`], default 0.25.
    pub blocker: f32,
    /// Gate [`bare_surfaces`] (a frame of floor or ceiling), default 1.0.
    pub surfaces: f32,
    /// Style [`viewpoint_entropy`] (all instances, walls included), default 3.0.
    pub entropy: f32,
    /// Style [`subject_entropy`] (distinct subjects), default 3.0.
    pub subjects: f32,
    /// Style [`rule_of_thirds`], default 0.5.
    pub thirds: f32,
    /// Style [`visual_balance`], default 2.0.
    pub balance: f32,
    /// Style [`depth_composition`], default 1.0.
    pub depth: f32,
    /// Style [`level_horizon`], default 0.25.
    pub horizon: f32,
    /// Style [`truncation`] (subjects cut by the frame), default 3.0.
    pub truncation: f32,
    /// Style [`colorfulness`], default 1.5.
    pub colorfulness: f32,
    /// Style [`contrast`], default 0.5.
    pub contrast: f32,
    /// Style [`exposure`], default 0.5.
    pub exposure: f32,
}

impl Default for CompositionWeights {
    fn default() -> Self {
        Self {
            coverage: 1.0,
            subject: 1.0,
            pitch: 2.0,
            blocker: 0.25,
            surfaces: 1.0,
            entropy: 3.0,
            subjects: 3.0,
            thirds: 0.5,
            balance: 2.0,
            depth: 1.0,
            horizon: 0.25,
            truncation: 3.0,
            colorfulness: 1.5,
            contrast: 0.5,
            exposure: 0.5,
        }
    }
}

/// Every term of one view, each in [0, 1], for inspection (`gait score`) and debugging;
/// the fields are the outputs of the functions of the same names.
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CompositionTerms {
    pub coverage: f32,
    pub subject: f32,
    pub pitch: f32,
    pub blocker: f32,
    pub surfaces: f32,
    pub entropy: f32,
    pub subjects: f32,
    pub thirds: f32,
    pub balance: f32,
    pub depth: f32,
    pub horizon: f32,
    pub truncation: f32,
    pub colorfulness: f32,
    pub contrast: f32,
    pub exposure: f32,
    /// Share of the frame's pixels that see a subject (what [`subject_coverage`] scores).
    pub subject_fraction: f32,
    /// Share of the frame's pixels that see floor: horizontal structure below the camera
    /// ([`floor_and_ceiling`]).
    pub floor_fraction: f32,
    /// Share of the frame's pixels that see ceiling: horizontal structure above it.
    pub ceiling_fraction: f32,
    /// Distinct subject instances covering at least [`MIN_SUBJECT_PIXELS`] of the frame.
    pub subject_count: u32,
}

/// A subject counts as "in view" for [`CompositionTerms::subject_count`] when it covers
/// at least this share of the frame.
pub const MIN_SUBJECT_PIXELS: f32 = 0.005;

/// The built-in composition model. Needs RGB, depth and instance ids.
#[derive(Clone, Debug, Default)]
pub struct CompositionModel {
    /// Term weights.
    pub weights: CompositionWeights,
    /// Instance ids that are room structure (walls, floor, ...), not subjects.
    structural: HashSet<u32>,
    /// The same set as a table indexed by id (ids are small: 1 … mesh count), so the
    /// per-pixel test is an index, not a hash.
    structural_table: Vec<bool>,
    /// Gates for an open scene ([`CompositionModel::for_open_scene`]).
    open: bool,
}

/// Per-instance statistics of one view, gathered in one pass over its pixels.
struct InstanceStats {
    /// Pixels per instance.
    area: u32,
    /// Pixels on the frame's outermost rows and columns.
    border: u32,
    /// Pixels closer than [`BLOCKER_DEPTH_M`].
    near: u32,
    subject: bool,
}

impl CompositionModel {
    /// A model for `scene`: instances whose role ([`Scene::roles`]) is structure are
    /// context, everything else is a potential subject.
    pub fn for_scene(scene: &Scene, weights: CompositionWeights) -> Self {
        let roles = scene.roles();
        Self::with_structural(weights, roles.structural_ids().collect())
    }

    /// A model for an open scene (docs/architecture.md § Scene kinds): as
    /// [`CompositionModel::for_scene`], with the sky, drone-height and ground gates
    /// ([`open_coverage`], [`open_pitch_sanity`], [`open_bare_ground`]) in place of the
    /// room's.
    pub fn for_open_scene(scene: &Scene, weights: CompositionWeights) -> Self {
        Self { open: true, ..Self::for_scene(scene, weights) }
    }

    fn with_structural(weights: CompositionWeights, structural: HashSet<u32>) -> Self {
        let len = structural.iter().copied().max().map_or(0, |m| m as usize + 1).min(DENSE_IDS);
        let mut structural_table = vec![false; len];
        for &id in &structural {
            if let Some(slot) = structural_table.get_mut(id as usize) {
                *slot = true;
            }
        }
        Self { weights, structural, structural_table, open: false }
    }

    /// The role of instance `id` as this model sees it.
    pub fn role(&self, id: u32) -> Role {
        if self.is_structural(id) { Role::Structure } else { Role::Subject }
    }

    fn is_structural(&self, id: u32) -> bool {
        match self.structural_table.get(id as usize) {
            Some(&s) => s,
            None => (id as usize) >= DENSE_IDS && self.structural.contains(&id),
        }
    }

    /// Statistics per instance in view, in the order first seen (row-major), so every
    /// float sum over them is deterministic.
    fn instance_stats(&self, ids: &[u32], depth: &[f32], width: usize) -> Vec<InstanceStats> {
        let width = width.max(1);
        let height = ids.len() / width;
        let max = ids.iter().copied().max().unwrap_or(0) as usize;
        // Instance ids are small: a table from id to slot, not a hash map.
        let mut dense: Vec<u32> = if max < DENSE_IDS { vec![u32::MAX; max + 1] } else { Vec::new() };
        let mut sparse: HashMap<u32, u32> = HashMap::new();
        let mut stats: Vec<InstanceStats> = Vec::new();
        let near = blocker_depth(depth);
        for (i, &id) in ids.iter().enumerate() {
            if id == 0 {
                continue;
            }
            let slot = match dense.get_mut(id as usize) {
                Some(slot) => slot,
                None => sparse.entry(id).or_insert(u32::MAX),
            };
            if *slot == u32::MAX {
                *slot = stats.len() as u32;
                stats.push(InstanceStats { area: 0, border: 0, near: 0, subject: !self.is_structural(id) });
            }
            let s = &mut stats[*slot as usize];
            s.area += 1;
            let (x, y) = (i % width, i / width);
            if x == 0 || y == 0 || x + 1 == width || y + 1 == height {
                s.border += 1;
            }
            if depth.get(i).is_some_and(|&d| d > 0.0 && d < near) {
                s.near += 1;
            }
        }
        stats
    }

    /// The subject instances of a view's id buffer that cover at least
    /// [`MIN_SUBJECT_PIXELS`] of it, in ascending id order.
    pub fn subjects_in_view(&self, ids: &[u32]) -> Vec<u32> {
        let n = ids.len().max(1) as f32;
        let mut counts: std::collections::BTreeMap<u32, u32> = std::collections::BTreeMap::new();
        for &id in ids.iter().filter(|&&id| id != 0 && !self.is_structural(id)) {
            *counts.entry(id).or_default() += 1;
        }
        counts.into_iter().filter(|&(_, c)| c as f32 / n >= MIN_SUBJECT_PIXELS).map(|(id, _)| id).collect()
    }

    /// Shares of the frame that see floor and ceiling: structure pixels whose surface is
    /// horizontal (|world-up component of its normal| > 0.9, the normal from the depths of
    /// the pixel and its right and lower neighbours on the same instance), below or above
    /// the camera. Needs depth, ids and the field of view; (0, 0) without them.
    pub fn floor_and_ceiling(&self, v: &View<'_>) -> (f32, f32) {
        let (Some(depth), Some(ids)) = (v.depth, v.ids) else { return (0.0, 0.0) };
        let (w, h) = (v.width as usize, v.height as usize);
        let Some(unproject) = super::Unprojector::new(v) else { return (0.0, 0.0) };
        if depth.len() != w * h || ids.len() != w * h {
            return (0.0, 0.0);
        }
        let (sp, cp) = v.pitch.sin_cos();
        let point = |x: usize, y: usize, d: f32| unproject.point(x, y, d);
        let world_up = |p: glam::Vec3| p.y * cp - p.z * sp;
        let (mut floor, mut ceiling) = (0u32, 0u32);
        for y in 0..h - 1 {
            for x in 0..w - 1 {
                let i = y * w + x;
                let (id, d) = (ids[i], depth[i]);
                if id == 0 || !self.is_structural(id) || !(d.is_finite() && d > 0.0) {
                    continue;
                }
                let (r, dn) = (i + 1, i + w);
                if ids[r] != id || ids[dn] != id || !(depth[r].is_finite() && depth[dn].is_finite()) {
                    continue;
                }
                let p = point(x, y, d);
                let n = (point(x + 1, y, depth[r]) - p).cross(point(x, y + 1, depth[dn]) - p);
                let len = n.length();
                if len > 0.0 && (world_up(n) / len).abs() > 0.9 {
                    if world_up(p) < 0.0 { floor += 1 } else { ceiling += 1 }
                }
            }
        }
        let total = (w * h) as f32;
        (floor as f32 / total, ceiling as f32 / total)
    }

    /// All terms of one view (buffers must be checked by the caller).
    pub fn terms(&self, v: &View<'_>) -> CompositionTerms {
        let depth = v.depth.unwrap_or(&[]);
        let ids = v.ids.unwrap_or(&[]);
        let w = v.width as usize;
        let salient: Vec<bool> = ids.iter().map(|&id| id != 0 && !self.is_structural(id)).collect();
        let stats = self.instance_stats(ids, depth, w);
        let n = ids.len().max(1) as f32;
        let subject_pixels: u32 = stats.iter().filter(|s| s.subject).map(|s| s.area).sum();
        let subject_fraction = subject_pixels as f32 / n;
        let subject_count = stats.iter().filter(|s| s.subject && s.area as f32 / n >= MIN_SUBJECT_PIXELS).count() as u32;
        let (floor_fraction, ceiling_fraction) = self.floor_and_ceiling(v);
        let luma = luma(v.rgb);
        CompositionTerms {
            coverage: if self.open { open_coverage(ids) } else { coverage(ids) },
            subject: subject_coverage(subject_fraction),
            pitch: if self.open { open_pitch_sanity(v.pitch) } else { pitch_sanity(v.pitch) },
            blocker: foreground_blocker(&stats, n),
            surfaces: if self.open { open_bare_ground(floor_fraction) } else { bare_surfaces(floor_fraction + ceiling_fraction) },
            entropy: viewpoint_entropy(ids),
            subjects: subject_entropy(&stats),
            thirds: rule_of_thirds(&salient, w),
            balance: visual_balance(&salient, w),
            depth: depth_composition(depth),
            horizon: level_horizon(v.pitch),
            truncation: truncation(&stats),
            colorfulness: colorfulness(v.rgb),
            contrast: contrast_of_luma(&luma),
            exposure: exposure_of_luma(&luma),
            subject_fraction,
            floor_fraction,
            ceiling_fraction,
            subject_count,
        }
    }

    /// The gates' product times the style terms' weighted geometric mean (module doc).
    pub fn combine(&self, t: &CompositionTerms) -> f32 {
        let w = &self.weights;
        let gates = [(t.coverage, w.coverage), (t.subject, w.subject), (t.pitch, w.pitch), (t.blocker, w.blocker), (t.surfaces, w.surfaces)];
        let style = [
            (t.entropy, w.entropy),
            (t.subjects, w.subjects),
            (t.thirds, w.thirds),
            (t.balance, w.balance),
            (t.depth, w.depth),
            (t.horizon, w.horizon),
            (t.truncation, w.truncation),
            (t.colorfulness, w.colorfulness),
            (t.contrast, w.contrast),
            (t.exposure, w.exposure),
        ];
        gated_geometric_mean(&gates, &style)
    }
}

/// Π_g gate_g^{w_g} · exp(Σ_s w_s ln style_s / Σ_s w_s), clamped to [0, 1], of (term,
/// weight) pairs: how every built-in judge combines its terms (module doc).
pub(crate) fn gated_geometric_mean(gates: &[(f32, f32)], style: &[(f32, f32)]) -> f32 {
    let gate: f32 = gates.iter().map(|&(s, wt)| s.clamp(0.0, 1.0).powf(wt.max(0.0))).product();
    let total: f32 = style.iter().map(|p| p.1.max(0.0)).sum();
    let mean = if total <= 0.0 {
        1.0
    } else {
        // ε keeps ln finite; a zero term still drives the mean to ~0.
        let log_sum: f32 = style.iter().map(|(s, wt)| wt.max(0.0) * s.clamp(1e-4, 1.0).ln()).sum();
        (log_sum / total).exp()
    };
    (gate * mean).clamp(0.0, 1.0)
}

impl AestheticModel for CompositionModel {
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

pub(crate) fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Share of the frame that must show subjects for [`subject_coverage`] to be 1.
pub const FULL_SUBJECT_FRACTION: f32 = 0.25;

/// Subject coverage (gate): smoothstep(0, [`FULL_SUBJECT_FRACTION`], f) of the share f
/// of pixels that see a subject. A view of floor, wall or ceiling alone is of nothing and
/// scores 0 here, whatever its colours; 5 % subject scores 0.1, 12.5 % 0.5, 25 % or more 1.
pub fn subject_coverage(subject_fraction: f32) -> f32 {
    smoothstep(0.0, FULL_SUBJECT_FRACTION, subject_fraction)
}

/// Pitch sanity (gate), in radians: 1 from −25° to +20°, then smoothly to 0 at −55°
/// (down at the floor) and +50° (up at the ceiling). A tour that dives to stare at the
/// floorboards is not cinematography, however it scores otherwise.
pub fn pitch_sanity(pitch: f32) -> f32 {
    let deg = pitch.to_degrees();
    if deg < 0.0 { 1.0 - smoothstep(25.0, 55.0, -deg) } else { 1.0 - smoothstep(20.0, 50.0, deg) }
}

/// Pitch sanity of an open scene (gate), in radians: 1 from −60° to +15°, then smoothly
/// to 0 at −85° and +40°. From a drone the ground and what stands on it are the subject,
/// so looking well down is fine; straight down is a map, and up is sky.
pub fn open_pitch_sanity(pitch: f32) -> f32 {
    let deg = pitch.to_degrees();
    if deg < 0.0 { 1.0 - smoothstep(60.0, 85.0, -deg) } else { 1.0 - smoothstep(15.0, 40.0, deg) }
}

/// Bare ground of an open scene (gate): 1 − smoothstep(0.7, 0.95, f), f the share of the
/// frame that is ground. From above, the ground under the things on it is most of a
/// good frame; only a frame of nothing but ground is of nothing.
pub fn open_bare_ground(ground_fraction: f32) -> f32 {
    1.0 - smoothstep(0.7, 0.95, ground_fraction)
}

/// Coverage of an open scene (gate): 1 − smoothstep(0.35, 0.8, f_void). Outdoors the
/// sky is void and a band of it belongs in the frame; a frame that is mostly sky is not
/// of the scene.
pub fn open_coverage(ids: &[u32]) -> f32 {
    if ids.is_empty() {
        return 0.0;
    }
    let void = ids.iter().filter(|&&id| id == 0).count() as f32 / ids.len() as f32;
    1.0 - smoothstep(0.35, 0.8, void)
}

/// Distance under which an instance always counts as in front of the lens for
/// [`foreground_blocker`], meters.
pub const BLOCKER_DEPTH_M: f32 = 1.2;

/// Share of the view's median depth under which an instance counts as in front of the
/// lens (a chair back 1.8 m away before shelves 5 m away).
pub const BLOCKER_RELATIVE_DEPTH: f32 = 0.55;

/// The depth under which a pixel is "in front of the lens": the larger of
/// [`BLOCKER_DEPTH_M`] and [`BLOCKER_RELATIVE_DEPTH`] × the median seen depth.
fn blocker_depth(depth: &[f32]) -> f32 {
    let mut seen: Vec<f32> = depth.iter().copied().filter(|d| d.is_finite() && *d > 0.0).collect();
    if seen.is_empty() {
        return BLOCKER_DEPTH_M;
    }
    let mid = seen.len() / 2;
    let (_, median, _) = seen.select_nth_unstable_by(mid, f32::total_cmp);
    BLOCKER_DEPTH_M.max(BLOCKER_RELATIVE_DEPTH * *median)
}

/// Foreground blocker (gate): 1 − smoothstep(0.05, 0.3, b), b the largest share of the
/// frame that one subject covers in front of the lens ([`blocker_depth`]). One thing
/// filling the frame before the scene hides it: a chair back, a plant, a table edge, the
/// corner of a block. (Structure is left out: the floor under the camera is always
/// near; a wall in the face is [`depth_composition`]'s.)
fn foreground_blocker(stats: &[InstanceStats], pixels: f32) -> f32 {
    let b = stats.iter().filter(|s| s.subject).map(|s| s.near as f32 / pixels).fold(0.0f32, f32::max);
    1.0 - smoothstep(0.05, 0.3, b)
}

/// Bare surfaces (gate): 1 − smoothstep(0.45, 0.8, f), f the share of the frame that is
/// floor or ceiling ([`CompositionModel::floor_and_ceiling`]). A room view shows some of
/// both; a frame that is mostly floorboards or ceiling tiles is of nothing.
pub fn bare_surfaces(floor_and_ceiling: f32) -> f32 {
    1.0 - smoothstep(0.45, 0.8, floor_and_ceiling)
}

/// Truncation (style): 1 − Σ a_i c_i / Σ a_i over the subjects i in view, a_i their
/// pixel areas and c_i = min(1, e_i / (4 √a_i)) how much of their outline the frame cuts
/// (e_i their pixels on the frame's outermost rows and columns; 4 √a is the perimeter of
/// a square of that area). A subject framed whole scores 1, one cut along one side about
/// 0.75, one filling the frame 0.
fn truncation(stats: &[InstanceStats]) -> f32 {
    let (mut cut, mut total) = (0f64, 0f64);
    for s in stats.iter().filter(|s| s.subject) {
        let a = s.area as f64;
        let c = (s.border as f64 / (4.0 * a.sqrt())).min(1.0);
        cut += a * c;
        total += a;
    }
    if total <= 0.0 { 1.0 } else { (1.0 - cut / total) as f32 }
}

/// Subject entropy (style): 0.35 + 0.65 · min(1, H / ln 4), H the entropy of the
/// subjects' pixel areas (walls, floor and ceiling excluded). One subject alone scores
/// 0.35, four or more sharing the frame evenly 1: an interior shot shows how things
/// relate. Nothing in view scores 0.35 too (the subject gate handles that case).
fn subject_entropy(stats: &[InstanceStats]) -> f32 {
    match area_entropy(stats.iter().filter(|s| s.subject).map(|s| s.area).collect()) {
        Some(h) => 0.35 + 0.65 * ((h / 4f64.ln()) as f32).min(1.0),
        None => 0.35,
    }
}

/// H = −Σ (a_i/A) ln(a_i/A) of pixel areas, in nats; `None` when they sum to 0. Sorted
/// first, so the float sum is the same whatever the counting order.
fn area_entropy(mut areas: Vec<u32>) -> Option<f64> {
    let total: u64 = areas.iter().map(|&a| a as u64).sum();
    if total == 0 {
        return None;
    }
    areas.sort_unstable();
    Some(areas.iter().map(|&a| {
        let p = a as f64 / total as f64;
        if p > 0.0 { -p * p.ln() } else { 0.0 }
    }).sum())
}

/// Viewpoint entropy (Vázquez et al. 2001) of the visible objects' projected areas,
/// H = −Σ (a_i/A) ln(a_i/A) over objects seen (void excluded), normalized by ln 8 and
/// clipped to 1: a view where eight or more objects share the frame evenly scores 1, a
/// single object 0.
pub fn viewpoint_entropy(ids: &[u32]) -> f32 {
    let max = ids.iter().copied().max().unwrap_or(0) as usize;
    let counts: Vec<u32> = if max < DENSE_IDS {
        // Instance ids are small: count in a table, not a hash map.
        let mut table = vec![0u32; max + 1];
        for &id in ids {
            table[id as usize] += 1;
        }
        table.into_iter().skip(1).filter(|&c| c > 0).collect()
    } else {
        let mut areas: HashMap<u32, u32> = HashMap::new();
        for &id in ids.iter().filter(|&&id| id != 0) {
            *areas.entry(id).or_default() += 1;
        }
        areas.into_values().collect()
    };
    area_entropy(counts).map_or(0.0, |h| ((h / 8f64.ln()) as f32).min(1.0))
}

fn salient_moments(salient: &[bool], width: usize) -> Option<(f32, f32, f32)> {
    if width == 0 {
        return None;
    }
    let height = salient.len() / width;
    let (mut n, mut sx, mut sy) = (0u64, 0f64, 0f64);
    for (i, _) in salient.iter().enumerate().filter(|(_, s)| **s) {
        n += 1;
        sx += ((i % width) as f64 + 0.5) / width as f64;
        sy += ((i / width) as f64 + 0.5) / height.max(1) as f64;
    }
    (n > 0).then(|| (n as f32, (sx / n as f64) as f32, (sy / n as f64) as f32))
}

/// Rule of thirds: distance d of the salient mass's centroid (frame coordinates in
/// [0, 1]²) to the nearest of the four power points (thirds intersections), scored
/// exp(−d² / (2 · 0.12²)). 0.3 when nothing salient is in view.
pub fn rule_of_thirds(salient: &[bool], width: usize) -> f32 {
    let Some((_, cx, cy)) = salient_moments(salient, width) else { return 0.3 };
    let mut best = f32::INFINITY;
    for px in [1.0 / 3.0, 2.0 / 3.0] {
        for py in [1.0 / 3.0, 2.0 / 3.0] {
            best = best.min((cx - px).powi(2) + (cy - py).powi(2));
        }
    }
    (-best / (2.0 * 0.12 * 0.12)).exp()
}

/// Left/right visual balance: 1 − |M_L − M_R| / (M_L + M_R), with M the salient pixel
/// mass weighted by its distance from the vertical center line (a lever). 0.5 when
/// nothing salient is in view.
pub fn visual_balance(salient: &[bool], width: usize) -> f32 {
    if width == 0 {
        return 0.5;
    }
    let (mut l, mut r) = (0f64, 0f64);
    for (i, _) in salient.iter().enumerate().filter(|(_, s)| **s) {
        let x = ((i % width) as f64 + 0.5) / width as f64 - 0.5;
        if x < 0.0 { l -= x } else { r += x }
    }
    if l + r <= 0.0 {
        return 0.5;
    }
    (1.0 - (l - r).abs() / (l + r)) as f32
}

/// Distance under which a surface counts as "in the camera's face", meters.
pub const NEAR_SURFACE_M: f32 = 0.5;

/// Depth composition: (1 − f_near)² · (0.4 + 0.6 · spread), where f_near is the fraction
/// of seen pixels closer than [`NEAR_SURFACE_M`] and spread = min(1, std(ln depth) / 0.5)
/// rewards a view with foreground, middle ground and background. 0 when nothing is seen.
pub fn depth_composition(depth: &[f32]) -> f32 {
    let seen: Vec<f32> = depth.iter().copied().filter(|d| d.is_finite() && *d > 0.0).collect();
    if seen.is_empty() {
        return 0.0;
    }
    let near = seen.iter().filter(|&&d| d < NEAR_SURFACE_M).count() as f32 / seen.len() as f32;
    let logs: Vec<f64> = seen.iter().map(|&d| (d as f64).ln()).collect();
    let mean = logs.iter().sum::<f64>() / logs.len() as f64;
    let var = logs.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / logs.len() as f64;
    let spread = ((var.sqrt() / 0.5) as f32).min(1.0);
    (1.0 - near).powi(2) * (0.4 + 0.6 * spread)
}

/// Level horizon, as architectural photography keeps verticals vertical: 1 for
/// |pitch| ≤ 15°, then exp(−((|pitch| − 15°) / 20°)²).
pub fn level_horizon(pitch: f32) -> f32 {
    let excess = (pitch.abs().to_degrees() - 15.0).max(0.0);
    (-(excess / 20.0).powi(2)).exp()
}

fn pixels(rgb: &[u8]) -> impl Iterator<Item = (f32, f32, f32)> + '_ {
    rgb.chunks_exact(3).map(|p| (p[0] as f32, p[1] as f32, p[2] as f32))
}

/// Colorfulness M of Hasler & Süsstrunk (2003) on sRGB values 0..255:
/// rg = R − G, yb = (R + G)/2 − B, M = √(σ_rg² + σ_yb²) + 0.3 √(μ_rg² + μ_yb²); scored
/// min(1, M / 45) (45 is their "quite colourful").
pub fn colorfulness(rgb: &[u8]) -> f32 {
    let n = (rgb.len() / 3) as f64;
    if n == 0.0 {
        return 0.0;
    }
    let (mut srg, mut syb, mut srg2, mut syb2) = (0f64, 0f64, 0f64, 0f64);
    for (r, g, b) in pixels(rgb) {
        let rg = (r - g) as f64;
        let yb = (0.5 * (r + g) - b) as f64;
        srg += rg;
        syb += yb;
        srg2 += rg * rg;
        syb2 += yb * yb;
    }
    let (mrg, myb) = (srg / n, syb / n);
    let var_rg = (srg2 / n - mrg * mrg).max(0.0);
    let var_yb = (syb2 / n - myb * myb).max(0.0);
    let m = (var_rg + var_yb).sqrt() + 0.3 * (mrg * mrg + myb * myb).sqrt();
    ((m / 45.0) as f32).min(1.0)
}

pub(crate) fn luma(rgb: &[u8]) -> Vec<f32> {
    pixels(rgb).map(|(r, g, b)| (0.2126 * r + 0.7152 * g + 0.0722 * b) / 255.0).collect()
}

/// RMS contrast: standard deviation of luma (sRGB-encoded, in [0, 1]), scored
/// min(1, σ / 0.18).
pub fn contrast(rgb: &[u8]) -> f32 {
    contrast_of_luma(&luma(rgb))
}

pub(crate) fn contrast_of_luma(l: &[f32]) -> f32 {
    if l.is_empty() {
        return 0.0;
    }
    let mean = l.iter().sum::<f32>() / l.len() as f32;
    let var = l.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / l.len() as f32;
    (var.sqrt() / 0.18).min(1.0)
}

/// Exposure: mean luma near mid-grey and few clipped pixels:
/// (1 − |mean − 0.45| / 0.45)₊ · (1 − f_clipped), where clipped means luma < 0.02 or
/// > 0.98.
pub fn exposure(rgb: &[u8]) -> f32 {
    exposure_of_luma(&luma(rgb))
}

pub(crate) fn exposure_of_luma(l: &[f32]) -> f32 {
    if l.is_empty() {
        return 0.0;
    }
    let mean = l.iter().sum::<f32>() / l.len() as f32;
    let clipped = l.iter().filter(|&&x| !(0.02..=0.98).contains(&x)).count() as f32 / l.len() as f32;
    (1.0 - (mean - 0.45).abs() / 0.45).max(0.0) * (1.0 - clipped)
}

/// Coverage: (1 − f_void)², f_void the fraction of pixels that see nothing (id 0). A view
/// of the void outside the scene scores 0.
pub fn coverage(ids: &[u32]) -> f32 {
    if ids.is_empty() {
        return 0.0;
    }
    let void = ids.iter().filter(|&&id| id == 0).count() as f32 / ids.len() as f32;
    (1.0 - void).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: usize = 30;

    fn blob(cx: f32, cy: f32, r: f32) -> Vec<bool> {
        (0..W * W)
            .map(|i| {
                let x = ((i % W) as f32 + 0.5) / W as f32;
                let y = ((i / W) as f32 + 0.5) / W as f32;
                (x - cx).powi(2) + (y - cy).powi(2) < r * r
            })
            .collect()
    }

    #[test]
    fn entropy_grows_with_evenly_shared_objects() {
        let one = vec![3u32; 100];
        let two: Vec<u32> = (0..100).map(|i| 1 + (i % 2)).collect();
        let many: Vec<u32> = (0..100).map(|i| 1 + (i % 10)).collect();
        assert_eq!(viewpoint_entropy(&one), 0.0);
        assert!(viewpoint_entropy(&two) < viewpoint_entropy(&many));
        assert_eq!(viewpoint_entropy(&many), 1.0);
        assert_eq!(viewpoint_entropy(&[0; 10]), 0.0);
    }

    #[test]
    fn a_subject_on_a_power_point_beats_one_at_the_edge() {
        let on = rule_of_thirds(&blob(1.0 / 3.0, 1.0 / 3.0, 0.08), W);
        let edge = rule_of_thirds(&blob(0.95, 0.5, 0.05), W);
        assert!(on > 0.9 && edge < 0.5, "{on} {edge}");
    }

    #[test]
    fn balance_prefers_mass_on_both_sides() {
        let mut both = blob(0.25, 0.5, 0.1);
        for (b, o) in both.iter_mut().zip(blob(0.75, 0.5, 0.1)) {
            *b |= o;
        }
        assert!(visual_balance(&both, W) > 0.95);
        assert!(visual_balance(&blob(0.8, 0.5, 0.1), W) < 0.05);
    }

    #[test]
    fn a_wall_in_the_face_scores_below_a_deep_view() {
        let wall = vec![0.2f32; 900];
        let deep: Vec<f32> = (0..900).map(|i| 0.8 + 6.0 * (i / 30) as f32 / 30.0).collect();
        assert!(depth_composition(&wall) < 0.01);
        assert!(depth_composition(&deep) > 0.7);
        assert_eq!(depth_composition(&[f32::INFINITY; 4]), 0.0);
    }

    #[test]
    fn level_views_beat_tilted_ones() {
        assert_eq!(level_horizon(0.1), 1.0);
        assert!(level_horizon(-60f32.to_radians()) < 0.01);
        assert!(level_horizon(25f32.to_radians()) > level_horizon(40f32.to_radians()));
    }

    #[test]
    fn colour_contrast_and_exposure_move_the_right_way() {
        let grey = vec![115u8; 300];
        let colours: Vec<u8> = (0..100).flat_map(|i| if i % 2 == 0 { [220, 40, 40] } else { [40, 60, 220] }).collect();
        assert!(colorfulness(&grey) < 0.01);
        assert!(colorfulness(&colours) > 0.9);
        assert!(contrast(&grey) < 1e-4);
        let stripes: Vec<u8> = (0..100).flat_map(|i| if i % 2 == 0 { [200; 3] } else { [40; 3] }).collect();
        assert!(contrast(&stripes) > 0.9);
        assert!(contrast(&colours) < contrast(&stripes));
        assert!(exposure(&grey) > 0.95);
        assert_eq!(exposure(&[0u8; 300]), 0.0);
        assert_eq!(exposure(&[255u8; 300]), 0.0);
    }

    #[test]
    fn the_void_scores_near_zero() {
        let model = CompositionModel::default();
        let rgb = vec![0u8; 900 * 3];
        let depth = vec![f32::INFINITY; 900];
        let ids = vec![0u32; 900];
        let v = View { width: 30, height: 30, rgb: &rgb, depth: Some(&depth), ids: Some(&ids), pitch: 0.0, vertical_fov: std::f32::consts::FRAC_PI_3 };
        let s = model.score(&[v]).unwrap()[0];
        assert!(s < 0.01, "{s}");
        assert_eq!(coverage(&ids), 0.0);
    }

    /// A W×W view: floor (id 1, structure) everywhere at `floor_m`, and a square subject
    /// (id 2) of side `side` px at (x0, y0) at depth `subject_m`.
    fn scene_view(x0: usize, y0: usize, side: usize, subject_m: f32) -> (Vec<u32>, Vec<f32>) {
        let mut ids = vec![1u32; W * W];
        let mut depth = vec![3.0f32; W * W];
        for y in y0..(y0 + side).min(W) {
            for x in x0..(x0 + side).min(W) {
                ids[y * W + x] = 2;
                depth[y * W + x] = subject_m;
            }
        }
        (ids, depth)
    }

    fn model_with_floor() -> CompositionModel {
        CompositionModel::with_structural(CompositionWeights::default(), [1u32].into_iter().collect())
    }

    #[test]
    fn structure_alone_scores_near_zero_and_a_framed_subject_does_not() {
        let model = model_with_floor();
        let rgb: Vec<u8> = (0..W * W).flat_map(|i| [(i * 7 % 200) as u8 + 30, 90, (i * 3 % 150) as u8 + 50]).collect();
        let (ids, depth) = scene_view(0, 0, 0, 2.0);
        let floor = View { width: W as u32, height: W as u32, rgb: &rgb, depth: Some(&depth), ids: Some(&ids), pitch: 0.0, vertical_fov: std::f32::consts::FRAC_PI_3 };
        let t = model.terms(&floor);
        assert_eq!(t.subject, 0.0);
        assert!(model.combine(&t) < 0.01);
        let (ids, depth) = scene_view(7, 7, 16, 2.0);
        let framed = View { ids: Some(&ids), depth: Some(&depth), ..floor };
        let t = model.terms(&framed);
        assert_eq!(t.subject, 1.0);
        assert_eq!(t.subject_count, 1);
        assert_eq!(t.truncation, 1.0);
        assert!(model.combine(&t) > 0.2, "{t:?}");
    }

    #[test]
    fn gates_follow_their_definitions() {
        assert_eq!(subject_coverage(0.0), 0.0);
        assert!((subject_coverage(FULL_SUBJECT_FRACTION / 2.0) - 0.5).abs() < 1e-6);
        assert_eq!(subject_coverage(0.5), 1.0);
        assert_eq!(pitch_sanity(-20f32.to_radians()), 1.0);
        assert_eq!(pitch_sanity(15f32.to_radians()), 1.0);
        assert!((pitch_sanity(-40f32.to_radians()) - 0.5).abs() < 1e-4);
        assert_eq!(pitch_sanity(-60f32.to_radians()), 0.0);
        assert_eq!(pitch_sanity(55f32.to_radians()), 0.0);
        let model = model_with_floor();
        // A subject filling the frame 0.3 m away blocks it; the same 3 m away does not.
        let (ids, near) = scene_view(0, 0, W, 0.3);
        let stats = model.instance_stats(&ids, &near, W);
        assert_eq!(foreground_blocker(&stats, (W * W) as f32), 0.0);
        let (ids, far) = scene_view(0, 0, W, 3.0);
        assert_eq!(foreground_blocker(&model.instance_stats(&ids, &far, W), (W * W) as f32), 1.0);
    }

    #[test]
    fn floor_and_ceiling_are_told_from_walls_by_their_depths() {
        // A level camera 1.5 m above a floor, a wall 5 m ahead above the horizon.
        let n = 40usize;
        let fov = std::f32::consts::FRAC_PI_3;
        let ty = (fov / 2.0).tan();
        let (mut ids, mut depth) = (vec![0u32; n * n], vec![0f32; n * n]);
        for y in 0..n {
            let v = 1.0 - 2.0 * (y as f32 + 0.5) / n as f32;
            for x in 0..n {
                let (id, d) = if v < 0.0 { (1, (1.5 / (-v * ty)).min(5.0)) } else { (2, 5.0) };
                ids[y * n + x] = if d >= 5.0 { 2 } else { id };
                depth[y * n + x] = d;
            }
        }
        let model = CompositionModel::with_structural(CompositionWeights::default(), [1u32, 2].into_iter().collect());
        let rgb = vec![100u8; n * n * 3];
        let view = View { width: n as u32, height: n as u32, rgb: &rgb, depth: Some(&depth), ids: Some(&ids), pitch: 0.0, vertical_fov: fov };
        let (floor, ceiling) = model.floor_and_ceiling(&view);
        let floor_rows = ids.iter().filter(|&&i| i == 1).count() as f32 / (n * n) as f32;
        assert!(floor > 0.8 * floor_rows && floor <= floor_rows, "floor {floor} of {floor_rows}");
        assert_eq!(ceiling, 0.0);
        // The same depths mirrored top to bottom: a plane 1.5 m above the camera, a ceiling.
        let flipped: Vec<f32> = (0..n * n).map(|i| depth[(n - 1 - i / n) * n + i % n]).collect();
        let flipped_ids: Vec<u32> = (0..n * n).map(|i| ids[(n - 1 - i / n) * n + i % n]).collect();
        let up = View { depth: Some(&flipped), ids: Some(&flipped_ids), ..view };
        let (floor, ceiling) = model.floor_and_ceiling(&up);
        assert_eq!(floor, 0.0);
        assert!(ceiling > 0.8 * floor_rows, "ceiling {ceiling}");
        assert_eq!(bare_surfaces(0.2), 1.0);
        assert_eq!(bare_surfaces(0.9), 0.0);
    }

    #[test]
    fn truncation_and_subject_entropy_move_the_right_way() {
        let model = model_with_floor();
        let whole = model.instance_stats(&scene_view(10, 10, 10, 2.0).0, &[], W);
        let cut = model.instance_stats(&scene_view(0, 10, 10, 2.0).0, &[], W);
        let filling = model.instance_stats(&scene_view(0, 0, W, 2.0).0, &[], W);
        assert_eq!(truncation(&whole), 1.0);
        assert!((truncation(&cut) - 0.75).abs() < 1e-6, "{}", truncation(&cut));
        assert!(truncation(&filling) < 0.05);
        assert!((subject_entropy(&whole) - 0.35).abs() < 1e-6);
        let four: Vec<u32> = (0..W * W).map(|i| 2 + (i % 4) as u32).collect();
        assert!((subject_entropy(&model.instance_stats(&four, &[], W)) - 1.0).abs() < 1e-6);
        // Walls do not count as subjects.
        let walls: Vec<u32> = (0..W * W).map(|i| if i % 2 == 0 { 1 } else { 2 }).collect();
        assert!((subject_entropy(&model.instance_stats(&walls, &[], W)) - 0.35).abs() < 1e-6);
    }

    #[test]
    fn wrong_buffer_sizes_are_errors() {
        let model = CompositionModel::default();
        let rgb = vec![0u8; 10];
        let v = View { width: 30, height: 30, rgb: &rgb, depth: None, ids: None, pitch: 0.0, vertical_fov: std::f32::consts::FRAC_PI_3 };
        assert!(matches!(model.score(&[v]), Err(AestheticsError::BufferSize { buffer: "rgb", .. })));
        let rgb = vec![0u8; 2700];
        let v = View { width: 30, height: 30, rgb: &rgb, depth: None, ids: None, pitch: 0.0, vertical_fov: std::f32::consts::FRAC_PI_3 };
        assert!(matches!(model.score(&[v]), Err(AestheticsError::MissingBuffer { buffer: "depth", .. })));
    }
}
