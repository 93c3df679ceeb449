//! Furnishing a room: pieces placed against walls, in corners, around tables and on
//! walls, keeping doorways clear, tall pieces out of windows and everything inside the
//! room. Each room kind has its own arrangement (one function per kind, which is why the
//! file runs past 600 lines: splitting the kinds apart would scatter the shared
//! placement rules).

use glam::{Vec2, Vec3};

use super::builder::SceneBuilder;
use super::materials::{plain, textured};
use super::furniture::{self as f, Piece};
use super::layout::{OpeningKind, Plan, Rect, RoomKind, Side};
use super::rng::SplitMix64;
use super::shapes::Placement;

/// Clearance kept in front of a door, meters.
const DOOR_CLEARANCE: f32 = 1.0;
/// Gap between a piece's back and the wall, meters.
const WALL_GAP: f32 = 0.03;
/// Pieces taller than this stay out of the corner the start pose looks from.
const CAMERA_CORNER_MAX_HEIGHT: f32 = 1.3;

/// One room being furnished.
pub(crate) struct Furnisher<'a> {
    b: &'a mut SceneBuilder,
    rng: &'a mut SplitMix64,
    height: f32,
    interior: Rect,
    placed: Vec<Rect>,
    keep_clear: Vec<Rect>,
    low_only: Vec<(Rect, f32)>,
    /// Used wall areas: side, u0, u1, y0, y1.
    wall_spans: Vec<(Side, f32, f32, f32, f32)>,
}

impl<'a> Furnisher<'a> {
    /// Prepares room `r` of `plan`, keeping the corner `camera` (signs of x and z: false
    /// for the low end) free of tall pieces for the start pose.
    pub(crate) fn new(b: &'a mut SceneBuilder, rng: &'a mut SplitMix64, plan: &Plan, r: usize, camera: (bool, bool)) -> Self {
        let interior = plan.rooms[r].interior;
        let mut fu = Self { b, rng, height: plan.height, interior, placed: Vec::new(), keep_clear: Vec::new(), low_only: Vec::new(), wall_spans: Vec::new() };
        for side in Side::ALL {
            for o in plan.openings_on(r, side) {
                match o.kind {
                    OpeningKind::Window => {
                        fu.low_only.push((fu.strip(side, o.u0 - 0.1, o.u1 + 0.1, 0.35), o.v0 - 0.04));
                        fu.wall_spans.push((side, o.u0 - 0.1, o.u1 + 0.1, o.v0 - 0.1, o.v1 + 0.05));
                    }
                    OpeningKind::Door | OpeningKind::Doorway { .. } => {
                        fu.keep_clear.push(fu.strip(side, o.u0 - 0.2, o.u1 + 0.2, DOOR_CLEARANCE));
                        fu.wall_spans.push((side, o.u0 - 0.15, o.u1 + 0.15, 0.0, o.v1 + 0.15));
                    }
                }
            }
        }
        let i = interior;
        // The start pose looks from this corner: nothing stands right under it, and
        // nothing tall near it, so its view opens onto the room.
        let near = 0.9f32.min(i.width().min(i.depth()) * 0.3);
        let cx = if camera.0 { i.x1 - near } else { i.x0 };
        let cz = if camera.1 { i.z1 - near } else { i.z0 };
        fu.keep_clear.push(Rect::new(cx, cz, cx + near, cz + near));
        let cx = if camera.0 { i.x1 - 1.4 } else { i.x0 };
        let cz = if camera.1 { i.z1 - 1.4 } else { i.z0 };
        fu.low_only.push((Rect::new(cx, cz, cx + 1.4, cz + 1.4), CAMERA_CORNER_MAX_HEIGHT));
        fu
    }

    /// The strip of floor along `side` from `u0` to `u1`, `depth` meters into the room.
    fn strip(&self, side: Side, u0: f32, u1: f32, depth: f32) -> Rect {
        let i = self.interior;
        match side {
            Side::North => Rect::new(u0, i.z0, u1, i.z0 + depth),
            Side::South => Rect::new(u0, i.z1 - depth, u1, i.z1),
            Side::West => Rect::new(i.x0, u0, i.x0 + depth, u1),
            Side::East => Rect::new(i.x1 - depth, u0, i.x1, u1),
        }
    }

