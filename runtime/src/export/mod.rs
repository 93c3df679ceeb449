//! Tour exports that need no scene file format: the `tour.json` document, PNG images
//! (keyframes, dense frames, the contact sheet, the top-down map) and an MP4 through
//! `ffmpeg`. USD camera layers and glTF camera animations live in `gait-importers`.
//!
//! Every file is written to a temporary name beside its destination and renamed into
//! place, so an interrupted export never leaves a half-written file where a good one
//! was.

mod document;
mod font;
mod map;
mod sheet;
mod video;

use std::io::Write;
use std::path::{Path, PathBuf};

pub use document::{tour_document, TOUR_FORMAT, TOUR_FORMAT_VERSION};
pub use font::{draw_text, text_width, GLYPH_SIZE};
pub use map::{top_down_map, MapOptions, MapProjection, START_COLOR};
pub use sheet::{contact_sheet, SheetCell};
pub use video::{encode_mp4, render_frames, Mp4Outcome};

use crate::render::RenderError;

/// Why an export failed. Each variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Creating, writing or renaming a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// PNG encoding failed.
    #[error("{}: cannot encode the image: {cause}", path.display())]
    Image {
        /// The destination.
        path: PathBuf,
        /// The encoder's message.
        cause: String,
    },
    /// Rendering the frames failed.
    #[error("cannot render the frames: {0}")]
    Render(#[from] RenderError),
    /// `ffmpeg` ran and failed.
    #[error("{}: ffmpeg failed: {cause}", path.display())]
    Ffmpeg {
        /// The video that was to be written.
        path: PathBuf,
        /// Its exit status and the end of its error output.
        cause: String,
    },
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    let io = |source| ExportError::Io { path: path.to_path_buf(), source };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "export".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    if let Err(e) = written.and_then(|_| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

/// Encodes an RGB8 image as PNG and writes it with [`write_atomic`].
pub fn write_png(path: &Path, image: &image::RgbImage) -> Result<(), ExportError> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let mut bytes = Vec::new();
    // Renders compress well with adaptive filtering; these files are written once and kept.
    let encoder = PngEncoder::new_with_quality(&mut bytes, CompressionType::Best, FilterType::Adaptive);
    image.write_with_encoder(encoder).map_err(|e| ExportError::Image { path: path.to_path_buf(), cause: e.to_string() })?;
    write_atomic(path, &bytes)
}
