//! The furniture catalogue. Every piece is built in its own frame: origin at the floor
//! under the center of its footprint, +Y up, front facing +Z (the back goes against a
//! wall), meters. Sizes follow common real furniture (seat 0.45 m, table 0.75 m, ...).

use glam::{Vec2, Vec3};
use gait_runtime::Material;

use super::materials::{glowing, plain, textured, Textures};
use super::rng::SplitMix64;
use super::shapes::{block, cuboid, cylinder, ellipsoid, frustum, spoke, MeshData};
use super::texture::repeat;

/// One part of a piece: geometry in the piece's frame and its material.
#[derive(Clone, Debug)]
pub(crate) struct Part {
    pub data: MeshData,
    pub material: Material,
    /// `Some(label)` for parts that are objects of their own (books on a shelf, a lamp on
    /// a nightstand); `None` for parts of the piece itself.
    pub own_label: Option<&'static str>,
}

/// A piece of furniture in its own frame.
#[derive(Clone, Debug)]
pub(crate) struct Piece {
    /// Name for mesh names and messages.
    pub name: String,
    /// Semantic label of the piece.
    pub label: &'static str,
    pub parts: Vec<Part>,
    /// Footprint half extents (x, z) about the local origin, meters.
    pub half: Vec2,
    /// Height of the top, meters.
    pub height: f32,
}

impl Piece {
    fn new(name: &str, label: &'static str, half: Vec2, height: f32) -> Self {
        Self { name: name.to_string(), label, parts: Vec::new(), half, height }
    }

    fn add(&mut self, data: MeshData, material: &Material) {
        self.parts.push(Part { data, material: material.clone(), own_label: None });
    }

    fn add_own(&mut self, data: MeshData, material: &Material, label: &'static str) {
        self.parts.push(Part { data, material: material.clone(), own_label: Some(label) });
    }
}

/// Upholstery colors (linear RGB).
const FABRICS: [[f32; 3]; 7] = [
    [0.13, 0.17, 0.24],
    [0.52, 0.33, 0.07],
    [0.10, 0.20, 0.13],
    [0.26, 0.26, 0.27],
    [0.45, 0.16, 0.09],
    [0.55, 0.46, 0.34],
    [0.30, 0.10, 0.18],
];
/// Wood tints multiplied onto the wood texture.
const WOODS: [[f32; 3]; 4] = [[1.0, 1.0, 1.0], [0.45, 0.30, 0.22], [0.75, 0.62, 0.5], [0.28, 0.2, 0.16]];
/// Book spine colors.
const BOOKS: [[f32; 3]; 8] = [
    [0.5, 0.05, 0.04],
    [0.05, 0.12, 0.35],
    [0.08, 0.25, 0.1],
    [0.7, 0.55, 0.2],
    [0.8, 0.78, 0.7],
    [0.05, 0.05, 0.05],
    [0.35, 0.12, 0.3],
    [0.6, 0.25, 0.05],
];
const METAL_DARK: [f32; 3] = [0.03, 0.03, 0.035];
const METAL: [f32; 3] = [0.45, 0.45, 0.47];
const WHITE: [f32; 3] = [0.8, 0.8, 0.78];
const WARM_LIGHT: [f32; 3] = [1.0, 0.82, 0.55];
const COOL_LIGHT: [f32; 3] = [0.95, 0.95, 0.9];

fn pick3(rng: &mut SplitMix64, list: &[[f32; 3]]) -> [f32; 3] {
    rng.pick(list).unwrap_or(WHITE)
}

fn scale3(c: [f32; 3], k: f32) -> [f32; 3] {
    [c[0] * k, c[1] * k, c[2] * k]
}

fn wood_mat(tx: &Textures, rng: &mut SplitMix64) -> Material {
    textured(tx.wood, pick3(rng, &WOODS))
}

/// Four square legs of side `s` inset `inset` from the corners of a `2hx × 2hz`
/// footprint, from the floor to `top`.
fn legs(piece: &mut Piece, hx: f32, hz: f32, inset: f32, s: f32, top: f32, m: &Material) {
    for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let x = sx * (hx - inset - s * 0.5);
        let z = sz * (hz - inset - s * 0.5);
        piece.add(block(x, z, s * 0.5, s * 0.5, 0.0, top, repeat::WOOD), m);
    }
}

