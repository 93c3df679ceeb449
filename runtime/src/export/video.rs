//! Dense-frame PNGs and the MP4 made from them by `ffmpeg`.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::ExportError;
use crate::camera::Pose5;
use crate::render::{Outputs, RenderSettings, Renderer};

/// Poses rendered per submission: large enough to amortize a submission, small enough to
/// keep the readback buffer modest at high resolutions.
const FRAMES_PER_BATCH: usize = 32;

/// Renders `poses` as square `size`-pixel views and writes them to
/// `dir/frame_000.png`, `frame_001.png`, … (three digits, more for longer paths).
/// `progress(done, total)` is called after each batch. Returns the files in order.
pub fn render_frames(renderer: &Renderer, poses: &[Pose5], size: u32, dir: &Path, progress: &mut dyn FnMut(usize, usize)) -> Result<Vec<PathBuf>, ExportError> {
    std::fs::create_dir_all(dir).map_err(|source| ExportError::Io { path: dir.to_path_buf(), source })?;
    let settings = RenderSettings::square(size, Outputs::COLOR);
    let digits = frame_digits(poses.len());
    let mut files = Vec::with_capacity(poses.len());
    for chunk in poses.chunks(FRAMES_PER_BATCH) {
        let views = renderer.render(chunk, &settings)?;
        for i in 0..views.count {
            let path = dir.join(format!("frame_{:0digits$}.png", files.len()));
            let rgb = views.rgb_of(i).unwrap_or(&[]).to_vec();
            let image = image::RgbImage::from_raw(views.width, views.height, rgb).ok_or_else(|| ExportError::Image { path: path.clone(), cause: "the renderer returned a short buffer".into() })?;
            super::write_png(&path, &image)?;
            files.push(path);
        }
        progress(files.len(), poses.len());
    }
    Ok(files)
}

/// Digits in the frame file names: at least 3.
fn frame_digits(count: usize) -> usize {
    count.saturating_sub(1).max(1).to_string().len().max(3)
}

/// What [`encode_mp4`] did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Mp4Outcome {
    /// The video was written with this encoder.
    Written {
        /// `libx264` or, where ffmpeg lacks it, `mpeg4`.
        encoder: &'static str,
    },
    /// `ffmpeg` is not on PATH; nothing was written.
    NoFfmpeg,
}

/// Encodes the `frame_NNN.png` files of `frames_dir` (as [`render_frames`] wrote
/// `frame_count` of them) at `fps` frames per second into `out` with `ffmpeg`:
/// H.264 (yuv420p, for every player), or MPEG-4 part 2 where ffmpeg has no libx264.
pub fn encode_mp4(frames_dir: &Path, frame_count: usize, fps: f32, out: &Path) -> Result<Mp4Outcome, ExportError> {
    let pattern = frames_dir.join(format!("frame_%0{}d.png", frame_digits(frame_count)));
    let tmp = out.with_extension("partial.mp4");
    let mut last_error = String::new();
    for encoder in ["libx264", "mpeg4"] {
        let run = Command::new("ffmpeg")
            .args(["-y", "-loglevel", "error", "-framerate", &format!("{fps}"), "-i"])
            .arg(&pattern)
            .args(["-c:v", encoder, "-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .arg(&tmp)
            .output();
        match run {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Mp4Outcome::NoFfmpeg),
            Err(source) => return Err(ExportError::Io { path: PathBuf::from("ffmpeg"), source }),
            Ok(o) if o.status.success() => {
                std::fs::rename(&tmp, out).map_err(|source| ExportError::Io { path: out.to_path_buf(), source })?;
                return Ok(Mp4Outcome::Written { encoder });
            }
            Ok(o) => {
                let err = String::from_utf8_lossy(&o.stderr);
                last_error = format!("{} ({encoder}): {}", o.status, err.trim().lines().last().unwrap_or(""));
            }
        }
    }
    let _ = std::fs::remove_file(&tmp);
    Err(ExportError::Ffmpeg { path: out.to_path_buf(), cause: last_error })
}
