//! The built-in computational-aesthetics score (DESIGN.md § 5).
//!
//! Each term is its own function returning a score in [0, 1] (1 = good); the model combines
//! them as a weighted geometric mean, so one very bad term (a wall in the face, a view of
//! the void) pulls the whole score down, as a photographer's judgement would.

use std::collections::{HashMap, HashSet};

use crate::scene::Scene;

use super::{AestheticModel, AestheticsError, View, ViewNeeds};

/// Ids below this are counted in tables rather than hash maps.
const DENSE_IDS: usize = 1 << 20;

/// Labels of room structure: never the subject of a shot.
pub const STRUCTURAL_LABELS: &[&str] = &["wall", "floor", "ceiling", "baseboard", "room", "door", "window", "stairs"];

/// Weights of the terms in the geometric mean. Defaults favour what most breaks a view
/// (void, a surface in the face, a tilted camera) over subtler composition rules.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CompositionWeights {
    /// [`viewpoint_entropy`], default 1.0.
    pub entropy: f32,
    /// [`rule_of_thirds`], default 0.5.
    pub thirds: f32,
    /// [`visual_balance`], default 0.25.
    pub balance: f32,
    /// [`depth_composition`], default 1.5.
    pub depth: f32,
    /// [`level_horizon`], default 1.0.
    pub horizon: f32,
    /// [`colorfulness`], default 0.25.
    pub colorfulness: f32,
    /// [`contrast`], default 0.25.
    pub contrast: f32,
    /// [`exposure`], default 0.5.
    pub exposure: f32,
    /// [`coverage`] (penalty for pixels that see nothing), default 2.0.
    pub coverage: f32,
}

impl Default for CompositionWeights {
    fn default() -> Self {
        Self { entropy: 1.0, thirds: 0.5, balance: 0.25, depth: 1.5, horizon: 1.0, colorfulness: 0.25, contrast: 0.25, exposure: 0.5, coverage: 2.0 }
    }
}

/// Every term of one view, each in [0, 1], for inspection and debugging; the fields are
/// the outputs of the functions of the same names.
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CompositionTerms {
    pub entropy: f32,
    pub thirds: f32,
    pub balance: f32,
    pub depth: f32,
    pub horizon: f32,
    pub colorfulness: f32,
    pub contrast: f32,
    pub exposure: f32,
    pub coverage: f32,
}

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
}

impl CompositionModel {
    /// A model for `scene`: instance ids whose label is in [`STRUCTURAL_LABELS`], or whose
    /// bounds span more than 60 % of the scene's diagonal (a room shell imported as one
    /// mesh), count as structure; everything else is a potential subject.
    pub fn for_scene(scene: &Scene, weights: CompositionWeights) -> Self {
        let diag = scene.bounds().diagonal();
        let structural = scene
            .meshes
            .iter()
            .filter(|m| STRUCTURAL_LABELS.contains(&m.label.as_str()) || m.bounds().diagonal() > 0.6 * diag)
            .map(|m| m.instance_id)
            .collect();
        Self::with_structural(weights, structural)
    }

    fn with_structural(weights: CompositionWeights, structural: HashSet<u32>) -> Self {
        let len = structural.iter().copied().max().map_or(0, |m| m as usize + 1).min(DENSE_IDS);
        let mut structural_table = vec![false; len];
        for &id in &structural {
            if let Some(slot) = structural_table.get_mut(id as usize) {
                *slot = true;
            }
        }
        Self { weights, structural, structural_table }
    }

    fn is_structural(&self, id: u32) -> bool {
        match self.structural_table.get(id as usize) {
            Some(&s) => s,
            None => (id as usize) >= DENSE_IDS && self.structural.contains(&id),
        }
    }

    /// All terms of one view (buffers must be checked by the caller).
    pub fn terms(&self, v: &View<'_>) -> CompositionTerms {
        let depth = v.depth.unwrap_or(&[]);
        let ids = v.ids.unwrap_or(&[]);
        let w = v.width as usize;
        let salient: Vec<bool> = ids.iter().map(|&id| id != 0 && !self.is_structural(id)).collect();
        let luma = luma(v.rgb);
        CompositionTerms {
            entropy: viewpoint_entropy(ids),
            thirds: rule_of_thirds(&salient, w),
            balance: visual_balance(&salient, w),
            depth: depth_composition(depth),
            horizon: level_horizon(v.pitch),
            colorfulness: colorfulness(v.rgb),
            contrast: contrast_of_luma(&luma),
            exposure: exposure_of_luma(&luma),
            coverage: coverage(ids),
        }
    }