/// A sofa about 2.0 × 0.9 × 0.85 m: base, arms, back, seat and back cushions, legs and
/// two throw pillows.
pub(crate) fn sofa(tx: &Textures, rng: &mut SplitMix64, seats: u32) -> Piece {
    let seats = seats.clamp(1, 3);
    let w = if seats == 1 { 0.9 } else { 0.55 + 0.55 * seats as f32 };
    let (hx, hz) = (w * 0.5, 0.45);
    let mut p = Piece::new(if seats == 1 { "armchair" } else { "sofa" }, if seats == 1 { "armchair" } else { "sofa" }, Vec2::new(hx, hz), 0.85);
    let color = pick3(rng, &FABRICS);
    let body = textured(tx.fabric, color);
    let cushion = textured(tx.fabric, scale3(color, 1.25));
    let leg = plain(METAL_DARK);
    for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        p.add(cylinder(Vec3::new(sx * (hx - 0.08), 0.0, sz * (hz - 0.08)), 0.025, 0.1, 8, repeat::WOOD), &leg);
    }
    p.add(block(0.0, 0.0, hx, hz, 0.1, 0.42, repeat::FABRIC), &body);
    for sx in [-1.0, 1.0] {
        p.add(block(sx * (hx - 0.1), 0.0, 0.1, hz, 0.42, 0.64, repeat::FABRIC), &body);
    }
    let inner = hx - 0.2;
    p.add(cuboid(Vec3::new(-inner, 0.42, -hz), Vec3::new(inner, 0.85, -hz + 0.18), repeat::FABRIC), &body);
    let n = seats as f32;
    let cw = 2.0 * inner / n;
    for i in 0..seats {
        let x0 = -inner + cw * i as f32 + 0.005;
        let x1 = x0 + cw - 0.01;
        p.add(cuboid(Vec3::new(x0, 0.42, -hz + 0.18), Vec3::new(x1, 0.56, hz - 0.02), repeat::FABRIC), &cushion);
        p.add(cuboid(Vec3::new(x0, 0.56, -hz + 0.18), Vec3::new(x1, 0.82, -hz + 0.34), repeat::FABRIC), &cushion);
    }
    if seats > 1 {
        let accent = textured(tx.fabric, pick3(rng, &FABRICS));
        for sx in [-1.0, 1.0] {
            let x = sx * (inner - 0.22);
            p.add(cuboid(Vec3::new(x - 0.2, 0.56, -hz + 0.34), Vec3::new(x + 0.2, 0.92 - 0.1, -hz + 0.46), repeat::FABRIC), &accent);
        }
    }
    p
}

/// A table of `w × d` meters with its top at `height`, on four legs.
pub(crate) fn table(tx: &Textures, rng: &mut SplitMix64, name: &str, label: &'static str, w: f32, d: f32, height: f32) -> Piece {
    let (hx, hz) = (w * 0.5, d * 0.5);
    let mut p = Piece::new(name, label, Vec2::new(hx, hz), height);
    let top = wood_mat(tx, rng);
    let leg = if rng.chance(0.5) { top.clone() } else { plain(METAL_DARK) };
    p.add(block(0.0, 0.0, hx, hz, height - 0.035, height, repeat::WOOD), &top);
    let s = if height > 0.6 { 0.055 } else { 0.045 };
    legs(&mut p, hx, hz, 0.05, s, height - 0.035, &leg);
    // An apron under the top stiffens dining tables and makes them read as tables.
    if height > 0.6 {
        p.add(block(0.0, 0.0, hx - 0.06, hz - 0.06, height - 0.12, height - 0.035, repeat::WOOD), &top);
    }
    p
}

/// A dining or side chair: seat at 0.45 m, four legs, two back posts and a backrest.
pub(crate) fn chair(color: &Material, wood: &Material) -> Piece {
    let (hx, hz) = (0.22, 0.23);
    let mut p = Piece::new("chair", "chair", Vec2::new(hx, hz), 0.9);
    legs(&mut p, hx, hz, 0.01, 0.035, 0.42, wood);
    p.add(block(0.0, 0.0, hx, hz, 0.42, 0.46, repeat::WOOD), color);
    for sx in [-1.0, 1.0] {
        p.add(block(sx * (hx - 0.03), -hz + 0.02, 0.02, 0.02, 0.46, 0.9, repeat::WOOD), wood);
    }
    p.add(cuboid(Vec3::new(-hx + 0.01, 0.62, -hz + 0.005), Vec3::new(hx - 0.01, 0.88, -hz + 0.035), repeat::WOOD), color);
    p
}

