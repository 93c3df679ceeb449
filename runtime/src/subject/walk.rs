//! Seeded walking paths on a scene's floor, for the built-in figure
//! (docs/architecture.md § Moving subjects).
//!
//! The floor is rasterized on a grid: a cell is walkable when a ray down from 1 m above
//! the scene's lowest point meets a surface within [`WalkOptions::max_floor_rise_m`] of
//! it (the floor, not a table top) and a vertical capsule of the body's radius standing
//! there touches nothing. A seeded start cell is drawn; the goal is drawn among the cells
//! whose walking distance from it is at least [`WalkOptions::far_fraction`] of the
//! farthest one, so the walk crosses rooms where there are several. The grid path
//! (Dijkstra, 8-connected) is then shortened to the farthest cell each point sees in a
//! straight walkable line, and its corners cut (Chaikin) while the result stays walkable.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glam::{Quat, Vec3};
use parry3d::math::Pose;
use parry3d::shape::Capsule;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::SubjectError;
use crate::aabb::Aabb;
use crate::collide::CollisionWorld;

/// How walking paths are found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkOptions {
    /// Grid cell side, meters (default 0.1).
    pub cell_m: f32,
    /// Radius of the body's capsule, meters (default 0.28: swinging arms clear door
    /// casings of 0.9 m doorways).
    pub body_radius_m: f32,
    /// Capsule height from the floor, meters (default 1.8).
    pub body_height_m: f32,
    /// Highest floor above the scene's lowest point that still counts as floor (default
    /// 0.25 m: a step, not a bed).
    pub max_floor_rise_m: f32,
    /// The goal is at least this fraction of the farthest walking distance (default 0.7).
    pub far_fraction: f32,
    /// Shortest acceptable path, meters (default 3).
    pub min_length_m: f32,
    /// Most grid cells examined (default 400 000: 63 m × 63 m at 0.1 m).
    pub max_cells: usize,
}

impl Default for WalkOptions {
    fn default() -> Self {
        Self { cell_m: 0.1, body_radius_m: 0.28, body_height_m: 1.8, max_floor_rise_m: 0.25, far_fraction: 0.7, min_length_m: 3.0, max_cells: 400_000 }
    }
}

/// The walkable cells of a scene's floor.
pub struct FloorGrid {
    origin: Vec3,
    cell: f32,
    nx: usize,
    nz: usize,
    /// Floor height per cell, `None` where not walkable.
    floor: Vec<Option<f32>>,
}

impl FloorGrid {
    /// Rasterizes the floor of the scene in `bounds` (the static scene's box).
    pub fn new(world: &CollisionWorld, bounds: Aabb, options: &WalkOptions) -> Result<Self, SubjectError> {
        if bounds.is_empty() || !(options.cell_m > 0.0) {
            return Err(SubjectError::NoWalkPath("the scene has no extent to walk in".into()));
        }
        let cell = options.cell_m;
        let nx = ((bounds.max.x - bounds.min.x) / cell).ceil().max(1.0) as usize;
        let nz = ((bounds.max.z - bounds.min.z) / cell).ceil().max(1.0) as usize;
        if nx.saturating_mul(nz) > options.max_cells {
            return Err(SubjectError::NoWalkPath(format!("the floor is {nx} × {nz} cells of {cell} m, more than the limit of {} cells", options.max_cells)));
        }
        let origin = Vec3::new(bounds.min.x + cell * 0.5, bounds.min.y, bounds.min.z + cell * 0.5);
        let r = options.body_radius_m;
        let half = ((options.body_height_m - 2.0 * r) * 0.5).max(0.05);
        let capsule = Capsule::new_y(half, r);
        let probe = 1.0 + options.max_floor_rise_m;
        let mut floor = vec![None; nx * nz];
        for iz in 0..nz {
            for ix in 0..nx {
                let top = Vec3::new(origin.x + ix as f32 * cell, bounds.min.y + probe, origin.z + iz as f32 * cell);
                let Some(d) = world.ray_distance(top, Vec3::NEG_Y, probe + 0.05) else { continue };
                let y = top.y - d;
                if y > bounds.min.y + options.max_floor_rise_m {
                    continue;
                }
                // The capsule stands 2 cm above the floor so that touching it is no hit.
                let center = Vec3::new(top.x, y + 0.02 + r + half, top.z);
                if !world.shape_intersects(&Pose::from_parts(center, Quat::IDENTITY), &capsule) {
                    floor[iz * nx + ix] = Some(y);
                }
            }
        }
        Ok(Self { origin, cell, nx, nz, floor })
    }

