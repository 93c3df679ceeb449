//! Built-in procedural indoor scenes: `builtin:room`, `builtin:apartment` and
//! `builtin:office`, each optionally `?seed=N` (u64, default 0).
//!
//! A scene is generated from its seed alone with a private SplitMix64 generator, so the
//! same spec gives a bit-identical scene (same [`Scene::fingerprint`]) on every run.
//! Units are meters, +Y up; floors are at y = 0; ceilings 2.5–3 m; doorways 0.9 × 2.1 m.
//! Every mesh has a semantic label ("wall", "floor", "sofa", "book", ...) and an instance
//! id shared by the parts of one object.
//!
//! Submodules: [`layout`] (floor plans, walls with openings), `furniture` (the pieces),
//! `furnish` (placing them), `texture` (procedural textures), `shapes` (mesh builders),
//! `rng` (the seeded generator), `builder` (scene assembly).

mod builder;
mod furnish;
mod furniture;
mod materials;
pub mod layout;
mod rng;
mod shapes;
mod texture;

use glam::Vec3;
use gait_runtime::{Aabb, Pose5, Scene, SceneMetadata};

use builder::SceneBuilder;
use furnish::Furnisher;
use layout::{OpeningKind, Plan, Rect, RoomKind, Side};
use rng::SplitMix64;

/// The names `builtin:` understands.
pub const SCENE_NAMES: [&str; 3] = ["room", "apartment", "office"];

/// Eye height of the suggested start poses, meters.
pub const EYE_HEIGHT: f32 = 1.6;

/// Why a builtin scene spec was not understood. Every variant names the spec.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BuiltinError {
    /// The name before `?` is none of [`SCENE_NAMES`].
    #[error("builtin:{spec}: unknown scene `{name}` (valid: room, apartment, office)")]
    UnknownScene {
        /// The spec after `builtin:`.
        spec: String,
        /// The scene name that was asked for.
        name: String,
    },
    /// A query parameter is malformed, unknown or repeated.
    #[error("builtin:{spec}: bad query parameter `{param}`: {reason} (valid keys: seed=N, N an unsigned 64-bit integer)")]
    BadQuery {
        /// The spec after `builtin:`.
        spec: String,
        /// The offending `key=value` text.
        param: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// A parsed `NAME[?seed=N]` spec.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuiltinSpec {
    /// One of [`SCENE_NAMES`].
    pub name: &'static str,
    /// The seed (0 when not given).
    pub seed: u64,
}

impl BuiltinSpec {
    /// Parses what follows `builtin:`, e.g. `apartment?seed=7`.
    pub fn parse(spec: &str) -> Result<Self, BuiltinError> {
        let (name, query) = match spec.split_once('?') {
            Some((n, q)) => (n, Some(q)),
            None => (spec, None),
        };
        let Some(&name) = SCENE_NAMES.iter().find(|&&n| n == name) else {
            return Err(BuiltinError::UnknownScene { spec: spec.to_string(), name: name.to_string() });
        };
        let mut seed = None;
        for param in query.into_iter().flat_map(|q| q.split('&')) {
            let bad = |reason: &str| BuiltinError::BadQuery { spec: spec.to_string(), param: param.to_string(), reason: reason.to_string() };
            let (key, value) = param.split_once('=').ok_or_else(|| bad("expected key=value"))?;
            if key != "seed" {
                return Err(bad(&format!("unknown key `{key}`")));
            }
            if seed.is_some() {
                return Err(bad("seed given twice"));
            }
            seed = Some(value.parse::<u64>().map_err(|e| bad(&format!("`{value}` is not an unsigned 64-bit integer ({e})")))?);
        }
        Ok(Self { name, seed: seed.unwrap_or(0) })
    }
}

/// A room of a generated scene.
#[derive(Clone, Debug, PartialEq)]
pub struct RoomInfo {
    /// What the room is ("living room", "kitchen", "bedroom", "hallway", ...).
    pub kind: String,
    /// The free space inside its walls, floor (y = 0) to ceiling, meters.
    pub interior: Aabb,
}

