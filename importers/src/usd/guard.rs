//! The asset resolver every USD load goes through (docs/architecture.md § Hardening).
//!
//! openusd reads every layer, package and package entry through an [`ar::Resolver`]
//! (`StageBuilder::resolver`), so this one sees each asset before a byte of it is read:
//!
//! - **Where:** an asset must be a regular file, and by default under the asset root
//!   ([`crate::root_folder`]: the host's, else the working directory holding the root
//!   layer, else the root layer's folder) or inside its package. Absolute paths named by a
//!   layer, URIs (`file://`...) and `..` escapes (checked after canonicalizing, so
//!   symlinks count) are refused unless the host allows [`AssetAccess::Anywhere`]. A reference to `/dev/zero` is refused at
//!   resolve time and never opened.
//! - **How much:** a file or package entry is read only up to `max_file_bytes`.
//! - **What:** a crate layer passes [`crate_check`](super::crate_check), a text layer the
//!   nesting pre-scan ([`text_check`](super::text_check)), a package
//!   [`Package::parse`](super::package::Package::parse) (stored entries only).
//!
//! openusd treats an asset the resolver cannot give as a missing one (a composition
//! warning), so the resolver also records the first refusal; the loader turns it into the
//! load's error. Validated bytes are kept, so openusd parses exactly what was checked.

use std::collections::HashMap;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

use openusd::ar::{self, Resolver};

use super::crate_check::{self, CrateLimits, CrateProblem};
use super::package::{Package, PackageProblem};
use super::{text_check, UsdError};
use crate::{AssetAccess, AssetError, AssetRoot, LimitError, LoadLimits, LoadOptions};

/// What a load may read, and what it found. Shared by the resolver openusd holds and the
/// walker (textures).
pub struct Guard {
    /// The root layer as given (errors name it).
    scene: PathBuf,
    /// The canonical folder assets must lie in, and the bounded reads under it.
    assets: AssetRoot,
    /// The canonical root layer (always readable, even through a symlink).
    root_file: PathBuf,
    limits: LoadLimits,
    state: Mutex<State>,
}

#[derive(Default)]
struct State {
    /// Identifier → the asset path as a layer authored it (for messages and the
    /// absolute-path rule).
    authored: HashMap<String, String>,
    /// Validated layer bytes by resolved path.
    layers: HashMap<String, Vec<u8>>,
    /// Validated packages by canonical path.
    packages: HashMap<PathBuf, Arc<Package>>,
    /// The first refusal.
    error: Option<UsdError>,
}

/// Whether `asset` starts with a URI scheme (`file:`, `http:`...; one-letter schemes are
/// Windows drive letters).
fn has_scheme(asset: &str) -> bool {
    match asset.find(':') {
        Some(i) if i > 1 => asset[..i].chars().all(|c| c.is_ascii_alphanumeric() || "+.-".contains(c)) && asset.as_bytes()[0].is_ascii_alphabetic(),
        _ => false,
    }
}

impl Guard {
    /// The guard of a load of `scene` (an existing file) under `options`' limits, asset
    /// access and asset root.
    pub fn new(scene: &Path, options: &LoadOptions) -> Result<Arc<Self>, UsdError> {
        let io = |e: io::Error| UsdError::Io { path: scene.to_path_buf(), cause: e.to_string() };
        let root_file = scene.canonicalize().map_err(io)?;
        let assets = AssetRoot::for_scene(scene, options.assets, options.asset_root.as_deref())?;
        Ok(Arc::new(Self { scene: scene.to_path_buf(), assets, root_file, limits: options.limits, state: Mutex::new(State::default()) }))
    }

    fn state(&self) -> MutexGuard<'_, State> {
        // A panic while the lock was held left nothing half-written that matters here.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Takes the first refusal recorded so far.
    pub fn take_error(&self) -> Option<UsdError> {
        self.state().error.take()
    }

    fn refuse(&self, e: UsdError) -> io::Error {
        let msg = e.to_string();
        let mut st = self.state();
        if st.error.is_none() {
            st.error = Some(e);
        }
        io::Error::new(io::ErrorKind::PermissionDenied, msg)
    }

    fn outside(&self, asset: &str) -> UsdError {
        UsdError::Asset(AssetError::OutsideRoot { scene: self.scene.clone(), asset: asset.to_string(), root: self.assets.root().to_path_buf() })
    }

