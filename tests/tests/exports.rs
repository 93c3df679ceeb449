//! A real tour's exports read back by other readers: the glTF camera animation through
//! our importer, the USD camera layer through Pixar's usd-core (Y-up meters, and Z-up
//! centimeters sublayered over a USD Working Group stage), the tour document, the
//! contact sheet and the map.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use gait_importers::gltf::{camera_glb, load_camera_paths};
use gait_importers::usd::camera_layer::{tour_camera_layer, CameraLayerOptions};
use gait_importers::usd::read_stage_units;
use gait_runtime::env::{EnvConfig, EnvScene};
use gait_runtime::export::{contact_sheet, top_down_map, tour_document, MapOptions, MapProjection, SheetCell, START_COLOR, TOUR_FORMAT};
use gait_runtime::plan::{suggest_tour, PlannerOptions, Tour, TourRequest};
use gait_runtime::{Pose5, Scene};
use glam::{DVec3, Vec3};
use serde_json::Value;

const UP_AXIS_Z: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/usd-wg/test_assets/foundation/stage_configuration/upAxis/upAxis_Z.usda");

fn config() -> EnvConfig {
    EnvConfig { aesthetic_size: 48, observation_size: 32, ..EnvConfig::default() }
}

fn tour() -> (Scene, Arc<EnvScene>, Tour) {
    let scene = gait_importers::load_scene("builtin:room").unwrap();
    let env_scene = Arc::new(EnvScene::new(&scene, &config(), None).unwrap());
    let request = TourRequest { seed: 3, start_candidates: 4, planner: PlannerOptions { popsize: 6, max_generations: 2, seed: 3, aesthetic_size: Some(24), ..PlannerOptions::default() }, ..TourRequest::default() };
    let tour = suggest_tour(&env_scene, &config(), &request, None).unwrap();
    assert_eq!(tour.frames.len(), 151);
    (scene, env_scene, tour)
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn same_pose(a: &Pose5, b: &Pose5, what: &str) {
    assert!((a.position - b.position).length() < 1e-5, "{what}: position {:?} vs {:?}", a.position, b.position);
    assert!((a.forward() - b.forward()).length() < 1e-5, "{what}: view direction {:?} vs {:?}", a.forward(), b.forward());
}

#[test]
fn gltf_camera_animation_loads_back_with_the_same_path() {
    let (_, _, tour) = tour();
    let path = scratch("gltf-export").join("tour.glb");
    std::fs::write(&path, camera_glb(&tour.frames, tour.fps, None)).unwrap();
    let paths = load_camera_paths(&path).unwrap();
    assert_eq!(paths.len(), 1, "one animated camera node");
    let p = &paths[0];
    assert_eq!(p.times.len(), 151);
    assert!((p.times[150] - tour.duration_s).abs() < 1e-5, "ends at {} s", p.times[150]);
    for (i, (got, want)) in p.poses.iter().zip(&tour.frames).enumerate() {
        same_pose(got, want, &format!("frame {i}"));
        assert!((p.times[i] - tour.frame_time(i)).abs() < 1e-5);
    }
    // The same file is also a scene file with a camera: the importer's start pose is frame 0
    // (the node's rest transform), and a scene without meshes is refused with its name.
    match gait_importers::load_scene(path.to_str().unwrap()) {
        Err(e) => assert!(e.to_string().contains("tour.glb"), "{e}"),
        Ok(s) => same_pose(&s.start_poses[0], &tour.frames[0], "rest pose"),
    }
    // A glTF without animation is a clear error.
    let still = scratch("gltf-still").join("still.glb");
    std::fs::write(&still, camera_glb(&[], 30.0, None)).unwrap();
    let err = load_camera_paths(&still).unwrap_err().to_string();
    assert!(err.contains("still.glb") && err.contains("no animation"), "{err}");
}

fn python() -> Option<String> {
    match std::env::var("GAIT_PYTHON") {
        Ok(p) if !p.is_empty() => Some(p),
        _ => {
            assert!(std::env::var_os("CI").is_none(), "GAIT_PYTHON is not set: the USD export test needs a Python with usd-core");
            eprintln!("skipped: GAIT_PYTHON is not set (a Python with usd-core)");
            None
        }
    }
}

fn pxr_report(python: &str, layer: &Path, scene: Option<&str>) -> Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("usd_reference/camera_layer.py");
    let mut cmd = Command::new(python);
    cmd.arg(script).arg(layer).arg("/GaitTour/Camera");
    if let Some(s) = scene {
        cmd.arg(s);
    }
    let out = cmd.output().expect("running GAIT_PYTHON");
    assert!(out.status.success(), "camera_layer.py failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("camera_layer.py prints JSON")
}

fn vec3(v: &Value) -> DVec3 {
    DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap())
}