/// An open doorway between two rooms.
#[derive(Clone, Debug, PartialEq)]
pub struct DoorwayInfo {
    /// The opening through the wall: 0.9 m along the wall, 2.1 m high, the wall's
    /// thickness across it.
    pub opening: Aabb,
    /// Indices into [`FloorPlan::rooms`] of the rooms it joins.
    pub rooms: [usize; 2],
}

/// The layout of a generated scene, for checks and for hosts that want room bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct FloorPlan {
    /// Floor-to-ceiling height, meters.
    pub ceiling_height: f32,
    /// The space inside the exterior walls, floor to ceiling.
    pub interior: Aabb,
    /// The rooms.
    pub rooms: Vec<RoomInfo>,
    /// The open doorways.
    pub doorways: Vec<DoorwayInfo>,
    /// Window openings (through the wall).
    pub windows: Vec<Aabb>,
}

/// A generated scene with its floor plan.
#[derive(Clone, Debug)]
pub struct Builtin {
    /// The scene.
    pub scene: Scene,
    /// Its layout.
    pub plan: FloorPlan,
}

/// Loads the builtin scene `spec` (what follows `builtin:`, e.g. `apartment?seed=7`).
pub fn load(spec: &str) -> Result<Scene, BuiltinError> {
    Ok(generate(spec)?.scene)
}

/// Generates the builtin scene `spec` together with its floor plan.
pub fn generate(spec: &str) -> Result<Builtin, BuiltinError> {
    let parsed = BuiltinSpec::parse(spec)?;
    Ok(generate_spec(parsed))
}

/// Generates a parsed spec.
pub fn generate_spec(spec: BuiltinSpec) -> Builtin {
    // Separate streams for the plan and the furniture keep a layout change from
    // reshuffling everything else in unrelated ways.
    let mut plan_rng = SplitMix64::new(spec.seed ^ 0x6A09_E667_F3BC_C908);
    let mut rng = SplitMix64::new(spec.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xBB67_AE85_84CA_A73B);
    let plan = match spec.name {
        "apartment" => apartment_plan(&mut plan_rng),
        "office" => office_plan(&mut plan_rng),
        _ => room_plan(&mut plan_rng),
    };
    let metadata = SceneMetadata { name: spec.name.to_string(), source: format!("builtin:{}?seed={}", spec.name, spec.seed), unit_scale: 1.0, warnings: Vec::new() };
    let mut b = SceneBuilder::new(metadata);
    layout::build_architecture(&mut b, &mut rng, &plan);
    let mut poses = Vec::new();
    for (r, room) in plan.rooms.iter().enumerate() {
        let corner = (rng.chance(0.5), rng.chance(0.5));
        let mut fu = Furnisher::new(&mut b, &mut rng, &plan, r, corner);
        fu.furnish(room.kind);
        poses.push(corner_pose(&room.interior, corner, plan.height));
    }
    let mut scene = b.scene;
    scene.start_poses = poses;
    let interior = plan.outer.grown(-layout::EXTERIOR_WALL * 0.5).aabb(0.0, plan.height);
    let margin = gait_runtime::scene::DEFAULT_DOMAIN_MARGIN;
    // The domain is the inside of the exterior walls, not the bounds of the facade.
    let domain = Aabb { min: interior.min + Vec3::splat(margin), max: interior.max - Vec3::splat(margin) };
    if scene.set_camera_domain(Some(domain)).is_err() {
        scene.metadata.warnings.push("camera domain left at its default".to_string());
    }
    let info = FloorPlan {
        ceiling_height: plan.height,
        interior,
        rooms: plan.rooms.iter().map(|r| RoomInfo { kind: r.kind.name().to_string(), interior: r.interior.aabb(0.0, plan.height) }).collect(),
        doorways: plan
            .openings
            .iter()
            .filter_map(|o| match o.kind {
                OpeningKind::Doorway { a, b } => Some(DoorwayInfo { opening: opening_box(&plan, o), rooms: [a, b] }),
                _ => None,
            })
            .collect(),
        windows: plan.openings.iter().filter(|o| o.kind == OpeningKind::Window).map(|o| opening_box(&plan, o)).collect(),
    };
    Builtin { scene, plan: info }
}