/// An office chair: five-spoke base on casters, gas lift, seat at 0.47 m, backrest, arms.
pub(crate) fn office_chair(tx: &Textures, rng: &mut SplitMix64) -> Piece {
    let mut p = Piece::new("office chair", "chair", Vec2::new(0.32, 0.32), 1.05);
    let black = plain(METAL_DARK);
    let seat = textured(tx.fabric, pick3(rng, &[[0.04, 0.04, 0.05], [0.05, 0.09, 0.2], [0.18, 0.18, 0.19], [0.25, 0.05, 0.04]]));
    for k in 0..5 {
        let a = std::f32::consts::TAU * k as f32 / 5.0;
        let (s, c) = a.sin_cos();
        p.add(spoke(Vec3::new(s * 0.14, 0.07, c * 0.14), Vec3::new(0.02, 0.02, 0.14), a, repeat::WOOD), &black);
        p.add(cylinder(Vec3::new(s * 0.27, 0.0, c * 0.27), 0.025, 0.05, 8, repeat::WOOD), &black);
    }
    p.add(cylinder(Vec3::new(0.0, 0.05, 0.0), 0.03, 0.38, 10, repeat::WOOD), &plain(METAL));
    p.add(block(0.0, 0.02, 0.25, 0.24, 0.42, 0.5, repeat::FABRIC), &seat);
    p.add(block(0.0, -0.24, 0.025, 0.025, 0.45, 0.62, repeat::WOOD), &black);
    p.add(block(0.0, -0.25, 0.23, 0.035, 0.6, 1.05, repeat::FABRIC), &seat);
    for sx in [-1.0, 1.0] {
        p.add(block(sx * 0.25, 0.0, 0.015, 0.015, 0.5, 0.66, repeat::WOOD), &black);
        p.add(block(sx * 0.25, 0.02, 0.03, 0.12, 0.66, 0.69, repeat::WOOD), &black);
    }
    p
}

/// A work desk `w` × 0.75 m, top at 0.75 m, with a monitor and keyboard (own objects).
pub(crate) fn desk(tx: &Textures, rng: &mut SplitMix64, w: f32) -> Piece {
    let (hx, hz) = (w * 0.5, 0.375);
    let mut p = Piece::new("desk", "desk", Vec2::new(hx, hz), 1.3);
    let top = if rng.chance(0.5) { textured(tx.wood, WOODS[0]) } else { plain(WHITE) };
    let frame = plain(if rng.chance(0.5) { METAL_DARK } else { METAL });
    p.add(block(0.0, 0.0, hx, hz, 0.72, 0.75, repeat::WOOD), &top);
    for sx in [-1.0, 1.0] {
        p.add(block(sx * (hx - 0.05), 0.0, 0.025, hz - 0.05, 0.0, 0.72, repeat::WOOD), &frame);
    }
    p.add(block(0.0, -hz + 0.08, hx - 0.08, 0.01, 0.45, 0.7, repeat::WOOD), &frame);
    let dark = plain(METAL_DARK);
    let screen = glowing([0.02, 0.03, 0.05], [0.05, 0.08, 0.12]);
    let mx = rng.range(-0.15, 0.15) * w;
    p.add_own(block(mx, -hz + 0.2, 0.1, 0.08, 0.75, 0.765, repeat::WOOD), &dark, "monitor");
    p.add_own(block(mx, -hz + 0.17, 0.025, 0.015, 0.765, 1.0, repeat::WOOD), &dark, "monitor");
    p.add_own(block(mx, -hz + 0.2, 0.3, 0.015, 0.93, 1.27, repeat::WOOD), &dark, "monitor");
    p.add_own(block(mx, -hz + 0.2155, 0.29, 0.0005, 0.94, 1.26, repeat::WOOD), &screen, "monitor");
    p.add_own(block(mx, 0.05, 0.22, 0.07, 0.75, 0.77, repeat::WOOD), &plain([0.6, 0.6, 0.62]), "keyboard");
    p
}

