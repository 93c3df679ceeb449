//! The contact sheet: a grid of views (a tour's keyframes, a shot list) with a caption
//! under each and a title on top.

use image::{Rgb, RgbImage};

use super::font::{draw_text, text_width, GLYPH_SIZE};

/// One view of a contact sheet: RGB8 pixels, row-major, top row first.
#[derive(Clone, Copy, Debug)]
pub struct SheetCell<'a> {
    /// `width × height × 3` bytes.
    pub rgb: &'a [u8],
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Caption drawn under the view (ASCII).
    pub caption: &'a str,
}

const GUTTER: u32 = 6;
const BACKGROUND: [u8; 3] = [24, 24, 28];
const TEXT: [u8; 3] = [235, 235, 235];

/// Lays `cells` out in rows of `columns` (at least 1) under `title`. Cells may differ in
/// size; each grid slot is as large as the largest view or caption. A cell whose pixel buffer is too short
/// for its size is drawn as far as it goes.
pub fn contact_sheet(title: &str, cells: &[SheetCell], columns: u32) -> RgbImage {
    let columns = columns.max(1).min(cells.len().max(1) as u32);
    let rows = (cells.len() as u32).div_ceil(columns).max(1);
    let slot_w = cells.iter().map(|c| c.width.max(text_width(c.caption, 1))).max().unwrap_or(64);
    let slot_h = cells.iter().map(|c| c.height).max().unwrap_or(64);
    let caption_h = GLYPH_SIZE + 6;
    let title_h = 2 * GLYPH_SIZE + 2 * GUTTER;
    let width = GUTTER + columns * (slot_w + GUTTER);
    let height = title_h + rows * (slot_h + caption_h + GUTTER);
    let mut image = RgbImage::from_pixel(width, height, Rgb(BACKGROUND));
    draw_text(&mut image, GUTTER as i64, GUTTER as i64, title, 2, TEXT);
    for (i, cell) in cells.iter().enumerate() {
        let (col, row) = (i as u32 % columns, i as u32 / columns);
        let x0 = GUTTER + col * (slot_w + GUTTER);
        let y0 = title_h + row * (slot_h + caption_h + GUTTER);
        for y in 0..cell.height.min(slot_h) {
            for x in 0..cell.width.min(slot_w) {
                let k = ((y * cell.width + x) * 3) as usize;
                if let Some(p) = cell.rgb.get(k..k + 3) {
                    image.put_pixel(x0 + x, y0 + y, Rgb([p[0], p[1], p[2]]));
                }
            }
        }
        draw_text(&mut image, x0 as i64, (y0 + slot_h + 3) as i64, cell.caption, 1, TEXT);
    }
    image
}

/// Marks a subject on an RGB8 view in place (`width × height × 3` bytes): the rectangle
/// `bounds` = `[x0, y0, x1, y1]` in screen fractions (0..1, top left origin; clipped to the
/// view) in `color`, and a cross at `target`. Used on moving-subject contact sheets.
pub fn mark_subject(rgb: &mut [u8], width: u32, height: u32, bounds: [f32; 4], target: [f32; 2], color: [u8; 3]) {
    let (w, h) = (width as i64, height as i64);
    let mut put = |x: i64, y: i64, c: [u8; 3]| {
        if (0..w).contains(&x) && (0..h).contains(&y) {
            let k = ((y * w + x) * 3) as usize;
            if let Some(px) = rgb.get_mut(k..k + 3) {
                px.copy_from_slice(&c);
            }
        }
    };
    let px = |f: f32, n: i64| ((f * n as f32).round() as i64).clamp(-1, n);
    let (x0, y0, x1, y1) = (px(bounds[0], w), px(bounds[1], h), px(bounds[2], w), px(bounds[3], h));
    for x in x0.min(x1)..=x0.max(x1) {
        put(x, y0, color);
        put(x, y1, color);
    }
    for y in y0.min(y1)..=y0.max(y1) {
        put(x0, y, color);
        put(x1, y, color);
    }
    let (tx, ty) = (px(target[0], w), px(target[1], h));
    for d in -4..=4 {
        put(tx + d, ty, [255, 255, 255]);
        put(tx, ty + d, [255, 255, 255]);
    }
}
