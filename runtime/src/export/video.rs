//! Dense-frame PNGs and the MP4 made from them by `ffmpeg`.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::{clear_numbered, fresh_name, ExportError};
use crate::camera::Pose5;
use crate::render::{Outputs, RenderSettings, Renderer};

/// Poses rendered per submission: large enough to amortize a submission, small enough to
/// keep the readback buffer modest at high resolutions.
const FRAMES_PER_BATCH: usize = 32;

/// Renders `poses` as square `size`-pixel views and writes them to
/// `dir/frame_000.png`, `frame_001.png`, … (three digits, more for longer paths).
/// Every `frame_N.png` already in `dir` is removed first, so the folder holds exactly
/// these frames (an earlier, longer path leaves none behind for the MP4 to pick up).
/// `progress(done, total)` is called after each batch. Returns the files in order.
pub fn render_frames(renderer: &Renderer, poses: &[Pose5], size: u32, dir: &Path, progress: &mut dyn FnMut(usize, usize)) -> Result<Vec<PathBuf>, ExportError> {
    render_frames_at(renderer, poses, &[], &RenderSettings::square(size, Outputs::COLOR), dir, progress)
}

/// [`render_frames`] with `settings` (color is what is written) and the scene's moving
/// subjects of frame `i` at `times[i]` seconds (`times` empty: all at 0).
pub fn render_frames_at(renderer: &Renderer, poses: &[Pose5], times: &[f32], settings: &RenderSettings, dir: &Path, progress: &mut dyn FnMut(usize, usize)) -> Result<Vec<PathBuf>, ExportError> {
    std::fs::create_dir_all(dir).map_err(|source| ExportError::Io { path: dir.to_path_buf(), source })?;
    clear_numbered(dir, "frame", "png")?;
    let settings = RenderSettings { outputs: Outputs::COLOR, ..*settings };
    let digits = frame_digits(poses.len());
    let mut files = Vec::with_capacity(poses.len());
    for (c, chunk) in poses.chunks(FRAMES_PER_BATCH).enumerate() {
        let chunk_times = times.get(c * FRAMES_PER_BATCH..c * FRAMES_PER_BATCH + chunk.len()).unwrap_or(&[]);
        let views = renderer.render_at(chunk, chunk_times, &settings)?;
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

/// `path` as an ffmpeg URL: `file:` first, so a name with a colon or a leading `-` is
/// read as a local file, never as a protocol or an option.
fn file_url(path: &Path) -> OsString {
    let mut url = OsString::from("file:");
    url.push(path.as_os_str());
    url
}

/// The ffmpeg arguments that encode `frame_count` frames matching `pattern` (a
/// `frame_%03d.png`-style path) at `fps` with `encoder` into `out`: no input from the
/// terminal, the image2 demuxer from frame 0, exactly `frame_count` frames
/// (`-frames:v`, so other files matching the pattern are never encoded), and `file:`
/// URLs for both paths.
pub fn ffmpeg_args(pattern: &Path, frame_count: usize, fps: f32, encoder: &str, out: &Path) -> Vec<OsString> {
    let mut args: Vec<OsString> = ["-nostdin", "-y", "-loglevel", "error", "-f", "image2", "-framerate"].iter().map(OsString::from).collect();
    args.push(format!("{fps}").into());
    args.extend(["-start_number", "0", "-i"].map(OsString::from));
    args.push(file_url(pattern));
    args.extend(["-frames:v".into(), frame_count.to_string().into()]);
    args.extend(["-c:v", encoder, "-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-f", "mp4"].map(OsString::from));
    args.push(file_url(out));
    args
}

/// Encodes the `frame_NNN.png` files of `frames_dir` (as [`render_frames`] wrote
/// `frame_count` of them) at `fps` frames per second into `out` with `ffmpeg`:
/// H.264 (yuv420p, for every player), or MPEG-4 part 2 where ffmpeg has no libx264.
///
/// ffmpeg writes into a new private folder beside `out` (random name, created here, so
/// nothing planted there is written through); the video is then renamed over `out`.
pub fn encode_mp4(frames_dir: &Path, frame_count: usize, fps: f32, out: &Path) -> Result<Mp4Outcome, ExportError> {
    let pattern = frames_dir.join(format!("frame_%0{}d.png", frame_digits(frame_count)));
    let (work, ()) = fresh_name(out, "ffmpeg", create_private_dir).map_err(|source| ExportError::Io { path: out.to_path_buf(), source })?;
    let result = run_ffmpeg(&pattern, frame_count, fps, &work.join("video.mp4"), out);
    let _ = std::fs::remove_dir_all(&work);
    result
}

/// A new folder only its owner can enter.
fn create_private_dir(path: &Path) -> std::io::Result<()> {
    let mut builder = std::fs::DirBuilder::new();
    #[cfg(unix)]
    std::os::unix::fs::DirBuilderExt::mode(&mut builder, 0o700);
    builder.create(path)
}

fn run_ffmpeg(pattern: &Path, frame_count: usize, fps: f32, tmp: &Path, out: &Path) -> Result<Mp4Outcome, ExportError> {
    let mut last_error = String::new();
    for encoder in ["libx264", "mpeg4"] {
        let run = Command::new("ffmpeg").args(ffmpeg_args(pattern, frame_count, fps, encoder, tmp)).stdin(std::process::Stdio::null()).output();
        match run {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Mp4Outcome::NoFfmpeg),
            Err(source) => return Err(ExportError::Io { path: PathBuf::from("ffmpeg"), source }),
            Ok(o) if o.status.success() => {
                std::fs::rename(tmp, out).map_err(|source| ExportError::Io { path: out.to_path_buf(), source })?;
                return Ok(Mp4Outcome::Written { encoder });
            }
            Ok(o) => {
                let err = String::from_utf8_lossy(&o.stderr);
                last_error = format!("{} ({encoder}): {}", o.status, err.trim().lines().last().unwrap_or(""));
            }
        }
    }
    Err(ExportError::Ffmpeg { path: out.to_path_buf(), cause: last_error })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ffmpeg_gets_file_urls_and_an_exact_frame_count() {
        let args = ffmpeg_args(Path::new("-odd:dir/frames/frame_%03d.png"), 151, 30.0, "libx264", Path::new("out/x.mp4"));
        let args: Vec<String> = args.iter().map(|a| a.to_string_lossy().into_owned()).collect();
        let after = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).map(String::as_str);
        assert_eq!(after("-i"), Some("file:-odd:dir/frames/frame_%03d.png"));
        assert_eq!(after("-frames:v"), Some("151"));
        assert_eq!(after("-start_number"), Some("0"));
        assert_eq!(after("-c:v"), Some("libx264"));
        assert_eq!(args.last().map(String::as_str), Some("file:out/x.mp4"));
        assert!(args.contains(&"-nostdin".to_string()));
        // Options come before the input and output they apply to.
        assert!(args.iter().position(|a| a == "-frames:v") > args.iter().position(|a| a == "-i"));
        assert!(args.iter().position(|a| a == "-framerate") < args.iter().position(|a| a == "-i"));
    }

    #[test]
    fn frame_names_have_at_least_three_digits() {
        assert_eq!(frame_digits(151), 3);
        assert_eq!(frame_digits(1), 3);
        assert_eq!(frame_digits(1001), 4);
    }
}
