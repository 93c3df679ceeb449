//! The export folder: the marker that says an earlier export of ours is there, the
//! check before writing into a folder, and the clean-up of what an earlier, longer
//! export left (docs/architecture.md § Hardening).
//!
//! The marker `gait-export.json`:
//!
//! ```json
//! { "format": "gait.export", "version": 1, "kind": "tour", "complete": true,
//!   "files": ["tour.json", "keyframes", "..."] }
//! ```
//!
//! It is written before anything else (`complete: false`, so an interrupted export can
//! be rerun into the same folder) and again at the end with the files written, relative
//! to the folder.

use std::io::Read;
use std::path::{Path, PathBuf};

use serde_json::json;

use super::{write_atomic, ExportError};

/// File name of the marker in an export folder.
pub const EXPORT_MARKER: &str = "gait-export.json";

/// The marker's `format` field.
pub const EXPORT_FORMAT: &str = "gait.export";

/// Largest marker read back, in bytes: a marker lists a few dozen names.
const MAX_MARKER_BYTES: u64 = 1 << 20;

/// What the output folder was before this export.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFolder {
    /// It did not exist, or was empty.
    New,
    /// It holds an earlier export of ours (its [`EXPORT_MARKER`]): files of the same
    /// names are replaced and what this export does not write again is removed.
    Previous,
    /// It held other files and the caller forced the export into it: files of the same
    /// names are replaced, nothing else is touched.
    Forced,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ExportError + '_ {
    move |source| ExportError::Io { path: path.to_path_buf(), source }
}

/// True when `dir` holds a marker of ours: a regular file (not a symlink) whose
/// `format` is [`EXPORT_FORMAT`].
fn has_marker(dir: &Path) -> bool {
    let path = dir.join(EXPORT_MARKER);
    if !std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
        return false;
    }
    let mut text = String::new();
    let read = std::fs::File::open(&path).and_then(|f| f.take(MAX_MARKER_BYTES).read_to_string(&mut text));
    read.is_ok() && serde_json::from_str::<serde_json::Value>(&text).is_ok_and(|v| v["format"] == EXPORT_FORMAT)
}

fn marker(kind: &str, complete: bool, files: &[String]) -> Vec<u8> {
    let doc = json!({ "format": EXPORT_FORMAT, "version": 1, "kind": kind, "complete": complete, "files": files });
    serde_json::to_vec_pretty(&doc).unwrap_or_default()
}

/// Makes `dir` ready for an export of `kind` (`"tour"`, `"shots"`) and writes its
/// marker: a missing folder is created; an empty one or one with an earlier export of
/// ours is taken; any other non-empty folder is refused with
/// [`ExportError::ForeignFolder`] unless `force`.
pub fn prepare_export_dir(dir: &Path, kind: &str, force: bool) -> Result<ExportFolder, ExportError> {
    let state = match std::fs::metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::create_dir_all(dir).map_err(io(dir))?;
            ExportFolder::New
        }
        Err(e) => return Err(io(dir)(e)),
        Ok(m) if !m.is_dir() => return Err(ExportError::NotAFolder { path: dir.to_path_buf() }),
        Ok(_) => {
            let empty = std::fs::read_dir(dir).map_err(io(dir))?.next().is_none();
            if empty {
                ExportFolder::New
            } else if has_marker(dir) {
                ExportFolder::Previous
            } else if force {
                ExportFolder::Forced
            } else {
                return Err(ExportError::ForeignFolder { path: dir.to_path_buf() });
            }
        }
    };
    write_atomic(&dir.join(EXPORT_MARKER), &marker(kind, false, &[]))?;
    Ok(state)
}

/// Rewrites the marker of `dir` at the end of an export: complete, listing `files`
/// (paths under `dir`, stored relative to it).
pub fn finish_export_dir(dir: &Path, kind: &str, files: &[PathBuf]) -> Result<(), ExportError> {
    let names: Vec<String> = files.iter().map(|f| f.strip_prefix(dir).unwrap_or(f).to_string_lossy().into_owned()).collect();
    write_atomic(&dir.join(EXPORT_MARKER), &marker(kind, true, &names))
}

/// Makes `path` a real folder: created when missing; a symlink or file of that name
/// (inside an export folder, so ours to replace) is removed first, so the files written
/// into it never land elsewhere.
pub fn prepare_subdir(path: &Path) -> Result<(), ExportError> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => return Ok(()),
        Ok(_) => std::fs::remove_file(path).map_err(io(path))?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(io(path)(e)),
    }
    std::fs::create_dir(path).map_err(io(path))
}

/// Removes the files `PREFIX_DIGITS.EXT` in `dir` (e.g. `frame_000.png`), so a shorter
/// export does not leave the frames of a longer earlier one; other files stay. Returns
/// how many were removed; a missing folder has none.
pub fn clear_numbered(dir: &Path, prefix: &str, ext: &str) -> Result<usize, ExportError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(io(dir)(e)),
    };
    let mut removed = 0;
    for entry in entries {
        let entry = entry.map_err(io(dir))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let digits = name.strip_prefix(prefix).and_then(|r| r.strip_prefix('_')).and_then(|r| r.strip_suffix(ext)).and_then(|r| r.strip_suffix('.'));
        if digits.is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())) {
            let path = entry.path();
            // Files and symlinks go; a folder of that name is not ours to remove.
            if entry.file_type().is_ok_and(|t| !t.is_dir()) {
                std::fs::remove_file(&path).map_err(io(&path))?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}