/// A double bed: 1.6 × 2.0 m mattress on a frame, duvet, two pillows and a headboard
/// (the headboard, `headboard` meters tall, at −Z goes against the wall).
pub(crate) fn bed(tx: &Textures, rng: &mut SplitMix64, mattress_w: f32, headboard: f32) -> Piece {
    let (mw, ml) = (mattress_w, 2.0);
    let total_l = ml + 0.1 + 0.08;
    let (hx, hz) = ((mw + 0.1) * 0.5, total_l * 0.5);
    let mut p = Piece::new("bed", "bed", Vec2::new(hx, hz), headboard);
    let wood = wood_mat(tx, rng);
    let z_head = -hz + 0.08;
    p.add(cuboid(Vec3::new(-hx, 0.0, -hz), Vec3::new(hx, headboard, z_head), repeat::WOOD), &wood);
    p.add(cuboid(Vec3::new(-hx, 0.08, z_head), Vec3::new(hx, 0.32, hz), repeat::WOOD), &wood);
    legs(&mut p, hx, hz, 0.0, 0.06, 0.08, &wood);
    let sheet = textured(tx.fabric, [0.85, 0.85, 0.82]);
    let (mz0, mz1) = (z_head + 0.05, hz - 0.05);
    p.add(cuboid(Vec3::new(-mw * 0.5, 0.32, mz0), Vec3::new(mw * 0.5, 0.55, mz1), repeat::FABRIC), &sheet);
    let duvet = textured(tx.fabric, pick3(rng, &FABRICS));
    p.add(cuboid(Vec3::new(-mw * 0.5 - 0.03, 0.4, mz0 + 0.55), Vec3::new(mw * 0.5 + 0.03, 0.6, mz1 + 0.03), repeat::FABRIC), &duvet);
    for sx in [-1.0, 1.0] {
        let x = sx * mw * 0.25;
        p.add(cuboid(Vec3::new(x - 0.33, 0.55, mz0 + 0.05), Vec3::new(x + 0.33, 0.68, mz0 + 0.45), repeat::FABRIC), &sheet);
    }
    p
}

/// A small lamp standing on `base_y` at `(x, z)` (for nightstands and side tables).
fn table_lamp(p: &mut Piece, x: f32, z: f32, base_y: f32) {
    let base = plain([0.6, 0.55, 0.45]);
    p.add_own(cylinder(Vec3::new(x, base_y, z), 0.07, 0.03, 12, repeat::WOOD), &base, "lamp");
    p.add_own(cylinder(Vec3::new(x, base_y + 0.03, z), 0.012, 0.27, 6, repeat::WOOD), &base, "lamp");
    p.add_own(frustum(Vec3::new(x, base_y + 0.26, z), 0.14, 0.1, 0.2, 14, repeat::WOOD), &glowing([0.9, 0.85, 0.7], WARM_LIGHT), "lamp");
}

/// A nightstand (0.45 × 0.4 × 0.5 m) with a drawer and a table lamp on it.
pub(crate) fn nightstand(tx: &Textures, rng: &mut SplitMix64) -> Piece {
    let mut p = Piece::new("nightstand", "cabinet", Vec2::new(0.225, 0.2), 0.98);
    let wood = wood_mat(tx, rng);
    p.add(block(0.0, 0.0, 0.225, 0.2, 0.05, 0.5, repeat::WOOD), &wood);
    legs(&mut p, 0.225, 0.2, 0.0, 0.04, 0.05, &wood);
    p.add(block(0.0, 0.2, 0.2, 0.008, 0.3, 0.46, repeat::WOOD), &textured(tx.wood, scale3(WOODS[2], 0.8)));
    p.add(block(0.0, 0.21, 0.05, 0.01, 0.37, 0.39, repeat::WOOD), &plain(METAL));
    table_lamp(&mut p, 0.02, -0.02, 0.5);
    p
}

/// A cabinet `w × d × h` with `doors` door fronts and handles (wardrobe, sideboard,
/// shoe cabinet, TV unit).
pub(crate) fn cabinet(tx: &Textures, rng: &mut SplitMix64, name: &str, w: f32, d: f32, h: f32, doors: u32) -> Piece {
    let (hx, hz) = (w * 0.5, d * 0.5);
    let mut p = Piece::new(name, "cabinet", Vec2::new(hx, hz), h);
    let body = if rng.chance(0.4) { plain(pick3(rng, &[WHITE, [0.1, 0.12, 0.1], [0.3, 0.35, 0.4]])) } else { wood_mat(tx, rng) };
    let front = match &body.base_color_texture {
        Some(_) => textured(tx.wood, scale3([body.base_color[0], body.base_color[1], body.base_color[2]], 0.85)),
        None => plain(scale3([body.base_color[0], body.base_color[1], body.base_color[2]], 0.85)),
    };
    p.add(block(0.0, 0.0, hx, hz - 0.01, 0.06, h, repeat::WOOD), &body);
    p.add(block(0.0, -0.03, hx - 0.03, hz - 0.04, 0.0, 0.06, repeat::WOOD), &plain(METAL_DARK));
    let n = doors.max(1);
    let dw = (w - 0.02) / n as f32;
    let handle = plain(METAL);
    for i in 0..n {
        let x0 = -hx + 0.01 + dw * i as f32 + 0.003;
        let x1 = x0 + dw - 0.006;
        p.add(cuboid(Vec3::new(x0, 0.08, hz - 0.01), Vec3::new(x1, h - 0.02, hz), repeat::WOOD), &front);
        let hxp = if i % 2 == 0 { x1 - 0.05 } else { x0 + 0.05 };
        let hy = if h > 1.2 { 1.0 } else { h - 0.12 };
        p.add(cuboid(Vec3::new(hxp - 0.01, hy - 0.08, hz), Vec3::new(hxp + 0.01, hy + 0.08, hz + 0.02 - 0.001), repeat::WOOD), &handle);
    }
    p
}

