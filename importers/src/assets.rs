//! Asset resolution inside a root (docs/architecture.md § Hardening).
//!
//! A scene file names other files: glTF buffers and images, USD sublayers, references,
//! payloads and textures. A scene may read only regular files under its *asset root*
//! ([`root_folder`]): the folder the host names (`--asset-root`), else the working
//! directory when the scene lies under it, else the scene's own folder. So an asset
//! library whose components reference `../geo/` loads from the library's root folder,
//! while absolute paths, `file://` URIs and `..` that leave the root are refused unless
//! the host allows them ([`AssetAccess::Anywhere`]). Reads never take more bytes than the
//! caller expects, so `/dev/zero` or a growing file cannot exhaust memory.

use std::fs::File;
use std::io::Read;
use std::path::{Component, Path, PathBuf};

/// Which files a scene may read besides itself.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AssetAccess {
    /// Only regular files under the asset root ([`root_folder`]; default).
    #[default]
    InsideRoot,
    /// Any regular file the process can read (the host trusts the scene).
    Anywhere,
}

/// Why an asset a scene names may not be read.
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    /// The asset lies outside the asset root and the host did not allow that.
    #[error("{}: asset {asset:?} is outside the asset root {} (name a wider one with --asset-root / asset_root, or allow any file with --allow-outside-assets / allow_outside_assets)", scene.display(), root.display())]
    OutsideRoot {
        /// The scene file that names the asset.
        scene: PathBuf,
        /// The asset as named.
        asset: String,
        /// The folder the scene may read.
        root: PathBuf,
    },
    /// The host named an asset root that does not hold the scene file.
    #[error("{}: the scene is not under the asset root {} it was given", scene.display(), root.display())]
    SceneOutsideRoot {
        /// The scene file.
        scene: PathBuf,
        /// The asset root the host named (canonical).
        root: PathBuf,
    },
    /// The asset is not a regular file (a device, a folder, a FIFO...).
    #[error("{}: asset {} is not a regular file", scene.display(), asset.display())]
    NotRegularFile {
        /// The scene file that names the asset.
        scene: PathBuf,
        /// The resolved asset path.
        asset: PathBuf,
    },
    /// The asset is larger than expected (the format's declared size or the file limit).
    #[error("{}: asset {} holds more than the {max} bytes expected", scene.display(), asset.display())]
    TooLarge {
        /// The scene file that names the asset.
        scene: PathBuf,
        /// The resolved asset path.
        asset: PathBuf,
        /// The most bytes the reader accepts.
        max: u64,
    },
    /// The asset cannot be read.
    #[error("{}: cannot read asset {}: {source}", scene.display(), asset.display())]
    Io {
        /// The scene file that names the asset.
        scene: PathBuf,
        /// The resolved asset path.
        asset: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// The folder a scene's assets must lie in, and whether that is enforced.
#[derive(Clone, Debug)]
pub struct AssetRoot {
    /// The scene file (for error messages).
    scene: PathBuf,
    /// The canonical folder of the scene file, which relative names start from.
    folder: PathBuf,
    /// The canonical root folder.
    root: PathBuf,
    access: AssetAccess,
}

/// The canonical asset root of `scene_file` (docs/architecture.md § Hardening):
///
/// - `named` (the host's `--asset-root`), which must hold the scene file;
/// - else the working directory, when the scene lies under it, so a library's
///   components that reference `../geo/` load from the library's root folder — except
///   where that is the filesystem root or the home directory, which hold far more than
///   a scene's assets;
/// - else the scene file's folder.
pub fn root_folder(scene_file: &Path, named: Option<&Path>) -> Result<PathBuf, AssetError> {
    root_of(scene_file, &scene_folder(scene_file)?, named)
}

/// The canonical folder of `scene_file`.
fn scene_folder(scene_file: &Path) -> Result<PathBuf, AssetError> {
    let folder = match scene_file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    folder.canonicalize().map_err(|source| AssetError::Io { scene: scene_file.to_path_buf(), asset: folder.to_path_buf(), source })
}

/// [`root_folder`] of `scene_file`, whose canonical folder is `folder`.
fn root_of(scene_file: &Path, folder: &Path, named: Option<&Path>) -> Result<PathBuf, AssetError> {
    if let Some(named) = named {
        let root = named.canonicalize().map_err(|source| AssetError::Io { scene: scene_file.to_path_buf(), asset: named.to_path_buf(), source })?;
        return if folder.starts_with(&root) { Ok(root) } else { Err(AssetError::SceneOutsideRoot { scene: scene_file.to_path_buf(), root }) };
    }
    let too_wide = |dir: &Path| dir.parent().is_none() || std::env::var_os("HOME").and_then(|h| Path::new(&h).canonicalize().ok()).is_some_and(|home| home == dir);
    match std::env::current_dir().and_then(|d| d.canonicalize()) {
        Ok(cwd) if folder.starts_with(&cwd) && !too_wide(&cwd) => Ok(cwd),
        _ => Ok(folder.to_path_buf()),
    }
}

impl AssetRoot {
    /// The root of `scene_file` ([`root_folder`] with the host's `named` root, if any).
    pub fn for_scene(scene_file: &Path, access: AssetAccess, named: Option<&Path>) -> Result<Self, AssetError> {
        let folder = scene_folder(scene_file)?;
        let root = root_of(scene_file, &folder, named)?;
        Ok(Self { scene: scene_file.to_path_buf(), folder, root, access })
    }

    /// The canonical root folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The canonical folder of the scene file, which its relative asset names start from.
    pub fn scene_folder(&self) -> &Path {
        &self.folder
    }

    /// The access policy.
    pub fn access(&self) -> AssetAccess {
        self.access
    }

    /// Resolves `asset` (a path already decoded from its URI; relative paths are taken
    /// against `base`, the folder of the file that names it) to a canonical path of a
    /// regular file the scene may read.
    pub fn resolve(&self, base: &Path, asset: &str) -> Result<PathBuf, AssetError> {
        let named = Path::new(asset);
        let joined = if named.is_absolute() { named.to_path_buf() } else { base.join(named) };
        let outside = || AssetError::OutsideRoot { scene: self.scene.clone(), asset: asset.to_string(), root: self.root.clone() };
        if self.access == AssetAccess::InsideRoot && (named.is_absolute() || named.components().any(|c| matches!(c, Component::Prefix(_)))) {
            return Err(outside());
        }
        let canonical = joined.canonicalize().map_err(|source| AssetError::Io { scene: self.scene.clone(), asset: joined.clone(), source })?;
        // Checked after canonicalizing, so `..` and symlinks that leave the root are caught.
        if self.access == AssetAccess::InsideRoot && !canonical.starts_with(&self.root) {
            return Err(outside());
        }
        let meta = std::fs::metadata(&canonical).map_err(|source| AssetError::Io { scene: self.scene.clone(), asset: canonical.clone(), source })?;
        if !meta.is_file() {
            return Err(AssetError::NotRegularFile { scene: self.scene.clone(), asset: canonical });
        }
        Ok(canonical)
    }

    /// Reads `path` (from [`AssetRoot::resolve`]), refusing more than `max` bytes.
    pub fn read(&self, path: &Path, max: u64) -> Result<Vec<u8>, AssetError> {
        let too_large = || AssetError::TooLarge { scene: self.scene.clone(), asset: path.to_path_buf(), max };
        let (file, size) = open_regular(&self.scene, path)?;
        if size > max {
            return Err(too_large());
        }
        read_at_most(file, size, max).map_err(|source| AssetError::Io { scene: self.scene.clone(), asset: path.to_path_buf(), source })?.ok_or_else(too_large)
    }
}

/// Opens `file` after checking that it is a regular file, and returns it with its size.
/// The check runs before opening (opening a FIFO would block) and again on the open
/// handle (the path may have been replaced in between). `scene` names the scene file in
/// errors.
pub(crate) fn open_regular(scene: &Path, file: &Path) -> Result<(File, u64), AssetError> {
    let io = |source| AssetError::Io { scene: scene.to_path_buf(), asset: file.to_path_buf(), source };
    let not_regular = || AssetError::NotRegularFile { scene: scene.to_path_buf(), asset: file.to_path_buf() };
    if !std::fs::metadata(file).map_err(io)?.is_file() {
        return Err(not_regular());
    }
    let handle = File::open(file).map_err(io)?;
    let meta = handle.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(not_regular());
    }
    Ok((handle, meta.len()))
}

