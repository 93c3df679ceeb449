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
    let domain = env_scene.domain();
    let center = projection.project(Vec3::new(domain.min.x + 0.1, 0.0, domain.min.z + 0.1));
    assert_ne!(map.get_pixel(center.x as u32, center.y as u32).0, [250, 250, 250], "the floor near the domain corner is drawn");
}
