//! The C host example (examples/c_host/gait_host.c), compiled with the system's C
//! compiler as plain C99 with warnings as errors, linked against the real shared
//! library, run on builtin:apartment and the living room, and run under valgrind's
//! memcheck with a policy tour on builtin:room. And the C rig test
//! (tests/c_api/rig_tour.c): a tour and a shot on the UR3e arm with the D415 (the files
//! under `../shared/rigs`), its joints read back, and bad rigs refused. And the C moving
//! subject test (tests/c_api/follow.c): the walking figure in builtin:apartment filmed
//! by an orbit, read back, exported, and bad requests refused; then learned-style shots
//! (`gait_imitate`): bad requests and models refused, and with a trained style model
//! (policies/styles, or the folder `GAIT_TEST_STYLE_MODEL` names) the figure filmed in
//! each style it knows and exported.

use std::path::{Path, PathBuf};
use std::process::Command;

const LIVING_ROOM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/scenes/living-room/furnished_living_room.gltf");

/// The folder holding this build's libgait.so: target/<profile>/deps, beside this test
/// (cargo copies it up to target/<profile> only when nothing else there is named gait).
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent().expect("target/<profile>/deps/<test>").to_path_buf()
}

/// A command running `program` against this build's libgait.so. `cargo test` puts
/// target/<profile> on LD_LIBRARY_PATH, which the loader searches before the
/// executable's runpath, so a libgait.so left there by an earlier `cargo build` (older
/// code) would be the one tested; this puts the build's own folder first.
fn against_this_build(program: impl AsRef<std::ffi::OsStr>) -> Command {
    let mut command = Command::new(program);
    command.env("LD_LIBRARY_PATH", library_dir());
    command
}

/// Compiles the C host into a fresh work folder; returns (folder, executable).
fn build_host(name: &str) -> (PathBuf, PathBuf) {
    build_c(name, "examples/c_host/gait_host.c")
}

/// Compiles `source` (relative to the repository root) into a fresh work folder; returns
/// (folder, executable).
fn build_c(name: &str, source: &str) -> (PathBuf, PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let lib = library_dir();
    assert!(lib.join("libgait.so").exists(), "libgait.so not built in {}", lib.display());
    let work = std::env::temp_dir().join(format!("gait-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&work).unwrap();
    let exe = work.join(Path::new(source).file_stem().expect("a source file name"));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O1", "-g"])
        .arg(root.join(source))
        .arg("-I")
        .arg(root.join("plugin-api/include"))
        .arg("-L")
        .arg(&lib)
        .args(["-lgait", &format!("-Wl,-rpath,{}", lib.display()), "-o"])
        .arg(&exe)
        .arg("-lm")
        .output()
        .expect("a C compiler (cc) runs");
    assert!(out.status.success(), "cc failed:\n{}", String::from_utf8_lossy(&out.stderr));
    (work, exe)
}

#[test]
fn the_c_host_plans_tours_and_shots_and_writes_pngs() {
    let (work, exe) = build_host("c-host");
    let run = against_this_build(&exe).arg("--quick").arg(&work).args(["builtin:apartment", LIVING_ROOM]).env("XDG_RUNTIME_DIR", std::env::temp_dir()).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "gait_host failed:\n{stdout}\n{}", String::from_utf8_lossy(&run.stderr));
    assert!(stdout.contains("scene builtin:apartment"), "{stdout}");
    assert!(stdout.contains("27 meshes, 35447 triangles"), "{stdout}");
    assert_eq!(stdout.matches("tour: 16 keyframes").count(), 2, "{stdout}");
    assert_eq!(stdout.lines().filter(|l| l.starts_with("keyframe")).count(), 32);
    assert_eq!(stdout.lines().filter(|l| l.starts_with("shot ")).count(), 10, "five shots per scene:\n{stdout}");
    assert_eq!(stdout.matches("exclusions after the tour: 1").count(), 2, "remember adds the end pose");
    for scene in 0..2 {
        for k in 0..16 {
            let png = work.join(format!("scene{scene}_keyframe{k:02}.png"));
            let img = image::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display())).to_rgba8();
            assert_eq!(img.dimensions(), (160, 120));
            let first = img.get_pixel(0, 0);
            assert!(img.pixels().any(|p| p != first), "{} is a flat image", png.display());
        }
    }
    std::fs::remove_dir_all(&work).ok();
}