#[test]
fn usd_camera_layer_opens_in_usd_core_with_151_samples() {
    let Some(python) = python() else { return };
    let (_, _, tour) = tour();
    let dir = scratch("usd-export");

    // +Y-up meters, as a builtin or glTF scene.
    let layer = dir.join("tour.usda");
    std::fs::write(&layer, tour_camera_layer(&tour, &CameraLayerOptions::default()).unwrap()).unwrap();
    let r = pxr_report(&python, &layer, None);
    assert_eq!(r["is_camera"], true, "{r}");
    assert_eq!(r["up_axis"], "Y");
    assert_eq!(r["transform_samples"], 151);
    assert_eq!(r["focal_length_samples"], 151);
    assert!((r["time_codes_per_second"].as_f64().unwrap() - 30.0).abs() < 1e-9);
    for (i, f) in r["frames"].as_array().unwrap().iter().enumerate() {
        let want = &tour.frames[i];
        assert!((vec3(&f["position"]) - want.position.as_dvec3()).length() < 1e-5, "frame {i}: {f}");
        assert!((vec3(&f["forward"]) - want.forward().as_dvec3()).length() < 1e-5, "frame {i}: {f}");
        assert!((f["vertical_fov_deg"].as_f64().unwrap() - 60.0).abs() < 1e-3, "frame {i}: {f}");
    }

    // Z-up centimeters, sublayered over a Z-up stage: pxr's positions, taken back through
    // the importer's conversion, are the tour's.
    let units = read_stage_units(Path::new(UP_AXIS_Z)).unwrap();
    assert!(units.z_up);
    let options = CameraLayerOptions { meters_per_unit: 0.01, ..CameraLayerOptions::for_stage(&units) };
    let layer = dir.join("tour_z_up.usda");
    std::fs::write(&layer, tour_camera_layer(&tour, &options).unwrap()).unwrap();
    let r = pxr_report(&python, &layer, Some(UP_AXIS_Z));
    assert_eq!(r["up_axis"], "Z");
    assert_eq!(r["scene_prims_kept"], true, "{r}");
    assert_eq!(r["transform_samples"], 151);
    let to_world = gait_importers::usd::StageUnits { meters_per_unit: 0.01, z_up: true, warnings: vec![] }.to_y_up_meters();
    for (i, f) in r["frames"].as_array().unwrap().iter().enumerate() {
        let want = &tour.frames[i];
        let p = to_world.transform_point3(vec3(&f["position"]));
        let d = to_world.transform_vector3(vec3(&f["forward"])).normalize();
        assert!((p - want.position.as_dvec3()).length() < 1e-5, "frame {i}: {p} vs {:?}", want.position);
        assert!((d - want.forward().as_dvec3()).length() < 1e-5, "frame {i}: {d}");
    }
}