/// A low TV unit with a flat television on it (the TV is its own object).
pub(crate) fn tv_unit(tx: &Textures, rng: &mut SplitMix64) -> Piece {
    let mut p = cabinet(tx, rng, "tv unit", 1.6, 0.42, 0.5, 3);
    let black = plain(METAL_DARK);
    p.add_own(block(0.0, -0.05, 0.2, 0.1, 0.5, 0.52, repeat::WOOD), &black, "tv");
    p.add_own(block(0.0, -0.06, 0.03, 0.02, 0.52, 0.6, repeat::WOOD), &black, "tv");
    p.add_own(block(0.0, -0.06, 0.6, 0.025, 0.6, 1.3, repeat::WOOD), &black, "tv");
    p.add_own(block(0.0, -0.034, 0.585, 0.0005, 0.615, 1.285, repeat::WOOD), &glowing([0.01, 0.01, 0.015], [0.02, 0.025, 0.04]), "tv");
    p.height = 1.3;
    p
}

/// A bookcase `w` wide, 0.32 m deep, `h` tall, its shelves filled with books of varied
/// sizes and colors (each color group its own "book" object).
pub(crate) fn bookcase(tx: &Textures, rng: &mut SplitMix64, w: f32, h: f32) -> Piece {
    let (hx, hz) = (w * 0.5, 0.16);
    let mut p = Piece::new("bookcase", "shelf", Vec2::new(hx, hz), h);
    let wood = wood_mat(tx, rng);
    let t = 0.02;
    for sx in [-1.0, 1.0] {
        p.add(block(sx * (hx - t * 0.5), 0.0, t * 0.5, hz, 0.0, h, repeat::WOOD), &wood);
    }
    p.add(cuboid(Vec3::new(-hx + t, 0.0, -hz), Vec3::new(hx - t, h, -hz + 0.01), repeat::WOOD), &wood);
    let levels = ((h - 0.1) / 0.36).floor().max(1.0) as u32;
    let gap = (h - 0.08 - t) / levels as f32;
    for i in 0..=levels {
        let y = 0.06 + gap * i as f32;
        p.add(cuboid(Vec3::new(-hx + t, y, -hz + 0.01), Vec3::new(hx - t, y + t, hz), repeat::WOOD), &wood);
    }
    p.add(cuboid(Vec3::new(-hx + t, 0.0, -hz + 0.01), Vec3::new(hx - t, 0.06, hz - 0.02), repeat::WOOD), &wood);
    let book_mats: Vec<Material> = BOOKS.iter().map(|&c| plain(c)).collect();
    for i in 0..levels {
        let y = 0.06 + gap * i as f32 + t;
        let mut x = -hx + t + rng.range(0.0, 0.1);
        let x_end = hx - t - 0.01;
        while x < x_end {
            let bw = rng.range(0.018, 0.05);
            if x + bw > x_end {
                break;
            }
            if rng.chance(0.06) {
                x += rng.range(0.05, 0.2);
                continue;
            }
            let bh = rng.range(0.15, (gap - t - 0.03).min(0.3));
            let bd = rng.range(0.14, 0.24);
            let mat = &book_mats[rng.below(book_mats.len())];
            p.add_own(cuboid(Vec3::new(x, y, hz - 0.02 - bd), Vec3::new(x + bw, y + bh, hz - 0.02), repeat::WOOD), mat, "book");
            x += bw + 0.002;
        }
    }
    p
}

/// A floor lamp about 1.7 m tall with a glowing shade.
pub(crate) fn floor_lamp() -> Piece {
    let mut p = Piece::new("floor lamp", "lamp", Vec2::new(0.22, 0.22), 1.72);
    let metal = plain([0.15, 0.13, 0.1]);
    p.add(cylinder(Vec3::ZERO, 0.16, 0.03, 16, repeat::WOOD), &metal);
    p.add(cylinder(Vec3::new(0.0, 0.03, 0.0), 0.014, 1.4, 6, repeat::WOOD), &metal);
    p.add(frustum(Vec3::new(0.0, 1.4, 0.0), 0.22, 0.15, 0.32, 18, repeat::WOOD), &glowing([0.95, 0.9, 0.75], WARM_LIGHT));
    p
}