    /// The canonical regular file at identifier `id`, `Ok(None)` when it does not exist.
    fn locate(&self, id: &str) -> Result<Option<PathBuf>, UsdError> {
        let authored = self.state().authored.get(id).cloned();
        let named = authored.as_deref().unwrap_or(id);
        if self.assets.access() == AssetAccess::InsideRoot && (has_scheme(named) || Path::new(named).is_absolute()) && authored.is_some() {
            return Err(self.outside(named));
        }
        let path = Path::new(id);
        let canonical = match path.canonicalize() {
            Ok(c) => c,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(UsdError::Asset(AssetError::Io { scene: self.scene.clone(), asset: path.to_path_buf(), source: e })),
        };
        // Checked on the canonical path, so `..` and symlinks that leave the root count.
        if self.assets.access() == AssetAccess::InsideRoot && canonical != self.root_file && !canonical.starts_with(self.assets.root()) {
            return Err(self.outside(named));
        }
        match std::fs::metadata(&canonical) {
            Ok(m) if m.is_file() => Ok(Some(canonical)),
            Ok(_) => Err(UsdError::Asset(AssetError::NotRegularFile { scene: self.scene.clone(), asset: canonical })),
            Err(source) => Err(UsdError::Asset(AssetError::Io { scene: self.scene.clone(), asset: canonical, source })),
        }
    }

    /// Reads the regular file `path` (from [`Guard::locate`]), at most `max_file_bytes`.
    fn read_file(&self, path: &Path) -> Result<Vec<u8>, UsdError> {
        let max = self.limits.max_file_bytes;
        let len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        if len > max {
            return Err(LimitError { file: path.to_path_buf(), limit: crate::Limit::FileBytes, needed: len, max }.into());
        }
        Ok(self.assets.read(path, max)?)
    }

    /// The validated package at canonical `path`.
    fn package(&self, path: &Path) -> Result<Arc<Package>, UsdError> {
        let cached = self.state().packages.get(path).cloned();
        if let Some(p) = cached {
            return Ok(p);
        }
        let bytes = self.read_file(path)?;
        self.parse_package(path, bytes)
    }

    fn parse_package(&self, path: &Path, bytes: Vec<u8>) -> Result<Arc<Package>, UsdError> {
        let package = Package::parse(bytes, self.limits.max_file_bytes).map_err(|e| match e {
            PackageProblem::Invalid(cause) => UsdError::Package { path: path.to_path_buf(), cause },
            PackageProblem::EntryTooLarge { name, size } => {
                LimitError { file: PathBuf::from(format!("{}[{name}]", path.display())), limit: crate::Limit::FileBytes, needed: size, max: self.limits.max_file_bytes }.into()
            }
        })?;
        let package = Arc::new(package);
        self.state().packages.insert(path.to_path_buf(), package.clone());
        Ok(package)
    }

    /// Checks the bytes of layer `name` before openusd parses them.
    fn check_layer(&self, name: &Path, bytes: &[u8]) -> Result<(), UsdError> {
        let limits = CrateLimits { max_decoded_bytes: self.limits.max_file_bytes, max_depth: self.limits.max_nesting_depth };
        if bytes.starts_with(crate_check::MAGIC) {
            return crate_check::check_crate(bytes, limits).map_err(|e| match e {
                CrateProblem::Corrupt(cause) => UsdError::CorruptCrate { path: self.scene.clone(), cause: format!("layer {}: {cause}", name.display()) },
                CrateProblem::Limit { limit, needed } => {
                    let max = match limit {
                        crate::Limit::NestingDepth => u64::from(self.limits.max_nesting_depth),
                        _ => self.limits.max_file_bytes,
                    };
                    LimitError { file: name.to_path_buf(), limit, needed, max }.into()
                }
            });
        }
        if bytes.starts_with(b"PK") {
            return Ok(()); // a nested package: openusd refuses those itself
        }
        let max = self.limits.max_nesting_depth;
        let (depth, line) = text_check::nesting_depth(bytes, max);
        if depth > max {
            let file = PathBuf::from(format!("{}:{line}", name.display()));
            return Err(LimitError { file, limit: crate::Limit::NestingDepth, needed: u64::from(depth), max: u64::from(max) }.into());
        }
        Ok(())
    }

