//! Camera domains (docs/architecture.md § Camera domains): where the camera may be, and
//! how a world pose maps to the normalized units policies observe and actions move in.
//!
//! - [`CameraDomain::Box`]: a box the camera moves freely in (interiors, open scenes).
//!   Normalized: position mapped from the box to [−1, 1]³, yaw/π, pitch/(π/2).
//! - [`CameraDomain::Orbit`]: a shell around an object, the camera looking at it.
//!   Normalized: `[truck, elevation, distance, yaw/π, tilt]`, each in [−1, 1] (yaw
//!   wraps as in a box); the position follows the heading, so a yaw action orbits the
//!   object instead of turning away from it. See [`OrbitShell`].
//!
//! In both, component 3 is the heading and is the only one that wraps, so the diversity
//! distance, exclusions, CMA-ES and the policy interface work unchanged in either.

use glam::Vec3;
use rand::Rng;

use crate::aabb::Aabb;
use crate::camera::{NormalizedPose, Pose5, MAX_PITCH};
use crate::reward::wrap_unit;
use crate::scene::DEFAULT_DOMAIN_MARGIN;
use crate::scene_kind::SceneKind;

/// Where the camera may be and how its poses are normalized.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum CameraDomain {
    /// A box in world meters.
    Box(Aabb),
    /// A shell around an object.
    Orbit(OrbitShell),
}

/// A shell of camera positions around an object, every camera looking at it.
///
/// The normalized pose `n = [truck, elevation, distance, yaw/π, tilt]` (each in [−1, 1])
/// is the camera at heading `yaw` (radians, as [`Pose5`]), at `elevation` above the
/// object's centre (degrees of arc, linear in n₁ over [`OrbitShell::elevation`]), at a
/// distance from it linear in n₂ over [`OrbitShell::distance`], moved sideways by
/// `truck · truck_share · distance · tan(fov/2)` (so the object slides towards a third
/// of the frame), and pitched `tilt · max_tilt` away from looking at the centre. With
/// `truck = tilt = 0` the centre of the object is the centre of the frame.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct OrbitShell {
    /// The point the camera looks at: the centre of the object's bounds, meters.
    pub center: Vec3,
    /// Radius of the object's bounding sphere (half its bounds' diagonal), meters.
    pub object_radius: f32,
    /// Nearest and farthest distance from `center`, meters.
    pub distance: [f32; 2],
    /// Lowest and highest elevation of the camera above `center`, radians.
    pub elevation: [f32; 2],
    /// Largest sideways offset, as a share of the half-frame width at the distance
    /// (0.5: the object's centre may slide halfway to the frame edge).
    pub truck_share: f32,
    /// Largest pitch away from the centre, radians.
    pub max_tilt: f32,
    /// `tan` of half the vertical field of view the shell was made for.
    pub tan_half_fov: f32,
}

/// How an object's shell is made from its bounds ([`OrbitShell::around`]). Defaults
/// documented per field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitParams {
    /// Distances as multiples of the distance at which the bounding sphere just fills
    /// the vertical field of view (`r / sin(fov/2)`). Default [0.7, 3.0]: from a frame
    /// that a compact object overfills (an elongated one, whose bounding sphere is mostly
    /// air, fills it then) to one where it covers a tenth of it. At 0.7 the camera is
    /// still 1.4 radii from the centre for a 60° field of view, outside the sphere.
    pub distance_factors: [f32; 2],
    /// Elevation range in degrees. Default [−10, 80]: from slightly below the centre
    /// (a low hero angle) to nearly straight above (a top shot); never from beneath,
    /// where an object on a ground would show the ground.
    pub elevation_deg: [f32; 2],
    /// [`OrbitShell::truck_share`]. Default 0.5.
    pub truck_share: f32,
    /// [`OrbitShell::max_tilt`] in degrees. Default 12.
    pub max_tilt_deg: f32,
}

impl Default for OrbitParams {
    fn default() -> Self {
        Self { distance_factors: [0.7, 3.0], elevation_deg: [-10.0, 80.0], truck_share: 0.5, max_tilt_deg: 12.0 }
    }
}

/// How far an open scene's domain reaches beyond its footprint, as a share of the
/// footprint's larger side (a camera may stand back from the things on the ground).
pub const OPEN_MARGIN_SHARE: f32 = 0.25;
/// Lowest camera height above an open scene's ground, meters (eye height of a person
/// standing).
pub const OPEN_MIN_HEIGHT_M: f32 = 1.2;
/// Highest camera height above an open scene's ground, as a multiple of the tallest
/// thing's height, at least [`OPEN_MIN_DRONE_HEIGHT_M`] (drone heights).
pub const OPEN_HEIGHT_FACTOR: f32 = 2.5;
/// Least top of an open scene's domain above the ground, meters.
pub const OPEN_MIN_DRONE_HEIGHT_M: f32 = 8.0;

