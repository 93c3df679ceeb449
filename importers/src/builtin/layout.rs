//! Floor plans and the architecture built from them: rectangular rooms on a guillotine
//! partition, walls as panels around door and window openings, floors, ceilings,
//! windows, door casings and closed doors.
//!
//! Walls are centered on the partition lines; each room builds the half of each wall on
//! its side (so the two faces of a wall can have different paint), and the outer half of
//! exterior walls is a facade of its own.

use glam::{Vec2, Vec3};
use gait_runtime::Aabb;

use super::builder::SceneBuilder;
use super::materials::{glowing, plain, textured, two_sided};
use super::rng::SplitMix64;
use super::shapes::{cuboid, MeshData};
use super::texture::repeat;

/// Thickness of exterior walls, meters.
pub(crate) const EXTERIOR_WALL: f32 = 0.24;
/// Thickness of interior walls, meters.
pub(crate) const INTERIOR_WALL: f32 = 0.12;
/// Clear width of a doorway, meters.
pub const DOOR_WIDTH: f32 = 0.9;
/// Clear height of a doorway, meters.
pub const DOOR_HEIGHT: f32 = 2.1;
/// Width of the casing (trim) around a door, meters.
const CASING: f32 = 0.07;

/// A rectangle on the floor: x from `x0` to `x1`, z from `z0` to `z1` (meters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Rect {
    pub x0: f32,
    pub z0: f32,
    pub x1: f32,
    pub z1: f32,
}

impl Rect {
    pub(crate) fn new(x0: f32, z0: f32, x1: f32, z1: f32) -> Self {
        Self { x0: x0.min(x1), z0: z0.min(z1), x1: x0.max(x1), z1: z0.max(z1) }
    }
    pub(crate) fn around(c: Vec2, half: Vec2) -> Self {
        Self::new(c.x - half.x, c.y - half.y, c.x + half.x, c.y + half.y)
    }
    pub(crate) fn width(&self) -> f32 {
        self.x1 - self.x0
    }
    pub(crate) fn depth(&self) -> f32 {
        self.z1 - self.z0
    }
    pub(crate) fn center(&self) -> Vec2 {
        Vec2::new((self.x0 + self.x1) * 0.5, (self.z0 + self.z1) * 0.5)
    }
    pub(crate) fn grown(&self, by: f32) -> Self {
        Self { x0: self.x0 - by, z0: self.z0 - by, x1: self.x1 + by, z1: self.z1 + by }
    }
    /// True when the interiors overlap.
    pub(crate) fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.z0 < o.z1 && o.z0 < self.z1
    }
    pub(crate) fn contains(&self, o: &Rect) -> bool {
        o.x0 >= self.x0 && o.x1 <= self.x1 && o.z0 >= self.z0 && o.z1 <= self.z1
    }
    pub(crate) fn aabb(&self, y0: f32, y1: f32) -> Aabb {
        Aabb::from_corners(Vec3::new(self.x0, y0, self.z0), Vec3::new(self.x1, y1, self.z1))
    }
}

/// A side of a room. North is the wall at the room's smallest z; a piece standing
/// against it faces +Z.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Side {
    North,
    South,
    West,
    East,
}

impl Side {
    pub(crate) const ALL: [Side; 4] = [Side::North, Side::South, Side::West, Side::East];

    /// Quarter turns that make a piece's front (+Z) face into the room from this wall.
    pub(crate) fn turns(self) -> u8 {
        match self {
            Side::North => 0,
            Side::West => 1,
            Side::South => 2,
            Side::East => 3,
        }
    }
    pub(crate) fn opposite(self) -> Side {
        match self {
            Side::North => Side::South,
            Side::South => Side::North,
            Side::West => Side::East,
            Side::East => Side::West,
        }
    }
    /// True for walls that run along x (their position along the wall is x).
    pub(crate) fn along_x(self) -> bool {
        matches!(self, Side::North | Side::South)
    }
    /// Unit vector from the wall into the room, on the floor plane (x, z).
    pub(crate) fn inward(self) -> Vec2 {
        match self {
            Side::North => Vec2::new(0.0, 1.0),
            Side::South => Vec2::new(0.0, -1.0),
            Side::West => Vec2::new(1.0, 0.0),
            Side::East => Vec2::new(-1.0, 0.0),
        }
    }
}