    /// The bytes of resolved asset `resolved` (a file or `package[entry]`), located and
    /// bounded; `layer` asks for the layer content checks as well.
    fn read_asset(&self, resolved: &str, layer: bool) -> Result<Vec<u8>, UsdError> {
        let cached = self.state().layers.get(resolved).cloned();
        if let Some(b) = cached {
            return Ok(b);
        }
        let missing = || UsdError::Asset(AssetError::Io { scene: self.scene.clone(), asset: PathBuf::from(resolved), source: io::ErrorKind::NotFound.into() });
        let bytes = if let Some((outer, inner)) = package_parts(resolved) {
            let path = self.locate(&outer)?.ok_or_else(missing)?;
            let package = self.package(&path)?;
            package.entry(&inner).ok_or_else(missing)?.to_vec()
        } else {
            let path = self.locate(resolved)?.ok_or_else(missing)?;
            let bytes = self.read_file(&path)?;
            if bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(b"PK\x05\x06") {
                // A package: served whole (openusd reads its directory), checked first.
                // (The lock is released before parsing, which takes it again.)
                let cached = self.state().packages.get(&path).cloned();
                let package = match cached {
                    Some(p) => p,
                    None => self.parse_package(&path, bytes)?,
                };
                return Ok(package.bytes.clone());
            }
            bytes
        };
        if layer {
            self.check_layer(Path::new(resolved), &bytes)?;
            self.state().layers.insert(resolved.to_string(), bytes.clone());
        }
        Ok(bytes)
    }

    /// Reads a texture `resolved` (an identifier or resolved path), under the same rules
    /// as layers. `Err` for a refusal (also recorded as the load's error) or a missing
    /// file.
    pub fn read_texture(&self, resolved: &str) -> Result<Vec<u8>, String> {
        self.read_asset(resolved, false).map_err(|e| {
            let msg = e.to_string();
            if !matches!(&e, UsdError::Asset(AssetError::Io { .. })) {
                self.refuse(e);
            }
            msg
        })
    }

    /// The identifier of `asset` authored in the layer at `anchor` (openusd's default
    /// rules); remembers how it was authored for the absolute-path rule and messages.
    pub fn identifier(&self, asset: &str, anchor: Option<&ar::ResolvedPath>) -> String {
        let id = ar::DefaultResolver::new().create_identifier(asset, anchor);
        // Only paths a layer names are subject to the absolute-path rule (the root layer's
        // own path is the user's).
        if anchor.is_some() && !id.is_empty() {
            self.state().authored.entry(id.clone()).or_insert_with(|| asset.to_string());
        }
        id
    }
}

/// `pkg.usdz[entry]` split into its canonical package identifier and entry.
fn package_parts(resolved: &str) -> Option<(String, String)> {
    if !ar::is_package_relative_path(resolved) {
        return None;
    }
    ar::split_package_relative_path_outer(resolved)
}

/// The resolver openusd is given: openusd's default identifier rules, with every resolve
/// and read checked by the [`Guard`].
pub struct GuardedResolver {
    guard: Arc<Guard>,
}

impl GuardedResolver {
    /// The resolver of `guard`'s load.
    pub fn new(guard: Arc<Guard>) -> Self {
        Self { guard }
    }
}

impl Resolver for GuardedResolver {
    fn create_identifier(&self, asset_path: &str, anchor: Option<&ar::ResolvedPath>) -> String {
        self.guard.identifier(asset_path, anchor)
    }

    fn resolve(&self, asset_path: &str) -> Option<ar::ResolvedPath> {
        let result = match package_parts(asset_path) {
            Some((outer, inner)) => self.guard.locate(&outer).and_then(|p| match p {
                None => Ok(None),
                Some(path) => {
                    let package = self.guard.package(&path)?;
                    let nested = ar::is_package_relative_path(&inner);
                    Ok((nested || package.entry(&inner).is_some()).then(|| ar::join_package_relative_path(&path.to_string_lossy(), &inner)))
                }
            }),
            None => self.guard.locate(asset_path).map(|p| p.map(|p| p.to_string_lossy().into_owned())),
        };
        match result {
            Ok(found) => found.map(ar::ResolvedPath::new),
            Err(e) => {
                self.guard.refuse(e);
                None
            }
        }
    }

    fn resolve_for_new_asset(&self, _asset_path: &str) -> Option<ar::ResolvedPath> {
        None // loads never write
    }

    fn open_asset(&self, resolved_path: &ar::ResolvedPath) -> io::Result<Box<dyn ar::Asset>> {
        let resolved = resolved_path.to_string_lossy();
        match self.guard.read_asset(&resolved, true) {
            Ok(bytes) => Ok(Box::new(io::Cursor::new(bytes))),
            Err(UsdError::Asset(AssetError::Io { source, .. })) if source.kind() == io::ErrorKind::NotFound => Err(source),
            Err(e) => Err(self.guard.refuse(e)),
        }
    }

    fn identity(&self) -> String {
        format!("gait-guarded:{}:{:?}", self.guard.assets.root().display(), self.guard.assets.access())
    }
}