fn opening_box(plan: &Plan, o: &layout::Opening) -> Aabb {
    let exterior = if o.along_x { (o.line - plan.outer.z0).abs() < 1e-4 || (o.line - plan.outer.z1).abs() < 1e-4 } else { (o.line - plan.outer.x0).abs() < 1e-4 || (o.line - plan.outer.x1).abs() < 1e-4 };
    let t = if exterior { layout::EXTERIOR_WALL * 0.5 } else { layout::INTERIOR_WALL * 0.5 };
    if o.along_x {
        Aabb::from_corners(Vec3::new(o.u0, o.v0, o.line - t), Vec3::new(o.u1, o.v1, o.line + t))
    } else {
        Aabb::from_corners(Vec3::new(o.line - t, o.v0, o.u0), Vec3::new(o.line + t, o.v1, o.u1))
    }
}

/// Eye-height pose in a corner of `interior` (0.5 m from both walls) looking at the
/// room's center at 1.1 m.
fn corner_pose(interior: &Rect, corner: (bool, bool), _height: f32) -> Pose5 {
    let x = if corner.0 { interior.x1 - 0.5 } else { interior.x0 + 0.5 };
    let z = if corner.1 { interior.z1 - 0.5 } else { interior.z0 + 0.5 };
    let pos = Vec3::new(x, EYE_HEIGHT, z);
    let c = interior.center();
    let target = Vec3::new(c.x, 1.1, c.y);
    Pose5::looking_along(pos, target - pos).unwrap_or(Pose5::new(pos, 0.0, 0.0))
}

/// One furnished living room.
fn room_plan(rng: &mut SplitMix64) -> Plan {
    let w = rng.range(5.0, 6.4);
    let d = rng.range(4.0, 5.2);
    let h = rng.range(2.6, 2.9);
    let outer = Rect::new(0.0, 0.0, w, d);
    let mut plan = Plan::new(outer, h, vec![(RoomKind::Living, outer)]);
    let mut sides = Side::ALL;
    rng.shuffle(&mut sides);
    plan.add_entrance(rng, 0, sides[0]);
    let width = rng.range(1.2, 1.8);
    plan.add_windows(0, sides[1], if rng.chance(0.5) { 2 } else { 1 }, width, 0.95, 2.25);
    if rng.chance(0.6) {
        plan.add_windows(0, sides[2], 1, width, 0.95, 2.25);
    }
    plan
}