/// Whether valgrind can run here (it must on CI); prints why a test is skipped otherwise.
fn have_valgrind() -> bool {
    if Command::new("valgrind").arg("--version").output().is_err() {
        assert!(std::env::var_os("CI").is_none(), "valgrind is not installed (apt-get install valgrind)");
        eprintln!("skipped: valgrind is not installed");
        return false;
    }
    true
}

/// Runs `exe args` in `dir` under memcheck (its log in `work`) and asserts no invalid
/// read or write and no definite leak, except the third-party findings listed (with
/// their reasons) in tests/valgrind.supp. Returns the program's stdout.
fn memcheck(work: &Path, exe: &Path, args: &[std::ffi::OsString], dir: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let log = work.join("memcheck.log");
    let run = against_this_build("valgrind")
        .args(["--tool=memcheck", "--leak-check=full", "--errors-for-leak-kinds=definite", "--error-exitcode=99", "--num-callers=40"])
        .arg(format!("--suppressions={}", root.join("plugin-api/tests/valgrind.supp").display()))
        .arg(format!("--log-file={}", log.display()))
        .arg(exe)
        .args(args)
        .current_dir(dir)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    let report = std::fs::read_to_string(&log).unwrap_or_default();
    let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(run.status.success(), "memcheck found errors (exit {:?}):\n{}\n{stdout}", run.status.code(), report.lines().filter(|l| !l.trim_end().ends_with("==")).take(200).collect::<Vec<_>>().join("\n"));
    assert!(report.contains("ERROR SUMMARY: 0 errors"), "{report}");
    assert!(report.contains("definitely lost: 0 bytes") || report.contains("All heap blocks were freed"), "{report}");
    stdout
}

/// No invalid read or write and no definite leak in memcheck's view, except the
/// third-party findings listed (with their reasons) in tests/valgrind.supp: a policy
/// loaded and freed, a tour, a keyframe rendered and a shots call, each at the least work
/// that makes the call (`--tiny`: under valgrind lavapipe and the networks run 70 to 120
/// times slower, and the `--quick` policy tour alone took 220 s).
#[test]
fn the_c_host_runs_clean_under_valgrind() {
    if !have_valgrind() {
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let (work, exe) = build_host("c-host-valgrind");
    let args = ["--tiny".into(), "--policy".into(), root.join("runtime/tests/data/policy").into_os_string(), work.clone().into_os_string(), "builtin:room".into()];
    let stdout = memcheck(&work, &exe, &args, &root);
    assert!(stdout.contains("tour: 16 keyframes") && stdout.lines().filter(|l| l.starts_with("shot ")).count() == 2, "{stdout}");
    assert!(work.join("scene0_keyframe00.png").is_file(), "the first keyframe's view was not written");
    std::fs::remove_dir_all(&work).ok();
}

/// The rig test's arguments, relative to the repository root (its working folder): the
/// UR3e, the D415 mounted on it, and a URDF that does not exist.
const RIG_ARGS: [&str; 3] = ["../shared/rigs/ur3e_cylinders_collision.urdf", "../shared/rigs/d415.urdf", "../shared/rigs/no_such_rig.urdf"];

#[test]
fn the_c_rig_test_tours_builtin_room_on_the_ur3e_and_reads_its_joints() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let (work, exe) = build_c("c-rig", "plugin-api/tests/c_api/rig_tour.c");
    let run = against_this_build(&exe).args(RIG_ARGS).current_dir(&root).env("XDG_RUNTIME_DIR", std::env::temp_dir()).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "rig_tour failed:\n{stdout}\n{}", String::from_utf8_lossy(&run.stderr));
    assert!(stdout.contains("rig checks passed"), "{stdout}");
    assert!(stdout.contains("joint 0 ur_shoulder_pan_joint (rad)"), "{stdout}");
    assert_eq!(stdout.lines().filter(|l| l.starts_with("joint ")).count(), 6, "{stdout}");
    assert!(stdout.contains("missing rig: gait_suggest_tour: rig: ../shared/rigs/no_such_rig.urdf: cannot read"), "{stdout}");
    std::fs::remove_dir_all(&work).ok();
}

