//! Tour exports that need no scene file format: the `tour.json` document, PNG images
//! (keyframes, dense frames, the contact sheet, the top-down map) and an MP4 through
//! `ffmpeg`. USD camera layers and glTF camera animations live in `gait-importers`.
//!
//! Every file is written to a fresh temporary name beside its destination (random, and
//! created with `create_new`, so a file or symlink planted there is never written
//! through) and renamed into place, so an interrupted export never leaves a half-written
//! file where a good one was, and a symlink at the destination is replaced, not
//! followed. An export folder is marked with [`EXPORT_MARKER`]; a non-empty folder
//! without it is refused unless forced ([`prepare_export_dir`]), so an export never
//! overwrites files it did not write (docs/architecture.md § Hardening).

mod document;
mod folder;
mod font;
mod map;
mod npy;
mod sheet;
mod video;

use std::fs::OpenOptions;
use std::hash::{BuildHasher, Hasher};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

pub use document::{domain_json, tour_document, TOUR_FORMAT, TOUR_FORMAT_VERSION};
pub use folder::{clear_numbered, finish_export_dir, prepare_export_dir, prepare_subdir, ExportFolder, EXPORT_FORMAT, EXPORT_MARKER};
pub use font::{draw_text, text_width, GLYPH_SIZE};
pub use map::{draw_disc, draw_line, exclusion_ring_m, floor_plan, path_color, top_down_map, MapOptions, MapProjection, START_COLOR};
pub use npy::npy_f32;
pub use sheet::{contact_sheet, mark_subject, SheetCell};
pub use video::{encode_mp4, ffmpeg_args, render_frames, render_frames_at, Mp4Outcome};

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
    /// The output folder holds files but no [`EXPORT_MARKER`] of an earlier export:
    /// writing there could overwrite files that are not ours.
    #[error("{}: the output folder is not empty and holds no earlier GAIT export (no {EXPORT_MARKER}); choose a new or empty folder, or pass --force to write into it anyway", path.display())]
    ForeignFolder {
        /// The folder.
        path: PathBuf,
    },
    /// The output path exists and is not a folder.
    #[error("{}: the output path exists and is not a folder", path.display())]
    NotAFolder {
        /// The path.
        path: PathBuf,
    },
}

/// Tries at a fresh temporary name before giving up (each name is random, so a clash
/// means something keeps creating names there).
const TEMP_TRIES: usize = 16;

/// A name no one can guess in advance: std's randomly keyed hasher (keys seeded from
/// the operating system) over the process id, a counter and the clock.
pub(crate) fn random_token() -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.write_u128(std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos()));
    format!("{:016x}", h.finish())
}

/// The folder a file at `path` is in (`.` for a bare name).
pub(crate) fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Runs `create(candidate)` on random names `.NAME.TOKEN.SUFFIX` beside `path` until
/// one is new (`AlreadyExists` means: try another name).
pub(crate) fn fresh_name<T>(path: &Path, suffix: &str, create: impl Fn(&Path) -> std::io::Result<T>) -> std::io::Result<(PathBuf, T)> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "export".into());
    let mut last = None;
    for _ in 0..TEMP_TRIES {
        let candidate = parent_of(path).join(format!(".{name}.{}.{suffix}", random_token()));
        match create(&candidate) {
            Ok(v) => return Ok((candidate, v)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::from(std::io::ErrorKind::AlreadyExists)))
}

/// Writes `bytes` to `path` through a fresh temporary file in the same folder (random
/// name, `create_new`: nothing planted there is opened) and a rename, so a symlink at
/// `path` is replaced by the file, never written through.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    let io = |source| ExportError::Io { path: path.to_path_buf(), source };
    let (tmp, mut file) = fresh_name(path, "tmp", |p| OpenOptions::new().write(true).create_new(true).open(p)).map_err(io)?;
    let written = file.write_all(bytes).and_then(|()| file.sync_all());
    drop(file);
    if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, path)) {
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
