//! Levels of detail (docs/architecture.md § Rendering): per mesh, simplified index lists
//! made once when a scene is prepared (meshoptimizer's edge-collapse simplifier, through
//! the `meshopt` crate), each with its geometric error in meters; per view, the coarsest
//! level whose error projects to at most [`RenderSettings::lod_error_px`] pixels.
//!
//! A level reuses the mesh's own vertices (the simplifier only drops some), so instance
//! ids, materials and texture coordinates need nothing new, and a mesh's border stays
//! where it is (`LockBorder`), so meshes that meet keep meeting without cracks.
//!
//! [`RenderSettings::lod_error_px`]: super::RenderSettings::lod_error_px

use glam::Vec3;
use meshopt::SimplifyOptions;

use crate::aabb::Aabb;

/// Meshes with fewer triangles keep only their full detail.
pub(crate) const MIN_TRIANGLES: usize = 64;

/// Each level aims at this fraction of the triangles of the one before.
const REDUCTION: f32 = 0.5;

/// A level keeping more than this fraction of the triangles of the one before is dropped
/// and ends the chain (the simplifier stalled on locked borders or seams).
const STALL: f32 = 0.8;

/// Most simplified levels per mesh.
const MAX_LEVELS: usize = 8;

/// Fewest triangles a simplified level aims at.
const MIN_TARGET_TRIANGLES: usize = 8;

/// The simplified levels of a mesh, coarser after coarser, as (error in meters, triangle
/// indices into `positions`). Each level is simplified from the one before (so the
/// whole chain costs about two simplifications of the full mesh) and its error is the
/// sum of the simplifier's bounds along the chain: a bound on the distance between the
/// level's surface and the full mesh's. Empty for meshes under
/// [`MIN_TRIANGLES`] and meshes the simplifier cannot reduce. `indices` must index
/// `positions` (the scene was validated).
pub(crate) fn simplified_levels(positions: &[Vec3], indices: &[u32]) -> Vec<(f32, Vec<u32>)> {
    let triangles = indices.len() / 3;
    if triangles < MIN_TRIANGLES {
        return Vec::new();
    }
    let Ok(vertices) = meshopt::VertexDataAdapter::new(bytemuck::cast_slice(positions), std::mem::size_of::<Vec3>(), 0) else {
        return Vec::new();
    };
    // Errors are asked for in meters (absolute); the target error is never the limit.
    let extent = Aabb::from_points(positions.iter().copied()).size().length().max(f32::MIN_POSITIVE);
    let options = SimplifyOptions::LockBorder | SimplifyOptions::ErrorAbsolute;
    let mut levels: Vec<(f32, Vec<u32>)> = Vec::new();
    for _ in 0..MAX_LEVELS {
        let (previous_error, previous) = levels.last().map_or((0.0, indices), |(e, l)| (*e, l.as_slice()));
        let target = (previous.len() / 3) as f32 * REDUCTION;
        if target < MIN_TARGET_TRIANGLES as f32 {
            break;
        }
        let mut error = 0.0f32;
        let simplified = meshopt::simplify(previous, &vertices, target as usize * 3, extent, options, Some(&mut error));
        if simplified.is_empty() || simplified.len() as f32 > previous.len() as f32 * STALL || !error.is_finite() {
            break;
        }
        levels.push((previous_error + error, simplified));
    }
    levels
}

/// One level of a mesh as culling sees it.
#[derive(Clone, Debug)]
pub(crate) struct LodLevel {
    /// Geometric error against full detail, meters (0 for full detail).
    pub error_m: f32,
    /// Range of this level's chunks in its draw list's chunks.
    pub chunks: std::ops::Range<usize>,
}

/// A mesh's levels, full detail first, and the mesh's box.
#[derive(Clone, Debug)]
pub(crate) struct LodGroup {
    pub bounds: Aabb,
    /// Never empty; error grows level after level.
    pub levels: Vec<LodLevel>,
}

/// How one call's views choose levels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LodChoice {
    /// Pixels a 1 m error spans at 1 m from the eye, anywhere in the image: the focal
    /// length in pixels over cos² of the angle to the image corner (a sideways error is
    /// magnified by up to that much away from the axis).
    pixels_per_meter_at_1m: f32,
    /// Largest projected error allowed, pixels.
    max_error_px: f32,
}

impl LodChoice {
    /// For images `height` pixels high with this vertical field of view (radians) and
    /// aspect (width / height); `None` when `max_error_px` is not positive (full detail).
    pub fn new(height: u32, vertical_fov: f32, aspect: f32, max_error_px: f32) -> Option<Self> {
        if !(max_error_px > 0.0) {
            return None;
        }
        let tan_y = (vertical_fov * 0.5).tan();
        let tan_x = tan_y * aspect;
        let focal_px = height as f32 * 0.5 / tan_y;
        Some(Self { pixels_per_meter_at_1m: focal_px * (1.0 + tan_x * tan_x + tan_y * tan_y), max_error_px })
    }