impl OrbitShell {
    /// The shell around an object with `bounds` (meters) for a camera of vertical field
    /// of view `vertical_fov` (radians).
    pub fn around(bounds: Aabb, vertical_fov: f32, params: &OrbitParams) -> Self {
        let center = bounds.center();
        let object_radius = (bounds.size().length() * 0.5).max(1e-4);
        let half = (vertical_fov * 0.5).clamp(0.05, 1.5);
        let fill = object_radius / half.sin();
        let [f0, f1] = params.distance_factors;
        let [e0, e1] = params.elevation_deg;
        Self {
            center,
            object_radius,
            distance: [fill * f0.min(f1), fill * f0.max(f1)],
            elevation: [e0.min(e1).to_radians(), e0.max(e1).to_radians()],
            truck_share: params.truck_share.max(0.0),
            max_tilt: params.max_tilt_deg.abs().to_radians(),
            tan_half_fov: half.tan(),
        }
    }

    fn lerp([a, b]: [f32; 2], n: f32) -> f32 {
        a + (b - a) * (n.clamp(-1.0, 1.0) + 1.0) * 0.5
    }

    fn unlerp([a, b]: [f32; 2], v: f32) -> f32 {
        if b > a { 2.0 * (v - a) / (b - a) - 1.0 } else { 0.0 }
    }

    /// The normalized elevation (n₁, in [−1, 1]) of `elevation` radians, clamped to the
    /// shell's range.
    pub fn normalized_elevation(&self, elevation: f32) -> f32 {
        let [a, b] = self.elevation;
        Self::unlerp(self.elevation, elevation.clamp(a, b)).clamp(-1.0, 1.0)
    }

    /// The distance in meters normalized distance `n` stands for.
    pub fn distance_at(&self, n: f32) -> f32 {
        Self::lerp(self.distance, n)
    }

    /// The world pose of normalized `n` (components clamped to [−1, 1], yaw wrapped).
    pub fn pose(&self, n: NormalizedPose) -> Pose5 {
        let yaw = wrap_unit(n[3]) * std::f32::consts::PI;
        let elevation = Self::lerp(self.elevation, n[1]);
        let r = Self::lerp(self.distance, n[2]);
        let (sy, cy) = yaw.sin_cos();
        let (se, ce) = elevation.sin_cos();
        // Behind the look direction (yaw, −elevation) from the centre, then trucked along
        // the camera's right (+X of camera space in world: (cos yaw, 0, −sin yaw)).
        let back = Vec3::new(sy * ce, se, cy * ce);
        let right = Vec3::new(cy, 0.0, -sy);
        let truck = n[0].clamp(-1.0, 1.0) * self.truck_share * r * self.tan_half_fov;
        let position = self.center + back * r + right * truck;
        Pose5::new(position, yaw, -elevation + n[4].clamp(-1.0, 1.0) * self.max_tilt)
    }

    /// Normalized units of `pose` (inverse of [`OrbitShell::pose`] on the shell; a pose
    /// off it maps to the nearest coordinates, which may lie outside [−1, 1]).
    pub fn normalize(&self, pose: Pose5) -> NormalizedPose {
        let (sy, cy) = pose.yaw.sin_cos();
        let right = Vec3::new(cy, 0.0, -sy);
        let v = pose.position - self.center;
        let t = v.dot(right);
        let inplane = v - right * t;
        let r = inplane.length().max(1e-9);
        let elevation = (inplane.y / r).clamp(-1.0, 1.0).asin();
        let truck_unit = self.truck_share * r * self.tan_half_fov;
        let truck = if truck_unit > 0.0 { t / truck_unit } else { 0.0 };
        let tilt = if self.max_tilt > 0.0 { (pose.pitch + elevation) / self.max_tilt } else { 0.0 };
        [truck, Self::unlerp(self.elevation, elevation), Self::unlerp(self.distance, r), wrap_unit(pose.yaw / std::f32::consts::PI), tilt]
    }

    /// The least camera-to-surface distance on this shell for a `requested` one, meters:
    /// half the gap between the nearest distance and
    /// the bounding sphere, so that a small object (a 5 cm cup) keeps its whole shell
    /// valid under the room default of 0.15 m.
    pub fn clearance(&self, requested: f32) -> f32 {
        requested.min(0.5 * (self.distance[0] - self.object_radius)).max(1e-5)
    }