    fn span(&self, side: Side) -> (f32, f32) {
        if side.along_x() { (self.interior.x0, self.interior.x1) } else { (self.interior.z0, self.interior.z1) }
    }

    /// True when a footprint `rect` of a piece `height` tall may stand here.
    fn fits(&self, rect: &Rect, height: f32) -> bool {
        self.interior.contains(rect)
            && !self.keep_clear.iter().any(|k| k.overlaps(rect))
            && !self.low_only.iter().any(|(l, max)| height > *max && l.overlaps(rect))
            && !self.placed.iter().any(|p| p.grown(0.01).overlaps(rect))
    }

    /// The world footprint of `piece` centered at `c` with `turns` quarter turns.
    fn footprint(piece: &Piece, c: Vec2, turns: u8) -> Rect {
        let half = if turns.is_multiple_of(2) { piece.half } else { Vec2::new(piece.half.y, piece.half.x) };
        Rect::around(c, half)
    }

    fn commit(&mut self, piece: &Piece, c: Vec2, turns: u8, blocks_floor: bool) -> u32 {
        let rect = Self::footprint(piece, c, turns);
        let id = self.b.add_piece(piece, Placement::new(Vec3::new(c.x, 0.0, c.y), turns));
        if blocks_floor {
            self.placed.push(rect);
            let i = self.interior;
            for (side, d, u0, u1) in [
                (Side::North, rect.z0 - i.z0, rect.x0, rect.x1),
                (Side::South, i.z1 - rect.z1, rect.x0, rect.x1),
                (Side::West, rect.x0 - i.x0, rect.z0, rect.z1),
                (Side::East, i.x1 - rect.x1, rect.z0, rect.z1),
            ] {
                if d < 0.15 {
                    self.wall_spans.push((side, u0, u1, 0.0, piece.height));
                }
            }
        }
        id
    }

    /// Places `piece` at `c` with `turns` if it fits.
    pub(crate) fn at(&mut self, piece: &Piece, c: Vec2, turns: u8) -> bool {
        if self.fits(&Self::footprint(piece, c, turns), piece.height) {
            self.commit(piece, c, turns, true);
            true
        } else {
            false
        }
    }

    /// Where `piece` stands with its back `gap` from `side`'s wall at `u` along it.
    fn wall_spot(&self, piece: &Piece, side: Side, u: f32, gap: f32) -> Vec2 {
        let d = gap + piece.half.y;
        let i = self.interior;
        match side {
            Side::North => Vec2::new(u, i.z0 + d),
            Side::South => Vec2::new(u, i.z1 - d),
            Side::West => Vec2::new(i.x0 + d, u),
            Side::East => Vec2::new(i.x1 - d, u),
        }
    }

    /// Places `piece` against `side` at `u` if it fits.
    pub(crate) fn on_wall_at(&mut self, piece: &Piece, side: Side, u: f32) -> Option<Vec2> {
        let c = self.wall_spot(piece, side, u, WALL_GAP);
        self.at(piece, c, side.turns()).then_some(c)
    }

    /// Places `piece` against one of `sides` at a random free spot.
    pub(crate) fn against_wall(&mut self, piece: &Piece, sides: &[Side], tries: u32) -> Option<(Side, f32)> {
        for _ in 0..tries {
            let side = self.rng.pick(sides)?;
            let (a, b) = self.span(side);
            let (lo, hi) = (a + piece.half.x + 0.02, b - piece.half.x - 0.02);
            if hi < lo {
                continue;
            }
            let u = self.rng.range(lo, hi);
            if self.on_wall_at(piece, side, u).is_some() {
                return Some((side, u));
            }
        }
        None
    }

    /// Places `piece` in a free corner.
    pub(crate) fn corner(&mut self, piece: &Piece) -> bool {
        let mut corners = [(false, false), (false, true), (true, false), (true, true)];
        self.rng.shuffle(&mut corners);
        let i = self.interior;
        let (hx, hz) = (piece.half.x, piece.half.y);
        corners.iter().any(|&(sx, sz)| {
            let c = Vec2::new(if sx { i.x1 - hx - 0.05 } else { i.x0 + hx + 0.05 }, if sz { i.z1 - hz - 0.05 } else { i.z0 + hz + 0.05 });
            self.at(piece, c, 0)
        })
    }

