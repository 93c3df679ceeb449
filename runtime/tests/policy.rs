//! Trained policies through tract: against onnxruntime's actions for the same model and
//! observations (tests/onnx_models/make_policy.py made both), batching, determinism, every
//! load and compatibility error, and a policy driving a real environment episode.

use std::path::PathBuf;

use gait_runtime::env::{EnvConfig, Observation, ResetOptions, TourEnv};
use gait_runtime::policy::{Mismatch, Policy, PolicyError, POLICY_FORMAT_VERSION};
use gait_runtime::render::DEFAULT_VERTICAL_FOV;
use gait_runtime::scene::SceneMetadata;
use gait_runtime::{Pose5, Scene};
use glam::Vec3;

mod render_support;
use render_support::box_mesh;

/// The identity of an interior scene with fingerprint `fingerprint`.
fn id(fingerprint: &str) -> gait_runtime::policy::SceneIdentity {
    gait_runtime::policy::SceneIdentity { fingerprint: fingerprint.to_string(), kind: gait_runtime::SceneKind::Interior }
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/policy")).join(name)
}

fn load() -> Policy {
    Policy::load_dir(&data("")).unwrap_or_else(|e| panic!("{e}"))
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gait-policy-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn manifest_json() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(data("policy.json")).unwrap()).unwrap()
}

/// A policy folder holding the test network and the manifest edited by `edit`.
fn with_manifest(name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> PathBuf {
    let dir = scratch(name);
    std::fs::copy(data("policy.onnx"), dir.join("policy.onnx")).unwrap();
    let mut m = manifest_json();
    edit(&mut m);
    std::fs::write(dir.join("policy.json"), serde_json::to_string_pretty(&m).unwrap()).unwrap();
    dir
}

fn f(m: u32, d: f32) -> f32 {
    m as f32 / d
}

/// Observation k: the same formulas as `image()` and `vectors()` in the generator script.
fn observation(k: usize, size: usize) -> Observation {
    let mut image = Vec::with_capacity(size * size * 3);
    for y in 0..size {
        for x in 0..size {
            for c in 0..3 {
                image.push(((x * 13 + y * 7 + c * 50 + k * 31 + (x * y * (k + 1)) % 17) % 256) as u8);
            }
        }
    }
    let k32 = k as u32;
    let pose = std::array::from_fn(|i| f((k32 * 7 + i as u32 * 3) % 11, 5.0) - 1.0);
    let mut exclusions = [[0.0f32; 7]; 4];
    for (j, slot) in exclusions.iter_mut().enumerate().take(k % 5) {
        let j = j as u32;
        for (ff, v) in slot.iter_mut().enumerate().take(6) {
            *v = f((k32 + 2 * j + 3 * ff as u32) % 9, 4.0) - 1.0;
        }
        slot[6] = f((k32 + j) % 5, 4.0) + 0.3;
    }
    let recent_actions = std::array::from_fn(|h| std::array::from_fn(|a| f((k32 * 5 + h as u32 * 11 + a as u32 * 2) % 13, 6.0) - 1.0));
    Observation { image, pose, t: f(k32, 15.0), exclusions, recent_actions }
}

fn reference() -> (Vec<Observation>, Vec<[f64; 5]>) {
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(data("reference.json")).unwrap()).unwrap();
    let size = r["size"].as_u64().unwrap() as usize;
    let stored = r["observations"].as_array().unwrap();
    let obs: Vec<Observation> = (0..stored.len()).map(|k| observation(k, size)).collect();
    // The formulas here reproduce the script's numbers exactly.
    for (o, s) in obs.iter().zip(stored) {
        let pose: [f32; 5] = serde_json::from_value(s["pose"].clone()).unwrap();
        let exclusions: [[f32; 7]; 4] = serde_json::from_value(s["exclusions"].clone()).unwrap();
        let recent: [[f32; 5]; 3] = serde_json::from_value(s["recent_actions"].clone()).unwrap();
        assert_eq!((o.pose, o.t, o.exclusions, o.recent_actions), (pose, s["t"].as_f64().unwrap() as f32, exclusions, recent));
    }
    (obs, serde_json::from_value(r["actions"].clone()).unwrap())
}