#[test]
fn document_sheet_and_map_describe_the_tour() {
    let (scene, env_scene, tour) = tour();
    let doc = tour_document("builtin:room", &scene.fingerprint(), &env_scene.domain(), &config(), &tour);
    assert_eq!(doc["format"], TOUR_FORMAT);
    assert_eq!(doc["version"], 1);
    let times = doc["frame_times"].as_array().unwrap();
    assert_eq!(times.len(), 151);
    assert!((times[150].as_f64().unwrap() - 5.0).abs() < 1e-4);
    assert_eq!(doc["tour"]["keyframes"].as_array().unwrap().len(), 16);
    assert_eq!(doc["scene"]["fingerprint"], scene.fingerprint());

    // Contact sheet: 4 columns of 16 keyframes, captions included.
    let poses = tour.keyframe_poses();
    let views = env_scene.renderer().render(&poses, &gait_runtime::RenderSettings::square(48, gait_runtime::Outputs::COLOR)).unwrap();
    let captions: Vec<String> = (0..16).map(|k| format!("{k:02} A {:.3}", tour.keyframes[k].aesthetic)).collect();
    let cells: Vec<SheetCell> = (0..16).map(|i| SheetCell { rgb: views.rgb_of(i).unwrap(), width: 48, height: 48, caption: &captions[i] }).collect();
    let sheet = contact_sheet("builtin:room", &cells, 4);
    let slot = 10 * 8; // the 10-character captions are wider than the 48-pixel views
    assert_eq!(sheet.width(), 6 + 4 * (slot + 6));
    // Keyframe 5 (row 1, column 1) is copied pixel for pixel.
    let (x0, y0) = (6 + (slot + 6), 2 * 8 + 12 + (48 + 14 + 6));
    let rgb = views.rgb_of(5).unwrap();
    for (x, y) in [(0u32, 0u32), (20, 30), (47, 47)] {
        let k = ((y * 48 + x) * 3) as usize;
        assert_eq!(sheet.get_pixel(x0 + x, y0 + y).0, [rgb[k], rgb[k + 1], rgb[k + 2]], "pixel {x},{y}");
    }

    // Map: the start dot sits where the projection puts the start keyframe.
    let options = MapOptions::default();
    let map = top_down_map(&scene, &env_scene.domain(), &tour, &options);
    let projection = MapProjection::new(&scene, &env_scene.domain(), &tour, &options);
    assert_eq!(map.height(), projection.size.1 + 16);
    let start = projection.project(tour.keyframes[0].pose.position);
    assert_eq!(map.get_pixel(start.x.round() as u32, start.y.round() as u32).0, START_COLOR);
    // The floor plan is drawn: most of the room's interior is not background.
    let domain = env_scene.domain().bounds();
    let center = projection.project(Vec3::new(domain.min.x + 0.1, 0.0, domain.min.z + 0.1));
    assert_ne!(map.get_pixel(center.x as u32, center.y as u32).0, [250, 250, 250], "the floor near the domain corner is drawn");
}

// ---- Hardening: the export folder, atomic writes, stale frames, ffmpeg (docs/architecture.md § Hardening).

#[cfg(unix)]
fn symlink(target: &Path, link: &Path) {
    std::os::unix::fs::symlink(target, link).unwrap();
}

/// Names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[cfg(unix)]
#[test]
fn atomic_writes_replace_a_symlink_and_never_write_through_it() {
    use gait_runtime::export::write_atomic;
    let dir = scratch("atomic-symlink");
    let outside = scratch("atomic-symlink-outside").join("victim.txt");
    std::fs::write(&outside, "keep me").unwrap();
    // A symlink at the destination and at the temporary name the old code used
    // (`.NAME.PID.tmp`): neither is followed.
    let target = dir.join("tour.json");
    symlink(&outside, &target);
    symlink(&outside, &dir.join(format!(".tour.json.{}.tmp", std::process::id())));
    write_atomic(&target, b"{\"ok\": true}").unwrap();
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "keep me", "the file outside was not written through a symlink");
    assert!(std::fs::symlink_metadata(&target).unwrap().file_type().is_file(), "the symlink was replaced by a regular file");
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "{\"ok\": true}");
    // No temporary file is left behind; the planted link is still only a link.
    let left: Vec<String> = names(&dir).into_iter().filter(|n| n.ends_with(".tmp")).collect();
    assert_eq!(left, vec![format!(".tour.json.{}.tmp", std::process::id())], "only the planted name remains");
    // Writing into a missing folder is an error naming the file.
    let e = write_atomic(&dir.join("missing/x.json"), b"x").unwrap_err().to_string();
    assert!(e.contains("missing/x.json"), "{e}");
}

