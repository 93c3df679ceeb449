//! Camera validity against scene geometry (parry3d): inside the camera domain, not inside
//! geometry, at least a clearance from every surface, and no step through a surface.
//!
//! The whole scene is one oriented triangle mesh with a BVH, built once per scene. "Inside"
//! is judged by the winding of the nearest surface (parry's pseudo-normals): geometry's
//! front faces look into free space, so a room's walls face the room and a sofa's faces
//! face out. Double-sided thin panels are judged the same way; points just behind them
//! are within the clearance anyway.

use glam::Vec3;
use parry3d::query::{PointQueryWithLocation, Ray, RayCast};
use parry3d::shape::{TriMesh, TriMeshFlags};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::camera::Pose5;
use crate::domain::CameraDomain;
use crate::scene::Scene;

/// Default minimum distance between the camera and any surface, meters.
pub const DEFAULT_CLEARANCE_M: f32 = 0.15;

/// A uniformly random point of `b`.
fn uniform_in(b: &crate::aabb::Aabb, rng: &mut impl Rng) -> Vec3 {
    b.min + b.size() * Vec3::new(rng.random::<f32>(), rng.random::<f32>(), rng.random::<f32>())
}

/// Random positions [`CollisionWorld::sample_start_pose`] tries before it gives up.
pub const START_POSE_TRIES: usize = 10_000;

/// What a search for one valid camera position found ([`CollisionWorld::probe_free_space`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FreeSpaceProbe {
    /// Positions tried.
    pub tried: usize,
    /// Valid positions found (the search stops at the first).
    pub valid: usize,
    /// Positions outside the domain (an orbit shell's box corners).
    pub outside: usize,
    /// Positions behind a surface (inside geometry).
    pub inside: usize,
    /// Positions closer than the clearance to a surface.
    pub too_close: usize,
}

impl FreeSpaceProbe {
    /// Why no position was valid and what to do, for an error message (`world` is the
    /// world probed).
    pub fn explain(&self, world: &CollisionWorld) -> String {
        let b = world.domain().bounds();
        let thinnest = b.size().min_element();
        if thinnest < 2.0 * world.clearance {
            return format!(
                "the camera domain is {thinnest:.3} m across on its thinnest axis, less than twice the clearance of {:.3} m; give a larger camera domain or a smaller clearance",
                world.clearance
            );
        }
        if self.inside * 2 >= self.tried {
            return format!(
                "the camera domain lies inside geometry ({} of {} sampled positions are behind a surface); if the camera should film this from outside, load it with the scene kind `object`, or give a camera domain outside the geometry",
                self.inside, self.tried
            );
        }
        format!(
            "every sampled position is behind a surface or closer than the clearance of {:.3} m to one ({} too close, {} inside, {} outside of {}); give a smaller clearance or a camera domain with free space",
            world.clearance, self.too_close, self.inside, self.outside, self.tried
        )
    }
}

/// Why a camera position is not valid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Invalid {
    /// Outside the camera domain (GAIT's only validity rule).
    OutsideDomain,
    /// Behind the nearest surface, i.e. inside an object or outside the rooms.
    InsideGeometry,
    /// Closer than the clearance to a surface.
    TooClose,
    /// The straight segment from the previous position passes through a surface.
    CrossesGeometry,
    /// The camera's rig cannot put the camera there (docs/architecture.md § Rigs).
    Unreachable,
    /// A link of the camera's rig would be inside geometry, there or on the way.
    RigCollides,
    /// The camera's rig cannot make the move in the step's time within its joints'
    /// velocity limits.
    TooFast,
}

/// Why a collision world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum CollideError {
    /// The scene has no triangles to collide with.
    #[error("scene {0:?} has no triangles")]
    Empty(String),
    /// parry refused the mesh.
    #[error("scene {name:?}: cannot build the collision mesh: {reason}")]
    Mesh { name: String, reason: String },
}

/// The collision structure of one scene.
#[derive(Clone)]
pub struct CollisionWorld {
    mesh: TriMesh,
    domain: CameraDomain,
    /// Minimum camera-to-surface distance, meters.
    pub clearance: f32,
}

