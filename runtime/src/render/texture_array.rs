//! Base-color textures packed into one sRGB texture array of a common square size, with
//! mipmaps filtered on the CPU in linear light (so downsampling is sRGB-correct).

use crate::scene::Texture;

/// sRGB byte → linear value.
fn srgb_to_linear_table() -> [f32; 256] {
    let mut t = [0.0f32; 256];
    for (i, v) in t.iter_mut().enumerate() {
        let c = i as f32 / 255.0;
        *v = if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) };
    }
    t
}

/// Linear value in [0, 1] → sRGB byte, rounded to nearest.
pub(crate) fn linear_to_srgb_u8(x: f32) -> u8 {
    let x = x.clamp(0.0, 1.0);
    let s = if x <= 0.003_130_8 { x * 12.92 } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

/// Steps of the linear → sRGB lookup table (fine enough that every sRGB byte is reached).
const ENCODE_STEPS: usize = 1 << 14;

struct Encoder {
    table: Vec<u8>,
}

impl Encoder {
    fn new() -> Self {
        Self { table: (0..=ENCODE_STEPS).map(|i| linear_to_srgb_u8(i as f32 / ENCODE_STEPS as f32)).collect() }
    }
    fn encode(&self, x: f32) -> u8 {
        let i = (x.clamp(0.0, 1.0) * ENCODE_STEPS as f32 + 0.5) as usize;
        self.table[i.min(ENCODE_STEPS)]
    }
}

/// A linear-light RGBA float image.
struct LinearImage {
    width: usize,
    height: usize,
    px: Vec<[f32; 4]>,
}

impl LinearImage {
    /// The texture in linear light, halved `halvings` times (0: every texel), reading the
    /// source bytes block by block: each output pixel the mean of a 2ⁿ × 2ⁿ block (the rows and
    /// columns left over at the end dropped, as each halving drops an odd last one), so a
    /// huge texture never exists as floats (16 bytes a texel: 1.9 GB for 11000²).
    fn from_texture(t: &Texture, decode: &[f32; 256], halvings: u32) -> Self {
        let (sw, sh) = (t.width.max(1) as usize, t.height.max(1) as usize);
        let k = 1usize << halvings;
        let (w, h) = ((sw / k).max(1), (sh / k).max(1));
        let lin = |b: u8| if t.srgb { decode[b as usize] } else { b as f32 / 255.0 };
        let mut px = Vec::with_capacity(w * h);
        let norm = 1.0 / (k * k) as f32;
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0.0f32; 4];
                for yy in y * k..((y + 1) * k).min(sh) {
                    for xx in x * k..((x + 1) * k).min(sw) {
                        let i = yy * sw + xx;
                        let p = match t.rgba8.get(i * 4..i * 4 + 4) {
                            Some(p) => [lin(p[0]), lin(p[1]), lin(p[2]), p[3] as f32 / 255.0],
                            None => [1.0; 4],
                        };
                        for c in 0..4 {
                            acc[c] += p[c];
                        }
                    }
                }
                px.push(acc.map(|a| a * norm));
            }
        }
        Self { width: w, height: h, px }
    }

    /// Averages 2×2 blocks (an odd last row/column is dropped).
    fn halve(&self) -> Self {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let mut px = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0.0f32; 4];
                let ys = [(2 * y).min(self.height - 1), (2 * y + 1).min(self.height - 1)];
                let xs = [(2 * x).min(self.width - 1), (2 * x + 1).min(self.width - 1)];
                for yy in ys {
                    for xx in xs {
                        let p = self.px[yy * self.width + xx];
                        for c in 0..4 {
                            acc[c] += p[c];
                        }
                    }
                }
                px.push(acc.map(|v| v * 0.25));
            }
        }
        Self { width: w, height: h, px }
    }

    /// Bilinear resample to `size`×`size`, wrapping (textures repeat).
    fn resample(&self, size: usize) -> Self {
        if self.width == size && self.height == size {
            return Self { width: size, height: size, px: self.px.clone() };
        }
        let mut px = Vec::with_capacity(size * size);
        for y in 0..size {
            let fy = (y as f32 + 0.5) * self.height as f32 / size as f32 - 0.5;
            let y0 = fy.floor();
            let ty = fy - y0;
            let y0 = (y0 as isize).rem_euclid(self.height as isize) as usize;
            let y1 = (y0 + 1) % self.height;
            for x in 0..size {
                let fx = (x as f32 + 0.5) * self.width as f32 / size as f32 - 0.5;
                let x0 = fx.floor();
                let tx = fx - x0;
                let x0 = (x0 as isize).rem_euclid(self.width as isize) as usize;
                let x1 = (x0 + 1) % self.width;
                let p = |xx: usize, yy: usize| self.px[yy * self.width + xx];
                let (a, b, c, d) = (p(x0, y0), p(x1, y0), p(x0, y1), p(x1, y1));
                let mut o = [0.0f32; 4];
                for k in 0..4 {
                    let top = a[k] + (b[k] - a[k]) * tx;
                    let bottom = c[k] + (d[k] - c[k]) * tx;
                    o[k] = top + (bottom - top) * ty;
                }
                px.push(o);
            }
        }
        Self { width: size, height: size, px }
    }

    fn to_srgb8(&self, enc: &Encoder) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.px.len() * 4);
        for p in &self.px {
            out.extend_from_slice(&[enc.encode(p[0]), enc.encode(p[1]), enc.encode(p[2]), (p[3].clamp(0.0, 1.0) * 255.0 + 0.5) as u8]);
        }
        out
    }
}