#[test]
fn export_folders_are_new_empty_ours_or_forced() {
    use gait_runtime::export::{finish_export_dir, prepare_export_dir, ExportError, ExportFolder, EXPORT_MARKER};
    let root = scratch("export-folders");
    // Missing: created and marked.
    let fresh = root.join("a/b");
    assert_eq!(prepare_export_dir(&fresh, "tour", false).unwrap(), ExportFolder::New);
    assert!(fresh.join(EXPORT_MARKER).is_file());
    finish_export_dir(&fresh, "tour", &[fresh.join("tour.json"), fresh.join("frames")]).unwrap();
    let marker: Value = serde_json::from_str(&std::fs::read_to_string(fresh.join(EXPORT_MARKER)).unwrap()).unwrap();
    assert_eq!((marker["format"].as_str(), marker["kind"].as_str(), marker["complete"].as_bool()), (Some("gait.export"), Some("tour"), Some(true)));
    assert_eq!(marker["files"], serde_json::json!(["tour.json", "frames"]));
    // Ours: taken again.
    assert_eq!(prepare_export_dir(&fresh, "shots", false).unwrap(), ExportFolder::Previous);
    // Empty: taken.
    let empty = root.join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert_eq!(prepare_export_dir(&empty, "tour", false).unwrap(), ExportFolder::New);
    // Foreign: refused, naming the folder and --force, and nothing is written there.
    let foreign = root.join("photos");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("holiday.png"), "not ours").unwrap();
    let e = prepare_export_dir(&foreign, "tour", false).unwrap_err();
    assert!(matches!(e, ExportError::ForeignFolder { .. }), "{e:?}");
    let text = e.to_string();
    assert!(text.contains("photos") && text.contains("--force") && text.contains(EXPORT_MARKER), "{text}");
    assert_eq!(names(&foreign), vec!["holiday.png"]);
    // A marker of someone else's format does not make a folder ours.
    std::fs::write(foreign.join(EXPORT_MARKER), "{\"format\": \"other\"}").unwrap();
    assert!(prepare_export_dir(&foreign, "tour", false).is_err());
    // Forced: taken, the other files stay.
    assert_eq!(prepare_export_dir(&foreign, "tour", true).unwrap(), ExportFolder::Forced);
    assert!(foreign.join("holiday.png").exists());
    // A file where the folder should be.
    let file = root.join("file");
    std::fs::write(&file, "x").unwrap();
    let e = prepare_export_dir(&file, "tour", true).unwrap_err();
    assert!(matches!(e, ExportError::NotAFolder { .. }) && e.to_string().contains("file"), "{e}");
}

#[cfg(unix)]
#[test]
fn a_symlinked_subfolder_is_replaced_not_written_into() {
    use gait_runtime::export::prepare_subdir;
    let dir = scratch("subdir-symlink");
    let outside = scratch("subdir-symlink-outside");
    symlink(&outside, &dir.join("frames"));
    prepare_subdir(&dir.join("frames")).unwrap();
    assert!(std::fs::symlink_metadata(dir.join("frames")).unwrap().is_dir(), "a real folder now");
    std::fs::write(dir.join("frames/frame_000.png"), "x").unwrap();
    assert!(names(&outside).is_empty(), "nothing written outside");
}