/// The rig test under memcheck: the rig desc read, the rig tour's readback into C
/// buffers, the refusals, with no invalid access and no definite leak. Not in the default
/// run: CI's memcheck subset is one tour, one shots call and one follow (above and below),
/// and this one takes 3 minutes more; `cargo test --workspace --test c_host -- --ignored`.
#[test]
#[ignore = "memcheck subset: run with --ignored (3 minutes on 2 cores)"]
fn the_c_rig_test_runs_clean_under_valgrind() {
    if !have_valgrind() {
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let (work, exe) = build_c("c-rig-valgrind", "plugin-api/tests/c_api/rig_tour.c");
    let stdout = memcheck(&work, &exe, &RIG_ARGS.map(std::ffi::OsString::from), &root);
    assert!(stdout.contains("rig checks passed"), "{stdout}");
    std::fs::remove_dir_all(&work).ok();
}

/// The trained style model the C follow test films with: `GAIT_TEST_STYLE_MODEL`, else
/// the one shipped in policies/styles; `None` (the learned-style shots skipped, with a
/// note) while there is neither.
fn trained_style_model() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("GAIT_TEST_STYLE_MODEL") {
        return Some(PathBuf::from(dir));
    }
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../policies/styles");
    shipped.is_dir().then_some(shipped)
}

#[test]
fn the_c_follow_test_orbits_the_walking_figure_in_builtin_apartment() {
    let (work, exe) = build_c("c-follow", "plugin-api/tests/c_api/follow.c");
    let out = work.join("export");
    let model = trained_style_model();
    let mut command = against_this_build(&exe);
    command.arg(&out);
    match &model {
        Some(dir) => {
            command.arg("--style-model").arg(dir);
        }
        None => eprintln!("note: no trained style model yet (policies/styles holds none; GAIT_TEST_STYLE_MODEL names none): the C learned-style shots are skipped"),
    }
    let run = command.env("XDG_RUNTIME_DIR", std::env::temp_dir()).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "follow failed:\n{stdout}\n{}", String::from_utf8_lossy(&run.stderr));
    assert!(stdout.contains("follow checks passed"), "{stdout}");
    assert!(stdout.contains("orbit of figure: ") && stdout.contains(", cut 0,"), "{stdout}");
    assert!(stdout.contains("bad mode: gait_follow: request->mode_name: unknown mode \"zoom\" (follow, side, lead, orbit, dronie, rise, reveal, lock-off)"), "{stdout}");
    assert!(stdout.contains("unknown subject: gait_follow: subject: \"nobody\" is not a subject of the scene"), "{stdout}");
    for file in ["follow.json", "follow.usda", "follow.glb", "contact_sheet.png", "frames/frame_000.png"] {
        assert!(out.join(file).is_file(), "{file} missing from the C export");
    }
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("follow.json")).unwrap()).unwrap();
    assert_eq!((doc["mode"].as_str(), doc["scene"].as_str()), (Some("orbit"), Some("builtin:apartment")));
    assert_eq!(doc["metrics"]["cut_frames"].as_u64(), Some(0));

    // Learned styles: the refusals, the built-in model (or why there is none), the shots.
    assert!(stdout.contains("bad style: gait_imitate: request->style is 6: expected a GaitStyle"), "{stdout}");
    assert!(stdout.contains("missing model: gait_style_model_load: model: style model no/such/style_model_folder/style_model.json"), "{stdout}");
    assert!(stdout.contains("no built-in model: gait_imitate: model: this build has no built-in style model") || stdout.contains("built-in style model: a learned follow shot"), "{stdout}");
    if let Some(dir) = &model {
        let styles = gait_host::imitate::load_style_model(dir).unwrap().manifest().styles.len();
        assert_eq!(stdout.lines().filter(|l| l.starts_with("learned ") && l.contains(" of figure: 73 frames at 24 fps, 25 network steps")).count(), styles, "{stdout}");
        let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("imitation/follow.json")).unwrap()).unwrap();
        assert_eq!(doc["frames"].as_array().map(Vec::len), Some(73));
    } else {
        assert!(stdout.contains("learned-style shots skipped: no --style-model"), "{stdout}");
    }
    std::fs::remove_dir_all(&work).ok();
}

/// The moving-subject test under memcheck: the figure desc, the shot's readback into C
/// buffers, the export and the refusals, with no invalid access and no definite leak.
#[test]
fn the_c_follow_test_runs_clean_under_valgrind() {
    if !have_valgrind() {
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let (work, exe) = build_c("c-follow-valgrind", "plugin-api/tests/c_api/follow.c");
    let stdout = memcheck(&work, &exe, &[work.join("export").into_os_string(), "--no-frames".into()], &root);
    assert!(stdout.contains("follow checks passed"), "{stdout}");
    std::fs::remove_dir_all(&work).ok();
}
