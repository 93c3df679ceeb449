//! Decoding base-colour images under the load budget (glTF, USD, OBJ and COLLADA textures;
//! docs/architecture.md § Hardening).
//!
//! The image's size is read from its header first. A texture is kept at most
//! [`LoadLimits::max_texture_side`](crate::LoadLimits::max_texture_side) pixels a side
//! ([`kept_size`]), and that size is what the [`LoadBudget`] is charged ([`charge`]),
//! before a pixel is decoded. The full-size decode is transient, though it too must fit
//! `max_texture_bytes`: [`decode_kept`] runs the decoder under `image::Limits` of exactly
//! the header's dimensions, reserves its buffer fallibly first, so an address-space
//! limit gives an error naming the file rather than an abort, and box-filters the result
//! down.

use std::io::{BufRead, Cursor, Seek};
use std::path::Path;

use gait_runtime::Texture;
use image::{DynamicImage, ImageReader, RgbaImage};

use crate::{LimitError, LoadBudget};

/// Bytes a decoder may allocate beyond 8 per pixel (16-bit RGBA) for its own buffers.
const DECODER_SLACK_BYTES: u64 = 64 << 20;

/// The size a `width` × `height` image is kept at: scaled down to `max_side` on its
/// longer side (aspect ratio kept, each side at least 1), or as it is when it fits.
pub fn kept_size(width: u32, height: u32, max_side: u32) -> (u32, u32) {
    let longest = width.max(height);
    if longest <= max_side || max_side == 0 {
        return (width, height);
    }
    let scale = |side: u32| ((u64::from(side) * u64::from(max_side) + u64::from(longest) / 2) / u64::from(longest)).max(1) as u32;
    (scale(width), scale(height))
}

/// Charges an image whose header says `width` × `height` to `budget`, as read from
/// `file`: its full-size decode must fit `max_texture_bytes`, and its kept size is added.
pub fn charge(budget: &mut LoadBudget, file: &Path, width: u32, height: u32) -> Result<(), LimitError> {
    let (w, h) = kept_size(width, height, budget.limits().max_texture_side);
    budget.check_texture_decode(file, u64::from(width) * u64::from(height) * 4)?;
    budget.add_texture_bytes(file, u64::from(w) * u64::from(h) * 4)
}

/// Decodes the image `reader` holds, whose header said `width` × `height` (already
/// [`charge`]d), to the RGBA8 texture it is kept as, at most `max_side` a side. The
/// decoder runs under `image::Limits` of exactly those dimensions, after its buffer was
/// reserved fallibly ([`reserve_decode`]).
pub fn decode_kept<R: BufRead + Seek>(mut reader: ImageReader<R>, width: u32, height: u32, max_side: u32) -> Result<RgbaImage, String> {
    reserve_decode(width, height)?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(width);
    limits.max_image_height = Some(height);
    // 16-bit RGBA and the decoder's own buffers; the default 512 MiB cap would refuse
    // large textures that are kept smaller.
    limits.max_alloc = Some(u64::from(width).saturating_mul(u64::from(height)).saturating_mul(8).saturating_add(DECODER_SLACK_BYTES));
    reader.limits(limits);
    Ok(fit(reader.decode().map_err(|e| e.to_string())?, max_side))
}

/// Checks that the decoder's buffer for a `width` × `height` image can be allocated,
/// by reserving (and releasing) it fallibly: under an address-space limit an image too
/// large to decode is refused with a message instead of aborting the process.
fn reserve_decode(width: u32, height: u32) -> Result<(), String> {
    // 16-bit RGBA is the largest the decoders produce.
    let bytes = u64::from(width).saturating_mul(u64::from(height)).saturating_mul(8);
    let mut probe: Vec<u8> = Vec::new();
    usize::try_from(bytes).ok().and_then(|n| probe.try_reserve_exact(n).ok()).ok_or_else(|| format!("cannot allocate the {bytes} bytes to decode its {width}x{height} pixels (out of memory)"))
}

/// `decoded` as the RGBA8 texture it is kept as: box-filtered down to [`kept_size`].
fn fit(decoded: DynamicImage, max_side: u32) -> RgbaImage {
    let (w, h) = kept_size(decoded.width(), decoded.height(), max_side);
    if (w, h) == (decoded.width(), decoded.height()) {
        return decoded.into_rgba8();
    }
    // `thumbnail` averages every source texel a target texel covers (a box filter, the
    // mip chain's in one pass), in time linear in the source.
    decoded.thumbnail_exact(w, h).into_rgba8()
}

/// Decodes `bytes` (PNG or JPEG) to an sRGB RGBA8 texture named `name`, kept at most
/// `max_texture_side` a side and charged to `budget` as read from `file`. The outer
/// `Err` is a load limit; the inner one an image that cannot be decoded (the caller
/// warns and draws without it).
pub fn decode(bytes: &[u8], name: String, file: &Path, budget: &mut LoadBudget) -> Result<Result<Texture, String>, LimitError> {
    let reader = || ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| e.to_string());
    let (width, height) = match reader().and_then(|r| r.into_dimensions().map_err(|e| e.to_string())) {
        Ok(d) => d,
        Err(e) => return Ok(Err(e)),
    };
    charge(budget, file, width, height)?;
    let max_side = budget.limits().max_texture_side;
    Ok(reader().and_then(|r| decode_kept(r, width, height, max_side)).map(|img| Texture { name, width: img.width(), height: img.height(), rgba8: img.into_raw(), srgb: true }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_images_are_kept_at_the_side_limit_with_their_aspect() {
        assert_eq!(kept_size(11000, 11000, 1024), (1024, 1024));
        assert_eq!(kept_size(4000, 1000, 1024), (1024, 256));
        assert_eq!(kept_size(5000, 3, 1024), (1024, 1));
        assert_eq!(kept_size(800, 600, 1024), (800, 600));
        // The filter averages: a fine checker becomes its mean grey.
        let checker = RgbaImage::from_fn(64, 64, |x, y| if (x + y) % 2 == 0 { image::Rgba([255, 255, 255, 255]) } else { image::Rgba([0, 0, 0, 255]) });
        let small = fit(DynamicImage::ImageRgba8(checker), 8);
        assert_eq!(small.dimensions(), (8, 8));
        assert!(small.pixels().all(|p| (100..=155).contains(&p[0])), "{:?}", small.get_pixel(3, 3));
    }
}