    /// Places `piece` in a free corner, else against any wall.
    pub(crate) fn corner_or_wall(&mut self, piece: &Piece) -> bool {
        self.corner(piece) || self.against_wall(piece, &Side::ALL, 40).is_some()
    }

    /// Places `piece` anywhere free (random position and quarter turn).
    pub(crate) fn anywhere(&mut self, piece: &Piece, tries: u32) -> Option<Vec2> {
        let i = self.interior;
        for _ in 0..tries {
            let turns = self.rng.below(4) as u8;
            let c = Vec2::new(self.rng.range(i.x0, i.x1), self.rng.range(i.z0, i.z1));
            if self.at(piece, c, turns) {
                return Some(c);
            }
        }
        None
    }

    /// A rug centered at `c`, shrunk to stay in the room; it blocks nothing.
    pub(crate) fn rug(&mut self, c: Vec2, w: f32, d: f32, turns: u8) {
        let i = self.interior.grown(-0.05);
        let (hw, hd) = if turns.is_multiple_of(2) { (w * 0.5, d * 0.5) } else { (d * 0.5, w * 0.5) };
        let r = Rect::new((c.x - hw).max(i.x0), (c.y - hd).max(i.z0), (c.x + hw).min(i.x1), (c.y + hd).min(i.z1));
        if r.width() < 0.6 || r.depth() < 0.6 {
            return;
        }
        let (w, d) = if turns.is_multiple_of(2) { (r.width(), r.depth()) } else { (r.depth(), r.width()) };
        let piece = f::rug(&self.b.tex, self.rng, w, d);
        self.commit(&piece, r.center(), turns, false);
    }

    /// Hangs a picture-like piece (its back at −Z on the wall) on one of `sides`, at a
    /// free part of the wall; `u` fixes the position along the wall when given.
    pub(crate) fn hang(&mut self, piece: &Piece, sides: &[Side], u: Option<f32>, tries: u32) -> bool {
        let y0 = piece.parts.iter().flat_map(|p| p.data.positions.iter().map(|q| q.y)).fold(f32::INFINITY, f32::min);
        for _ in 0..tries {
            let Some(side) = self.rng.pick(sides) else { return false };
            let (a, b) = self.span(side);
            let (lo, hi) = (a + piece.half.x + 0.25, b - piece.half.x - 0.25);
            if hi < lo {
                continue;
            }
            let u = u.unwrap_or_else(|| self.rng.range(lo, hi));
            if u < lo || u > hi {
                return false;
            }
            let (u0, u1) = (u - piece.half.x, u + piece.half.x);
            let clash = self.wall_spans.iter().any(|&(s, a0, a1, b0, b1)| s == side && u0 < a1 + 0.1 && a0 < u1 + 0.1 && y0 < b1 + 0.05 && b0 < piece.height + 0.05);
            if clash {
                continue;
            }
            let c = self.wall_spot(piece, side, u, 0.0);
            self.commit(piece, c, side.turns(), false);
            self.wall_spans.push((side, u0, u1, y0, piece.height));
            return true;
        }
        false
    }

    /// A ceiling-mounted light at `c`.
    pub(crate) fn ceiling_light(&mut self, piece: &Piece, c: Vec2) {
        self.commit(piece, c, 0, false);
    }

