//! End-to-end tests of the `gait` binary: real scenes, real processes.

use std::process::{Command, Output};

const LIVING_ROOM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/scenes/living-room/furnished_living_room.gltf");

fn gait(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gait")).args(args).output().expect("the gait binary runs")
}

fn info_json(scene: &str) -> serde_json::Value {
    let out = gait(&["info", "--json", "--scene", scene]);
    assert!(out.status.success(), "gait info {scene} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("gait info --json prints JSON")
}

#[test]
fn info_reports_the_living_room() {
    let r = info_json(LIVING_ROOM);
    assert_eq!(r["meshes"], 27);
    assert_eq!(r["triangles"], 35_447);
    let min: Vec<f64> = serde_json::from_value(r["bounds"]["min"].clone()).unwrap();
    let max: Vec<f64> = serde_json::from_value(r["bounds"]["max"].clone()).unwrap();
    for (got, want) in min.iter().zip([-3.03, -0.01, -3.02]).chain(max.iter().zip([3.03, 3.20, 3.17])) {
        assert!((got - want).abs() < 0.01, "bounds {min:?} .. {max:?}");
    }
    assert!(r["textures"].as_u64().unwrap() > 0);
    assert_eq!(r["fingerprint"].as_str().unwrap().len(), 64);
}

#[test]
fn builtin_fingerprint_is_reproducible_and_seed_dependent() {
    let a = info_json("builtin:apartment?seed=7");
    let b = info_json("builtin:apartment?seed=7");
    let c = info_json("builtin:apartment?seed=8");
    assert_eq!(a["fingerprint"], b["fingerprint"]);
    assert_ne!(a["fingerprint"], c["fingerprint"]);
    assert_ne!(a["bounds"], c["bounds"], "different seeds should give different layouts");
    for name in ["builtin:room", "builtin:apartment", "builtin:office"] {
        let r = info_json(name);
        assert!(r["triangles"].as_u64().unwrap() > 500, "{name} is furnished");
    }
}

#[test]
fn bad_input_is_one_clear_line_and_a_failure_code() {
    for (args, needle) in [
        (vec!["info", "--scene", "no/such/file.gltf"], "no/such/file.gltf"),
        (vec!["info", "--scene", "scene.obj"], "scene.obj"),
        (vec!["info", "--scene", "builtin:castle"], "castle"),
    ] {
        let out = gait(&args);
        assert!(!out.status.success(), "{args:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("error: "), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?} should name {needle}: {err}");
        assert!(!err.contains("panicked") && !err.contains("RUST_BACKTRACE"), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    }
}

#[test]
fn every_subcommand_has_help() {
    let out = gait(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let commands: Vec<String> = text
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect();
    assert!(commands.contains(&"info".to_string()), "{text}");
    for c in commands {
        let out = gait(&[&c, "--help"]);
        assert!(out.status.success(), "gait {c} --help");
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage:"));
    }
}

#[test]
fn rollout_prints_every_step_and_replays_from_its_seed() {
    let run = |policy: &str| {
        let out = gait(&["rollout", "--scene", "builtin:room", "--policy", policy, "--episodes", "2", "--seed", "3", "--json"]);
        assert!(out.status.success(), "gait rollout: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8(out.stdout).unwrap()
    };
    let text = run("random");
    assert_eq!(text, run("random"), "the same seed replays the same rollout");
    let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).expect("one JSON object per line")).collect();
    assert_eq!(lines.len(), 2 * 15 + 1, "30 steps and a summary");
    for step in &lines[..30] {
        let (a, s, d) = (step["aesthetic"].as_f64().unwrap(), step["smoothness"].as_f64().unwrap(), step["diversity"].as_f64().unwrap());
        let want = if step["valid"].as_bool().unwrap() { a * s * d } else { -10.0 };
        assert!((step["reward"].as_f64().unwrap() - want).abs() < 1e-5, "{step}");
    }
    // The pan script stays put and turns 9° a step: always valid, perfectly smooth.
    let pan: Vec<serde_json::Value> = run("pan").lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    for step in &pan[..30] {
        assert_eq!(step["valid"], true, "{step}");
        assert!((step["smoothness"].as_f64().unwrap() - 1.0).abs() < 1e-6);
    }
    assert!(pan[30]["mean_return"].as_f64().unwrap() > 0.0);
}

/// A fresh empty directory under the target directory.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const SMALL_TOUR: [&str; 13] = ["--scene", "builtin:room", "--no-policy", "--popsize", "6", "--generations", "1", "--start-candidates", "2", "--aesthetic-size", "64", "--plan-size", "32"];

#[test]
fn tour_prints_keyframes_and_writes_every_export() {
    let dir = scratch("tour");
    let mut args = vec!["tour"];
    args.extend(SMALL_TOUR);
    let o = dir.to_str().unwrap();
    args.extend(["--seed", "4", "--smooth", "--out", o, "--frame-size", "32"]);
    let out = gait(&args);
    assert!(out.status.success(), "gait tour failed: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("total return"), "{text}");
    assert_eq!(text.lines().filter(|l| l.split_whitespace().next().is_some_and(|w| w.parse::<usize>().is_ok())).count(), 16, "16 keyframe rows: {text}");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("tour.json")).unwrap()).unwrap();
    assert_eq!(r["format"], "gait.tour");
    assert_eq!(r["tour"]["keyframes"].as_array().unwrap().len(), 16);
    assert_eq!(r["tour"]["frames"].as_array().unwrap().len(), 151);
    assert_eq!(r["tour"]["interpolation"], "Smooth");
    let pngs = |sub: &str| std::fs::read_dir(dir.join(sub)).unwrap().filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "png")).count();
    assert_eq!(pngs("keyframes"), 16);
    assert_eq!(pngs("frames"), 151);
    let frame = image::open(dir.join("frames/frame_150.png")).unwrap();
    assert_eq!((frame.width(), frame.height()), (32, 32));
    for file in ["tour.usda", "tour.glb", "contact_sheet.png", "map.png"] {
        assert!(std::fs::metadata(dir.join(file)).is_ok_and(|m| m.len() > 100), "{file} written");
        assert!(text.contains(&format!("wrote {}", dir.join(file).display())), "{file} reported: {text}");
    }
    let usda = std::fs::read_to_string(dir.join("tour.usda")).unwrap();
    assert!(usda.starts_with("#usda 1.0") && usda.contains("150: ("), "151 samples");
    let mp4 = dir.join("tour.mp4").exists();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(mp4 || err.contains("ffmpeg is not on PATH"), "an MP4 or the note: {err}");

    // --json prints the same tour (same seed, same options).
    let mut args = vec!["tour"];
    args.extend(SMALL_TOUR);
    args.extend(["--seed", "4", "--smooth", "--json"]);
    let out = gait(&args);
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).expect("gait tour --json prints JSON");
    assert_eq!(j["tour"]["keyframes"], r["tour"]["keyframes"], "seeded: the same tour twice");
}