/// What a room is for; decides floor, paint and furniture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RoomKind {
    Living,
    Kitchen,
    Bedroom,
    Hall,
    Study,
    OpenOffice,
    Meeting,
    Lounge,
}

impl RoomKind {
    pub(crate) fn name(self) -> &'static str {
        match self {
            RoomKind::Living => "living room",
            RoomKind::Kitchen => "kitchen",
            RoomKind::Bedroom => "bedroom",
            RoomKind::Hall => "hallway",
            RoomKind::Study => "study",
            RoomKind::OpenOffice => "open office",
            RoomKind::Meeting => "meeting room",
            RoomKind::Lounge => "lounge",
        }
    }
}

/// What fills an opening in a wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum OpeningKind {
    /// An open doorway between rooms `a` and `b` (indices into the plan's rooms).
    Doorway { a: usize, b: usize },
    /// A closed door (entrance).
    Door,
    /// A window.
    Window,
}

/// A hole in the wall on line `along_x ? z = line : x = line`, from `u0` to `u1` along
/// the wall and `v0` to `v1` in height (meters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Opening {
    pub along_x: bool,
    pub line: f32,
    pub u0: f32,
    pub u1: f32,
    pub v0: f32,
    pub v1: f32,
    pub kind: OpeningKind,
}

/// A room of a plan: its cell (to the wall center lines) and interior (to the wall faces).
#[derive(Clone, Debug)]
pub(crate) struct Room {
    pub kind: RoomKind,
    pub cell: Rect,
    pub interior: Rect,
}

/// A whole floor plan: rooms, openings and the ceiling height.
#[derive(Clone, Debug)]
pub(crate) struct Plan {
    pub outer: Rect,
    pub height: f32,
    pub rooms: Vec<Room>,
    pub openings: Vec<Opening>,
}

fn near(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-4
}

impl Plan {
    /// A plan of `cells` (rooms to the wall center lines) inside `outer`.
    pub(crate) fn new(outer: Rect, height: f32, cells: Vec<(RoomKind, Rect)>) -> Self {
        let rooms = cells
            .into_iter()
            .map(|(kind, cell)| {
                let t = |line: f32, edge: f32| if near(line, edge) { EXTERIOR_WALL * 0.5 } else { INTERIOR_WALL * 0.5 };
                let interior = Rect::new(cell.x0 + t(cell.x0, outer.x0), cell.z0 + t(cell.z0, outer.z0), cell.x1 - t(cell.x1, outer.x1), cell.z1 - t(cell.z1, outer.z1));
                Room { kind, cell, interior }
            })
            .collect();
        Self { outer, height, rooms, openings: Vec::new() }
    }

    /// True when `side` of room `r` is on the outer boundary.
    pub(crate) fn is_exterior(&self, r: usize, side: Side) -> bool {
        let (c, o) = (self.rooms[r].cell, self.outer);
        match side {
            Side::North => near(c.z0, o.z0),
            Side::South => near(c.z1, o.z1),
            Side::West => near(c.x0, o.x0),
            Side::East => near(c.x1, o.x1),
        }
    }

    /// The wall line of `side` of room `r` (z for North/South, x for West/East).
    pub(crate) fn line(&self, r: usize, side: Side) -> f32 {
        let c = self.rooms[r].cell;
        match side {
            Side::North => c.z0,
            Side::South => c.z1,
            Side::West => c.x0,
            Side::East => c.x1,
        }
    }

    /// The interior extent of room `r` along `side`'s wall.
    pub(crate) fn span(&self, r: usize, side: Side) -> (f32, f32) {
        let i = self.rooms[r].interior;
        if side.along_x() { (i.x0, i.x1) } else { (i.z0, i.z1) }
    }

    /// Openings in `side` of room `r`.
    pub(crate) fn openings_on(&self, r: usize, side: Side) -> Vec<Opening> {
        let (a, b) = self.span(r, side);
        let line = self.line(r, side);
        self.openings.iter().copied().filter(|o| o.along_x == side.along_x() && near(o.line, line) && o.u1 > a && o.u0 < b).collect()
    }