    /// A table with chairs around it, somewhere free; chairs face the table.
    pub(crate) fn dining_set(&mut self, table: &Piece, chair: &Piece, per_side: u32, ends: bool, tries: u32) -> Option<Vec2> {
        let i = self.interior;
        for _ in 0..tries {
            let turns = self.rng.below(2) as u8;
            let half = if turns == 0 { table.half } else { Vec2::new(table.half.y, table.half.x) };
            let reach = 2.0 * chair.half.y + 0.06;
            let ghalf = half + Vec2::new(if ends || turns == 1 { reach } else { 0.05 }, if ends || turns == 0 { reach } else { 0.05 });
            let (lo_x, hi_x, lo_z, hi_z) = (i.x0 + ghalf.x, i.x1 - ghalf.x, i.z0 + ghalf.y, i.z1 - ghalf.y);
            if hi_x < lo_x || hi_z < lo_z {
                return None;
            }
            let c = Vec2::new(self.rng.range(lo_x, hi_x), self.rng.range(lo_z, hi_z));
            if !self.fits(&Rect::around(c, ghalf), table.height.max(chair.height)) {
                continue;
            }
            self.commit(table, c, turns, true);
            // Long sides of the table; chairs on them face inward.
            let (long, across) = (table.half.x, table.half.y);
            let n = per_side.max(1);
            let off = across + chair.half.y + 0.02;
            for k in 0..n {
                let t = -long + 2.0 * long * (k as f32 + 0.5) / n as f32;
                for (dir, face) in [(1.0f32, 2u8), (-1.0, 0)] {
                    let local = Vec2::new(t, dir * off);
                    let (p, turn) = if turns == 0 { (local, face) } else { (Vec2::new(local.y, -local.x), (face + 1) % 4) };
                    self.at(chair, c + p, turn);
                }
            }
            if ends {
                for (dir, face) in [(1.0f32, 3u8), (-1.0, 1)] {
                    let local = Vec2::new(dir * (long + chair.half.y + 0.02), 0.0);
                    let (p, turn) = if turns == 0 { (local, face) } else { (Vec2::new(local.y, -local.x), (face + 1) % 4) };
                    self.at(chair, c + p, turn);
                }
            }
            return Some(c);
        }
        None
    }

    /// Room-size-dependent small random picture.
    fn picture(&mut self, big: bool) -> Piece {
        let (w, h) = if big { (self.rng.range(0.9, 1.3), self.rng.range(0.6, 0.8)) } else { (self.rng.range(0.4, 0.7), self.rng.range(0.5, 0.7)) };
        let y0 = if big { 1.3 } else { 1.35 } ;
        f::picture(&self.b.tex, self.rng, w, h, y0)
    }

    fn all_sides(&self) -> [Side; 4] {
        Side::ALL
    }

    fn ceiling_lights(&mut self, count_x: u32, count_z: u32) {
        let i = self.interior;
        for a in 0..count_x {
            for b in 0..count_z {
                let c = Vec2::new(i.x0 + i.width() * (a as f32 + 0.5) / count_x as f32, i.z0 + i.depth() * (b as f32 + 0.5) / count_z as f32);
                let light = f::ceiling_light(self.height);
                self.ceiling_light(&light, c);
            }
        }
    }

    /// Sofa facing a TV unit across a coffee table on a rug, an armchair beside it, a
    /// floor lamp at its end.
    fn seating_group(&mut self, seats: u32) -> Option<Side> {
        let tx = self.b.tex;
        let sofa = f::sofa(&tx, self.rng, seats);
        let coffee = f::table(&tx, self.rng, "coffee table", "table", 1.1, 0.6, 0.42);
        let sides = self.all_sides();
        // Sofa and coffee table go together: try spots until both fit.
        let mut spot = None;
        for _ in 0..80 {
            let Some(side) = self.rng.pick(&sides) else { break };
            let (a, b) = self.span(side);
            let (lo, hi) = (a + sofa.half.x + 0.02, b - sofa.half.x - 0.02);
            if hi < lo {
                continue;
            }
            let u = self.rng.range(lo, hi);
            let sofa_c = self.wall_spot(&sofa, side, u, WALL_GAP);
            let table_c = sofa_c + side.inward() * (sofa.half.y + 0.4 + coffee.half.y);
            let t = side.turns();
            if self.fits(&Self::footprint(&sofa, sofa_c, t), sofa.height) && self.fits(&Self::footprint(&coffee, table_c, t), coffee.height) {
                spot = Some((side, u, sofa_c, table_c));
                break;
            }
        }
        let Some((side, u, sofa_c, table_c)) = spot else {
            self.against_wall(&sofa, &sides, 60);
            self.anywhere(&coffee, 60);
            return None;
        };
        let inward = side.inward();
        self.rug(table_c - inward * 0.2, 2.4, 1.8, side.turns());
        self.commit(&sofa, sofa_c, side.turns(), true);
        let has_table = self.at(&coffee, table_c, side.turns());
        let tv = f::tv_unit(&tx, self.rng);
        if self.on_wall_at(&tv, side.opposite(), u).is_none() {
            let other = side.opposite();
            self.against_wall(&tv, &[other], 20);
        }
        if has_table {
            let arm = f::sofa(&tx, self.rng, 1);
            let across = Vec2::new(inward.y, -inward.x);
            for s in [1.0f32, -1.0] {
                let c = table_c + across * s * (coffee.half.x + 0.3 + arm.half.y);
                // Face the table: the chair's front points back along -s * across.
                let want = -across * s;
                let turns = [0u8, 1, 2, 3].into_iter().find(|&t| {
                    let f = Placement::new(Vec3::ZERO, t).rotate(Vec3::Z);
                    Vec2::new(f.x, f.z).dot(want) > 0.5
                }).unwrap_or(0);
                if self.at(&arm, c, turns) {
                    break;
                }
            }
        }
        let lamp = f::floor_lamp();
        let along = if side.along_x() { Vec2::X } else { Vec2::Y };
        for s in [1.0f32, -1.0] {
            let c = sofa_c + along * s * (sofa.half.x + lamp.half.x + 0.08) - inward * (sofa.half.y - lamp.half.y);
            if self.at(&lamp, c, 0) {
                break;
            }
        }
        let pic = self.picture(true);
        self.hang(&pic, &[side], Some(u), 1);
        Some(side)
    }

