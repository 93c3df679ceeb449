//! What kind of scene the camera films (docs/architecture.md § Scene kinds): an
//! *interior* (the camera inside an enclosing shell), an *object* (the camera outside,
//! looking at it) or an *open* scene (a ground with things on it, no ceiling). Planners,
//! judges and policies are made for one kind; a policy trained on interiors declares so
//! in its manifest and is refused elsewhere.
//!
//! Detection reads only the geometry. From free points of the camera domain, rays go out
//! in [`ENCLOSURE_RAYS`] directions spread evenly over the sphere; inside a room nearly
//! every one meets a wall, the floor or the ceiling (windows and doorways let a few out).
//! A scene whose median point sees at least [`INTERIOR_ENCLOSURE`] of its rays blocked
//! is an interior. Otherwise, rays cast straight down over the footprint of the bounds
//! tell an open scene (most of them first meet a ground at the bottom of the bounds)
//! from an object (they meet its top, or nothing), when the footprint is more than a
//! table top ([`GROUNDED_MIN_FOOTPRINT_M`]). A site without a ground (buildings
//! standing on nothing, as many city and temple models come) is open too when its
//! footprint is large for a person and wide for its height ([`SITE_MIN_FOOTPRINT_M`],
//! [`SITE_MIN_FLATNESS`]): a person walks and a drone flies over it, nobody holds it.

use glam::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::collide::CollisionWorld;
use crate::scene::Scene;

/// The kind of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SceneKind {
    /// The camera inside an enclosing shell (rooms, apartments, offices).
    Interior,
    /// One thing (or a group) seen from outside.
    Object,
    /// A ground with things on it and no ceiling.
    Open,
}

impl SceneKind {
    /// Every kind, in the order of the docs.
    pub const ALL: [SceneKind; 3] = [SceneKind::Interior, SceneKind::Object, SceneKind::Open];

    /// The lowercase name used in manifests, flags and messages.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Interior => "interior",
            SceneKind::Object => "object",
            SceneKind::Open => "open",
        }
    }

    /// The kind named `name` (case-insensitive), if any.
    pub fn from_name(name: &str) -> Option<SceneKind> {
        Self::ALL.into_iter().find(|k| k.name().eq_ignore_ascii_case(name.trim()))
    }
}

impl std::fmt::Display for SceneKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Rays per probe point (a Fibonacci sphere).
pub const ENCLOSURE_RAYS: usize = 96;
/// Free points of the domain probed; the median of their enclosures decides.
pub const PROBE_POINTS: usize = 7;
/// Share of blocked rays from which a scene is an interior. The built-in interiors and
/// the furnished living room measure 1.0 (their windows are glazed); a yard of blocks on
/// a ground, 0.44; an object whose domain lies inside it has no free point at all.
pub const INTERIOR_ENCLOSURE: f32 = 0.8;
/// Share of downward rays over the footprint that must first meet a ground (the bottom of
/// the bounds) for an open scene: the ground shows from above over at least half of it.
pub const GROUND_COVERAGE: f32 = 0.5;
/// How far above the bottom of the bounds a ground may lie, as a share of the bounds'
/// height.
pub const GROUND_HEIGHT_SHARE: f32 = 0.05;

/// Larger side of the footprint (meters) from which a scene with a ground may be open:
/// a few steps for a person whose eyes are at [`crate::domain::OPEN_MIN_HEIGHT_M`]. A
/// tea set or a model on a table top or a base plate is an object.
pub const GROUNDED_MIN_FOOTPRINT_M: f32 = 5.0;
/// Larger side of the footprint (meters) from which a scene without a ground may be a
/// site: 25 times the eye height of [`crate::domain::OPEN_MIN_HEIGHT_M`]. The largest
/// objects one films whole (a car, a truck, a fountain) stay below it.
pub const SITE_MIN_FOOTPRINT_M: f32 = 30.0;
/// Least ratio of the footprint's larger side to the height for a site: a tower or a
/// ship's hull is filmed as an object, a spread of buildings as an open scene.
pub const SITE_MIN_FLATNESS: f32 = 2.0;