    /// The shared wall of rooms `a` and `b`: (side of `a`, overlap of their interiors
    /// along it), when they touch.
    pub(crate) fn shared_wall(&self, a: usize, b: usize) -> Option<(Side, f32, f32)> {
        let (ca, cb) = (self.rooms[a].cell, self.rooms[b].cell);
        for side in Side::ALL {
            let touching = match side {
                Side::North => near(ca.z0, cb.z1),
                Side::South => near(ca.z1, cb.z0),
                Side::West => near(ca.x0, cb.x1),
                Side::East => near(ca.x1, cb.x0),
            };
            if touching {
                let (a0, a1) = self.span(a, side);
                let (b0, b1) = self.span(b, side);
                let (lo, hi) = (a0.max(b0), a1.min(b1));
                if hi > lo {
                    return Some((side, lo, hi));
                }
            }
        }
        None
    }

    /// True when an opening from `u0` to `u1` on `side` of room `r` keeps `gap` meters
    /// from the other openings there.
    pub(crate) fn is_free(&self, r: usize, side: Side, u0: f32, u1: f32, gap: f32) -> bool {
        self.openings_on(r, side).iter().all(|o| u1 + gap <= o.u0 || u0 >= o.u1 + gap)
    }

    /// Cuts a doorway between rooms `a` and `b` if their shared wall is long enough.
    pub(crate) fn add_doorway(&mut self, rng: &mut SplitMix64, a: usize, b: usize) -> bool {
        let Some((side, lo, hi)) = self.shared_wall(a, b) else { return false };
        let margin = 0.15 + CASING;
        let (c0, c1) = (lo + margin + DOOR_WIDTH * 0.5, hi - margin - DOOR_WIDTH * 0.5);
        if c1 < c0 {
            return false;
        }
        let c = rng.range(c0, c1);
        let line = self.line(a, side);
        self.openings.push(Opening { along_x: side.along_x(), line, u0: c - DOOR_WIDTH * 0.5, u1: c + DOOR_WIDTH * 0.5, v0: 0.0, v1: DOOR_HEIGHT, kind: OpeningKind::Doorway { a, b } });
        true
    }

    /// Puts a closed door in an exterior `side` of room `r`.
    pub(crate) fn add_entrance(&mut self, rng: &mut SplitMix64, r: usize, side: Side) -> bool {
        let (lo, hi) = self.span(r, side);
        let margin = 0.2 + CASING;
        let (c0, c1) = (lo + margin + DOOR_WIDTH * 0.5, hi - margin - DOOR_WIDTH * 0.5);
        if c1 < c0 {
            return false;
        }
        let c = rng.range(c0, c1);
        if !self.is_free(r, side, c - DOOR_WIDTH * 0.5 - CASING, c + DOOR_WIDTH * 0.5 + CASING, 0.2) {
            return false;
        }
        let line = self.line(r, side);
        self.openings.push(Opening { along_x: side.along_x(), line, u0: c - DOOR_WIDTH * 0.5, u1: c + DOOR_WIDTH * 0.5, v0: 0.0, v1: DOOR_HEIGHT, kind: OpeningKind::Door });
        true
    }

    /// Adds up to `count` windows `width` wide, evenly spread over an exterior `side` of
    /// room `r`, sill at `sill` and head at `head` meters; skips any that would crowd
    /// another opening.
    pub(crate) fn add_windows(&mut self, r: usize, side: Side, count: u32, width: f32, sill: f32, head: f32) {
        let (lo, hi) = self.span(r, side);
        let (lo, hi) = (lo + 0.3, hi - 0.3);
        let len = hi - lo;
        let count = count.min((len / (width + 0.4)).floor() as u32);
        let line = self.line(r, side);
        for i in 0..count {
            let c = lo + len * (i as f32 + 0.5) / count as f32;
            let (u0, u1) = (c - width * 0.5, c + width * 0.5);
            if self.is_free(r, side, u0, u1, 0.3) {
                self.openings.push(Opening { along_x: side.along_x(), line, u0, u1, v0: sill, v1: head, kind: OpeningKind::Window });
            }
        }
    }
}