/// Reads at most `max` bytes of `handle` (opened by [`open_regular`]); `None` when it
/// holds more. `take` bounds the read even if the file grows after its size was checked;
/// the buffer is reserved fallibly, so a file larger than the memory left is an error.
pub(crate) fn read_at_most(handle: File, size_hint: u64, max: u64) -> std::io::Result<Option<Vec<u8>>> {
    let want = size_hint.min(max);
    let mut bytes = Vec::new();
    usize::try_from(want).ok().and_then(|n| bytes.try_reserve_exact(n).ok()).ok_or_else(|| std::io::Error::new(std::io::ErrorKind::OutOfMemory, format!("cannot allocate {want} bytes to read it")))?;
    handle.take(max.saturating_add(1)).read_to_end(&mut bytes)?;
    Ok((bytes.len() as u64 <= max).then_some(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_escapes_and_non_files_but_reads_inside() {
        let dir = std::env::temp_dir().join(format!("gait-assets-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("scene/tex")).unwrap();
        std::fs::write(dir.join("scene/tex/a.bin"), [1u8, 2, 3]).unwrap();
        std::fs::write(dir.join("secret.bin"), [9u8]).unwrap();
        let scene = dir.join("scene/s.gltf");
        let root = AssetRoot::for_scene(&scene, AssetAccess::InsideRoot, None).unwrap();
        let base = dir.join("scene");
        let inside = root.resolve(&base, "tex/a.bin").unwrap();
        assert_eq!(root.read(&inside, 3).unwrap(), [1, 2, 3]);
        assert!(matches!(root.read(&inside, 2), Err(AssetError::TooLarge { .. })));
        assert!(matches!(root.resolve(&base, "../secret.bin"), Err(AssetError::OutsideRoot { .. })));
        assert!(matches!(root.resolve(&base, "/etc/passwd"), Err(AssetError::OutsideRoot { .. })));
        assert!(matches!(root.resolve(&base, "tex"), Err(AssetError::NotRegularFile { .. })));
        let anywhere = AssetRoot::for_scene(&scene, AssetAccess::Anywhere, None).unwrap();
        assert!(anywhere.resolve(&base, "../secret.bin").is_ok());
        assert!(matches!(anywhere.resolve(&base, "/dev/zero"), Err(AssetError::NotRegularFile { .. })));
        // A named root above the scene's folder serves `..` inside it, and nothing past it.
        let library = AssetRoot::for_scene(&scene, AssetAccess::InsideRoot, Some(&dir)).unwrap();
        assert_eq!(library.root(), dir.canonicalize().unwrap());
        assert_eq!(library.read(&library.resolve(&base, "../secret.bin").unwrap(), 1).unwrap(), [9]);
        assert!(matches!(library.resolve(&base, "../../../../../../../../etc/passwd"), Err(AssetError::OutsideRoot { .. })));
        assert!(matches!(library.resolve(&base, "/etc/passwd"), Err(AssetError::OutsideRoot { .. })));
        // A named root must hold the scene.
        let e = AssetRoot::for_scene(&scene, AssetAccess::InsideRoot, Some(&dir.join("scene/tex"))).unwrap_err();
        assert!(matches!(e, AssetError::SceneOutsideRoot { .. }) && e.to_string().contains("s.gltf"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
