//! Captions on exported images, drawn with the public-domain 8×8 bitmap font of the
//! `font8x8` crate (ASCII only; anything else is drawn as `?`).

use image::{Rgb, RgbImage};

/// Side in pixels of one glyph at scale 1.
pub const GLYPH_SIZE: u32 = 8;

/// Width in pixels of `text` at `scale`.
pub fn text_width(text: &str, scale: u32) -> u32 {
    text.chars().count() as u32 * GLYPH_SIZE * scale
}

/// Draws `text` with its top-left corner at (`x`, `y`) pixels, each glyph pixel a
/// `scale`×`scale` square; what falls outside the image is clipped.
pub fn draw_text(image: &mut RgbImage, x: i64, y: i64, text: &str, scale: u32, color: [u8; 3]) {
    let scale = scale.max(1) as i64;
    for (i, c) in text.chars().enumerate() {
        let code = if c.is_ascii() { c as usize } else { '?' as usize };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let gx = x + i as i64 * GLYPH_SIZE as i64 * scale;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                // Bit 0 is the leftmost pixel.
                if bits & (1 << col) == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        put(image, gx + col * scale + dx, y + row as i64 * scale + dy, color);
                    }
                }
            }
        }
    }
}

/// Sets one pixel if it lies inside the image.
pub(crate) fn put(image: &mut RgbImage, x: i64, y: i64, color: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < image.width() && (y as u32) < image.height() {
        image.put_pixel(x as u32, y as u32, Rgb(color));
    }
}
