//! The viewer in script mode in a real window: an X server (the `DISPLAY` given, else a
//! private Xvfb, which `.ci/run` installs) and the renderer on lavapipe. The screenshots
//! are the window's pixels as egui-wgpu painted them; each comes with `PATH.json`, which
//! says where the 3-D view and the map lie and which pose the view shows.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use gait_host::{HostScene, SceneOptions};
use gait_runtime::Pose5;

/// A private X server for one test, killed when dropped.
struct Display {
    name: String,
    server: Option<Child>,
}

impl Drop for Display {
    fn drop(&mut self) {
        if let Some(mut s) = self.server.take() {
            let _ = s.kill();
            let _ = s.wait();
        }
    }
}

/// `$DISPLAY` if set, else a new Xvfb, which picks a free display number itself
/// (`-displayfd`: it writes the number once it accepts connections).
fn display() -> Display {
    if let Ok(name) = std::env::var("DISPLAY") {
        if !name.is_empty() {
            return Display { name, server: None };
        }
    }
    let mut server = Command::new("Xvfb")
        .args(["-displayfd", "1", "-screen", "0", "1600x1000x24", "-nolisten", "tcp"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("Xvfb runs (install the xvfb package, as .ci/run does, or set DISPLAY)");
    let mut line = String::new();
    let mut stdout = std::io::BufReader::new(server.stdout.take().unwrap());
    std::io::BufRead::read_line(&mut stdout, &mut line).expect("Xvfb reports its display");
    let n: u32 = line.trim().parse().unwrap_or_else(|_| panic!("Xvfb did not start: {line:?}"));
    Display { name: format!(":{n}"), server: Some(server) }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gait-viewer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the viewer with `commands`; returns its exit status and output.
fn run_viewer(display: &Display, commands: &str) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gait-viewer"))
        .args(["--size", "1280x720", "--run", commands])
        .env("DISPLAY", &display.name)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .expect("gait-viewer runs");
    (out.status.code().unwrap_or(-1), format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
}

fn sidecar(png: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(format!("{}.json", png.display())).unwrap_or_else(|e| panic!("{}.json: {e}", png.display()));
    serde_json::from_str(&text).unwrap()
}

fn rect(v: &serde_json::Value) -> [u32; 4] {
    let r: Vec<u32> = v.as_array().unwrap_or_else(|| panic!("not a rect: {v}")).iter().map(|x| x.as_u64().unwrap() as u32).collect();
    [r[0], r[1], r[2], r[3]]
}

fn crop(image: &image::RgbImage, [x, y, w, h]: [u32; 4]) -> image::RgbImage {
    image::imageops::crop_imm(image, x, y, w, h).to_image()
}

/// Standard deviation of the gray levels: near 0 for a blank image.
fn spread(image: &image::RgbImage) -> f64 {
    let gray: Vec<f64> = image.pixels().map(|p| (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0).collect();
    let mean = gray.iter().sum::<f64>() / gray.len() as f64;
    (gray.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / gray.len() as f64).sqrt()
}

#[test]
fn a_seeded_tour_is_shown_with_the_runtimes_pixels_and_drawn_on_the_map() {
    let display = display();
    let dir = scratch("tour");
    let (view, map) = (dir.join("view.png"), dir.join("map.png"));
    let script = format!(
        "open builtin:room; overlays off; map off; tour seed=3; seek 2.5; view through; screenshot {}; map on; overlays on; screenshot {}; quit",
        view.display(),
        map.display()
    );
    let (code, output) = run_viewer(&display, &script);
    assert_eq!(code, 0, "{output}");

    // The 3-D view is the runtime's own render of the tour's pose at t = 2.5 s.
    let about = sidecar(&view);
    assert_eq!(about["errors"], serde_json::json!([]), "{about}");
    assert_eq!(about["t_s"], 2.5);
    assert_eq!(about["through_tour_camera"], true);
    let shot = image::open(&view).unwrap().to_rgb8();
    assert_eq!((shot.width(), shot.height()), (1280, 720));
    let [x, y, w, h] = rect(&about["view_rect_px"]);
    assert!(w > 600 && h > 400, "the 3-D view is most of the window: {w}x{h}");
    let shown = crop(&shot, [x, y, w, h]);
    assert!(spread(&shown) > 20.0, "the view is not blank (gray spread {:.1})", spread(&shown));
    let pose: Vec<f32> = about["view_pose_m_rad"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap() as f32).collect();
    let pose = Pose5::from_array([pose[0], pose[1], pose[2], pose[3], pose[4]]);
    let host = HostScene::load("builtin:room", &SceneOptions::default()).unwrap();
    let settings = HostScene::view_settings(w, h, (about["vertical_fov_deg"].as_f64().unwrap() as f32).to_radians()).unwrap();
    let reference = host.stage().renderer().render(&[pose], &settings).unwrap();
    let reference = image::RgbImage::from_raw(w, h, reference.rgb).unwrap();
    let diffs: Vec<u32> = shown.pixels().zip(reference.pixels()).map(|(a, b)| (0..3).map(|c| (a[c] as i32 - b[c] as i32).unsigned_abs()).max().unwrap()).collect();
    let mean = diffs.iter().sum::<u32>() as f64 / diffs.len() as f64;
    let off = diffs.iter().filter(|&&d| d > 8).count() as f64 / diffs.len() as f64;
    assert!(mean < 1.0 && off < 0.005, "the view differs from the runtime's render: mean |Δ| {mean:.2}, {:.2} % of pixels off by > 8", off * 100.0);

    // With the map shown, the tour's path (blue → red) is drawn on it.
    let about = sidecar(&map);
    assert_eq!(about["map_visible"], true);
    let plan = crop(&image::open(&map).unwrap().to_rgb8(), rect(&about["map_rect_px"]));
    let on_path = path_pixels(&plan);
    assert!(on_path > 60, "the path shows on the map ({on_path} pixels of its colors)");
    let before = path_pixels(&crop(&shot, rect(&about["map_rect_px"])));
    assert!(before * 4 < on_path, "the path colors come with the map ({before} before, {on_path} after)");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Pixels of `image` within 12 levels of a color of the path (blue → red,
/// `export::path_color`).
fn path_pixels(image: &image::RgbImage) -> usize {
    let colors: Vec<[u8; 3]> = (0..=10).map(|i| gait_runtime::export::path_color(i as f32 / 10.0)).collect();
    image.pixels().filter(|p| colors.iter().any(|c| (0..3).all(|k| (p[k] as i32 - c[k] as i32).abs() <= 12))).count()
}

#[test]
fn a_broken_file_shows_its_error_and_the_viewer_goes_on() {
    let display = display();
    let dir = scratch("broken");
    let broken = dir.join("broken.glb");
    std::fs::write(&broken, b"glTF\x02\x00\x00\x00 this is not a binary glTF").unwrap();
    let (err, ok) = (dir.join("error.png"), dir.join("after.png"));
    let script = format!("open {}; screenshot {}; open builtin:room; screenshot {}; quit 0", broken.display(), err.display(), ok.display());
    let (code, output) = run_viewer(&display, &script);
    assert_eq!(code, 0, "{output}");

    let about = sidecar(&err);
    let errors = about["errors"].as_array().unwrap();
    assert_eq!(errors.len(), 1, "{about}");
    assert!(errors[0].as_str().unwrap().contains("broken.glb"), "the message names the file: {}", errors[0]);
    assert!(about["scene"].is_null(), "nothing was opened: {about}");
    // The error banner (dark red) is on screen.
    let shot = image::open(&err).unwrap().to_rgb8();
    let banner = shot.pixels().filter(|p| p[0] == 90 && p[1] == 20 && p[2] == 20).count();
    assert!(banner > 2000, "the error banner is drawn ({banner} pixels)");

    let about = sidecar(&ok);
    assert_eq!(about["scene"], "builtin:room", "the viewer still opens scenes after the error: {about}");
    let [x, y, w, h] = rect(&about["view_rect_px"]);
    assert!(spread(&crop(&image::open(&ok).unwrap().to_rgb8(), [x, y, w, h])) > 20.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_script_is_refused_with_its_line() {
    let (code, output) = {
        let out = Command::new(env!("CARGO_BIN_EXE_gait-viewer")).args(["--run", "open builtin:room; fly away"]).output().unwrap();
        (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    assert_eq!(code, 1);
    assert!(output.contains("--run command 2: \"fly away\": unknown command"), "{output}");
}

#[test]
fn shots_exclusions_a_given_policy_and_the_exports_work_from_a_script() {
    let display = display();
    let dir = scratch("exports");
    let (tour_dir, shots_dir, shot) = (dir.join("tour"), dir.join("shots"), dir.join("window.png"));
    let policy = concat!(env!("CARGO_MANIFEST_DIR"), "/../policies/builtin-room");
    let script = format!(
        "open builtin:room; shots k=3 seed=2; exclude 2.5,1.5,2.5,0,0 radius=0.4; tour seed=1 policy={policy}; export-tour {}; export-shots {}; screenshot {}; quit",
        tour_dir.display(),
        shots_dir.display(),
        shot.display()
    );
    let (code, output) = run_viewer(&display, &script);
    assert_eq!(code, 0, "{output}");
    let about = sidecar(&shot);
    assert_eq!(about["errors"], serde_json::json!([]), "{about}");
    assert!(about["status"].as_str().unwrap().starts_with("wrote"), "{about}");

    // The same folders `gait tour --out` and `gait shots --out` write.
    for name in ["tour.json", "tour.usda", "tour.glb", "keyframes", "contact_sheet.png", "map.png", "frames", "gait-export.json"] {
        assert!(tour_dir.join(name).exists(), "tour export lacks {name}");
    }
    let document: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(tour_dir.join("tour.json")).unwrap()).unwrap();
    let tour = &document["tour"];
    assert_eq!(tour["keyframes"].as_array().unwrap().len(), 16);
    let exclusions = tour["exclusions"].as_array().unwrap();
    assert_eq!(exclusions.len(), 1, "the tour was planned against the exclusion: {exclusions:?}");
    assert_eq!(tour["source"], "Policy", "planned by the given policy");
    let shots: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(shots_dir.join("shots.json")).unwrap()).unwrap();
    assert_eq!(shots["shots"].as_array().unwrap().len(), 3);
    assert!(shots_dir.join("shots/shot_02.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