/// Paint (linear RGB) for the walls of a room kind, varied by the seed.
fn wall_paint(kind: RoomKind, rng: &mut SplitMix64) -> [f32; 3] {
    let options: &[[f32; 3]] = match kind {
        RoomKind::Living | RoomKind::Lounge => &[[0.78, 0.74, 0.66], [0.55, 0.62, 0.6], [0.8, 0.78, 0.75], [0.62, 0.5, 0.42]],
        RoomKind::Kitchen => &[[0.85, 0.85, 0.82], [0.7, 0.76, 0.7], [0.82, 0.75, 0.6]],
        RoomKind::Bedroom => &[[0.6, 0.66, 0.74], [0.78, 0.7, 0.68], [0.72, 0.74, 0.66], [0.85, 0.83, 0.8]],
        RoomKind::Hall | RoomKind::Study => &[[0.82, 0.8, 0.76], [0.7, 0.68, 0.62], [0.6, 0.58, 0.56]],
        RoomKind::OpenOffice | RoomKind::Meeting => &[[0.86, 0.86, 0.86], [0.78, 0.8, 0.82], [0.5, 0.56, 0.62]],
    };
    rng.pick(options).unwrap_or([0.8, 0.8, 0.8])
}

/// A wall box spanning `u0..u1` along the wall, `y0..y1`, `n0..n1` across it.
// Three ranges and the texture repeat: grouping them would only rename the numbers.
#[allow(clippy::too_many_arguments)]
fn wall_box(along_x: bool, u0: f32, u1: f32, y0: f32, y1: f32, n0: f32, n1: f32, rep: f32) -> MeshData {
    if along_x {
        cuboid(Vec3::new(u0, y0, n0.min(n1)), Vec3::new(u1, y1, n0.max(n1)), rep)
    } else {
        cuboid(Vec3::new(n0.min(n1), y0, u0), Vec3::new(n0.max(n1), y1, u1), rep)
    }
}

/// Wall panels covering `u0..u1` × `0..height` except the openings, `n0..n1` thick.
fn panels(along_x: bool, u0: f32, u1: f32, height: f32, n0: f32, n1: f32, openings: &[Opening]) -> MeshData {
    let mut cuts: Vec<f32> = vec![u0, u1];
    for o in openings {
        cuts.push(o.u0.clamp(u0, u1));
        cuts.push(o.u1.clamp(u0, u1));
    }
    cuts.sort_by(f32::total_cmp);
    cuts.dedup_by(|a, b| near(*a, *b));
    let mut m = MeshData::default();
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b - a < 1e-4 {
            continue;
        }
        let mid = (a + b) * 0.5;
        match openings.iter().find(|o| o.u0 < mid && mid < o.u1) {
            None => m.append(&wall_box(along_x, a, b, 0.0, height, n0, n1, repeat::PLASTER)),
            Some(o) => {
                if o.v0 > 1e-4 {
                    m.append(&wall_box(along_x, a, b, 0.0, o.v0, n0, n1, repeat::PLASTER));
                }
                if o.v1 < height - 1e-4 {
                    m.append(&wall_box(along_x, a, b, o.v1, height, n0, n1, repeat::PLASTER));
                }
            }
        }
    }
    m
}

