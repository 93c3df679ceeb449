//! What the fuzz targets share: a scratch folder per process and the load options they
//! load under (docs/architecture.md § Hardening, CONTRIBUTING.md § Fuzzing).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use gait_importers::{AssetAccess, LoadLimits, LoadOptions};

/// A folder of this process's own under the system temp folder, made once. Targets that
/// need files (the USD reader opens paths) write their input there.
pub fn scratch_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("gait-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("scene")).expect("scratch folder");
        // A file outside the scene's folder: assets that reach it must be refused.
        std::fs::write(dir.join("outside.bin"), [0u8; 64]).expect("scratch file");
        dir
    })
}

/// Writes `bytes` as `scene/NAME` in the scratch folder and returns its path.
pub fn scene_file(name: &str, bytes: &[u8]) -> PathBuf {
    let path = scratch_dir().join("scene").join(name);
    std::fs::write(&path, bytes).expect("scratch scene file");
    path
}

/// Limits well below the defaults, so one input cannot take the fuzzer's whole memory
/// (libFuzzer's `-rss_limit_mb` defaults to 2 GB) while every limit is still exercised.
pub fn options() -> LoadOptions {
    LoadOptions {
        limits: LoadLimits {
            max_file_bytes: 16 << 20,
            max_triangles: 2_000_000,
            max_instances: 20_000,
            max_texture_bytes: 64 << 20,
            max_nesting_depth: 64,
        },
        assets: AssetAccess::InsideRoot,
    }
}

/// Separates the files of a multi-file input (`fuzz/make_seeds.py` writes the same).
pub const FILE_SEPARATOR: &[u8] = b"\n--gait-fuzz-file--\n";

/// Splits `data` at each [`FILE_SEPARATOR`].
pub fn split_files(data: &[u8]) -> Vec<&[u8]> {
    let mut parts = Vec::new();
    let mut rest = data;
    while let Some(at) = rest.windows(FILE_SEPARATOR.len()).position(|w| w == FILE_SEPARATOR) {
        parts.push(&rest[..at]);
        rest = &rest[at + FILE_SEPARATOR.len()..];
    }
    parts.push(rest);
    parts
}