    /// Furnishes the room as a `kind`.
    pub(crate) fn furnish(&mut self, kind: RoomKind) {
        let tx = self.b.tex;
        let sides = self.all_sides();
        match kind {
            RoomKind::Living | RoomKind::Lounge => {
                self.ceiling_lights(1, 1);
                self.seating_group(if kind == RoomKind::Lounge { 2 } else { 3 });
                let (w, h) = (self.rng.range(0.8, 1.0), self.rng.range(1.8, 2.1));
                // Tall if a wall allows, else low enough to stand under a window.
                for height in [h, 1.2, 0.85] {
                    let shelf = f::bookcase(&tx, self.rng, w, height);
                    if self.against_wall(&shelf, &sides, 40).is_some() {
                        break;
                    }
                }
                if self.rng.chance(0.6) {
                    let shelf = f::bookcase(&tx, self.rng, w, h);
                    self.against_wall(&shelf, &sides, 20);
                }
                if self.rng.chance(0.6) {
                    let sb = f::cabinet(&tx, self.rng, "sideboard", 1.4, 0.45, 0.8, 3);
                    self.against_wall(&sb, &sides, 30);
                }
                for h in [1.2, 0.7] {
                    let p = f::plant(self.rng, h);
                    self.corner_or_wall(&p);
                }
                for _ in 0..2 {
                    let p = self.picture(false);
                    self.hang(&p, &sides, None, 20);
                }
            }
            RoomKind::Kitchen => {
                self.kitchen();
            }
            RoomKind::Bedroom => {
                self.ceiling_lights(1, 1);
                let mattress = if self.interior.width().min(self.interior.depth()) > 3.2 { 1.6 } else { 1.4 };
                // A low headboard lets the bed stand under a window when no wall is free.
                let mut bed = f::bed(&tx, self.rng, mattress, 1.1);
                let mut at = self.against_wall(&bed, &sides, 60);
                if at.is_none() {
                    bed = f::bed(&tx, self.rng, mattress, 0.9);
                    at = self.against_wall(&bed, &sides, 60);
                }
                if let Some((side, u)) = at {
                    let bed_c = self.wall_spot(&bed, side, u, WALL_GAP);
                    let ns = f::nightstand(&tx, self.rng);
                    for s in [1.0f32, -1.0] {
                        let c = self.wall_spot(&ns, side, u + s * (bed.half.x + ns.half.x + 0.05), WALL_GAP);
                        self.at(&ns, c, side.turns());
                    }
                    self.rug(bed_c + side.inward() * (bed.half.y + 0.2), 2.2, 1.2, side.turns());
                    let pic = f::picture(&tx, self.rng, 1.2, 0.6, 1.25);
                    self.hang(&pic, &[side], Some(u), 1);
                }
                let ww = self.rng.range(1.0, 1.6);
                let wardrobe = f::cabinet(&tx, self.rng, "wardrobe", ww, 0.6, 2.1, 3);
                self.against_wall(&wardrobe, &sides, 60);
                if self.rng.chance(0.5) {
                    self.desk_with_chair(false);
                }
                let p = f::plant(self.rng, 0.9);
                self.corner_or_wall(&p);
                let p = self.picture(false);
                self.hang(&p, &sides, None, 20);
            }
            RoomKind::Hall => {
                self.ceiling_lights(1, if self.interior.depth() > 3.0 { 2 } else { 1 });
                let c = self.interior.center();
                let long_x = self.interior.width() > self.interior.depth();
                self.rug(c, 2.2_f32.min(if long_x { self.interior.width() } else { self.interior.depth() } - 0.4), 0.8, if long_x { 0 } else { 1 });
                let shoes = f::cabinet(&tx, self.rng, "shoe cabinet", 1.0, 0.35, 0.85, 2);
                self.against_wall(&shoes, &sides, 40);
                let console = f::cabinet(&tx, self.rng, "console", 0.9, 0.35, 0.8, 2);
                self.against_wall(&console, &sides, 20);
                let p = f::plant(self.rng, 1.1);
                self.corner_or_wall(&p);
                for _ in 0..2 {
                    let p = self.picture(false);
                    self.hang(&p, &sides, None, 20);
                }
            }
            RoomKind::Study => {
                self.ceiling_lights(1, 1);
                self.desk_with_chair(true);
                let shelf = f::bookcase(&tx, self.rng, 0.9, 2.0);
                self.against_wall(&shelf, &sides, 40);
                let shelf = f::bookcase(&tx, self.rng, 0.8, 1.2);
                self.against_wall(&shelf, &sides, 30);
                let p = f::plant(self.rng, 1.0);
                self.corner_or_wall(&p);
                let p = self.picture(false);
                self.hang(&p, &sides, None, 20);
            }
            RoomKind::OpenOffice => self.open_office(),
            RoomKind::Meeting => {
                let nx = (self.interior.width() / 2.4).round().max(1.0) as u32;
                let nz = (self.interior.depth() / 2.4).round().max(1.0) as u32;
                self.panel_lights(nx, nz);
                let len = (self.interior.width().max(self.interior.depth()) - 2.2).clamp(1.6, 3.0);
                let table = f::table(&tx, self.rng, "meeting table", "table", len, 1.1, 0.75);
                let chair = f::office_chair(&tx, self.rng);
                self.dining_set(&table, &chair, (len / 0.75).floor() as u32, true, 60);
                let wb = f::whiteboard(1.6);
                self.hang(&wb, &sides, None, 30);
                let p = f::plant(self.rng, 1.3);
                self.corner_or_wall(&p);
                let p = self.picture(true);
                self.hang(&p, &sides, None, 20);
            }
        }
    }