/// Builds walls, floors, ceilings, windows and doors of `plan` into `b`.
pub(crate) fn build_architecture(b: &mut SceneBuilder, rng: &mut SplitMix64, plan: &Plan) {
    let h = plan.height;
    let tx = b.tex;
    for (r, room) in plan.rooms.iter().enumerate() {
        let paint = two_sided(textured(tx.plaster, wall_paint(room.kind, rng)));
        for side in Side::ALL {
            let line = plan.line(r, side);
            let half = if plan.is_exterior(r, side) { EXTERIOR_WALL * 0.5 } else { INTERIOR_WALL * 0.5 };
            let face = line + if matches!(side, Side::North | Side::West) { half } else { -half };
            let c = room.cell;
            let (u0, u1) = if side.along_x() { (c.x0, c.x1) } else { (c.z0, c.z1) };
            let data = panels(side.along_x(), u0, u1, h, line, face, &plan.openings_on(r, side));
            let id = b.object_id();
            b.push(&format!("{} wall {:?}", room.kind.name(), side), "wall", id, data, paint.clone());
        }
        let floor = match room.kind {
            RoomKind::Kitchen => textured(tx.tiles, rng.pick(&[[0.85, 0.84, 0.8], [0.5, 0.5, 0.52], [0.75, 0.62, 0.5]]).unwrap_or([0.8; 3])),
            RoomKind::OpenOffice | RoomKind::Meeting => textured(tx.fabric, rng.pick(&[[0.2, 0.22, 0.25], [0.3, 0.28, 0.25], [0.15, 0.2, 0.28]]).unwrap_or([0.3; 3])),
            RoomKind::Hall => textured(tx.tiles, rng.pick(&[[0.6, 0.58, 0.55], [0.35, 0.33, 0.32]]).unwrap_or([0.5; 3])),
            _ => textured(tx.planks, rng.pick(&[[1.0, 1.0, 1.0], [0.7, 0.6, 0.5], [1.0, 0.95, 0.85]]).unwrap_or([1.0; 3])),
        };
        let c = room.cell;
        let rep = match room.kind {
            RoomKind::Kitchen | RoomKind::Hall => repeat::TILES,
            RoomKind::OpenOffice | RoomKind::Meeting => repeat::FABRIC * 2.0,
            _ => repeat::PLANKS,
        };
        let id = b.object_id();
        b.push(&format!("{} floor", room.kind.name()), "floor", id, cuboid(Vec3::new(c.x0, -0.05, c.z0), Vec3::new(c.x1, 0.0, c.z1), rep), two_sided(floor));
        let id = b.object_id();
        let ceiling = two_sided(textured(tx.plaster, [0.9, 0.9, 0.88]));
        b.push(&format!("{} ceiling", room.kind.name()), "ceiling", id, cuboid(Vec3::new(c.x0, h, c.z0), Vec3::new(c.x1, h + 0.05, c.z1), repeat::PLASTER), ceiling);
    }
    build_facade(b, plan);
    for o in &plan.openings {
        match o.kind {
            OpeningKind::Window => build_window(b, plan, o),
            OpeningKind::Doorway { .. } => build_casing(b, plan, o, false, rng),
            OpeningKind::Door => build_casing(b, plan, o, true, rng),
        }
    }
}

/// The outer halves of the exterior walls.
fn build_facade(b: &mut SceneBuilder, plan: &Plan) {
    let o = plan.outer;
    let t = EXTERIOR_WALL * 0.5;
    let facade = two_sided(textured(b.tex.plaster, [0.55, 0.52, 0.48]));
    let sides = [(true, o.z0, o.z0 - t, o.x0 - t, o.x1 + t), (true, o.z1, o.z1 + t, o.x0 - t, o.x1 + t), (false, o.x0, o.x0 - t, o.z0 - t, o.z1 + t), (false, o.x1, o.x1 + t, o.z0 - t, o.z1 + t)];
    for (along_x, line, outer, u0, u1) in sides {
        let ops: Vec<Opening> = plan.openings.iter().copied().filter(|p| p.along_x == along_x && near(p.line, line)).collect();
        let id = b.object_id();
        b.push("facade", "wall", id, panels(along_x, u0, u1, plan.height + 0.05, line, outer, &ops), facade.clone());
    }
}

/// The half thickness of the wall an opening is in.
fn wall_half(plan: &Plan, o: &Opening) -> f32 {
    let exterior = if o.along_x { near(o.line, plan.outer.z0) || near(o.line, plan.outer.z1) } else { near(o.line, plan.outer.x0) || near(o.line, plan.outer.x1) };
    if exterior { EXTERIOR_WALL * 0.5 } else { INTERIOR_WALL * 0.5 }
}