    /// A random pose on the shell, not yet checked against geometry: uniform heading,
    /// elevation and distance, truck and tilt uniform within half their ranges.
    pub fn sample(&self, rng: &mut impl Rng) -> Pose5 {
        let mut u = || rng.random_range(-1f32..1f32);
        let n = [0.5 * u(), u(), u(), u(), 0.5 * u()];
        self.pose(n)
    }

    /// Farthest a shell point may be from the centre, meters (the far distance, trucked).
    pub fn max_reach(&self) -> f32 {
        self.distance[1] * (1.0 + (self.truck_share * self.tan_half_fov).powi(2)).sqrt()
    }
}

impl CameraDomain {
    /// The default domain of a scene of `kind` with `bounds` (meters) for a camera of
    /// vertical field of view `vertical_fov` (radians):
    ///
    /// - interior: the bounds shrunk by [`DEFAULT_DOMAIN_MARGIN`] ([`Aabb::shrunk`]);
    /// - object: the [`OrbitShell`] around the bounds with [`OrbitParams::default`];
    /// - open: the footprint grown by [`OPEN_MARGIN_SHARE`] of its larger side, heights
    ///   from [`OPEN_MIN_HEIGHT_M`] above the ground (the bottom of the bounds) to
    ///   [`OPEN_HEIGHT_FACTOR`] × the tallest thing, at least [`OPEN_MIN_DRONE_HEIGHT_M`].
    pub fn for_kind(kind: SceneKind, bounds: Aabb, vertical_fov: f32) -> Self {
        match kind {
            SceneKind::Interior => CameraDomain::Box(bounds.shrunk(DEFAULT_DOMAIN_MARGIN)),
            SceneKind::Object => CameraDomain::Orbit(OrbitShell::around(bounds, vertical_fov, &OrbitParams::default())),
            SceneKind::Open => {
                let size = bounds.size();
                let grow = OPEN_MARGIN_SHARE * size.x.max(size.z);
                let ground = bounds.min.y;
                let top = ground + (OPEN_HEIGHT_FACTOR * size.y).max(OPEN_MIN_DRONE_HEIGHT_M);
                CameraDomain::Box(Aabb::from_corners(
                    Vec3::new(bounds.min.x - grow, ground + OPEN_MIN_HEIGHT_M, bounds.min.z - grow),
                    Vec3::new(bounds.max.x + grow, top, bounds.max.z + grow),
                ))
            }
        }
    }

    /// The box enclosing every camera position of the domain (for maps and documents).
    pub fn bounds(&self) -> Aabb {
        match self {
            CameraDomain::Box(b) => *b,
            CameraDomain::Orbit(o) => {
                let r = o.max_reach();
                Aabb::from_corners(o.center - Vec3::splat(r), o.center + Vec3::splat(r))
            }
        }
    }

    /// True when a camera at `p` (meters) is inside the domain.
    pub fn contains(&self, p: Vec3) -> bool {
        match self {
            CameraDomain::Box(b) => b.contains(p),
            CameraDomain::Orbit(o) => {
                let d = (p - o.center).length();
                // The shell is never inside the object's bounding sphere.
                d > o.object_radius && d <= o.max_reach() * (1.0 + 1e-4)
            }
        }
    }

    /// The pose in normalized units (docs/architecture.md § Conventions).
    pub fn normalize(&self, pose: Pose5) -> NormalizedPose {
        match self {
            CameraDomain::Box(b) => pose.normalized(b),
            CameraDomain::Orbit(o) => o.normalize(pose),
        }
    }

    /// The world pose of normalized `n` (inverse of [`CameraDomain::normalize`]).
    pub fn pose(&self, n: NormalizedPose) -> Pose5 {
        match self {
            CameraDomain::Box(b) => Pose5::from_normalized(n, b),
            CameraDomain::Orbit(o) => o.pose(n),
        }
    }

    /// The largest |n₄| (normalized pitch in a box, 89/90; tilt on a shell, 1); the other
    /// components but the heading lie in [−1, 1].
    pub fn tilt_limit(&self) -> f32 {
        match self {
            CameraDomain::Box(_) => MAX_PITCH / std::f32::consts::FRAC_PI_2,
            CameraDomain::Orbit(_) => 1.0,
        }
    }

    /// Brings normalized `n` back into the domain after a step: every component into its
    /// range, the heading wrapped.
    pub fn clamp(&self, n: &mut NormalizedPose) {
        let tilt = self.tilt_limit();
        for v in &mut n[..3] {
            *v = v.clamp(-1.0, 1.0);
        }
        n[3] = wrap_unit(n[3]);
        n[4] = n[4].clamp(-tilt, tilt);
    }