    fn panel_lights(&mut self, nx: u32, nz: u32) {
        let i = self.interior;
        for a in 0..nx {
            for b in 0..nz {
                let c = Vec2::new(i.x0 + i.width() * (a as f32 + 0.5) / nx as f32, i.z0 + i.depth() * (b as f32 + 0.5) / nz as f32);
                let light = f::panel_light(self.height);
                self.ceiling_light(&light, c);
            }
        }
    }

    /// A desk against a wall with an office chair in front of it.
    fn desk_with_chair(&mut self, wide: bool) {
        let tx = self.b.tex;
        let desk = f::desk(&tx, self.rng, if wide { 1.6 } else { 1.2 });
        let chair = f::office_chair(&tx, self.rng);
        let sides = self.all_sides();
        for _ in 0..40 {
            let Some(side) = self.rng.pick(&sides) else { return };
            let (a, b) = self.span(side);
            let (lo, hi) = (a + desk.half.x + 0.02, b - desk.half.x - 0.02);
            if hi < lo {
                continue;
            }
            let u = self.rng.range(lo, hi);
            let dc = self.wall_spot(&desk, side, u, WALL_GAP);
            let cc = dc + side.inward() * (desk.half.y + chair.half.y + 0.02);
            if self.fits(&Self::footprint(&desk, dc, side.turns()), desk.height) && self.fits(&Self::footprint(&chair, cc, 0), chair.height) {
                self.commit(&desk, dc, side.turns(), true);
                self.commit(&chair, cc, side.opposite().turns(), true);
                return;
            }
        }
    }