/// Most texels of a texture copied whole as linear floats (64 MiB); a larger one is
/// block-averaged from its bytes ([`LinearImage::from_texture`]).
const FLOAT_COPY_MAX_TEXELS: usize = 1 << 22;

/// The common layer size: the largest texture side rounded up to a power of two, capped
/// at `max_size` (at least 1).
pub(crate) fn layer_size(textures: &[Texture], max_size: u32) -> u32 {
    let largest = textures.iter().map(|t| t.width.max(t.height)).max().unwrap_or(1).max(1);
    largest.next_power_of_two().min(max_size.max(1).next_power_of_two())
}

/// Mip chains (sRGB RGBA8, level 0 first) of every texture at `size`×`size`; a scene
/// without textures gets one white layer so the shader always has something to sample.
pub(crate) fn build_layers(textures: &[Texture], size: u32) -> Vec<Vec<Vec<u8>>> {
    let decode = srgb_to_linear_table();
    let enc = Encoder::new();
    let size = size as usize;
    let white = Texture { name: "white".into(), width: 1, height: 1, rgba8: vec![255; 4], srgb: true };
    let sources: Vec<&Texture> = if textures.is_empty() { vec![&white] } else { textures.iter().collect() };
    sources
        .into_iter()
        .map(|t| {
            // Halvings the loop below would make: a texture much larger than the layer
            // is reduced straight from its bytes instead of as floats.
            let (mut w, mut h, mut halvings) = (t.width.max(1) as usize, t.height.max(1) as usize, 0);
            while w >= 2 * size && h >= 2 * size {
                (w, h, halvings) = (w / 2, h / 2, halvings + 1);
            }
            let huge = (t.width as usize) * (t.height as usize) > FLOAT_COPY_MAX_TEXELS;
            let mut img = LinearImage::from_texture(t, &decode, if huge { halvings } else { 0 });
            while img.width >= 2 * size && img.height >= 2 * size {
                img = img.halve();
            }
            let mut level = img.resample(size);
            let mut chain = vec![level.to_srgb8(&enc)];
            while level.width > 1 {
                level = level.halve();
                chain.push(level.to_srgb8(&enc));
            }
            chain
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mips_average_in_linear_light() {
        // A black/white checker averages to linear 0.5, i.e. sRGB 188, not 128.
        let mut rgba = Vec::new();
        for i in 0..4 {
            let v = if i == 0 || i == 3 { 255 } else { 0 };
            rgba.extend_from_slice(&[v, v, v, 255]);
        }
        let t = Texture { name: "checker".into(), width: 2, height: 2, rgba8: rgba, srgb: true };
        let layers = build_layers(&[t], 2);
        assert_eq!(layers[0].len(), 2);
        assert_eq!(layers[0][1][0], 188);
    }

    #[test]
    fn a_huge_texture_is_reduced_from_its_bytes_as_halving_would() {
        // 2304 × 2048 (above the float-copy cap), left half black and right half white,
        // a red bottom row, reduced to a 256 layer.
        let (w, h) = (2304u32, 2048u32);
        let mut rgba = vec![0u8; (w * h * 4) as usize];
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 4) as usize;
                let v = if x >= w / 2 { 255 } else { 0 };
                rgba[i..i + 4].copy_from_slice(&if y == h - 1 { [255, 0, 0, 255] } else { [v, v, v, 255] });
            }
        }
        let t = Texture { name: "huge".into(), width: w, height: h, rgba8: rgba, srgb: true };
        assert!((w * h) as usize > FLOAT_COPY_MAX_TEXELS);
        let decode = srgb_to_linear_table();
        let mut halved = LinearImage::from_texture(&t, &decode, 0);
        for _ in 0..3 {
            halved = halved.halve();
        }
        let direct = LinearImage::from_texture(&t, &decode, 3);
        assert_eq!((direct.width, direct.height), (halved.width, halved.height));
        for (a, b) in direct.px.iter().zip(&halved.px) {
            for c in 0..4 {
                assert!((a[c] - b[c]).abs() < 1e-5, "{a:?} vs {b:?}");
            }
        }
        let layers = build_layers(&[t], 256);
        assert_eq!(layers[0][0].len(), 256 * 256 * 4);
    }

    #[test]
    fn layer_size_is_a_capped_power_of_two() {
        let t = |w, h| Texture { name: String::new(), width: w, height: h, rgba8: vec![0; (w * h * 4) as usize], srgb: true };
        assert_eq!(layer_size(&[t(300, 20)], 1024), 512);
        assert_eq!(layer_size(&[t(3000, 20)], 1024), 1024);
        assert_eq!(layer_size(&[], 1024), 1);
    }
}
