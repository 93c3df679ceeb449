//! Load budgets: how big a scene a load may build before it is refused
//! (docs/architecture.md § Hardening).
//!
//! A crafted file a few kilobytes long can describe terabytes (nested instancers, shared
//! meshes, wrapped counts). Every importer charges what it builds to one [`LoadBudget`]
//! as the scene grows, so the load stops with a [`LimitError`] naming the limit and the
//! file long before memory runs out.

use std::path::{Path, PathBuf};

/// Upper bounds on what one scene load may build. The defaults are generous (a large
/// production set fits); a host that loads untrusted files may lower them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadLimits {
    /// Bytes of one scene file or referenced asset read from disk (or one usdz entry).
    /// Default 2 GiB.
    pub max_file_bytes: u64,
    /// Triangles in the whole scene, after instancing. Default 50 million.
    pub max_triangles: u64,
    /// Meshes (instances included) in the whole scene. Default 1 million.
    pub max_instances: u64,
    /// Decoded texture bytes (RGBA8) in the whole scene, counted at the size each texture
    /// is kept at (after [`max_texture_side`](Self::max_texture_side)). Default 4 GiB.
    pub max_texture_bytes: u64,
    /// Longest side, in pixels, a texture is kept at: a larger image is decoded, then
    /// box-filtered down to fit (aspect ratio kept), one image at a time per decoder
    /// thread. Default 1024: the renderer draws views a few hundred pixels a side, so
    /// more texels are never seen, and eight 11000² textures would need 3.9 GB.
    pub max_texture_side: u32,
    /// Depth of any nesting the loaders follow: prim and node hierarchies, instancer and
    /// reference chains, text nesting. Default 256.
    pub max_nesting_depth: u32,
}

impl Default for LoadLimits {
    fn default() -> Self {
        Self {
            max_file_bytes: 2 << 30,
            max_triangles: 50_000_000,
            max_instances: 1_000_000,
            max_texture_bytes: 4 << 30,
            max_texture_side: 1024,
            max_nesting_depth: 256,
        }
    }
}

/// Which [`LoadLimits`] field a load exceeded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limit {
    /// [`LoadLimits::max_file_bytes`].
    FileBytes,
    /// [`LoadLimits::max_triangles`].
    Triangles,
    /// [`LoadLimits::max_instances`].
    Instances,
    /// [`LoadLimits::max_texture_bytes`].
    TextureBytes,
    /// [`LoadLimits::max_nesting_depth`].
    NestingDepth,
}

impl Limit {
    /// The field's name, as hosts spell it (`max_triangles`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Limit::FileBytes => "max_file_bytes",
            Limit::Triangles => "max_triangles",
            Limit::Instances => "max_instances",
            Limit::TextureBytes => "max_texture_bytes",
            Limit::NestingDepth => "max_nesting_depth",
        }
    }
}

/// A load that would exceed one of its [`LoadLimits`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}: load limit {} exceeded: needs at least {needed}, the limit is {max}", file.display(), limit.name())]
pub struct LimitError {
    /// The file being read when the limit was reached.
    pub file: PathBuf,
    /// Which limit.
    pub limit: Limit,
    /// What the load needed so far (a lower bound: it stopped there).
    pub needed: u64,
    /// The limit's value.
    pub max: u64,
}

/// What one load has built so far, checked against its [`LoadLimits`] at every charge.
#[derive(Clone, Debug)]
pub struct LoadBudget {
    limits: LoadLimits,
    triangles: u64,
    instances: u64,
    texture_bytes: u64,
}

impl LoadBudget {
    /// An empty budget under `limits`.
    pub fn new(limits: LoadLimits) -> Self {
        Self { limits, triangles: 0, instances: 0, texture_bytes: 0 }
    }

    /// The limits this budget checks.
    pub fn limits(&self) -> &LoadLimits {
        &self.limits
    }

    /// Charges one mesh of `triangles` triangles, read from `file`.
    pub fn add_mesh(&mut self, file: &Path, triangles: u64) -> Result<(), LimitError> {
        self.instances = charge(file, Limit::Instances, self.instances, 1, self.limits.max_instances)?;
        self.triangles = charge(file, Limit::Triangles, self.triangles, triangles, self.limits.max_triangles)?;
        Ok(())
    }

    /// Charges `bytes` of decoded texture, read from `file`.
    pub fn add_texture_bytes(&mut self, file: &Path, bytes: u64) -> Result<(), LimitError> {
        self.texture_bytes = charge(file, Limit::TextureBytes, self.texture_bytes, bytes, self.limits.max_texture_bytes)?;
        Ok(())
    }

    /// Checks that one image of `bytes` decoded at full size (RGBA8) fits
    /// `max_texture_bytes`: the decode is transient (the texture is kept smaller, and
    /// charged at that size), but it must fit all the same.
    pub fn check_texture_decode(&self, file: &Path, bytes: u64) -> Result<(), LimitError> {
        check(file, Limit::TextureBytes, bytes, self.limits.max_texture_bytes)
    }

    /// Checks that a file or entry of `bytes` may be read.
    pub fn check_file_bytes(&self, file: &Path, bytes: u64) -> Result<(), LimitError> {
        check(file, Limit::FileBytes, bytes, self.limits.max_file_bytes)
    }

    /// Checks that nesting `depth` (0 = top level) may be entered.
    pub fn check_depth(&self, file: &Path, depth: usize) -> Result<(), LimitError> {
        check(file, Limit::NestingDepth, depth as u64, u64::from(self.limits.max_nesting_depth))
    }
}

fn check(file: &Path, limit: Limit, needed: u64, max: u64) -> Result<(), LimitError> {
    if needed > max {
        return Err(LimitError { file: file.to_path_buf(), limit, needed, max });
    }
    Ok(())
}

fn charge(file: &Path, limit: Limit, so_far: u64, more: u64, max: u64) -> Result<u64, LimitError> {
    let total = so_far.saturating_add(more);
    check(file, limit, total, max)?;
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charges_accumulate_and_name_the_limit() {
        let limits = LoadLimits { max_triangles: 10, max_instances: 2, ..LoadLimits::default() };
        let mut budget = LoadBudget::new(limits);
        let f = Path::new("a.gltf");
        budget.add_mesh(f, 6).unwrap();
        let e = budget.add_mesh(f, 6).unwrap_err();
        assert_eq!((e.limit, e.needed, e.max), (Limit::Triangles, 12, 10));
        assert!(e.to_string().contains("a.gltf: load limit max_triangles exceeded"), "{e}");
        let e = budget.add_mesh(f, 0).unwrap_err();
        assert_eq!(e.limit, Limit::Instances);
        assert!(budget.add_texture_bytes(f, u64::MAX).is_err());
        assert!(budget.check_depth(f, 256).is_ok() && budget.check_depth(f, 257).is_err());
    }
}