    /// Number of walkable cells.
    pub fn walkable_count(&self) -> usize {
        self.floor.iter().filter(|f| f.is_some()).count()
    }

    fn point(&self, i: usize) -> Vec3 {
        let (ix, iz) = (i % self.nx, i / self.nx);
        Vec3::new(self.origin.x + ix as f32 * self.cell, self.floor[i].unwrap_or(self.origin.y), self.origin.z + iz as f32 * self.cell)
    }

    /// The cell under `p`, if inside the grid.
    fn cell_of(&self, p: Vec3) -> Option<usize> {
        let fx = ((p.x - self.origin.x) / self.cell).round();
        let fz = ((p.z - self.origin.z) / self.cell).round();
        (fx >= 0.0 && fz >= 0.0 && (fx as usize) < self.nx && (fz as usize) < self.nz).then(|| fz as usize * self.nx + fx as usize)
    }

    /// True when `p` (floor plane) is over a walkable cell.
    pub fn walkable(&self, p: Vec3) -> bool {
        self.cell_of(p).is_some_and(|i| self.floor[i].is_some())
    }

    /// True when the straight walk `a → b` stays over walkable cells (sampled every half
    /// cell).
    pub fn line_walkable(&self, a: Vec3, b: Vec3) -> bool {
        let n = (a.distance(b) / (self.cell * 0.5)).ceil().max(1.0) as usize;
        (0..=n).all(|k| self.walkable(a.lerp(b, k as f32 / n as f32)))
    }