    fn kitchen(&mut self) {
        let tx = self.b.tex;
        let sides = self.all_sides();
        self.ceiling_lights(1, 1);
        let longest = self.interior.width().max(self.interior.depth());
        let len = (self.rng.range(2.4, 3.6)).min(longest - 1.0).max(1.2);
        let fridge = f::fridge(self.rng);
        // Full run with wall cabinets if a wall allows, else shorter, else without wall
        // cabinets (under a window, as real kitchens put the sink).
        let modules = (len / 0.6).floor().max(2.0) as u32;
        let mut placed = None;
        for (m, uppers) in [(modules, true), (modules - 1, true), (modules, false), (modules - 1, false), (2, false)] {
            let counter = f::kitchen_counter(&tx, self.rng, m.max(2) as f32 * 0.6, uppers);
            if let Some(at) = self.against_wall(&counter, &sides, 40) {
                placed = Some((at, counter.half.x));
                break;
            }
        }
        if let Some(((side, u), half)) = placed {
            let counter_half = half;
            for s in [1.0f32, -1.0] {
                if self.on_wall_at(&fridge, side, u + s * (counter_half + fridge.half.x + 0.02)).is_some() {
                    break;
                }
            }
        } else {
            self.against_wall(&fridge, &sides, 40);
        }
        let tw = self.rng.range(1.2, 1.6);
        let table = f::table(&tx, self.rng, "dining table", "table", tw, 0.85, 0.75);
        let color = textured(tx.wood, [0.5, 0.36, 0.26]);
        let seat = if self.rng.chance(0.5) { plain([0.05, 0.05, 0.05]) } else { color.clone() };
        let chair = f::chair(&seat, &color);
        if let Some(c) = self.dining_set(&table, &chair, 2, false, 80) {
            let pendant = f::pendant_light(self.height);
            self.ceiling_light(&pendant, c);
        }
        let p = f::plant(self.rng, 0.5);
        self.corner_or_wall(&p);
        let p = self.picture(false);
        self.hang(&p, &sides, None, 20);
    }

    fn open_office(&mut self) {
        let tx = self.b.tex;
        let i = self.interior;
        let nx = (i.width() / 2.4).round().max(1.0) as u32;
        let nz = (i.depth() / 2.4).round().max(1.0) as u32;
        self.panel_lights(nx, nz);
        // Clusters of desk pairs facing each other, in rows with aisles.
        let desk_w = 1.4;
        let per_row = if i.width() > 9.0 { 3 } else { 2 };
        let cluster = Vec2::new(desk_w * per_row as f32 * 0.5, 0.75);
        let reach = 0.75;
        let gx = cluster.x + 0.2;
        let gz = cluster.y + reach;
        let mut z = i.z0 + 1.3 + gz;
        while z + gz < i.z1 - 0.8 {
            let mut x = i.x0 + 1.2 + gx + self.rng.range(0.0, 0.4);
            while x + gx < i.x1 - 1.0 {
                let c = Vec2::new(x, z);
                if self.fits(&Rect::around(c, Vec2::new(gx, gz)), 1.3) {
                    for k in 0..per_row {
                        let dx = -cluster.x + desk_w * (k as f32 + 0.5);
                        for (dz, turns) in [(-0.375f32, 2u8), (0.375, 0)] {
                            let desk = f::desk(&tx, self.rng, desk_w);
                            let dc = c + Vec2::new(dx, dz);
                            self.commit(&desk, dc, turns, true);
                            let chair = f::office_chair(&tx, self.rng);
                            let cc = dc + Vec2::new(0.0, dz.signum() * (0.375 + chair.half.y + 0.02));
                            self.at(&chair, cc, (turns + 2) % 4);
                        }
                    }
                }
                x += 2.0 * gx + 1.4;
            }
            z += 2.0 * gz + 1.0;
        }
        let sides = self.all_sides();
        for _ in 0..4 {
            let sh = self.rng.range(1.2, 2.0);
            let shelf = f::bookcase(&tx, self.rng, 0.9, sh);
            self.against_wall(&shelf, &sides, 30);
        }
        for _ in 0..2 {
            let cab = f::cabinet(&tx, self.rng, "filing cabinet", 0.8, 0.5, 1.1, 2);
            self.against_wall(&cab, &sides, 30);
        }
        for h in [1.5, 1.3, 1.1, 1.4] {
            let p = f::plant(self.rng, h);
            self.corner_or_wall(&p);
        }
        for _ in 0..3 {
            let p = f::plant(self.rng, 1.0);
            self.anywhere(&p, 30);
        }
        for _ in 0..3 {
            let p = self.picture(true);
            self.hang(&p, &sides, None, 20);
        }
    }
}