impl CollisionWorld {
    /// Builds the BVH over all meshes of `scene` with the scene's camera domain and the
    /// default clearance.
    pub fn new(scene: &Scene) -> Result<Self, CollideError> {
        let mut vertices = Vec::with_capacity(scene.vertex_count());
        let mut indices = Vec::with_capacity(scene.triangle_count());
        for m in &scene.meshes {
            let base = vertices.len() as u32;
            vertices.extend_from_slice(&m.positions);
            indices.extend(m.indices.chunks_exact(3).map(|t| [base + t[0], base + t[1], base + t[2]]));
        }
        if indices.is_empty() {
            return Err(CollideError::Empty(scene.metadata.name.clone()));
        }
        let flags = TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES | TriMeshFlags::DELETE_DEGENERATE_TRIANGLES;
        let mesh = TriMesh::with_flags(vertices, indices, flags)
            .map_err(|e| CollideError::Mesh { name: scene.metadata.name.clone(), reason: e.to_string() })?;
        Ok(Self { mesh, domain: CameraDomain::Box(scene.camera_domain()), clearance: DEFAULT_CLEARANCE_M })
    }

    /// The camera domain used for [`Invalid::OutsideDomain`] (initially the scene's box,
    /// [`Scene::camera_domain`]).
    pub fn domain(&self) -> CameraDomain {
        self.domain
    }

    /// Replaces the camera domain.
    pub fn set_domain(&mut self, domain: CameraDomain) {
        self.domain = domain;
    }

    /// Distance from `p` to the nearest surface in meters, and whether `p` is behind it.
    pub fn nearest_surface(&self, p: Vec3) -> (f32, bool) {
        let (proj, _) = self.mesh.project_local_point_and_get_location(p, false);
        ((proj.point - p).length(), proj.is_inside)
    }

    /// The nearest surface point to `p` (meters) and whether `p` is behind that surface.
    pub fn nearest_point(&self, p: Vec3) -> (Vec3, bool) {
        let (proj, _) = self.mesh.project_local_point_and_get_location(p, false);
        (proj.point, proj.is_inside)
    }

    /// Checks one camera position.
    pub fn check_point(&self, p: Vec3) -> Result<(), Invalid> {
        if !self.domain.contains(p) {
            return Err(Invalid::OutsideDomain);
        }
        let (dist, behind) = self.nearest_surface(p);
        if behind {
            return Err(Invalid::InsideGeometry);
        }
        if dist < self.clearance {
            return Err(Invalid::TooClose);
        }
        Ok(())
    }

    /// True when `shape` at `pose` (world frame) touches or crosses a surface, or its
    /// center lies behind one (a shape wholly inside an object or a wall).
    pub(crate) fn shape_intersects(&self, pose: &parry3d::math::Pose, shape: &dyn parry3d::shape::Shape) -> bool {
        let identity = parry3d::math::Pose::IDENTITY;
        if parry3d::query::intersection_test(&identity, &self.mesh, pose, shape).unwrap_or(true) {
            return true;
        }
        self.nearest_surface(pose.translation).1
    }

    /// True when the segment `a → b` passes through a surface.
    pub fn segment_hits(&self, a: Vec3, b: Vec3) -> bool {
        let d = b - a;
        if d.length_squared() == 0.0 {
            return false;
        }
        self.mesh.intersects_local_ray(&Ray::new(a, d), 1.0)
    }

    /// Distance in meters along the ray from `origin` in direction `dir` (any length) to
    /// the first surface within `max_distance` meters, if any.
    pub fn ray_distance(&self, origin: Vec3, dir: Vec3, max_distance: f32) -> Option<f32> {
        let d = dir.normalize_or_zero();
        if d == Vec3::ZERO {
            return None;
        }
        self.mesh.cast_local_ray(&Ray::new(origin, d), max_distance, false)
    }

    /// Checks a move from `from` to `to`: the end point, then the segment.
    pub fn check_step(&self, from: Vec3, to: Vec3) -> Result<(), Invalid> {
        self.check_point(to)?;
        if self.segment_hits(from, to) {
            return Err(Invalid::CrossesGeometry);
        }
        Ok(())
    }