    /// The point of the domain nearest to `p` (a box: clamped just inside; a shell:
    /// moved along the ray from the centre into the shell's distances).
    pub fn nearest_inside(&self, p: Vec3) -> Vec3 {
        match self {
            CameraDomain::Box(b) => {
                let eps = Vec3::splat(1e-4).min(b.size() * 0.25);
                p.clamp(b.min + eps, b.max - eps)
            }
            CameraDomain::Orbit(o) => {
                let v = p - o.center;
                let dir = v.try_normalize().unwrap_or(Vec3::Z);
                o.center + dir * v.length().clamp(o.distance[0], o.max_reach() * (1.0 - 1e-4))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn shell() -> OrbitShell {
        OrbitShell::around(Aabb::from_corners(Vec3::new(-0.5, 0.0, -0.3), Vec3::new(0.5, 0.8, 0.3)), std::f32::consts::FRAC_PI_3, &OrbitParams::default())
    }

    #[test]
    fn orbit_poses_look_at_the_centre_and_round_trip() {
        let o = shell();
        for n in [[0.0, 0.0, 0.0, 0.25, 0.0], [0.7, -0.4, 0.9, -0.8, -0.5], [-1.0, 1.0, -1.0, 0.99, 1.0]] {
            let p = o.pose(n);
            let back = o.normalize(p);
            for k in 0..5 {
                assert!((back[k] - n[k]).abs() < 1e-4, "{n:?} -> {back:?}");
            }
            let d = (p.position - o.center).length();
            assert!(d > o.object_radius && d <= o.max_reach() + 1e-4);
        }
        // Centred: the view ray passes through the centre.
        let p = o.pose([0.0, 0.3, 0.2, 0.4, 0.0]);
        let to_center = (o.center - p.position).normalize();
        assert!(p.forward().dot(to_center) > 0.9999);
    }

    #[test]
    fn a_yaw_step_orbits_instead_of_turning_away() {
        let o = shell();
        let a = o.pose([0.0, 0.0, 0.0, 0.0, 0.0]);
        let b = o.pose([0.0, 0.0, 0.0, 0.5, 0.0]);
        // A quarter turn of heading moves the camera a quarter round the object.
        let (va, vb) = (a.position - o.center, b.position - o.center);
        let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
        assert!(flat(va).dot(flat(vb)).abs() < 1e-4 * va.length() * vb.length(), "{va} {vb}");
        assert!((va.length() - vb.length()).abs() < 1e-4 && (va.y - vb.y).abs() < 1e-5);
    }

    #[test]
    fn the_shell_frames_the_object_and_open_domains_stand_above_the_ground() {
        let o = shell();
        // At the nearest distance the camera is 0.7 × the distance that fits the sphere.
        assert!((o.object_radius / o.distance[0] - (30f32.to_radians().sin() / 0.7)).abs() < 1e-5);
        assert!(o.distance[0] > o.object_radius);
        let bounds = Aabb::from_corners(Vec3::new(-10.0, 0.0, -8.0), Vec3::new(10.0, 3.0, 8.0));
        let CameraDomain::Box(b) = CameraDomain::for_kind(SceneKind::Open, bounds, 1.0) else { panic!("open is a box") };
        assert_eq!(b.min.y, OPEN_MIN_HEIGHT_M);
        assert_eq!(b.max.y, OPEN_MIN_DRONE_HEIGHT_M);
        assert_eq!(b.min.x, -15.0);
        let CameraDomain::Box(i) = CameraDomain::for_kind(SceneKind::Interior, bounds, 1.0) else { panic!("interior is a box") };
        assert_eq!(i, bounds.shrunk(DEFAULT_DOMAIN_MARGIN));
    }

    #[test]
    fn sampling_and_clamping_keep_the_conventions() {
        let o = CameraDomain::Orbit(shell());
        let CameraDomain::Orbit(shell) = o else { unreachable!() };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..100 {
            let p = shell.sample(&mut rng);
            assert!(o.contains(p.position));
            assert!(o.contains(o.nearest_inside(p.position * 0.01)));
        }
        let d = CameraDomain::Box(Aabb::from_corners(Vec3::ZERO, Vec3::ONE));
        assert!(d.contains(d.nearest_inside(Vec3::splat(3.0))));
        let mut n = [2.0, -3.0, 0.5, 1.5, 1.2];
        d.clamp(&mut n);
        assert_eq!(n[..3], [1.0, -1.0, 0.5]);
        assert!((n[3] + 0.5).abs() < 1e-6 && n[4] < 1.0);
    }
}