    fn neighbours(&self, i: usize) -> impl Iterator<Item = (usize, u32)> + '_ {
        let (ix, iz) = ((i % self.nx) as i64, (i / self.nx) as i64);
        let free = move |x: i64, z: i64| x >= 0 && z >= 0 && (x as usize) < self.nx && (z as usize) < self.nz && self.floor[z as usize * self.nx + x as usize].is_some();
        [(-1, 0, 10), (1, 0, 10), (0, -1, 10), (0, 1, 10), (-1, -1, 14), (1, -1, 14), (-1, 1, 14), (1, 1, 14)].into_iter().filter_map(move |(dx, dz, cost)| {
            let (x, z) = (ix + dx, iz + dz);
            // A diagonal step needs both of its side cells free (no corner cutting).
            let ok = free(x, z) && (dx == 0 || dz == 0 || (free(ix + dx, iz) && free(ix, iz + dz)));
            ok.then(|| (z as usize * self.nx + x as usize, cost))
        })
    }

    /// Walking distances (tenths of a cell) from `start` to every cell and each cell's
    /// predecessor.
    fn dijkstra(&self, start: usize) -> (Vec<u32>, Vec<usize>) {
        let mut dist = vec![u32::MAX; self.floor.len()];
        let mut prev = vec![usize::MAX; self.floor.len()];
        let mut heap = BinaryHeap::new();
        dist[start] = 0;
        heap.push(Reverse((0u32, start)));
        while let Some(Reverse((d, i))) = heap.pop() {
            if d > dist[i] {
                continue;
            }
            for (j, c) in self.neighbours(i) {
                let nd = d + c;
                if nd < dist[j] {
                    dist[j] = nd;
                    prev[j] = i;
                    heap.push(Reverse((nd, j)));
                }
            }
        }
        (dist, prev)
    }

    /// A seeded walk across the floor: floor points (meters), at least
    /// [`WalkOptions::min_length_m`] long. Deterministic in `seed`.
    pub fn seeded_path(&self, seed: u64, options: &WalkOptions) -> Result<Vec<Vec3>, SubjectError> {
        let cells: Vec<usize> = (0..self.floor.len()).filter(|&i| self.floor[i].is_some()).collect();
        if cells.is_empty() {
            return Err(SubjectError::NoWalkPath(format!("no floor cell has room for a body of radius {} m and height {} m", options.body_radius_m, options.body_height_m)));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut best: Option<Vec<Vec3>> = None;
        for _attempt in 0..8 {
            let start = cells[rng.random_range(0..cells.len())];
            let (dist, prev) = self.dijkstra(start);
            let far = dist.iter().filter(|&&d| d != u32::MAX).max().copied().unwrap_or(0);
            let goals: Vec<usize> = (0..dist.len()).filter(|&i| dist[i] != u32::MAX && dist[i] as f32 >= options.far_fraction * far as f32).collect();
            if goals.is_empty() {
                continue;
            }
            let goal = goals[rng.random_range(0..goals.len())];
            let mut grid_path = vec![goal];
            while let Some(&last) = grid_path.last() {
                if last == start || prev[last] == usize::MAX {
                    break;
                }
                grid_path.push(prev[last]);
            }
            grid_path.reverse();
            let path = self.smooth(&grid_path.iter().map(|&i| self.point(i)).collect::<Vec<_>>());
            let length: f32 = path.windows(2).map(|w| w[0].distance(w[1])).sum();
            if length >= options.min_length_m {
                return Ok(path);
            }
            if best.as_ref().is_none_or(|b| b.windows(2).map(|w| w[0].distance(w[1])).sum::<f32>() < length) {
                best = Some(path);
            }
        }
        Err(SubjectError::NoWalkPath(format!(
            "the longest walk found is {:.2} m, shorter than {} m ({} walkable cells of {} m)",
            best.map_or(0.0, |b| b.windows(2).map(|w| w[0].distance(w[1])).sum::<f32>()),
            options.min_length_m,
            cells.len(),
            self.cell
        )))
    }

    /// Shortcuts a grid path to the points that see each other, then cuts its corners
    /// (two Chaikin rounds) where the cut stays walkable.
    fn smooth(&self, points: &[Vec3]) -> Vec<Vec3> {
        if points.len() < 3 {
            return points.to_vec();
        }
        let mut short = vec![points[0]];
        let mut i = 0;
        while i < points.len() - 1 {
            let mut j = points.len() - 1;
            while j > i + 1 && !self.line_walkable(points[i], points[j]) {
                j -= 1;
            }
            short.push(points[j]);
            i = j;
        }
        let mut path = short;
        for _ in 0..2 {
            let mut cut = vec![path[0]];
            for w in path.windows(2) {
                let (a, b) = (w[0].lerp(w[1], 0.25), w[0].lerp(w[1], 0.75));
                cut.push(a);
                cut.push(b);
            }
            cut.push(*path.last().unwrap_or(&path[0]));
            cut.dedup_by(|a, b| a.distance(*b) < 1e-4);
            if cut.windows(2).all(|w| self.line_walkable(w[0], w[1])) {
                path = cut;
            } else {
                break;
            }
        }
        path
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collide::tests::box_mesh;
    use crate::scene::{Scene, SceneMetadata};

    /// A 6 × 4 m room (inward box, 2.6 m high) with a 1 × 1 m pillar in the middle.
    fn room() -> Scene {
        let mut s = Scene::new(SceneMetadata { name: "walk".into(), source: "test".into(), unit_scale: 1.0, warnings: vec![] });
        s.meshes.push(box_mesh(Vec3::new(0.0, 0.0, 0.0), Vec3::new(6.0, 2.6, 4.0), true, 1));
        s.meshes.push(box_mesh(Vec3::new(2.5, 0.0, 1.5), Vec3::new(3.5, 2.6, 2.5), false, 2));
        s
    }

    #[test]
    fn seeded_paths_walk_the_floor_around_obstacles_and_repeat() {
        let scene = room();
        let world = CollisionWorld::new(&scene).unwrap();
        let options = WalkOptions::default();
        let grid = FloorGrid::new(&world, scene.bounds(), &options).unwrap();
        assert!(grid.walkable(Vec3::new(1.0, 0.0, 1.0)));
        assert!(!grid.walkable(Vec3::new(3.0, 0.0, 2.0)), "the pillar");
        assert!(!grid.walkable(Vec3::new(0.1, 0.0, 2.0)), "too close to the wall");
        for seed in 0..4 {
            let path = grid.seeded_path(seed, &options).unwrap();
            let length: f32 = path.windows(2).map(|w| w[0].distance(w[1])).sum();
            assert!(length >= 3.0, "{length}");
            assert!(path.windows(2).all(|w| grid.line_walkable(w[0], w[1])));
            assert!(path.iter().all(|p| p.y.abs() < 1e-3));
            assert_eq!(path, grid.seeded_path(seed, &options).unwrap());
        }
    }
}