fn bits(a: &[[f32; 5]]) -> Vec<[u32; 5]> {
    a.iter().map(|r| r.map(f32::to_bits)).collect()
}

#[test]
fn tract_matches_onnxruntime() {
    let policy = load();
    let (obs, expected) = reference();
    let got = policy.act(&obs).unwrap();
    assert_eq!(got.len(), expected.len());
    for (k, (g, e)) in got.iter().zip(&expected).enumerate() {
        for (a, b) in g.iter().zip(e) {
            assert!((*a as f64 - b).abs() < 1e-5, "observation {k}: tract {g:?} vs onnxruntime {e:?}");
        }
    }
    // Different observations, different actions: the network really runs on each input.
    assert!(got.windows(2).all(|w| w[0] != w[1]), "{got:?}");
    assert!(got.iter().flatten().all(|v| (-1.0..=1.0).contains(v)));
}

#[test]
fn a_batch_equals_single_calls() {
    let policy = load();
    assert_eq!(policy.fixed_batch(), None, "the test network has a symbolic batch dimension");
    let (obs, _) = reference();
    let singles: Vec<[f32; 5]> = obs.iter().map(|o| policy.act(std::slice::from_ref(o)).unwrap()[0]).collect();
    for b in 1..=obs.len() {
        assert_eq!(bits(&policy.act(&obs[..b]).unwrap()), bits(&singles[..b]), "batch of {b}");
    }
    // A larger batch with repeats (8 = 5 + 3).
    let big: Vec<Observation> = (0..8).map(|i| obs[i % obs.len()].clone()).collect();
    let want: Vec<[f32; 5]> = (0..8).map(|i| singles[i % obs.len()]).collect();
    assert_eq!(bits(&policy.act(&big).unwrap()), bits(&want));
    assert!(policy.act(&[]).unwrap().is_empty());
}

#[test]
fn a_fixed_batch_graph_runs_any_batch_in_chunks() {
    let policy = Policy::load(&data("policy_batch1.onnx"), Some(&data("policy.json"))).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(policy.fixed_batch(), Some(1));
    let (obs, expected) = reference();
    let got = policy.act(&obs).unwrap();
    for (g, e) in got.iter().zip(&expected) {
        assert!(g.iter().zip(e).all(|(a, b)| (*a as f64 - b).abs() < 1e-5), "{g:?} vs {e:?}");
    }
}

#[test]
fn actions_are_deterministic_across_calls_and_threads() {
    let policy = load();
    let (obs, _) = reference();
    let first = bits(&policy.act(&obs).unwrap());
    assert_eq!(bits(&policy.act(&obs).unwrap()), first);
    let threaded: Vec<Vec<[u32; 5]>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..3).map(|_| s.spawn(|| bits(&policy.act(&obs).unwrap()))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(threaded.iter().all(|t| *t == first));
    // A loaded copy agrees too.
    assert_eq!(bits(&load().act(&obs).unwrap()), first);
}

