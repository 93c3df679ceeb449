//! Hostile USD files through the real binary (docs/architecture.md § Hardening):
//! `gait info --scene FILE` under a 4 GiB address-space cap and a 60 s wall clock must
//! exit with code 1 (not a signal: no abort, no stack overflow, no OOM kill) and print one
//! error naming the file and the cause.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const TIMEOUT: Duration = Duration::from_secs(60);

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gait-cli-hardening-usd-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `gait info --scene FILE [extra]` with `ulimit -v 4 GiB`; (exit code, stdout,
/// stderr). Panics if it runs past [`TIMEOUT`] (killed) or ends by a signal.
fn gait_info(scene: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 4194304; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_gait"))
        .args(["info", "--scene"])
        .arg(scene)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{}: gait info ran past {TIMEOUT:?}", scene.display());
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    // The outputs are small (one error line or an info summary), so they fit the pipes
    // while the child runs.
    let (mut out, mut err) = (String::new(), String::new());
    std::io::Read::read_to_string(child.stdout.as_mut().unwrap(), &mut out).unwrap();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    let code = status.code().unwrap_or_else(|| panic!("{}: gait info ended by a signal ({status}); stderr: {err}", scene.display()));
    (code, out, err)
}

fn refused(scene: &Path, extra: &[&str], cause: &str) {
    let (code, _, err) = gait_info(scene, extra);
    assert_eq!(code, 1, "{}: exit code {code}; stderr: {err}", scene.display());
    let name = scene.file_name().unwrap().to_string_lossy();
    assert!(err.starts_with("error: ") && err.contains(&*name) && err.contains(cause), "{}: expected {cause:?} in: {err}", scene.display());
    assert!(!err.contains("panicked") && !err.contains("RUST_BACKTRACE"), "{err}");
}

fn u64s(values: &[u64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A ~100-byte crate file whose TOKENS section states a terabyte-sized compressed block.
fn terabyte_crate() -> Vec<u8> {
    let tb = 1u64 << 40;
    let mut b = b"PXR-USDC".to_vec();
    b.extend([0, 8, 0, 0, 0, 0, 0, 0]);
    b.extend(56u64.to_le_bytes()); // TOC after the 24-byte section body
    b.extend([0u8; 8]);
    b.extend(u64s(&[1, tb, tb]));
    b.extend(1u64.to_le_bytes());
    b.extend(b"TOKENS\0\0\0\0\0\0\0\0\0\0");
    b.extend(u64s(&[32, 24]));
    b
}

fn instancer(name: &str, proto: &str, n: usize, body: &str) -> String {
    let idx = vec!["0"; n].join(", ");
    let pos = (0..n).map(|i| format!("({i}, 0, 0)")).collect::<Vec<_>>().join(", ");
    format!("def PointInstancer \"{name}\" {{\n rel prototypes = [<{proto}>]\n int[] protoIndices = [{idx}]\n point3f[] positions = [{pos}]\n{body}}}\n")
}

/// A zip with one deflate entry claiming almost 4 GiB.
fn bomb_usdz() -> Vec<u8> {
    let (name, data) = ("root.usda", [0x4bu8, 0x04, 0x00]);
    let header = |sig: u32, central: bool| {
        let mut h = sig.to_le_bytes().to_vec();
        if central {
            h.extend(20u16.to_le_bytes());
        }
        h.extend([20, 0, 0, 0, 8, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
        h.extend((data.len() as u32).to_le_bytes());
        h.extend((u32::MAX - 1).to_le_bytes());
        h.extend((name.len() as u16).to_le_bytes());
        h.extend([0, 0]);
        if central {
            h.extend([0; 14]);
        }
        h.extend(name.as_bytes());
        h
    };
    let mut z = header(0x0403_4b50, false);
    z.extend(data);
    let cd = z.len() as u32;
    let central = header(0x0201_4b50, true);
    z.extend(&central);
    z.extend(0x0605_4b50u32.to_le_bytes());
    z.extend([0, 0, 0, 0, 1, 0, 1, 0]);
    z.extend((central.len() as u32).to_le_bytes());
    z.extend(cd.to_le_bytes());
    z.extend([0, 0]);
    z
}

#[test]
fn hostile_usd_files_exit_1_with_a_clear_error() {
    let dir = temp_dir("probes");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let crate_file = write("terabyte.usdc", &terabyte_crate());
    refused(&crate_file, &[], "corrupt binary USD data");

    let cycle = write("cycle.usda", format!("#usda 1.0\ndef Xform \"W\" {{\n{}}}\n", instancer("I", "/W", 2, "")).as_bytes());
    refused(&cycle, &[], "instancing cycle");

    // Six nested instancers of ten: a million cubes from a 2 KB file.
    let mut body = "def Cube \"Box\" { double size = 0.5 }\n".to_string();
    for l in (0..6).rev() {
        let proto: String = (0..=l).map(|k| format!("/L{k}/P")).collect();
        body = instancer(&format!("L{l}"), &proto, 10, &format!("def Xform \"P\" {{\n{body}}}\n"));
    }
    let nested = write("nested.usda", format!("#usda 1.0\n{body}").as_bytes());
    refused(&nested, &["--max-instances", "10000"], "max_instances");

    let deep = write("deep.usda", format!("#usda 1.0\n{}{}", "def Xform \"N\" {\n".repeat(10_000), "}\n".repeat(10_000)).as_bytes());
    refused(&deep, &[], "max_nesting_depth");

    let bomb = write("bomb.usdz", &bomb_usdz());
    refused(&bomb, &[], "compressed (zip method 8)");

    let zero = write("zero.usda", b"#usda 1.0\ndef Xform \"W\" (references = @/dev/zero@</A>) {}\n");
    refused(&zero, &[], "outside the asset root");
    // Allowed outside the folder, /dev/zero is still not read.
    refused(&zero, &["--allow-outside-assets"], "is not a regular file");

    let big = 1u64 << 62;
    let wrap = write(
        "wrap.usda",
        format!("#usda 1.0\ndef Mesh \"Wrap\" {{\n point3f[] points = [(0,0,0), (1,0,0), (0,1,0)]\n int64[] faceVertexCounts = [{big}, {big}, {big}, {}]\n int[] faceVertexIndices = [0, 1, 2]\n normal3f[] normals = [(0,0,1), (0,0,1), (0,0,1), (0,0,1)] (interpolation = \"uniform\")\n}}\ndef Cube \"Box\" {{}}\n", big + 3).as_bytes(),
    );
    // A malformed mesh is skipped with a warning, like any other; the rest loads.
    let (code, out, err) = gait_info(&wrap, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("/Wrap: mesh skipped: faceVertexCounts sum to more than 2^64"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `gait info --scene SCENE [extra]` run in `dir`: (exit code, stdout, stderr).
fn gait_info_in(dir: &Path, scene: &str, extra: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gait")).current_dir(dir).args(["info", "--scene", scene]).args(extra).output().expect("gait runs");
    (out.status.code().expect("gait exits"), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// An asset library in the standard layout (tests/usd_reference/asset_library.py, written
/// with usd-core): run from the library's root folder, a shot that references
/// `../../assets/` and components that reference `../geo/` load with the default options;
/// run from the shot's folder they are refused, unless `--asset-root` names the library;
/// a layer outside the library stays refused from its root.
#[test]
fn an_asset_library_loads_from_its_root_folder() {
    let python = match std::env::var("GAIT_PYTHON") {
        Ok(p) if !p.is_empty() => p,
        _ => {
            assert!(std::env::var_os("CI").is_none(), "GAIT_PYTHON is not set: this test needs a Python with usd-core");
            eprintln!("skipped: GAIT_PYTHON is not set (a Python with usd-core)");
            return;
        }
    };
    let dir = temp_dir("library");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/usd_reference/asset_library.py");
    let status = Command::new(&python).arg(script).arg(&dir).status().expect("running GAIT_PYTHON");
    assert!(status.success(), "asset_library.py failed: {status}");
    let library = dir.join("library");
    // 1 floor, 5 table boxes and 2 chairs of 2 boxes, 12 triangles each.
    let (code, out, err) = gait_info_in(&library, "shots/s010/s010.usda", &[]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("triangles   120"), "{out}");

    let shot_folder = library.join("shots/s010");
    let (code, _, err) = gait_info_in(&shot_folder, "s010.usda", &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("s010.usda") && err.contains("\"../../assets/") && err.contains("outside the asset root") && err.contains("--asset-root"), "{err}");
    let (code, out, err) = gait_info_in(&shot_folder, "s010.usda", &["--asset-root", "../.."]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("triangles   120"), "{out}");

    let (code, _, err) = gait_info_in(&library, "shots/s010/escape.usda", &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("escape.usda") && err.contains("\"../../../outside.usda\"") && err.contains("outside the asset root"), "{err}");
    // A named root must hold the scene.
    let (code, _, err) = gait_info_in(&library, "shots/s010/s010.usda", &["--asset-root", "assets"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("s010.usda") && err.contains("not under the asset root"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