    /// The level of `group` to draw for a view from `eye`: the coarsest whose error,
    /// seen from the nearest point of the mesh's box, spans at most the allowed pixels.
    pub fn level<'g>(&self, group: &'g LodGroup, eye: Vec3) -> Option<&'g LodLevel> {
        let distance = eye.clamp(group.bounds.min, group.bounds.max).distance(eye);
        let allowed_m = self.max_error_px * distance / self.pixels_per_meter_at_1m;
        group.levels.get(group.levels.iter().rposition(|l| l.error_m <= allowed_m).unwrap_or(0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bumpy `n × n` grid of quads on the XZ plane, 1 m across.
    fn grid(n: u32, bump: f32) -> (Vec<Vec3>, Vec<u32>) {
        let mut positions = Vec::new();
        for z in 0..=n {
            for x in 0..=n {
                let (u, v) = (x as f32 / n as f32, z as f32 / n as f32);
                positions.push(Vec3::new(u, bump * (u * 7.0).sin() * (v * 5.0).cos(), v));
            }
        }
        let mut indices = Vec::new();
        for z in 0..n {
            for x in 0..n {
                let i = z * (n + 1) + x;
                indices.extend_from_slice(&[i, i + n + 1, i + 1, i + 1, i + n + 1, i + n + 2]);
            }
        }
        (positions, indices)
    }

    #[test]
    fn levels_halve_and_their_errors_grow_and_borders_stay() {
        let (positions, indices) = grid(32, 0.05);
        let levels = simplified_levels(&positions, &indices);
        assert!(levels.len() >= 3, "{} levels", levels.len());
        let mut previous = (0.0, indices.len());
        // Bounds summed along the chain: a few times the 5 cm bumps at most.
        for (error, level) in &levels {
            assert!(level.len() < previous.1 && *error >= previous.0 && *error < 0.25, "{error} m, {} indices", level.len());
            assert!(level.iter().all(|&i| (i as usize) < positions.len()));
            previous = (*error, level.len());
        }
        // Every border vertex of the grid is still used by the coarsest level.
        let coarsest = &levels.last().expect("levels").1;
        let on_border = |p: Vec3| p.x == 0.0 || p.x == 1.0 || p.z == 0.0 || p.z == 1.0;
        for (i, p) in positions.iter().enumerate() {
            if on_border(*p) {
                assert!(coarsest.contains(&(i as u32)), "border vertex {i} at {p} dropped");
            }
        }
        // A flat grid simplifies with next to no error (under 1 mm on 1 m); small meshes
        // are left alone.
        let (flat, flat_indices) = grid(16, 0.0);
        let flat_levels = simplified_levels(&flat, &flat_indices);
        assert!(!flat_levels.is_empty() && flat_levels.iter().all(|(e, _)| *e < 1e-3), "{:?}", flat_levels.iter().map(|(e, l)| (*e, l.len() / 3)).collect::<Vec<_>>());
        let (small, small_indices) = grid(4, 0.05);
        assert!(simplified_levels(&small, &small_indices).is_empty());
    }

    #[test]
    fn far_meshes_get_coarse_levels_and_near_or_exact_views_full_detail() {
        let group = LodGroup {
            bounds: Aabb::from_corners(Vec3::ZERO, Vec3::ONE),
            levels: [0.0, 0.001, 0.01, 0.1].iter().map(|&error_m| LodLevel { error_m, chunks: 0..0 }).collect(),
        };
        let choice = LodChoice::new(84, std::f32::consts::FRAC_PI_3, 1.0, 0.5).expect("on");
        // 84 px, 60°: focal 72.7 px, × 1.667 toward the corners = 121 px per meter at 1 m.
        assert!((choice.pixels_per_meter_at_1m - 121.2).abs() < 0.5, "{}", choice.pixels_per_meter_at_1m);
        let error_at = |eye: Vec3| choice.level(&group, eye).expect("a level").error_m;
        assert_eq!(error_at(Vec3::splat(0.5)), 0.0, "inside the box");
        assert_eq!(error_at(Vec3::new(0.5, 0.5, 1.05)), 0.0, "5 cm away: 0.21 mm allowed");
        assert_eq!(error_at(Vec3::new(0.5, 0.5, 1.5)), 0.001, "0.5 m away: 2.1 mm allowed");
        assert_eq!(error_at(Vec3::new(0.5, 0.5, 4.0)), 0.01, "3 m away: 12 mm allowed");
        assert_eq!(error_at(Vec3::new(0.5, 0.5, 500.0)), 0.1);
        assert!(LodChoice::new(84, 1.0, 1.0, 0.0).is_none() && LodChoice::new(84, 1.0, 1.0, f32::NAN).is_none());
    }
}