#[test]
fn frames_of_a_longer_earlier_export_do_not_survive() {
    use gait_runtime::export::{clear_numbered, render_frames};
    let scene = gait_importers::load_scene("builtin:room").unwrap();
    let env_scene = EnvScene::new(&scene, &config(), None).unwrap();
    let dir = scratch("stale-frames");
    // An earlier export with 12 frames, and files that are not frames.
    for i in 0..12 {
        std::fs::write(dir.join(format!("frame_{i:03}.png")), "stale").unwrap();
    }
    std::fs::write(dir.join("frame_notes.png"), "keep").unwrap();
    std::fs::write(dir.join("notes.txt"), "keep").unwrap();
    let start = scene.start_poses.first().copied().unwrap_or_else(|| Pose5::new(env_scene.domain().bounds().center(), 0.0, 0.0));
    let poses: Vec<Pose5> = (0..3).map(|i| Pose5::new(start.position, start.yaw + 0.2 * i as f32, 0.0)).collect();
    let mut calls = 0;
    let files = render_frames(env_scene.renderer(), &poses, 16, &dir, &mut |_, _| calls += 1).unwrap();
    assert_eq!(files.len(), 3);
    assert!(calls >= 1);
    assert_eq!(names(&dir), vec!["frame_000.png", "frame_001.png", "frame_002.png", "frame_notes.png", "notes.txt"]);
    for f in &files {
        let image = image_size(f);
        assert_eq!(image, (16, 16), "{} is a rendered frame", f.display());
    }
    assert_eq!(clear_numbered(&dir, "frame", "png").unwrap(), 3);
    assert_eq!(clear_numbered(&dir.join("missing"), "frame", "png").unwrap(), 0);
}

/// Width and height from a PNG's IHDR chunk.
fn image_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG", "{} is a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

#[test]
fn ffmpeg_reads_only_the_frames_asked_for_through_file_urls() {
    use gait_runtime::export::{encode_mp4, ffmpeg_args, Mp4Outcome};
    let args: Vec<String> = ffmpeg_args(Path::new("out/frames/frame_%03d.png"), 151, 30.0, "mpeg4", Path::new("out/.tour.mp4.x/video.mp4")).into_iter().map(|a| a.into_string().unwrap()).collect();
    let i = args.iter().position(|a| a == "-i").unwrap();
    assert_eq!(args[i + 1], "file:out/frames/frame_%03d.png");
    let n = args.iter().position(|a| a == "-frames:v").unwrap();
    assert_eq!(args[n + 1], "151");
    assert!(n > i, "-frames:v is an output option");
    assert_eq!(args.last().unwrap(), "file:out/.tour.mp4.x/video.mp4");

    // A real encode where ffmpeg is installed: frames beyond the count are not encoded,
    // and no temporary folder is left behind either way.
    let dir = scratch("mp4");
    let frames = dir.join("frames");
    let scene = gait_importers::load_scene("builtin:room").unwrap();
    let env_scene = EnvScene::new(&scene, &config(), None).unwrap();
    let poses = vec![Pose5::new(env_scene.domain().bounds().center(), 0.0, 0.0); 10];
    gait_runtime::export::render_frames(env_scene.renderer(), &poses, 16, &frames, &mut |_, _| {}).unwrap();
    let out = dir.join("tour.mp4");
    match encode_mp4(&frames, 4, 30.0, &out).unwrap() {
        Mp4Outcome::NoFfmpeg => eprintln!("ffmpeg is not installed: only the arguments were checked"),
        Mp4Outcome::Written { encoder } => {
            assert!(std::fs::metadata(&out).unwrap().len() > 0, "{encoder}");
            if let Ok(probe) = Command::new("ffprobe").args(["-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries", "stream=nb_read_frames", "-of", "csv=p=0"]).arg(&out).output() {
                assert_eq!(String::from_utf8_lossy(&probe.stdout).trim(), "4", "exactly the 4 frames asked for");
            }
        }
    }
    assert_eq!(names(&dir), vec!["frames".to_string()].into_iter().chain(out.exists().then(|| "tour.mp4".to_string())).collect::<Vec<_>>(), "no temporary folder left");
}
