//! The renderer on a backend other than Vulkan, through the real binary: with
//! `WGPU_BACKEND=gl` it either renders, or fails with one clear line that names the
//! adapter's backend and the Vulkan driver to install; never a panic (exit 101) or a
//! signal (docs/architecture.md § Hardening).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gait_with_backend(backend: &str, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gait")).env("WGPU_BACKEND", backend).args(args).output().expect("running gait")
}

/// `gait` as on a machine without a Vulkan driver: the Vulkan loader is pointed at a
/// driver list that does not exist, every backend allowed.
fn gait_without_vulkan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gait"))
        .env_remove("WGPU_BACKEND")
        .env("VK_DRIVER_FILES", "/nonexistent/gait-no-vulkan.json")
        .env("VK_ICD_FILENAMES", "/nonexistent/gait-no-vulkan.json")
        .args(args)
        .output()
        .expect("running gait")
}

/// A fresh empty directory under the target directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("backend-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Exit 0, or exit 1 with exactly one error line that says what was found (naming
/// `backend_word`, where an adapter was found at all) and what to install. Returns true
/// when it worked.
fn works_or_says_what_to_install(what: &str, out: &Output, backend_word: Option<&str>) -> bool {
    let err = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => true,
        Some(1) => {
            let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
            assert_eq!(lines.len(), 1, "{what}: one error line, printed once: {err}");
            assert!(!err.contains("please report") && !err.contains("internal error"), "{what}: a clear error, not a bug report: {err}");
            assert!(lines[0].contains("mesa-vulkan-drivers"), "{what}: says what to install: {err}");
            if let Some(word) = backend_word.filter(|_| !lines[0].contains("no graphics adapter found")) {
                assert!(lines[0].contains(word), "{what}: names the backend ({word}): {err}");
            }
            eprintln!("{what}: no usable adapter here: {}", lines[0]);
            false
        }
        other => panic!("{what}: exit {other:?} (a panic is 101, None a signal): {err}"),
    }
}

#[test]
fn gl_backend_renders_or_says_what_to_install() {
    let dir = scratch("gl-render");
    let (color, depth, ids) = (dir.join("color.png"), dir.join("depth.png"), dir.join("ids.png"));
    let out = gait_with_backend(
        "gl",
        &["render", "--scene", "builtin:room", "--size", "32", "--out", color.to_str().unwrap(), "--depth", depth.to_str().unwrap(), "--ids", ids.to_str().unwrap()],
    );
    if works_or_says_what_to_install("gait render", &out, Some("Gl")) {
        for (name, path) in [("color", &color), ("depth", &depth), ("ids", &ids)] {
            let image = image::open(path).unwrap_or_else(|e| panic!("{name}: {e}")).to_rgb8();
            assert_eq!(image.dimensions(), (32, 32), "{name}");
            let first = image.get_pixel(0, 0);
            assert!(image.pixels().any(|p| p != first), "{name}: the room is seen, not one flat color");
        }
    }
}

#[test]
fn gl_backend_tour_renders_or_says_what_to_install() {
    let dir = scratch("gl-tour");
    let out = gait_with_backend(
        "gl",
        &[
            "tour", "--scene", "builtin:room", "--no-policy", "--popsize", "4", "--generations", "1", "--start-candidates", "2", "--aesthetic-size", "32", "--plan-size", "24", "--out",
            dir.to_str().unwrap(), "--frame-size", "0",
        ],
    );
    if works_or_says_what_to_install("gait tour", &out, Some("Gl")) {
        assert_eq!(std::fs::read_dir(dir.join("keyframes")).unwrap().count(), 16);
    }
}

#[test]
fn a_backend_without_adapters_is_one_clear_error() {
    // Metal exists only on Apple platforms: no adapter anywhere else.
    if cfg!(target_vendor = "apple") {
        return;
    }
    let out = gait_with_backend("metal", &["render", "--scene", "builtin:room", "--size", "16", "--out", scratch("metal").join("v.png").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("WGPU_BACKEND") && err.contains("metal") && err.contains("mesa-vulkan-drivers"), "{err}");
    assert_eq!(err.lines().filter(|l| l.starts_with("error:")).count(), 1, "{err}");
}

#[test]
fn without_a_vulkan_driver_the_renderer_works_or_says_what_to_install() {
    let dir = scratch("no-vulkan");
    let color = dir.join("color.png");
    let out = gait_without_vulkan(&["render", "--scene", "builtin:room", "--size", "24", "--out", color.to_str().unwrap(), "--depth", dir.join("depth.png").to_str().unwrap()]);
    if works_or_says_what_to_install("gait render without Vulkan", &out, Some("Gl")) {
        let image = image::open(&color).unwrap().to_rgb8();
        let first = image.get_pixel(0, 0);
        assert!(image.pixels().any(|p| p != first), "the room is seen");
    }
}