/// Frame, mullion, glazing (glowing with daylight) and an inside sill.
fn build_window(b: &mut SceneBuilder, plan: &Plan, o: &Opening) {
    let t = wall_half(plan, o);
    let (n0, n1) = (o.line - t, o.line + t);
    let f = 0.05;
    let mut frame = MeshData::default();
    frame.append(&wall_box(o.along_x, o.u0, o.u0 + f, o.v0, o.v1, n0 + 0.04, n1 - 0.04, 1.0));
    frame.append(&wall_box(o.along_x, o.u1 - f, o.u1, o.v0, o.v1, n0 + 0.04, n1 - 0.04, 1.0));
    frame.append(&wall_box(o.along_x, o.u0 + f, o.u1 - f, o.v1 - f, o.v1, n0 + 0.04, n1 - 0.04, 1.0));
    frame.append(&wall_box(o.along_x, o.u0 + f, o.u1 - f, o.v0, o.v0 + f, n0 + 0.04, n1 - 0.04, 1.0));
    if o.u1 - o.u0 > 1.1 {
        let c = (o.u0 + o.u1) * 0.5;
        frame.append(&wall_box(o.along_x, c - 0.025, c + 0.025, o.v0 + f, o.v1 - f, o.line - 0.03, o.line + 0.03, 1.0));
    }
    // Sills on both faces, 5 cm proud of the wall.
    frame.append(&wall_box(o.along_x, o.u0 - 0.05, o.u1 + 0.05, o.v0 - 0.03, o.v0, n0 - 0.05, n1 + 0.05, 1.0));
    let id = b.object_id();
    b.push("window frame", "window", id, frame, plain([0.85, 0.85, 0.83]));
    let glass = wall_box(o.along_x, o.u0 + f, o.u1 - f, o.v0 + f, o.v1 - f, o.line - 0.005, o.line + 0.005, 1.0);
    b.push("window glass", "window", id, glass, glowing([0.6, 0.7, 0.8], [0.85, 0.92, 1.0]));
}

/// Casings on both faces around a doorway; with `closed`, also a door leaf and handles.
fn build_casing(b: &mut SceneBuilder, plan: &Plan, o: &Opening, closed: bool, rng: &mut SplitMix64) {
    let t = wall_half(plan, o);
    let mut trim = MeshData::default();
    for (face, out) in [(o.line - t, o.line - t - 0.015), (o.line + t, o.line + t + 0.015)] {
        trim.append(&wall_box(o.along_x, o.u0 - CASING, o.u0, 0.0, o.v1 + CASING, face, out, 1.0));
        trim.append(&wall_box(o.along_x, o.u1, o.u1 + CASING, 0.0, o.v1 + CASING, face, out, 1.0));
        trim.append(&wall_box(o.along_x, o.u0, o.u1, o.v1, o.v1 + CASING, face, out, 1.0));
    }
    let id = b.object_id();
    b.push("door casing", "door", id, trim, plain([0.82, 0.82, 0.8]));
    if closed {
        let leaf_color = rng.pick(&[[0.8, 0.8, 0.78], [0.35, 0.22, 0.14], [0.15, 0.2, 0.25]]).unwrap_or([0.8; 3]);
        let leaf = wall_box(o.along_x, o.u0 + 0.003, o.u1 - 0.003, 0.005, o.v1 - 0.003, o.line - 0.02, o.line + 0.02, repeat::WOOD);
        b.push("door leaf", "door", id, leaf, textured(b.tex.wood, leaf_color));
        let hu = o.u1 - 0.09;
        // The leaf sits mid-wall; the handles reach past both wall faces.
        let mut handle = wall_box(o.along_x, hu - 0.1, hu + 0.01, 1.0, 1.025, o.line - t - 0.06, o.line - t - 0.035, 1.0);
        handle.append(&wall_box(o.along_x, hu - 0.1, hu + 0.01, 1.0, 1.025, o.line + t + 0.035, o.line + t + 0.06, 1.0));
        handle.append(&wall_box(o.along_x, hu - 0.005, hu + 0.015, 0.99, 1.035, o.line - t - 0.035, o.line + t + 0.035, 1.0));
        b.push("door handle", "door", id, handle, plain([0.5, 0.5, 0.5]));
    }
}
