//! The fuzz targets ([`targets`]), what they share (a scratch folder, the load options
//! they load under) and the smoke run that replays their corpora in the test profile
//! ([`smoke`]); docs/architecture.md § Hardening, CONTRIBUTING.md § Fuzz.

mod c_abi_structs;
pub mod smoke;
pub mod targets;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use gait_importers::{AssetAccess, LoadLimits, LoadOptions};

/// A folder of this thread's own under the system temp folder, made on first use.
/// Targets that need files (the USD reader opens paths) write their input there; one per
/// thread, so the smoke test's targets, run side by side, never read each other's files.
pub fn scratch_dir() -> PathBuf {
    thread_local! {
        static DIR: PathBuf = {
            static NEXT: AtomicUsize = AtomicUsize::new(0);
            let n = NEXT.fetch_add(1, Ordering::Relaxed);
            let dir = std::env::temp_dir().join(format!("gait-fuzz-{}-{n}", std::process::id()));
            std::fs::create_dir_all(dir.join("scene")).expect("scratch folder");
            // A file outside the scene's folder (the asset root): assets that reach it must be refused.
            std::fs::write(dir.join("outside.bin"), [0u8; 64]).expect("scratch file");
            dir
        };
    }
    DIR.with(PathBuf::clone)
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
            max_texture_side: 256,
            max_nesting_depth: 64,
        },
        assets: AssetAccess::InsideRoot,
        asset_root: None,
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

/// A 6 × 2.6 × 4 m room (an inward box) with a 0.5 m cube labelled `box` in it, for
/// targets that move scene meshes.
pub fn small_room() -> gait_runtime::Scene {
    use gait_runtime::{Material, Mesh, Scene, SceneMetadata};
    use glam::Vec3;
    let cube = |min: Vec3, max: Vec3, inward: bool, id: u32, label: &str| {
        let c = |i: usize| Vec3::new(if i & 1 == 0 { min.x } else { max.x }, if i & 2 == 0 { min.y } else { max.y }, if i & 4 == 0 { min.z } else { max.z });
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let mut indices = Vec::new();
        for q in quads {
            for mut t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
                if inward {
                    t.swap(1, 2);
                }
                indices.extend(t.iter().map(|&i| i as u32));
            }
        }
        let mut m = Mesh { name: label.into(), label: label.into(), instance_id: id, positions: (0..8).map(c).collect(), normals: vec![], uvs: vec![], indices, material: Material::default() };
        m.compute_normals();
        m
    };
    let mut scene = Scene::new(SceneMetadata { name: "fuzz".into(), source: "fuzz".into(), unit_scale: 1.0, warnings: vec![] });
    scene.meshes.push(cube(Vec3::ZERO, Vec3::new(6.0, 2.6, 4.0), true, 1, "room"));
    scene.meshes.push(cube(Vec3::new(1.0, 0.0, 1.0), Vec3::new(1.5, 0.5, 1.5), false, 2, "box"));
    scene
}

/// Samples every subject of `scene` at 16 times over its motion and a little beyond (the
/// tracks, the figure's pose, the posed meshes), so the targets reach the motion code.
pub fn sample_subjects(scene: &gait_runtime::Scene) {
    for subject in &scene.subjects {
        let d = subject.duration_s();
        let d = if d.is_finite() { d.clamp(0.0, 1e6) } else { 0.0 };
        for k in 0..16 {
            let t = -0.5 + (d + 1.0) * k as f32 / 15.0;
            let state = subject.state_at(t);
            let _ = state.center();
            let _ = subject.posed_meshes(t);
        }
    }
}