    /// A uniformly random valid camera position in free space (rejection sampling in the
    /// domain's box, [`CameraDomain::bounds`]), or `None` after `max_tries` failures.
    pub fn sample_free_point(&self, rng: &mut impl Rng, max_tries: usize) -> Option<Vec3> {
        let bounds = self.domain.bounds();
        (0..max_tries).find_map(|_| {
            let p = uniform_in(&bounds, rng);
            self.check_point(p).ok().map(|_| p)
        })
    }

    /// Searches up to `tries` random positions of the domain (a box uniformly, a shell as
    /// [`crate::domain::OrbitShell::sample`]) for a valid one, stopping at the first, and
    /// counts why the others were refused. Deterministic in `seed`.
    pub fn probe_free_space(&self, seed: u64, tries: usize) -> FreeSpaceProbe {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let bounds = self.domain.bounds();
        let mut probe = FreeSpaceProbe::default();
        // Positions as the start sampling draws them.
        while probe.tried < tries && probe.valid == 0 {
            probe.tried += 1;
            let p = match self.domain {
                CameraDomain::Box(_) => uniform_in(&bounds, &mut rng),
                CameraDomain::Orbit(shell) => shell.sample(&mut rng).position,
            };
            match self.check_point(p) {
                Ok(()) => probe.valid += 1,
                Err(Invalid::OutsideDomain) => probe.outside += 1,
                Err(Invalid::InsideGeometry) => probe.inside += 1,
                // check_point only refuses for the reasons above; the rest count as close.
                Err(Invalid::TooClose | Invalid::CrossesGeometry | Invalid::Unreachable | Invalid::RigCollides | Invalid::TooFast) => probe.too_close += 1,
            }
        }
        probe
    }

    /// The valid camera position nearest to `p` on a 0.1 m grid around it, searched out to
    /// `max_radius` meters; `p` itself when it is valid, `None` when nothing within reach
    /// is. Deterministic: ties go to the first offset in x, y, z order.
    pub fn nearest_free_point(&self, p: Vec3, max_radius: f32) -> Option<Vec3> {
        const STEP: f32 = 0.1;
        let n = (max_radius / STEP).floor().max(0.0) as i32;
        let mut offsets: Vec<Vec3> = (-n..=n)
            .flat_map(|x| (-n..=n).flat_map(move |y| (-n..=n).map(move |z| Vec3::new(x as f32, y as f32, z as f32) * STEP)))
            .filter(|o| o.length() <= max_radius + 1e-6)
            .collect();
        // A stable sort keeps the x, y, z order among equally near offsets.
        offsets.sort_by(|a, b| a.length_squared().total_cmp(&b.length_squared()));
        offsets.into_iter().map(|o| p + o).find(|&q| self.check_point(q).is_ok())
    }

    /// A random valid start pose, deterministic in `seed`: in a box a free position, a
    /// uniform yaw and a level-ish pitch (uniform in ±15°); on an orbit shell a valid
    /// [`crate::domain::OrbitShell::sample`]. `None` after [`START_POSE_TRIES`] failures.
    pub fn sample_start_pose(&self, seed: u64) -> Option<Pose5> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        match self.domain {
            CameraDomain::Box(_) => {
                let p = self.sample_free_point(&mut rng, START_POSE_TRIES)?;
                let yaw = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
                let pitch = rng.random_range(-15f32..15f32).to_radians();
                Some(Pose5::new(p, yaw, pitch))
            }
            CameraDomain::Orbit(shell) => (0..START_POSE_TRIES).find_map(|_| {
                let pose = shell.sample(&mut rng);
                self.check_point(pose.position).ok().map(|_| pose)
            }),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::scene::{Material, Mesh, SceneMetadata};

    /// An axis-aligned box mesh with outward (`inward = false`) or inward faces.
    pub(crate) fn box_mesh(min: Vec3, max: Vec3, inward: bool, id: u32) -> Mesh {
        let c = |i: usize| Vec3::new(if i & 1 == 0 { min.x } else { max.x }, if i & 2 == 0 { min.y } else { max.y }, if i & 4 == 0 { min.z } else { max.z });
        let positions: Vec<Vec3> = (0..8).map(c).collect();
        // Outward-facing CCW quads of the unit cube corners.
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let mut indices = Vec::new();
        for q in quads {
            let tri = [[q[0], q[1], q[2]], [q[0], q[2], q[3]]];
            for mut t in tri {
                if inward {
                    t.swap(1, 2);
                }
                indices.extend(t.iter().map(|&i| i as u32));
            }
        }
        let mut m = Mesh { name: format!("box{id}"), label: "box".into(), instance_id: id, positions, normals: vec![], uvs: vec![], indices, material: Material::default() };
        m.compute_normals();
        m
    }

    /// A 6 × 2.8 × 6 m room (inward faces) around the origin with a 1 m cabinet at
    /// (0..1, 0..1, 0..1).
    pub(crate) fn room_with_cabinet() -> Scene {
        let mut s = Scene::new(SceneMetadata { name: "room".into(), ..Default::default() });
        s.meshes.push(box_mesh(Vec3::new(-3.0, 0.0, -3.0), Vec3::new(3.0, 2.8, 3.0), true, 1));
        s.meshes.push(box_mesh(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 1.0), false, 2));
        s
    }