/// What the detection measured, for `gait info` and tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KindProbe {
    /// The detected kind.
    pub kind: SceneKind,
    /// Median share of blocked rays over the probe points (0 when no free point exists).
    pub enclosure: f32,
    /// Share of downward rays over the footprint that first met a ground at the bottom.
    pub ground: f32,
    /// Free points probed (0: the camera domain holds no valid position).
    pub points: usize,
    /// The bounds are a site's ([`is_site`]): open even without a ground.
    pub site: bool,
}

/// `n` unit directions spread evenly over the sphere.
fn fibonacci_sphere(n: usize) -> impl Iterator<Item = Vec3> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..n).map(move |i| {
        let y = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
        let r = (1.0 - y * y).max(0.0).sqrt();
        let phi = golden * i as f32;
        Vec3::new(r * phi.cos(), y, r * phi.sin())
    })
}

/// Detects the kind of the scene behind `world` (its geometry and camera domain),
/// deterministically. `bounds` are the scene's bounds.
pub fn probe(world: &CollisionWorld, bounds: crate::Aabb) -> KindProbe {
    let reach = bounds.size().length() * 2.0 + 1.0;
    let mut rng = ChaCha8Rng::seed_from_u64(0x6b69_6e64);
    let mut shares: Vec<f32> = (0..PROBE_POINTS)
        .filter_map(|_| world.sample_free_point(&mut rng, 2000))
        .map(|p| fibonacci_sphere(ENCLOSURE_RAYS).filter(|&d| world.ray_distance(p, d, reach).is_some()).count() as f32 / ENCLOSURE_RAYS as f32)
        .collect();
    shares.sort_by(f32::total_cmp);
    let points = shares.len();
    let enclosure = if points == 0 { 0.0 } else { shares[points / 2] };
    // Downward rays on a 9 × 9 grid over the footprint, from just above the top: how
    // many first meet a surface at the bottom of the bounds (a ground seen from above).
    const GRID: usize = 9;
    let (lo, size) = (bounds.min, bounds.size());
    let top = bounds.max.y + 0.01 * size.y.max(1e-3);
    let ground_max = size.y * GROUND_HEIGHT_SHARE + 1e-4;
    let mut grounded = 0;
    for i in 0..GRID {
        for j in 0..GRID {
            let x = lo.x + size.x * (i as f32 + 0.5) / GRID as f32;
            let z = lo.z + size.z * (j as f32 + 0.5) / GRID as f32;
            let hit = world.ray_distance(Vec3::new(x, top, z), Vec3::NEG_Y, top - bounds.min.y + 1.0);
            if hit.is_some_and(|d| top - d - bounds.min.y <= ground_max) {
                grounded += 1;
            }
        }
    }
    let ground = grounded as f32 / (GRID * GRID) as f32;
    let site = is_site(size);
    let kind = if enclosure >= INTERIOR_ENCLOSURE {
        SceneKind::Interior
    } else if (ground >= GROUND_COVERAGE && size.x.max(size.z) >= GROUNDED_MIN_FOOTPRINT_M) || site {
        SceneKind::Open
    } else {
        SceneKind::Object
    };
    KindProbe { kind, enclosure, ground, points, site }
}

/// True when bounds of `size` (meters) are a site's: a footprint of at least
/// [`SITE_MIN_FOOTPRINT_M`] and [`SITE_MIN_FLATNESS`] times the height.
pub fn is_site(size: Vec3) -> bool {
    let footprint = size.x.max(size.z);
    footprint >= SITE_MIN_FOOTPRINT_M && footprint >= SITE_MIN_FLATNESS * size.y
}

/// Detects the kind of `scene` ([`probe`] on its collision mesh and camera domain).
pub fn detect(scene: &Scene) -> Result<KindProbe, crate::collide::CollideError> {
    let world = CollisionWorld::new(scene)?;
    Ok(probe(&world, scene.bounds()))
}