/// A round flush ceiling light hanging from `ceiling` (meters above the floor).
pub(crate) fn ceiling_light(ceiling: f32) -> Piece {
    let mut p = Piece::new("ceiling light", "lamp", Vec2::new(0.25, 0.25), ceiling);
    p.add(cylinder(Vec3::new(0.0, ceiling - 0.02, 0.0), 0.08, 0.02, 12, repeat::WOOD), &plain(WHITE));
    p.add(frustum(Vec3::new(0.0, ceiling - 0.1, 0.0), 0.2, 0.24, 0.08, 20, repeat::WOOD), &glowing([0.95, 0.95, 0.9], COOL_LIGHT));
    p
}

/// A pendant lamp over a table: cord from the ceiling and a shade whose bottom is at
/// 1.55 m.
pub(crate) fn pendant_light(ceiling: f32) -> Piece {
    let mut p = Piece::new("pendant light", "lamp", Vec2::new(0.2, 0.2), ceiling);
    p.add(cylinder(Vec3::new(0.0, 1.75, 0.0), 0.005, ceiling - 1.75, 4, repeat::WOOD), &plain(METAL_DARK));
    p.add(frustum(Vec3::new(0.0, 1.55, 0.0), 0.2, 0.05, 0.22, 18, repeat::WOOD), &glowing([0.9, 0.75, 0.4], WARM_LIGHT));
    p
}

/// A rectangular office light panel (1.2 × 0.6 m) flush under the ceiling.
pub(crate) fn panel_light(ceiling: f32) -> Piece {
    let mut p = Piece::new("panel light", "lamp", Vec2::new(0.6, 0.3), ceiling);
    p.add(block(0.0, 0.0, 0.6, 0.3, ceiling - 0.03, ceiling, repeat::WOOD), &plain(WHITE));
    p.add(block(0.0, 0.0, 0.57, 0.27, ceiling - 0.035, ceiling - 0.03, repeat::WOOD), &glowing([0.9, 0.9, 0.9], COOL_LIGHT));
    p
}

/// A potted plant about `height` meters tall: pot, soil, stems and clumps of foliage.
pub(crate) fn plant(rng: &mut SplitMix64, height: f32) -> Piece {
    let pot_r = (0.1 + height * 0.1).min(0.24);
    let spread = (0.18 + height * 0.22).min(0.5);
    let mut p = Piece::new("plant", "plant", Vec2::splat(spread.max(pot_r * 1.2)), height);
    let pot = plain(pick3(rng, &[[0.5, 0.2, 0.1], [0.8, 0.8, 0.78], [0.08, 0.08, 0.09], [0.35, 0.4, 0.45]]));
    let pot_h = (0.18 + height * 0.15).min(0.4);
    p.add(frustum(Vec3::ZERO, pot_r * 0.8, pot_r, pot_h, 16, repeat::WOOD), &pot);
    p.add(cylinder(Vec3::new(0.0, pot_h, 0.0), pot_r * 0.92, 0.005, 16, repeat::WOOD), &plain([0.08, 0.05, 0.03]));
    let stem = plain([0.15, 0.1, 0.05]);
    p.add(cylinder(Vec3::new(0.0, pot_h, 0.0), 0.015, (height - pot_h) * 0.6, 6, repeat::WOOD), &stem);
    let greens = [[0.05, 0.22, 0.04], [0.08, 0.3, 0.06], [0.04, 0.16, 0.05], [0.12, 0.3, 0.08]];
    let clumps = 5;
    let top = height;
    for i in 0..clumps {
        let leaf = plain(greens[i % greens.len()]);
        let a = rng.range(0.0, std::f32::consts::TAU);
        let (s, c) = a.sin_cos();
        let r_xz = rng.range(0.2, 0.55) * spread;
        let ry = rng.range(0.12, 0.22) * (height - pot_h) + 0.05;
        let rxz = (spread - r_xz).max(0.06) * rng.range(0.8, 1.0);
        let cy = rng.range(pot_h + ry, (top - ry).max(pot_h + ry));
        p.add(ellipsoid(Vec3::new(s * r_xz, cy, c * r_xz), Vec3::new(rxz, ry, rxz), 10, 6), &leaf);
    }
    p
}