    /// Weighted geometric mean of the terms.
    pub fn combine(&self, t: &CompositionTerms) -> f32 {
        let w = &self.weights;
        let pairs = [
            (t.entropy, w.entropy),
            (t.thirds, w.thirds),
            (t.balance, w.balance),
            (t.depth, w.depth),
            (t.horizon, w.horizon),
            (t.colorfulness, w.colorfulness),
            (t.contrast, w.contrast),
            (t.exposure, w.exposure),
            (t.coverage, w.coverage),
        ];
        let total: f32 = pairs.iter().map(|p| p.1.max(0.0)).sum();
        if total <= 0.0 {
            return 0.0;
        }
        // ε keeps ln finite; a zero term still drives the mean to ~0.
        let log_sum: f32 = pairs.iter().map(|(s, wt)| wt.max(0.0) * s.clamp(1e-4, 1.0).ln()).sum();
        (log_sum / total).exp().clamp(0.0, 1.0)
    }
}

impl AestheticModel for CompositionModel {
    fn needs(&self) -> ViewNeeds {
        ViewNeeds { depth: true, ids: true }
    }

    fn score(&self, views: &[View<'_>]) -> Result<Vec<f32>, AestheticsError> {
        views
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.check(i, self.needs())?;
                Ok(self.combine(&self.terms(v)))
            })
            .collect()
    }
}

/// Viewpoint entropy (Vázquez et al. 2001) of the visible objects' projected areas,
/// H = −Σ (a_i/A) ln(a_i/A) over objects seen (void excluded), normalized by ln 8 and
/// clipped to 1: a view where eight or more objects share the frame evenly scores 1, a
/// single object 0.
pub fn viewpoint_entropy(ids: &[u32]) -> f32 {
    let max = ids.iter().copied().max().unwrap_or(0) as usize;
    let mut counts: Vec<u32> = if max < DENSE_IDS {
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
    let total: u32 = counts.iter().sum();
    if total == 0 {
        return 0.0;
    }
    // Sorted so the float sum is the same whatever the counting order.
    counts.sort_unstable();
    let h: f64 = counts.iter().map(|&a| {
        let p = a as f64 / total as f64;
        -p * p.ln()
    }).sum();
    ((h / 8f64.ln()) as f32).min(1.0)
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

fn luma(rgb: &[u8]) -> Vec<f32> {
    pixels(rgb).map(|(r, g, b)| (0.2126 * r + 0.7152 * g + 0.0722 * b) / 255.0).collect()
}

/// RMS contrast: standard deviation of luma (sRGB-encoded, in [0, 1]), scored
/// min(1, σ / 0.18).
pub fn contrast(rgb: &[u8]) -> f32 {
    contrast_of_luma(&luma(rgb))
}

fn contrast_of_luma(l: &[f32]) -> f32 {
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

fn exposure_of_luma(l: &[f32]) -> f32 {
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
        let v = View { width: 30, height: 30, rgb: &rgb, depth: Some(&depth), ids: Some(&ids), pitch: 0.0 };
        let s = model.score(&[v]).unwrap()[0];
        assert!(s < 0.01, "{s}");
        assert_eq!(coverage(&ids), 0.0);
    }

    #[test]
    fn wrong_buffer_sizes_are_errors() {
        let model = CompositionModel::default();
        let rgb = vec![0u8; 10];
        let v = View { width: 30, height: 30, rgb: &rgb, depth: None, ids: None, pitch: 0.0 };
        assert!(matches!(model.score(&[v]), Err(AestheticsError::BufferSize { buffer: "rgb", .. })));
        let rgb = vec![0u8; 2700];
        let v = View { width: 30, height: 30, rgb: &rgb, depth: None, ids: None, pitch: 0.0 };
        assert!(matches!(model.score(&[v]), Err(AestheticsError::MissingBuffer { buffer: "depth", .. })));
    }
}