#[test]
fn shots_write_pngs_and_a_contact_sheet() {
    let dir = scratch("shots");
    let out = gait(&["shots", "--scene", "builtin:room", "-k", "3", "--samples", "16", "--generations", "0", "--aesthetic-size", "48", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "gait shots failed: {}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("shots.json")).unwrap()).unwrap();
    assert_eq!(r["shots"].as_array().unwrap().len(), 3);
    for i in 0..3 {
        let shot = image::open(dir.join(format!("shots/shot_{i:02}.png"))).unwrap();
        assert_eq!(shot.width(), 48);
    }
    assert!(image::open(dir.join("contact_sheet.png")).unwrap().width() > 3 * 48);
}

#[test]
fn tour_rejects_a_bad_start_in_one_line() {
    for (start, needle) in [("100,1.5,0,0,0", "not a valid camera pose"), ("1,2,3", "--start")] {
        let mut args = vec!["tour"];
        args.extend(SMALL_TOUR);
        args.extend(["--start", start]);
        let out = gait(&args);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("error: ") && err.contains(needle), "{start}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    }
}

#[test]
fn shots_lists_distinct_views() {
    let out = gait(&["shots", "--scene", "builtin:room", "-k", "3", "--samples", "24", "--generations", "1", "--aesthetic-size", "64", "--json"]);
    assert!(out.status.success(), "gait shots failed: {}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let shots = r["shots"].as_array().unwrap();
    assert_eq!(shots.len(), 3);
    let scores: Vec<f64> = shots.iter().map(|s| s["score"].as_f64().unwrap()).collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]), "best first: {scores:?}");
    let out = gait(&["shots", "--scene", "builtin:room", "-k", "2", "--samples", "16", "--generations", "0", "--aesthetic-size", "64"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("score"));
}

#[test]
fn tour_of_the_room_rolls_out_the_built_in_policy_unless_told_otherwise() {
    let out = gait(&["tour", "--scene", "builtin:room", "--start-candidates", "2", "--aesthetic-size", "64", "--seed", "1"]);
    assert!(out.status.success(), "gait tour failed: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("(Policy,") && text.contains("rolled out the built-in policy for builtin:room"), "{text}");
    assert!(!text.contains("planned with CMA-ES"), "{text}");
    // Any other interior: greedy CMA-ES with small steps (TourSpec::for_kind), and
    // `gait info` says what kind it found.
    let out = gait(&["tour", "--scene", "builtin:apartment?seed=900001", "--start-candidates", "2", "--aesthetic-size", "64", "--seed", "1", "--json"]);
    assert!(out.status.success(), "gait tour failed: {}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["tour"]["source"], "CmaEsGreedy", "{}", doc["tour"]["policy"]);
    // 24 × 6 candidates judged a step over 15 steps: the view budget.
    assert_eq!(doc["tour"]["planning"]["evaluations"], 2160, "{}", doc["tour"]["planning"]);
    assert_eq!(doc["tour"]["views"]["search"], doc["tour"]["planning"]["views"], "{}", doc["tour"]["views"]);
    let out = gait(&["info", "--scene", "builtin:apartment?seed=900001"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("kind        interior"), "{}", String::from_utf8_lossy(&out.stdout));

    let mut args = vec!["tour"];
    args.extend(SMALL_TOUR);
    let out = gait(&args);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("planned with CMA-ES") && !text.contains("rolled out"), "--no-policy plans: {text}");

    let out = gait(&["tour", "--scene", "builtin:room", "--no-policy", "--policy", "x"]);
    assert!(!out.status.success(), "--policy and --no-policy conflict");
}

#[test]
fn the_render_device_count_comes_from_the_environment_when_not_given() {
    let bench = |devices: Option<&str>, extra: &[&str]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_gait"));
        c.args(["bench", "render", "--scene", "builtin:room", "--sizes", "8", "--batches", "3", "--seconds", "0"]).args(extra);
        if let Some(d) = devices {
            c.env("GAIT_RENDER_DEVICES", d);
        }
        c.output().expect("the gait binary runs")
    };
    // The devices column of the one table row.
    let devices_of = |out: &Output| -> String {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let header = text.lines().find(|l| l.starts_with("| scene")).unwrap_or_else(|| panic!("no table header in {text}"));
        let column = header.split('|').position(|c| c.trim() == "devices").expect("a devices column");
        let row = text.lines().find(|l| l.starts_with("| builtin:room")).unwrap_or_else(|| panic!("no table row in {text}")).to_string();
        row.split('|').nth(column).unwrap_or_default().trim().to_string()
    };
    assert_eq!(devices_of(&bench(Some("1"), &[])), "1");
    // An explicit option wins over the variable.
    assert_eq!(devices_of(&bench(Some("1"), &["--devices", "2"])), "2");
    let bad = bench(Some("lots"), &[]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("GAIT_RENDER_DEVICES") && err.contains("lots"), "{err}");
}

/// A pose straight down at the floor of the built-in room, and one framing its sofa,
/// coffee table and plant (meters, degrees).
const FLOOR_POSE: &str = "2.5,1.6,2.5,0,-85";
const FRAMED_POSE: &str = "1.738,0.707,4.521,-46.9,-4.6";

#[test]
fn score_tells_the_floor_from_a_framed_subject_and_prints_every_term() {
    let out = gait(&["score", "--scene", "builtin:room", "--pose", FLOOR_POSE, "--pose", FRAMED_POSE, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let list: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).expect("gait score --json prints JSON");
    assert_eq!(list.len(), 2);
    let score = |i: usize| list[i]["score"].as_f64().unwrap();
    assert!(score(0) < 0.1, "floor view scores {}: {}", score(0), list[0]);
    assert!(score(1) > 0.6, "framed view scores {}: {}", score(1), list[1]);
    // Meters and degrees, as given; every term of the judge is there.
    let pose: Vec<f64> = serde_json::from_value(list[0]["pose"].clone()).unwrap();
    assert!((pose[4] + 85.0).abs() < 1e-3, "{pose:?}");
    for term in ["coverage", "subject", "pitch", "blocker", "subjects", "truncation", "depth", "thirds"] {
        assert!(list[1]["terms"][term].is_number(), "no {term} in {}", list[1]["terms"]);
    }
    assert_eq!(list[0]["terms"]["pitch"], 0.0, "a camera staring down at the floor");

    // --poses reads a JSON list; text output names the score; bad files fail in one line.
    let dir = scratch("score");
    let file = dir.join("poses.json");
    std::fs::write(&file, format!("[[{FRAMED_POSE}]]")).unwrap();
    let out = gait(&["score", "--scene", "builtin:room", "--poses", file.to_str().unwrap()]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("score 0."), "{}", String::from_utf8_lossy(&out.stdout));
    std::fs::write(&file, "[[1, 2]]").unwrap();
    let out = gait(&["score", "--scene", "builtin:room", "--poses", file.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("poses.json"), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn info_lists_roles_and_a_role_file_overrides_them() {
    let r = info_json(LIVING_ROOM);
    let role_of = |r: &serde_json::Value, name: &str| -> String {
        let x = r["roles"].as_array().unwrap().iter().find(|x| x["meshes"].as_array().unwrap().iter().any(|m| m.as_str().unwrap().starts_with(name))).unwrap_or_else(|| panic!("no {name}"));
        x["role"].as_str().unwrap().to_string()
    };
    assert_eq!(role_of(&r, "walls"), "structure");
    assert_eq!(role_of(&r, "sofa_03"), "subject");
    assert_eq!(role_of(&r, "painted_wooden_cabinet_door_01"), "subject");
    let dir = scratch("roles");
    let file = dir.join("roles.json");
    std::fs::write(&file, r#"{"structure": ["sofa_03 (primitive 0)"]}"#).unwrap();
    let out = gait(&["info", "--json", "--scene", LIVING_ROOM, "--roles", file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(role_of(&r, "sofa_03 (primitive 0)"), "structure");
    std::fs::write(&file, r#"{"structur": []}"#).unwrap();
    let out = gait(&["info", "--scene", LIVING_ROOM, "--roles", file.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("roles.json") && err.contains("structur"), "{err}");
}

#[test]
fn a_tour_through_the_cli_is_the_host_layers_tour_bit_for_bit() {
    let out = gait(&["tour", "--scene", "builtin:office?seed=1", "--no-policy", "--planner", "sequence", "--seed", "11", "--popsize", "8", "--generations", "2", "--start-candidates", "4", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let from_cli: Vec<[u32; 6]> = doc["tour"]["keyframes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| {
            let p = &k["pose"];
            let v = |x: &serde_json::Value| x.as_f64().unwrap_or(0.0) as f32;
            [v(&p["position"][0]), v(&p["position"][1]), v(&p["position"][2]), v(&p["yaw"]), v(&p["pitch"]), v(&k["reward"])].map(f32::to_bits)
        })
        .collect();
    let host = gait_host::HostScene::load("builtin:office?seed=1", &gait_host::SceneOptions::default()).unwrap();
    let spec = gait_host::TourSpec { seed: 11, popsize: 8, generations: 2, start_candidates: 4, planner: gait_runtime::plan::PlannerMode::Sequence, policy: gait_host::PolicyChoice::Planner, ..host.default_tour_spec() };
    let direct: Vec<[u32; 6]> = host.tour(&spec).unwrap().tour.keyframes.iter().map(|k| {
        let [x, y, z, yaw, pitch] = k.pose.to_array();
        [x, y, z, yaw, pitch, k.reward.unwrap_or(0.0)].map(f32::to_bits)
    }).collect();
    assert_eq!(from_cli.len(), 16);
    assert_eq!(from_cli, direct);
}

const CUBE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/usd-wg/test_assets/schemaTests/usdGeom/primitives/cube.usda");

#[test]
fn scene_kind_is_detected_shown_and_overridden_by_a_flag() {
    let cube = info_json(CUBE);
    assert_eq!(cube["kind"]["kind"], "object");
    assert_eq!(cube["domain"]["kind"], "orbit");
    let out = gait(&["info", "--json", "--scene", "builtin:room", "--scene-kind", "object"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((r["kind"]["kind"].as_str(), r["kind"]["detected"].as_str(), r["domain"]["kind"].as_str()), (Some("object"), Some("interior"), Some("orbit")));
    let text = String::from_utf8_lossy(&gait(&["info", "--scene", CUBE, "--scene-kind", "interior"]).stdout).into_owned();
    assert!(text.contains("kind        interior (set; detected object"), "{text}");
    let bad = gait(&["info", "--scene", CUBE, "--scene-kind", "cave"]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("unknown scene kind"));
    // Forced to be an interior, the cube has no camera position: one line saying why.
    let out = gait(&["shots", "--scene", CUBE, "--scene-kind", "interior"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("no valid camera position") && err.lines().count() == 1, "{err}");
}

#[test]
fn objects_get_presets_and_a_turntable_from_the_cli() {
    let out = gait(&["shots", "--scene", CUBE, "--preset", "hero,front", "--preset", "top", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["presets"], serde_json::json!(["hero", "front", "top"]));
    assert_eq!(r["shots"].as_array().unwrap().len(), 3);
    // Three-quarter from above beats the straight views of a cube's one face.
    let score = |i: usize| r["shots"][i]["score"].as_f64().unwrap();
    assert!(score(0) > 0.5 && score(0) > score(1) && score(0) > score(2), "{r}");
    let out = gait(&["tour", "--scene", CUBE, "--move", "turntable", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["tour"]["source"], "ObjectMove");
    assert_eq!(doc["scene"]["camera_domain"]["kind"], "orbit");
    let keys = doc["tour"]["keyframes"].as_array().unwrap();
    assert_eq!(keys.len(), 16);
    assert!(keys.iter().all(|k| k["aesthetic"].as_f64().unwrap() > 0.2), "every turntable view shows the cube");
    let bad = gait(&["tour", "--scene", "builtin:room", "--move", "orbit"]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("object scene"));
}

#[test]
fn follow_films_the_figure_and_refuses_bad_arguments_by_name() {
    let out = gait(&["follow", "--scene", "builtin:room", "--figure", "walk", "--path-seed", "2", "--mode", "orbit", "--duration", "3", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("gait follow --json prints JSON");
    assert_eq!(doc["mode"], "orbit");
    assert_eq!(doc["subject"], "figure");
    assert_eq!(doc["frames"].as_array().unwrap().len(), 73, "3 s at 24 fps, both ends");
    assert_eq!(doc["metrics"]["cut_frames"], 0);
    // A figure path of our own, and the summary.
    let out = gait(&["follow", "--scene", "builtin:office", "--figure", "jog", "--figure-path", "1,1;6,1;6,4", "--mode", "side"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && text.contains("side shot of \"figure\"") && text.contains("framing error"), "{text}{}", String::from_utf8_lossy(&out.stderr));
    for (args, needle) in [
        (vec!["follow", "--scene", "builtin:room", "--figure", "walk", "--mode", "spin"], "unknown mode \"spin\""),
        (vec!["follow", "--scene", "builtin:room", "--figure", "fly"], "unknown figure motion \"fly\""),
        (vec!["follow", "--scene", "builtin:room"], "no moving subjects"),
        (vec!["follow", "--scene", "builtin:room", "--figure", "walk", "--fps", "0"], "fps:"),
        (vec!["follow", "--scene", "builtin:room", "--figure", "walk", "--figure-path", "1,x"], "--figure-path"),
        (vec!["follow", "--scene", "builtin:room", "--subject-path", "/nonexistent/path.json"], "/nonexistent/path.json"),
    ] {
        let out = gait(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked") && !err.contains("internal error"), "{args:?}: {err}");
    }
    let info = info_json("builtin:room");
    assert_eq!(info["subjects"].as_array().unwrap().len(), 0);
}

#[test]
fn imitate_films_in_a_learned_style_and_references_come_from_follow_exports() {
    let out = gait(&["imitate", "--scene", "builtin:room", "--figure", "walk", "--path-seed", "2", "--style", "orbit", "--duration", "3", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("gait imitate --json prints JSON");
    assert_eq!(doc["style"], "orbit");
    assert_eq!(doc["frames"].as_array().unwrap().len(), 73);
    assert_eq!(doc["imitation"]["steps"].as_array().unwrap().len(), 25);
    assert_eq!(doc["imitation"]["warm_steps"], 8);

    // A follow shot's export is a user reference.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-imitate-references");
    let _ = std::fs::remove_dir_all(&dir);
    let shot = dir.join("shot");
    let out = gait(&["follow", "--scene", "builtin:room", "--figure", "walk", "--path-seed", "2", "--mode", "side", "--duration", "2.5", "--frame-width", "0", "--out", shot.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let refs = dir.join("refs");
    let out = gait(&["references", "--out", refs.to_str().unwrap(), "--from", shot.join("follow.json").to_str().unwrap(), "--styles", "side", "--figure", "walk", "--path-seed", "2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let index: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(refs.join("references.json")).unwrap()).unwrap();
    assert_eq!(index["references"][0]["style"], "side");
    assert_eq!(index["references"][0]["steps"], 21);
    assert!(refs.join("u0000.features.npy").exists());

    for (args, needle) in [
        (vec!["imitate", "--scene", "builtin:room", "--figure", "walk", "--style", "spin"], "unknown style \"spin\""),
        (vec!["imitate", "--scene", "builtin:room", "--figure", "walk", "--style", "side", "--model", "no-such-model"], "no-such-model"),
        (vec!["imitate", "--scene", "builtin:room", "--figure", "walk", "--style", "side", "--assist", "3"], "framing_assist"),
        (vec!["references", "--out", "never-written", "--from", "missing.json"], "--styles"),
        (vec!["references", "--out", "never-written", "--from", "missing.json", "--styles", "side"], "missing.json"),
    ] {
        let out = gait(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!std::path::Path::new("never-written").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_imitate_prints_a_row_per_style_with_every_baseline() {
    let out = gait(&["bench", "imitate", "--scenes", "builtin:room?seed=3", "--walks", "1", "--duration", "3"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let header: Vec<String> = text.lines().find(|l| l.starts_with("| style")).unwrap_or_else(|| panic!("no table in {text}")).split('|').map(|c| c.trim().to_string()).collect();
    let column = |name: &str| header.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name:?} in {header:?}"));
    let aee = ["AEE network", "AEE network step", "AEE parametric", "AEE const. velocity", "AEE last flow", "AEE follow"].map(column);
    let shots = column("recognized (shots / network alone)");
    let mut evaluated = 0;
    for style in ["follow", "side", "lead", "orbit", "zoom-out", "rise"] {
        let row: Vec<&str> = text.lines().find(|l| l.starts_with(&format!("| {style} |"))).unwrap_or_else(|| panic!("no {style} row in {text}")).split('|').map(str::trim).collect();
        if row[2].starts_with("0 /") {
            continue; // no reference of the style could be flown on this walk
        }
        evaluated += 1;
        for c in aee {
            let v: f64 = row[c].parse().unwrap_or_else(|_| panic!("{style}: {} is {:?}", header[c], row[c]));
            assert!(v.is_finite() && v > 0.0 && v < 20.0, "{style}: {} = {v}", header[c]);
        }
        assert!(row[shots].ends_with('%') && row[shots].contains(" / "), "{style}: {}", row[shots]);
    }
    assert!(evaluated >= 4, "{text}");
}

/// `gait bench anytime` on one scene with a small reference: a row per planner and
/// budget against the reference, the JSON and the plot.
#[test]
fn bench_anytime_writes_the_table_the_json_and_the_plot() {
    let dir = std::env::temp_dir().join(format!("gait-anytime-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = gait(&["bench", "anytime", "--scene", "builtin:room?seed=3", "--budgets", "0.2,0.4", "--planners", "greedy-16,policy", "--reference-popsize", "8", "--reference-generations", "2", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(text.contains("| greedy-100 unbounded | - | ") && text.contains("| 100 | 100 |"), "the reference row is its own 100 %: {text}");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("anytime.json")).unwrap()).unwrap();
    let rows = json["rows"].as_array().unwrap();
    let budgets: Vec<f64> = rows.iter().filter(|r| r["planner"] == "greedy-16").map(|r| r["budget_s"].as_f64().unwrap()).collect();
    assert_eq!(budgets, [0.2, 0.4], "{json}");
    // builtin:room?seed=3 is an interior: the interior policy runs once, unbounded.
    assert!(rows.iter().any(|r| r["planner"] == "policy" && r["budget_s"].is_null()), "{json}");
    for r in rows {
        let (ret, share) = (r["mean_return"].as_f64().unwrap(), r["of_reference"].as_f64().unwrap());
        assert!(ret.is_finite() && share.is_finite() && r["seconds"].as_f64().unwrap() > 0.0, "{r}");
    }
    let plot = image::open(dir.join("anytime.png")).unwrap().to_rgb8();
    assert_eq!(plot.dimensions(), (800, 500));
    // Not blank: the lines and labels are drawn.
    assert!(plot.pixels().filter(|p| p.0 != [255, 255, 255]).count() > 5_000);
    let bad = gait(&["bench", "anytime", "--budgets", "0,3"]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("--budgets"));
    std::fs::remove_dir_all(&dir).unwrap();
}