/// A flat rug `w × d` meters, 12 mm thick.
pub(crate) fn rug(tx: &Textures, rng: &mut SplitMix64, w: f32, d: f32) -> Piece {
    let mut p = Piece::new("rug", "rug", Vec2::new(w * 0.5, d * 0.5), 0.012);
    let c = pick3(rng, &[[0.5, 0.42, 0.32], [0.15, 0.2, 0.3], [0.4, 0.1, 0.08], [0.3, 0.3, 0.28], [0.6, 0.55, 0.45]]);
    p.add(block(0.0, 0.0, w * 0.5, d * 0.5, 0.0, 0.01, repeat::FABRIC), &textured(tx.fabric, c));
    let border = textured(tx.fabric, scale3(c, 0.5));
    let b = 0.08;
    for sz in [-1.0, 1.0] {
        p.add(block(0.0, sz * (d * 0.5 - b * 0.5), w * 0.5, b * 0.5, 0.0, 0.012, repeat::FABRIC), &border);
    }
    for sx in [-1.0, 1.0] {
        p.add(block(sx * (w * 0.5 - b * 0.5), 0.0, b * 0.5, d * 0.5 - b, 0.0, 0.012, repeat::FABRIC), &border);
    }
    p
}

/// A framed painting `w × h` meters whose bottom edge hangs at `y0`, 3 cm deep (its
/// back at −Z goes flat on the wall).
pub(crate) fn picture(tx: &Textures, rng: &mut SplitMix64, w: f32, h: f32, y0: f32) -> Piece {
    let mut p = Piece::new("picture", "picture", Vec2::new(w * 0.5, 0.015), y0 + h);
    let frame = if rng.chance(0.5) { plain(METAL_DARK) } else { wood_mat(tx, rng) };
    let f = 0.04;
    let (x0, x1, y1, z0, z1) = (-w * 0.5, w * 0.5, y0 + h, -0.015, 0.015);
    p.add(cuboid(Vec3::new(x0, y0, z0), Vec3::new(x1, y0 + f, z1), repeat::WOOD), &frame);
    p.add(cuboid(Vec3::new(x0, y1 - f, z0), Vec3::new(x1, y1, z1), repeat::WOOD), &frame);
    p.add(cuboid(Vec3::new(x0, y0 + f, z0), Vec3::new(x0 + f, y1 - f, z1), repeat::WOOD), &frame);
    p.add(cuboid(Vec3::new(x1 - f, y0 + f, z0), Vec3::new(x1, y1 - f, z1), repeat::WOOD), &frame);
    let art = tx.paintings[rng.below(tx.paintings.len())];
    let mut canvas = cuboid(Vec3::new(x0 + f, y0 + f, z0), Vec3::new(x1 - f, y1 - f, z1 - 0.01), 1.0);
    // The canvas shows the whole painting once: UVs from the front face's own extent.
    for (uv, pos) in canvas.uvs.iter_mut().zip(&canvas.positions) {
        *uv = Vec2::new((pos.x - x0 - f) / (w - 2.0 * f), 1.0 - (pos.y - y0 - f) / (h - 2.0 * f));
    }
    p.add(canvas, &textured(art, [1.0, 1.0, 1.0]));
    p
}

/// A whiteboard (`w` × 1.2 m) hanging with its bottom at 0.9 m.
pub(crate) fn whiteboard(w: f32) -> Piece {
    let mut p = Piece::new("whiteboard", "whiteboard", Vec2::new(w * 0.5, 0.015), 2.1);
    p.add(block(0.0, 0.0, w * 0.5, 0.015, 0.9, 2.1, repeat::WOOD), &plain(METAL));
    p.add(block(0.0, 0.005, w * 0.5 - 0.03, 0.011, 0.93, 2.07, repeat::WOOD), &plain([0.9, 0.9, 0.9]));
    p.add(block(0.0, 0.045, w * 0.4, 0.03, 0.9, 0.92, repeat::WOOD), &plain(METAL));
    p
}