    #[test]
    fn winding_decides_inside_and_outside() {
        let w = CollisionWorld::new(&room_with_cabinet()).unwrap();
        assert_eq!(w.check_point(Vec3::new(-1.5, 1.4, -1.5)), Ok(()));
        // (y = 0.7: nearer the cabinet top than the floor it stands on)
        assert_eq!(w.check_point(Vec3::new(0.5, 0.7, 0.5)), Err(Invalid::InsideGeometry));
        assert_eq!(w.check_point(Vec3::new(0.5, 1.1, 0.5)), Err(Invalid::TooClose));
        assert_eq!(w.check_point(Vec3::new(0.5, 1.2, 0.5)), Ok(()));
        assert_eq!(w.check_point(Vec3::new(-1.5, 2.7, -1.5)), Err(Invalid::OutsideDomain));
        let (d, behind) = w.nearest_surface(Vec3::new(-1.0, 1.4, -2.0));
        assert!((d - 1.0).abs() < 1e-5 && !behind);
    }

    #[test]
    fn a_step_through_the_cabinet_is_refused() {
        let w = CollisionWorld::new(&room_with_cabinet()).unwrap();
        let (a, b) = (Vec3::new(-0.5, 0.5, 0.5), Vec3::new(1.5, 0.5, 0.5));
        assert!(w.segment_hits(a, b));
        assert_eq!(w.check_step(a, b), Err(Invalid::CrossesGeometry));
        assert_eq!(w.check_step(a, Vec3::new(-0.5, 0.5, -1.5)), Ok(()));
    }

    #[test]
    fn sampled_starts_are_valid_and_seeded() {
        let w = CollisionWorld::new(&room_with_cabinet()).unwrap();
        let a = w.sample_start_pose(7).unwrap();
        assert_eq!(Some(a), w.sample_start_pose(7));
        assert_ne!(Some(a), w.sample_start_pose(8));
        for seed in 0..50 {
            let p = w.sample_start_pose(seed).unwrap();
            assert_eq!(w.check_point(p.position), Ok(()));
            assert!(p.pitch.abs() <= 15f32.to_radians());
        }
    }

    #[test]
    fn the_nearest_free_point_steps_off_the_cabinet() {
        let w = CollisionWorld::new(&room_with_cabinet()).unwrap();
        let free = Vec3::new(-1.5, 1.4, -1.5);
        assert_eq!(w.nearest_free_point(free, 1.0), Some(free));
        // Inside the cabinet (0..1 m cube): the nearest valid point is 0.2 m above its top.
        let q = w.nearest_free_point(Vec3::new(0.5, 0.9, 0.5), 1.0).unwrap();
        assert_eq!(w.check_point(q), Ok(()));
        assert!((q - Vec3::new(0.5, 1.2, 0.5)).length() < 1e-5, "{q}");
        assert_eq!(w.nearest_free_point(Vec3::new(10.0, 1.0, 10.0), 0.5), None);
    }

    #[test]
    fn an_empty_scene_is_an_error() {
        assert!(matches!(CollisionWorld::new(&Scene::new(SceneMetadata::default())), Err(CollideError::Empty(_))));
    }
}