#[test]
fn missing_files_are_errors_naming_the_file() {
    let dir = scratch("missing");
    let e = Policy::load_dir(&dir).unwrap_err();
    assert!(matches!(e, PolicyError::Io { .. }) && e.to_string().contains("policy.json"), "{e}");
    // The default sidecar is the model's name with .json.
    let lonely = dir.join("lonely.onnx");
    std::fs::copy(data("policy.onnx"), &lonely).unwrap();
    let e = Policy::load(&lonely, None).unwrap_err();
    assert!(matches!(e, PolicyError::Io { .. }) && e.to_string().contains("lonely.json"), "{e}");
    // A manifest without its network.
    std::fs::copy(data("policy.json"), dir.join("policy.json")).unwrap();
    let e = Policy::load_dir(&dir).unwrap_err();
    assert!(matches!(e, PolicyError::Io { .. }) && e.to_string().contains("policy.onnx"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn corrupt_onnx_bytes_are_clear_errors() {
    let dir = scratch("corrupt");
    std::fs::copy(data("policy.json"), dir.join("policy.json")).unwrap();
    let real = std::fs::read(data("policy.onnx")).unwrap();
    let cases: [(&str, Vec<u8>); 4] = [
        ("text", b"this is not a protobuf".to_vec()),
        ("empty", Vec::new()),
        ("truncated", real[..real.len() / 2].to_vec()),
        ("flipped", real.iter().enumerate().map(|(i, b)| if i % 7 == 3 { !b } else { *b }).collect()),
    ];
    for (name, bytes) in cases {
        std::fs::write(dir.join("policy.onnx"), &bytes).unwrap();
        let e = Policy::load_dir(&dir).unwrap_err();
        assert!(matches!(e, PolicyError::NotOnnx { .. } | PolicyError::Model { .. } | PolicyError::Interface { .. }), "{name}: {e:?}");
        assert!(e.to_string().contains("policy.onnx"), "{name}: {e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_manifests_are_clear_errors() {
    let dir = scratch("badjson");
    std::fs::copy(data("policy.onnx"), dir.join("policy.onnx")).unwrap();
    let write = |text: &str| std::fs::write(dir.join("policy.json"), text).unwrap();
    write("{ \"format_version\": 1, ");
    let e = Policy::load_dir(&dir).unwrap_err();
    assert!(matches!(e, PolicyError::Manifest { .. }) && e.to_string().contains("policy.json") && e.to_string().contains("EOF"), "{e}");

    let mut m = manifest_json();
    m.as_object_mut().unwrap().remove("steps");
    write(&m.to_string());
    let e = Policy::load_dir(&dir).unwrap_err();
    assert!(e.to_string().contains("missing field `steps`"), "{e}");

    let mut m = manifest_json();
    m["stpes"] = 15.into();
    write(&m.to_string());
    let e = Policy::load_dir(&dir).unwrap_err();
    assert!(e.to_string().contains("unknown field `stpes`"), "{e}");

    let mut m = manifest_json();
    m["renderer"]["observation_size"] = "84".into();
    write(&m.to_string());
    let e = Policy::load_dir(&dir).unwrap_err();
    assert!(matches!(e, PolicyError::Manifest { .. }) && e.to_string().contains("invalid type"), "{e}");

    let mut m = manifest_json();
    m["format_version"] = 2.into();
    m["a_field_of_version_2"] = true.into();
    write(&m.to_string());
    let e = Policy::load_dir(&dir).unwrap_err();
    assert!(matches!(e, PolicyError::UnknownFormatVersion { found: 2, supported: POLICY_FORMAT_VERSION, .. }), "{e:?}");
    assert!(e.to_string().contains("format version 2"), "{e}");

    let mut m = manifest_json();
    m["exclusion_slots"] = 8.into();
    m["scene_fingerprint"] = "not hex!".into();
    m["observation"]["vectors"][1]["name"] = "time".into();
    write(&m.to_string());
    let e = Policy::load_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("exclusion_slots is 8") && e.contains("scene_fingerprint") && e.contains("unknown input \"time\"") && e.contains("input t is missing"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_manifest_records_the_observation_channels_and_other_channels_are_refused() {
    // Written by the trainer: colour, what the runtime observes.
    let m = manifest_json();
    assert_eq!(m["observation"]["image"]["channels"], serde_json::json!(["rgb"]));
    assert_eq!(load().manifest().observation.image.channels, gait_runtime::policy::OBSERVED_CHANNELS);
    // A manifest written before channels were recorded means colour.
    let old = with_manifest("channels-absent", |m| {
        m["observation"]["image"].as_object_mut().unwrap().remove("channels");
    });
    assert_eq!(Policy::load_dir(&old).unwrap_or_else(|e| panic!("{e}")).manifest().observation.image.channels, gait_runtime::policy::OBSERVED_CHANNELS);
    // Trained on colour, depth and the roles' mask: refused, naming what it needs.
    let dir = with_manifest("channels-depth-mask", |m| m["observation"]["image"]["channels"] = serde_json::json!(["rgb", "depth", "mask"]));
    let e = Policy::load_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("observation.image.channels is [rgb, depth, mask]") && e.contains("trained on depth, mask") && e.contains("observes [rgb]"), "{e}");
    // An unknown channel is a parse error naming it and the known ones.
    let dir = with_manifest("channels-unknown", |m| m["observation"]["image"]["channels"] = serde_json::json!(["rgb", "normals"]));
    let e = Policy::load_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("normals") && e.contains("depth"), "{e}");
    for d in [old, dir] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn model_and_manifest_must_agree() {
    // A network whose input is called "time" where the manifest says "t".
    let e = Policy::load(&data("renamed_input.onnx"), Some(&data("policy.json"))).unwrap_err();
    let s = e.to_string();
    assert!(matches!(e, PolicyError::Interface { .. }), "{e:?}");
    assert!(s.contains("renamed_input.onnx") && s.contains("policy.json") && s.contains("input 2 is `time`, the manifest expects `t`"), "{s}");

    // The manifest lists the vectors in another order than the graph.
    let dir = with_manifest("order", |m| {
        let v = m["observation"]["vectors"].as_array_mut().unwrap();
        v.swap(0, 1);
    });
    let e = Policy::load_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("input 1 is `pose`, the manifest expects `t`"), "{e}");

    // The manifest claims 96-pixel observations; the graph takes 84.
    let dir = with_manifest("size", |m| {
        m["observation"]["image"]["width"] = 96.into();
        m["observation"]["image"]["height"] = 96.into();
        m["renderer"]["observation_size"] = 96.into();
    });
    let e = Policy::load_dir(&dir).unwrap_err();
    assert!(matches!(e, PolicyError::Interface { .. }) && e.to_string().contains("input `image` has shape [B, 3, 84, 84], the manifest implies [B, 3, 96, 96]"), "{e}");

    // Image size and renderer resolution disagree inside the manifest.
    let dir = with_manifest("square", |m| m["observation"]["image"]["width"] = 96.into());
    let e = Policy::load_dir(&dir).unwrap_err();
    assert!(matches!(e, PolicyError::Manifest { .. }) && e.to_string().contains("96x84"), "{e}");
}

#[test]
fn check_compatible_says_exactly_what_differs() {
    let config = EnvConfig::default();
    let policy = load();
    policy.check_compatible(&id("0123abcd"), &config, DEFAULT_VERTICAL_FOV).unwrap();
    assert_eq!(policy.env_config(), config, "the test policy was trained with the defaults");

    let trained = "ab".repeat(32);
    let dir = with_manifest("fingerprint", |m| m["scene_fingerprint"] = trained.clone().into());
    let mut policy = Policy::load_dir(&dir).unwrap();
    policy.check_compatible(&id(&trained), &config, DEFAULT_VERTICAL_FOV).unwrap();
    policy.check_compatible(&id(&trained.to_uppercase()), &config, DEFAULT_VERTICAL_FOV).unwrap();
    let other = "cd".repeat(32);
    let e = policy.check_compatible(&id(&other), &config, DEFAULT_VERTICAL_FOV).unwrap_err();
    let s = e.to_string();
    assert!(s.contains("trained on scene fingerprint abababababababab…, this scene is cdcdcdcdcdcdcdcd…"), "{s}");
    assert!(s.contains("allow_any_scene") && s.contains("policy.json"), "{s}");
    assert!(matches!(&e, PolicyError::Incompatible { mismatches, .. } if mismatches.len() == 1));

    // The override skips the fingerprint only.
    policy.set_allow_any_scene(true);
    assert!(policy.allows_any_scene());
    policy.check_compatible(&id(&other), &config, DEFAULT_VERTICAL_FOV).unwrap();
    let short = EnvConfig { steps: 10, ..config.clone() };
    let e = policy.check_compatible(&id(&other), &short, DEFAULT_VERTICAL_FOV).unwrap_err().to_string();
    assert!(e.contains("T 15 vs 10") && !e.contains("trained on scene"), "{e}");
    policy.set_allow_any_scene(false);

    // Every difference at once, policy's value first.
    let far = EnvConfig { steps: 10, observation_size: 96, action_scale: [0.25, 0.25, 0.25, 0.5, 0.25], ..config.clone() };
    let fov = 45f32.to_radians();
    let e = policy.check_compatible(&id(&other), &far, fov).unwrap_err();
    let s = e.to_string();
    for part in ["fingerprint", "observation size 84 vs 96", "T 15 vs 10", "action step sizes [0.25, 0.25, 0.25, 0.25, 0.25] vs [0.25, 0.25, 0.25, 0.5, 0.25]", "fov 1.0471976 vs 0.7853982"] {
        assert!(s.contains(part), "missing {part:?} in {s}");
    }
    let PolicyError::Incompatible { mismatches, .. } = e else { panic!() };
    assert_eq!(mismatches.len(), 5);
    assert!(mismatches.contains(&Mismatch::Steps { policy: 15, env: 10 }));

    // Settings that do not affect what the policy sees (reward shaping) are not checked.
    let reward_only = EnvConfig { aesthetic_size: 128, clearance: 0.3, ..config.clone() };
    policy.check_compatible(&id(&trained), &reward_only, DEFAULT_VERTICAL_FOV).unwrap();

    // A policy rendered with another shading model.
    let dir = with_manifest("shading", |m| m["renderer"]["shading_version"] = 2.into());
    let e = Policy::load_dir(&dir).unwrap().check_compatible(&id("00"), &config, DEFAULT_VERTICAL_FOV).unwrap_err().to_string();
    assert!(e.contains(&format!("shading version 2 vs {}", gait_runtime::render::SHADING_VERSION)), "{e}");

    // A policy trained on the reward before versions (no field: version 1) is refused,
    // naming both versions, even where every other setting fits.
    let dir = with_manifest("reward", |m| {
        m.as_object_mut().unwrap().remove("reward_version");
    });
    let old = Policy::load_dir(&dir).unwrap();
    assert_eq!(old.manifest().reward_version, 1);
    let e = old.check_compatible(&id("00"), &config, DEFAULT_VERTICAL_FOV).unwrap_err().to_string();
    assert!(e.contains(&format!("trained on reward version 1, this runtime's reward is version {}", gait_runtime::reward::REWARD_VERSION)), "{e}");

    // The training config of a non-default policy.
    let dir = with_manifest("config", |m| {
        m["steps"] = 10.into();
        m["action_step_sizes"] = serde_json::json!([0.1, 0.1, 0.1, 0.2, 0.2]);
    });
    let p = Policy::load_dir(&dir).unwrap();
    let c = p.env_config();
    assert_eq!((c.steps, c.action_scale, c.observation_size), (10, [0.1, 0.1, 0.1, 0.2, 0.2], 84));
    p.check_compatible(&id("00"), &c, DEFAULT_VERTICAL_FOV).unwrap();
}

#[test]
fn bad_observations_are_errors_not_panics() {
    let policy = load();
    let (mut obs, _) = reference();
    obs[2].image.truncate(100);
    let e = policy.act(&obs).unwrap_err();
    assert!(matches!(e, PolicyError::BadObservation { index: 2, .. }) && e.to_string().contains("84×84×3"), "{e}");
    let (mut obs, _) = reference();
    obs[3].pose[1] = f32::NAN;
    let e = policy.act(&obs).unwrap_err();
    assert!(matches!(e, PolicyError::BadObservation { index: 3, .. }) && e.to_string().contains("pose"), "{e}");
    let (mut obs, _) = reference();
    obs[0].exclusions[2][6] = f32::INFINITY;
    let e = policy.act(&obs).unwrap_err();
    assert!(matches!(e, PolicyError::BadObservation { index: 0, .. }) && e.to_string().contains("exclusions"), "{e}");
}

#[test]
fn a_non_finite_output_is_an_error() {
    // action = sqrt(pose): NaN where a pose component is negative.
    let policy = Policy::load(&data("sqrt_pose.onnx"), Some(&data("policy.json"))).unwrap_or_else(|e| panic!("{e}"));
    let (mut obs, _) = reference();
    for o in &mut obs {
        o.pose = [0.25, 0.0, 1.0, 0.5, 0.75];
    }
    let a = policy.act(&obs).unwrap();
    assert_eq!(a[4], [0.5, 0.0, 1.0, 0.70710677, 0.8660254]);
    obs[2].pose[3] = -0.5;
    let e = policy.act(&obs).unwrap_err();
    assert!(matches!(e, PolicyError::NonFiniteAction { index: 2, .. }) && e.to_string().contains("not finite"), "{e}");
}


fn room_with_cabinet() -> Scene {
    let mut s = Scene::new(SceneMetadata { name: "box room".into(), source: "test".into(), unit_scale: 1.0, warnings: vec![] });
    s.meshes.push(box_mesh(Vec3::new(-3.0, 0.0, -3.0), Vec3::new(3.0, 2.8, 3.0), true, 1, [0.7, 0.6, 0.5]));
    s.meshes.push(box_mesh(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5), false, 2, [0.2, 0.3, 0.8]));
    s.meshes.push(box_mesh(Vec3::new(1.5, 0.0, 1.8), Vec3::new(2.4, 0.8, 2.6), false, 3, [0.8, 0.2, 0.2]));
    s
}

#[test]
fn a_policy_drives_a_tour_episode_and_replays_bit_for_bit() {
    let policy = load();
    let scene = room_with_cabinet();
    let config = policy.env_config();
    policy.check_compatible(&id(&scene.fingerprint()), &config, DEFAULT_VERTICAL_FOV).unwrap();
    let mut env = TourEnv::new(&scene, config, None).unwrap();
    let start = Pose5::new(Vec3::new(-1.8, 1.4, 1.6), -0.6, -0.1);
    let mut run = || {
        let mut obs = env.reset(ResetOptions { start: Some(start), seed: Some(3), ..Default::default() }).unwrap();
        let mut trace = Vec::new();
        for k in 0..15 {
            let action = policy.act(std::slice::from_ref(&obs)).unwrap()[0];
            let r = env.step(action).unwrap();
            assert_eq!(r.done, k == 14, "done only after T = 15 steps");
            assert!(r.reward.is_finite(), "step {k}: reward {}", r.reward);
            assert_eq!(r.observation.recent_actions[0], action);
            trace.push((action.map(f32::to_bits), r.reward.to_bits(), r.pose.to_array().map(f32::to_bits), r.observation.image.clone()));
            obs = r.observation;
        }
        assert!(env.step([0.0; 5]).is_err(), "the episode has ended");
        trace
    };
    let a = run();
    assert_eq!(a.len(), 15);
    assert!(a.windows(2).any(|w| w[0].2 != w[1].2), "the policy moves the camera");
    assert!(a == run(), "the same start and policy replay bit for bit");
}

#[test]
#[ignore = "timing; run with --ignored --nocapture"]
fn forward_time_per_batch_size() {
    let policy = load();
    let (obs, _) = reference();
    for b in [1usize, 4, 16, 64, 256] {
        let batch: Vec<Observation> = (0..b).map(|i| obs[i % obs.len()].clone()).collect();
        policy.act(&batch).unwrap();
        let reps = (512 / b).clamp(3, 200);
        let t = std::time::Instant::now();
        for _ in 0..reps {
            policy.act(&batch).unwrap();
        }
        let per = t.elapsed().as_secs_f64() / reps as f64;
        println!("batch {b:>3}: {:.3} ms per forward, {:.1} µs per observation", per * 1e3, per * 1e6 / b as f64);
    }
}