/// Living room, bedroom (and maybe a study) in one row; kitchen and hallway (and maybe
/// a study) in the other; doorways from the hallway, the living room open to the kitchen.
fn apartment_plan(rng: &mut SplitMix64) -> Plan {
    let h = rng.range(2.55, 2.95);
    let mut back = vec![(RoomKind::Living, rng.range(4.4, 5.6)), (RoomKind::Bedroom, rng.range(3.4, 4.2))];
    rng.shuffle(&mut back);
    let w: f32 = back.iter().map(|(_, x)| x).sum();
    let hall_w = rng.range(1.9, 2.5);
    let study_w = rng.range(2.6, 3.2);
    let mut front = vec![(RoomKind::Hall, hall_w)];
    if w - hall_w - study_w >= 3.2 && rng.chance(0.7) {
        front.push((RoomKind::Study, study_w));
    }
    let used: f32 = front.iter().map(|(_, x)| x).sum();
    front.push((RoomKind::Kitchen, w - used));
    rng.shuffle(&mut front);
    let (d_back, d_front) = (rng.range(3.8, 4.8), rng.range(3.2, 4.0));
    let back_first = rng.chance(0.5);
    let (z_back, z_front) = if back_first { (0.0, d_back) } else { (d_front, 0.0) };
    let mut cells = Vec::new();
    for (row, z0, depth) in [(&back, z_back, d_back), (&front, z_front, d_front)] {
        let mut x = 0.0;
        for &(kind, width) in row.iter() {
            cells.push((kind, Rect::new(x, z0, x + width, z0 + depth)));
            x += width;
        }
    }
    let outer = Rect::new(0.0, 0.0, w, d_back + d_front);
    let mut plan = Plan::new(outer, h, cells);
    let idx = |k: RoomKind, plan: &Plan| plan.rooms.iter().position(|r| r.kind == k);
    let n = plan.rooms.len();
    let mut group: Vec<usize> = (0..n).collect();
    fn root(g: &mut [usize], mut i: usize) -> usize {
        while g[i] != i {
            i = g[i];
        }
        i
    }
    let join = |plan: &mut Plan, rng: &mut SplitMix64, a: usize, b: usize, g: &mut Vec<usize>| {
        let (ra, rb) = (root(g, a), root(g, b));
        if ra != rb && plan.add_doorway(rng, a, b) {
            g[ra] = rb;
        }
    };
    if let Some(hall) = idx(RoomKind::Hall, &plan) {
        for r in 0..n {
            if r != hall {
                join(&mut plan, rng, hall, r, &mut group);
            }
        }
    }
    if let (Some(l), Some(k)) = (idx(RoomKind::Living, &plan), idx(RoomKind::Kitchen, &plan)) {
        join(&mut plan, rng, l, k, &mut group);
    }
    // Whatever is still cut off opens onto a neighbour (never leave a room unreachable).
    for a in 0..n {
        for b in 0..n {
            if a != b {
                join(&mut plan, rng, a, b, &mut group);
            }
        }
    }
    if let Some(hall) = idx(RoomKind::Hall, &plan) {
        let ext: Vec<Side> = Side::ALL.into_iter().filter(|&s| plan.is_exterior(hall, s)).collect();
        for &s in &ext {
            if plan.add_entrance(rng, hall, s) {
                break;
            }
        }
    }
    for r in 0..n {
        if plan.rooms[r].kind == RoomKind::Hall {
            continue;
        }
        let mut ext: Vec<Side> = Side::ALL.into_iter().filter(|&s| plan.is_exterior(r, s)).collect();
        rng.shuffle(&mut ext);
        for (k, &s) in ext.iter().enumerate() {
            if k == 0 || rng.chance(0.5) {
                let count = if plan.span(r, s).1 - plan.span(r, s).0 > 4.0 { 2 } else { 1 };
                plan.add_windows(r, s, count, rng.range(1.0, 1.5), 0.95, 2.2);
            }
        }
    }
    plan
}

/// An open office with a meeting room and a lounge in a column on one side.
fn office_plan(rng: &mut SplitMix64) -> Plan {
    let h = rng.range(2.8, 3.0);
    let (w, d) = (rng.range(12.5, 15.0), rng.range(9.0, 11.0));
    let col = rng.range(3.8, 4.6);
    let meet_d = rng.range(4.4, 5.4);
    let left = rng.chance(0.5);
    let meet_first = rng.chance(0.5);
    let (cx0, cx1, ox0, ox1) = if left { (0.0, col, col, w) } else { (w - col, w, 0.0, w - col) };
    let (mz0, mz1, lz0, lz1) = if meet_first { (0.0, meet_d, meet_d, d) } else { (d - meet_d, d, 0.0, d - meet_d) };
    let cells = vec![
        (RoomKind::OpenOffice, Rect::new(ox0, 0.0, ox1, d)),
        (RoomKind::Meeting, Rect::new(cx0, mz0, cx1, mz1)),
        (RoomKind::Lounge, Rect::new(cx0, lz0, cx1, lz1)),
    ];
    let mut plan = Plan::new(Rect::new(0.0, 0.0, w, d), h, cells);
    plan.add_doorway(rng, 0, 1);
    plan.add_doorway(rng, 0, 2);
    let ext: Vec<Side> = Side::ALL.into_iter().filter(|&s| plan.is_exterior(0, s)).collect();
    if let Some(s) = rng.pick(&ext) {
        plan.add_entrance(rng, 0, s);
    }
    for r in 0..3 {
        for s in Side::ALL {
            if plan.is_exterior(r, s) {
                let len = plan.span(r, s).1 - plan.span(r, s).0;
                plan.add_windows(r, s, (len / 2.6).floor() as u32, 1.6, 0.8, 2.4);
            }
        }
    }
    plan
}

