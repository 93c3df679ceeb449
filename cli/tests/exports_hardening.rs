//! `--out` exports through the real binary: a foreign folder is refused unless
//! `--force`, symlinks planted at the destinations are replaced and never written
//! through, and what an earlier, longer export left does not survive
//! (docs/architecture.md § Hardening).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gait(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gait")).args(args).output().expect("running gait")
}

/// A fresh empty directory under the target directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("exports-hardening-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

fn shots(dir: &Path, k: &str, extra: &[&str]) -> Output {
    let mut args = vec!["shots", "--scene", "builtin:room", "-k", k, "--samples", "16", "--generations", "0", "--aesthetic-size", "32", "--out", dir.to_str().unwrap()];
    args.extend(extra);
    gait(&args)
}

#[test]
fn a_foreign_folder_is_refused_unless_forced() {
    let dir = scratch("foreign");
    std::fs::write(dir.join("holiday.png"), "not ours").unwrap();
    let out = shots(&dir, "2", &[]);
    assert_eq!(out.status.code(), Some(1), "refused: {}", stderr(&out));
    let err = stderr(&out);
    assert_eq!(err.lines().filter(|l| l.starts_with("error:")).count(), 1, "one error line: {err}");
    assert!(err.contains(dir.to_str().unwrap()) && err.contains("--force") && err.contains("gait-export.json"), "names the folder and --force: {err}");
    assert_eq!(names(&dir), vec!["holiday.png"], "nothing written");

    let out = shots(&dir, "2", &["--force"]);
    assert!(out.status.success(), "--force writes: {}", stderr(&out));
    assert_eq!(std::fs::read_to_string(dir.join("holiday.png")).unwrap(), "not ours", "other files stay");
    assert!(dir.join("shots.json").is_file() && dir.join("gait-export.json").is_file());

    // --force only means something with --out.
    let out = gait(&["shots", "--scene", "builtin:room", "--force"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}

#[cfg(unix)]
#[test]
fn symlinks_at_the_destinations_are_replaced_and_stale_shots_removed() {
    use std::os::unix::fs::symlink;
    let dir = scratch("symlinks");
    let outside = scratch("symlinks-outside");
    let out = shots(&dir, "3", &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(names(&dir.join("shots")), vec!["shot_00.png", "shot_01.png", "shot_02.png"]);

    // Plant symlinks to files outside where the next export writes.
    for (link, victim) in [("shots.json", "a.txt"), ("contact_sheet.png", "b.txt"), ("shots/shot_00.png", "c.txt")] {
        std::fs::write(outside.join(victim), "keep me").unwrap();
        std::fs::remove_file(dir.join(link)).unwrap();
        symlink(outside.join(victim), dir.join(link)).unwrap();
    }
    let out = shots(&dir, "2", &[]);
    assert!(out.status.success(), "an earlier export of ours is taken again: {}", stderr(&out));
    for victim in ["a.txt", "b.txt", "c.txt"] {
        assert_eq!(std::fs::read_to_string(outside.join(victim)).unwrap(), "keep me", "{victim} was not written through a symlink");
    }
    for file in ["shots.json", "contact_sheet.png", "shots/shot_00.png"] {
        assert!(std::fs::symlink_metadata(dir.join(file)).unwrap().file_type().is_file(), "{file} is a regular file now");
    }
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("shots.json")).unwrap()).unwrap();
    assert_eq!(report["shots"].as_array().unwrap().len(), 2);
    assert_eq!(names(&dir.join("shots")), vec!["shot_00.png", "shot_01.png"], "the third shot of the earlier export is gone");
    let marker: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("gait-export.json")).unwrap()).unwrap();
    assert_eq!((marker["kind"].as_str(), marker["complete"].as_bool()), (Some("shots"), Some(true)));
    assert!(marker["files"].as_array().unwrap().iter().any(|f| f == "shots.json"), "{marker}");
    // No temporary files are left behind.
    assert!(names(&dir).iter().all(|n| !n.ends_with(".tmp")), "{:?}", names(&dir));
}

const SMALL_TOUR: [&str; 13] = ["--scene", "builtin:room", "--no-policy", "--popsize", "6", "--generations", "1", "--start-candidates", "2", "--aesthetic-size", "32", "--plan-size", "32"];

#[test]
fn a_tour_export_leaves_no_frames_of_a_longer_earlier_one() {
    let dir = scratch("stale-frames");
    let outside = scratch("stale-frames-outside");
    // An earlier export of ours with a longer path (200 frames) and an old video.
    std::fs::write(dir.join("gait-export.json"), r#"{"format": "gait.export", "version": 1, "kind": "tour", "complete": true, "files": []}"#).unwrap();
    std::fs::create_dir(dir.join("frames")).unwrap();
    for i in 0..200 {
        std::fs::write(dir.join(format!("frames/frame_{i:03}.png")), "stale").unwrap();
    }
    std::fs::write(dir.join("tour.mp4"), "stale video").unwrap();
    #[cfg(unix)]
    {
        std::fs::write(outside.join("victim.txt"), "keep me").unwrap();
        std::os::unix::fs::symlink(outside.join("victim.txt"), dir.join("tour.json")).unwrap();
    }
    let mut args = vec!["tour"];
    args.extend(SMALL_TOUR);
    args.extend(["--seed", "2", "--out", dir.to_str().unwrap(), "--frame-size", "16"]);
    let out = gait(&args);
    assert!(out.status.success(), "gait tour: {}", stderr(&out));
    let frames = names(&dir.join("frames"));
    assert_eq!(frames.len(), 151, "exactly this tour's frames");
    assert_eq!(frames.last().map(String::as_str), Some("frame_150.png"));
    for f in ["frame_000.png", "frame_150.png"] {
        let image = image::open(dir.join("frames").join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!((image.width(), image.height()), (16, 16));
    }
    if Command::new("ffprobe").arg("-version").output().is_ok() {
        let probe = Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries", "stream=nb_read_frames", "-of", "csv=p=0"])
            .arg(dir.join("tour.mp4"))
            .output()
            .unwrap();
        assert_eq!(String::from_utf8_lossy(&probe.stdout).trim(), "151", "the video has this tour's frames: {}", String::from_utf8_lossy(&probe.stderr));
    } else if Command::new("ffmpeg").arg("-version").output().is_err() {
        assert!(!dir.join("tour.mp4").exists(), "the earlier video does not stay beside another tour's frames");
    }
    #[cfg(unix)]
    {
        assert_eq!(std::fs::read_to_string(outside.join("victim.txt")).unwrap(), "keep me");
        assert!(std::fs::symlink_metadata(dir.join("tour.json")).unwrap().file_type().is_file());
    }
    assert!(names(&dir).iter().all(|n| !n.starts_with('.')), "no temporary files or folders left: {:?}", names(&dir));
}