/// A kitchen run `len` meters long: base cabinets with doors, a worktop at 0.9 m with
/// sink and hob, and optionally wall cabinets from 1.45 to 2.15 m (their own "cabinet"
/// object). Without them the height used for placement is the worktop's; only the tap
/// rises above it.
pub(crate) fn kitchen_counter(tx: &Textures, rng: &mut SplitMix64, len: f32, wall_cabinets: bool) -> Piece {
    let (hx, hz) = (len * 0.5, 0.31);
    let mut p = Piece::new("kitchen counter", "counter", Vec2::new(hx, hz), if wall_cabinets { 2.15 } else { 0.91 });
    let front = plain(pick3(rng, &[WHITE, [0.1, 0.18, 0.14], [0.25, 0.3, 0.38], [0.5, 0.42, 0.3]]));
    let carcass = plain([0.6, 0.6, 0.58]);
    let worktop = if rng.chance(0.5) { textured(tx.wood, WOODS[2]) } else { textured(tx.tiles, [0.2, 0.2, 0.2]) };
    p.add(block(0.0, -0.02, hx, hz - 0.02, 0.1, 0.86, repeat::WOOD), &carcass);
    p.add(block(0.0, -0.05, hx - 0.01, hz - 0.05, 0.0, 0.1, repeat::WOOD), &plain(METAL_DARK));
    p.add(block(0.0, 0.0, hx, hz, 0.86, 0.9, repeat::TILES), &worktop);
    let modules = (len / 0.6).floor().max(1.0) as u32;
    let mw = len / modules as f32;
    let sink = rng.below(modules as usize) as u32;
    let hob = (sink + 1 + rng.below((modules - 1).max(1) as usize) as u32) % modules;
    let steel = plain([0.55, 0.56, 0.58]);
    let handle = plain(METAL);
    for i in 0..modules {
        let x0 = -hx + mw * i as f32 + 0.003;
        let x1 = x0 + mw - 0.006;
        let xc = (x0 + x1) * 0.5;
        p.add(cuboid(Vec3::new(x0, 0.11, hz - 0.04), Vec3::new(x1, 0.84, hz - 0.02), repeat::WOOD), &front);
        p.add(cuboid(Vec3::new(xc - 0.12, 0.76, hz - 0.02), Vec3::new(xc + 0.12, 0.78, hz - 0.005), repeat::WOOD), &handle);
        if i == sink && modules > 0 {
            p.add(block(xc, 0.02, mw * 0.38, 0.2, 0.9, 0.903, repeat::WOOD), &steel);
            p.add(cylinder(Vec3::new(xc, 0.9, -hz + 0.07), 0.015, 0.3, 8, repeat::WOOD), &steel);
            p.add(block(xc, -hz + 0.14, 0.012, 0.08, 1.18, 1.2, repeat::WOOD), &steel);
        } else if i == hob {
            p.add(block(xc, 0.0, mw * 0.45, 0.25, 0.9, 0.905, repeat::WOOD), &plain([0.01, 0.01, 0.01]));
            for (dx, dz) in [(-0.12, -0.1), (0.12, -0.1), (-0.12, 0.1), (0.12, 0.1)] {
                p.add(cylinder(Vec3::new(xc + dx * mw / 0.6, 0.905, dz), 0.08, 0.002, 16, repeat::WOOD), &plain([0.08, 0.08, 0.08]));
            }
        }
        if !wall_cabinets {
            continue;
        }
        // Wall cabinets above, a separate object.
        p.add_own(cuboid(Vec3::new(x0, 1.45, -hz), Vec3::new(x1, 2.15, -hz + 0.33), repeat::WOOD), &carcass, "cabinet");
        p.add_own(cuboid(Vec3::new(x0, 1.455, -hz + 0.33), Vec3::new(x1, 2.145, -hz + 0.35), repeat::WOOD), &front, "cabinet");
    }
    p
}

/// A refrigerator 0.6 × 0.65 × 1.85 m with two doors.
pub(crate) fn fridge(rng: &mut SplitMix64) -> Piece {
    let mut p = Piece::new("fridge", "fridge", Vec2::new(0.3, 0.325), 1.85);
    let body = plain(pick3(rng, &[[0.75, 0.75, 0.74], [0.45, 0.46, 0.48], [0.05, 0.05, 0.05]]));
    p.add(cuboid(Vec3::new(-0.3, 0.0, -0.325), Vec3::new(0.3, 1.85, 0.265), repeat::WOOD), &body);
    p.add(cuboid(Vec3::new(-0.295, 0.02, 0.265), Vec3::new(0.295, 1.2, 0.3), repeat::WOOD), &body);
    p.add(cuboid(Vec3::new(-0.295, 1.22, 0.265), Vec3::new(0.295, 1.84, 0.3), repeat::WOOD), &body);
    let handle = plain(METAL);
    p.add(cuboid(Vec3::new(0.24, 0.9, 0.3), Vec3::new(0.26, 1.15, 0.325), repeat::WOOD), &handle);
    p.add(cuboid(Vec3::new(0.24, 1.27, 0.3), Vec3::new(0.26, 1.5, 0.325), repeat::WOOD), &handle);
    p
}
