//! Every scene kind gets cameras (docs/architecture.md § Scene kinds, § Camera domains):
//! objects (Working Group USD primitives, our own centimeter Z-up USD assets, a glTF
//! chair written here) are filmed from a
//! shell around them, whole and inside the frame, in shots, planned tours, presets and
//! moves; an open yard from above its ground; a scene forced into the wrong kind fails
//! fast with the reason.

use std::path::PathBuf;
use std::time::Instant;

use gait_host::prelude::*;
use gait_runtime::CameraDomain;

const PRIMITIVES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/usd-wg/test_assets/schemaTests/usdGeom/primitives");
/// Side of the judged views in these tests: small, to keep them fast on lavapipe.
const SIZE: u32 = 96;
/// Least share of the frame the object must cover in every view.
const MIN_OBJECT: f64 = 0.03;
/// Most share of the frame's border the object may touch (a margin, not a cut).
const MAX_EDGE: f64 = 0.05;

fn options() -> SceneOptions {
    SceneOptions { aesthetic_size: SIZE, ..SceneOptions::default() }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gait-kinds-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A chair of five boxes (seat, back, two front legs merged into a rail, two back
/// legs) as a glTF file with its buffer in a data URI: one mesh per part.
fn write_gltf_chair(dir: &std::path::Path) -> PathBuf {
    let parts: [([f32; 3], [f32; 3]); 5] = [
        ([-0.22, 0.42, -0.22], [0.22, 0.47, 0.22]),
        ([-0.22, 0.47, -0.22], [0.22, 0.95, -0.18]),
        ([-0.22, 0.0, 0.18], [0.22, 0.42, 0.22]),
        ([-0.22, 0.0, -0.22], [-0.18, 0.42, -0.18]),
        ([0.18, 0.0, -0.22], [0.22, 0.42, -0.18]),
    ];
    let mut bytes: Vec<u8> = Vec::new();
    let (mut meshes, mut accessors, mut views, mut nodes) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, (lo, hi)) in parts.iter().enumerate() {
        let corner = |k: usize| [if k & 1 == 0 { lo[0] } else { hi[0] }, if k & 2 == 0 { lo[1] } else { hi[1] }, if k & 4 == 0 { lo[2] } else { hi[2] }];
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let indices: Vec<u16> = quads.iter().flat_map(|q| [q[0], q[1], q[2], q[0], q[2], q[3]]).map(|v| v as u16).collect();
        let start = bytes.len();
        for k in 0..8 {
            for c in corner(k) {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        let index_start = bytes.len();
        for v in &indices {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        while bytes.len() % 4 != 0 {
            bytes.push(0);
        }
        views.push(format!(r#"{{"buffer":0,"byteOffset":{start},"byteLength":96}}"#));
        views.push(format!(r#"{{"buffer":0,"byteOffset":{index_start},"byteLength":{}}}"#, indices.len() * 2));
        accessors.push(format!(r#"{{"bufferView":{},"componentType":5126,"count":8,"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}}"#, 2 * i, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]));
        accessors.push(format!(r#"{{"bufferView":{},"componentType":5123,"count":{},"type":"SCALAR"}}"#, 2 * i + 1, indices.len()));
        meshes.push(format!(r#"{{"name":"chair_part_{i}","primitives":[{{"attributes":{{"POSITION":{}}},"indices":{}}}]}}"#, 2 * i, 2 * i + 1));
        nodes.push(format!(r#"{{"name":"part_{i}","mesh":{i}}}"#));
    }
    let uri = format!("data:application/octet-stream;base64,{}", base64(&bytes));
    let roots: Vec<String> = (0..parts.len()).map(|i| i.to_string()).collect();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[{}]}}],"nodes":[{}],"meshes":[{}],"accessors":[{}],"bufferViews":[{}],"buffers":[{{"byteLength":{},"uri":"{uri}"}}]}}"#,
        roots.join(","),
        nodes.join(","),
        meshes.join(","),
        accessors.join(","),
        views.join(","),
        bytes.len()
    );
    let path = dir.join("chair.gltf");
    std::fs::write(&path, json).unwrap();
    path
}

fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            out.push(if k <= c.len() { A[(n >> (18 - 6 * k) & 63) as usize] as char } else { '=' });
        }
    }
    out
}

/// Every pose shows the object over at least [`MIN_OBJECT`] of the frame and touches at
/// most [`MAX_EDGE`] of its border, as the object judge measures.
fn assert_framed(host: &HostScene, what: &str, poses: &[Pose5]) {
    for (i, (score, terms)) in host.stage().explain_poses(poses, SIZE).unwrap().iter().enumerate() {
        let object = terms["object_fraction"].as_f64().unwrap();
        let edge = terms["edge_fraction"].as_f64().unwrap();
        assert!(object >= MIN_OBJECT && edge <= MAX_EDGE, "{what} view {i}: object {object:.3} of the frame, {edge:.3} of the border, score {score:.3} ({terms})");
    }
}

fn objects() -> Vec<String> {
    let dir = scratch("objects");
    let mut specs: Vec<String> = ["all_primitives", "cube", "cone"].iter().map(|n| format!("{PRIMITIVES}/{n}.usda")).collect();
    // Our own assets in centimeters and Z-up: a teapot whose root payloads its parts, a chair.
    for own in ["teapot/teapot.usda", "chair/chair.usda", "cup_set/cup_set.usda"] {
        specs.push(format!("{}/../tests/data/usd_objects/{own}", env!("CARGO_MANIFEST_DIR")));
    }
    specs.push(write_gltf_chair(&dir).to_string_lossy().into_owned());
    specs
}

#[test]
fn objects_get_shots_and_tours_that_show_them_whole() {
    for spec in objects() {
        let host = HostScene::load(&spec, &options()).unwrap_or_else(|e| panic!("{spec}: {e}"));
        assert_eq!(host.kind(), SceneKind::Object, "{spec}");
        let CameraDomain::Orbit(shell) = host.stage().domain() else { panic!("{spec}: an object's domain is an orbit shell") };
        assert!(shell.distance[0] > shell.object_radius, "{spec}: the shell is outside the bounding sphere");
        let shots = host.shots(&ShotSpec { k: 3, samples: 64, generations: 2, ..ShotSpec::default() }).unwrap_or_else(|e| panic!("{spec}: {e}"));
        assert_eq!(shots.len(), 3, "{spec}");
        assert_framed(&host, &format!("{spec} shots"), &shots.iter().map(|s| s.pose).collect::<Vec<_>>());
        let spec_tour = TourSpec { policy: PolicyChoice::Planner, popsize: 8, generations: 2, start_candidates: 8, plan_size: 48, seed: 3, ..TourSpec::default() };
        let tour = host.tour(&spec_tour).unwrap_or_else(|e| panic!("{spec}: {e}")).tour;
        assert_eq!(tour.keyframes.len(), 16);
        assert!(tour.keyframes.iter().all(|k| k.invalid.is_none()), "{spec}: every step valid");
        assert_framed(&host, &format!("{spec} tour"), &tour.keyframes.iter().map(|k| k.pose).collect::<Vec<_>>());
    }
}

#[test]
fn presets_and_moves_circle_the_object() {
    let spec = format!("{PRIMITIVES}/all_primitives.usda");
    let host = HostScene::load(&spec, &options()).unwrap();
    let presets = host.preset_shots(&ShotPreset::ALL).unwrap();
    assert_eq!(presets.iter().map(|(p, _)| *p).collect::<Vec<_>>(), ShotPreset::ALL);
    let yaw_of = |p: ShotPreset| presets.iter().find(|(q, _)| *q == p).unwrap().1.pose.yaw.to_degrees();
    assert!((yaw_of(ShotPreset::Hero) - 45.0).abs() < 0.01 && yaw_of(ShotPreset::Front).abs() < 0.01 && (yaw_of(ShotPreset::Side) - 90.0).abs() < 0.01);
    let top = presets[3].1.pose;
    assert!(top.pitch.to_degrees() < -70.0, "the top shot looks down: {top:?}");
    assert_framed(&host, "presets", &presets.iter().map(|(_, s)| s.pose).collect::<Vec<_>>());

    let turntable = host.tour(&TourSpec { camera_move: Some(ObjectMove::Turntable), ..TourSpec::default() }).unwrap().tour;
    let keys: Vec<Pose5> = turntable.keyframes.iter().map(|k| k.pose).collect();
    assert_eq!(keys.len(), 16);
    // A full turn at constant speed that ends where it began.
    let (first, last) = (keys[0], keys[15]);
    assert!((first.position - last.position).length() < 1e-4 * (1.0 + first.position.length()), "{first:?} vs {last:?}");
    for w in keys.windows(2) {
        let step = gait_runtime::reward::wrap_unit((w[1].yaw - w[0].yaw) / std::f32::consts::PI) * 180.0;
        assert!((step - 24.0).abs() < 0.01, "turntable step {step}°");
    }
    assert_framed(&host, "turntable", &keys);
    let orbit = host.tour(&TourSpec { camera_move: Some(ObjectMove::Orbit), ..TourSpec::default() }).unwrap().tour;
    let (a, b) = (orbit.keyframes[0].pose, orbit.keyframes[15].pose);
    assert!(b.position.y > a.position.y, "the orbit rises");
    assert!((gait_runtime::reward::wrap_unit((b.yaw - a.yaw) / std::f32::consts::PI).abs() - 1.0).abs() < 1e-3, "half a turn");

    // Interiors have no shell to circle.
    let room = HostScene::load("builtin:room", &options()).unwrap();
    let e = room.preset_shots(&[ShotPreset::Hero]).unwrap_err().to_string();
    assert!(e.contains("object scene"), "{e}");
}

#[test]
fn the_wrong_kind_fails_fast_with_the_reason() {
    let spec = format!("{PRIMITIVES}/cube.usda");
    let host = HostScene::load(&spec, &SceneOptions { scene_kind: Some(SceneKind::Interior), ..options() }).unwrap();
    assert_eq!(host.kind(), SceneKind::Interior);
    let t0 = Instant::now();
    let e = host.tour(&TourSpec::default()).err().expect("no tour without a camera position").to_string();
    let shots = host.shots(&ShotSpec::default()).unwrap_err().to_string();
    let seconds = t0.elapsed().as_secs_f64();
    assert!(seconds < 1.0, "took {seconds} s");
    assert!(e.contains("no valid camera position") && e.contains("clearance"), "{e}");
    assert!(shots.contains("no valid camera position"), "{shots}");

    // A big box seen as an interior: the domain lies inside it.
    let dir = scratch("bigbox");
    let path = dir.join("box.usda");
    std::fs::write(&path, "#usda 1.0\n(\n    upAxis = \"Y\"\n    metersPerUnit = 1\n)\n\ndef Cube \"Crate\"\n{\n    double size = 4\n}\n").unwrap();
    let host = HostScene::load(path.to_str().unwrap(), &SceneOptions { scene_kind: Some(SceneKind::Interior), ..options() }).unwrap();
    let t0 = Instant::now();
    let e = host.tour(&TourSpec::default()).err().expect("no tour without a camera position").to_string();
    assert!(t0.elapsed().as_secs_f64() < 1.0);
    assert!(e.contains("inside geometry") && e.contains("object"), "{e}");
    // Loaded as what it is, it gets cameras.
    let host = HostScene::load(path.to_str().unwrap(), &options()).unwrap();
    assert_eq!(host.kind(), SceneKind::Object);
    assert!(host.shots(&ShotSpec { k: 1, samples: 16, generations: 0, ..ShotSpec::default() }).is_ok());
}

#[test]
fn an_open_yard_is_filmed_from_above_its_ground() {
    let dir = scratch("yard");
    let path = dir.join("yard.usda");
    let mut text = String::from("#usda 1.0\n(\n    upAxis = \"Y\"\n    metersPerUnit = 1\n)\n\ndef Xform \"Yard\"\n{\n");
    text.push_str("    def Mesh \"Ground\"\n    {\n        int[] faceVertexCounts = [4]\n        int[] faceVertexIndices = [0, 1, 2, 3]\n        point3f[] points = [(-10, 0, -10), (-10, 0, 10), (10, 0, 10), (10, 0, -10)]\n    }\n");
    for (i, (x, z)) in [(-4.0, -3.0), (3.0, 2.0), (0.0, 5.0), (-6.0, 6.0), (5.0, -5.0)].iter().enumerate() {
        text.push_str(&format!("    def Cube \"Block{i}\"\n    {{\n        double size = 1.5\n        double3 xformOp:translate = ({x}, 0.75, {z})\n        uniform token[] xformOpOrder = [\"xformOp:translate\"]\n    }}\n"));
    }
    text.push_str("}\n");
    std::fs::write(&path, text).unwrap();
    let host = HostScene::load(path.to_str().unwrap(), &options()).unwrap();
    assert_eq!(host.kind(), SceneKind::Open);
    let CameraDomain::Box(b) = host.stage().domain() else { panic!("an open scene's domain is a box") };
    assert!(b.min.y >= 1.2 - 1e-4 && b.max.y >= 8.0 && b.min.x < -10.0, "{b:?}");
    let shots = host.shots(&ShotSpec { k: 3, samples: 64, generations: 2, ..ShotSpec::default() }).unwrap();
    for (score, terms) in host.stage().explain_poses(&shots.iter().map(|s| s.pose).collect::<Vec<_>>(), SIZE).unwrap() {
        assert!(score > 0.15, "an open shot scores {score}: {terms}");
        assert!(terms["subject_fraction"].as_f64().unwrap() > 0.02 && terms["subject_count"].as_u64().unwrap() >= 2, "blocks in view: {terms}");
    }
}

/// A tea set laid out on a table top called `Ground`: a pot, four cups on saucers and a
/// bowl spread over 0.9 × 0.3 m, 0.16 m tall, on a 1.6 × 0.9 m plane (USD, meters).
fn write_tea_set(dir: &std::path::Path) -> PathBuf {
    let mut text = String::from("#usda 1.0\n(\n    upAxis = \"Y\"\n    metersPerUnit = 1\n)\n\ndef Xform \"TeaSet\"\n{\n");
    text.push_str("    def Mesh \"Ground\"\n    {\n        int[] faceVertexCounts = [4]\n        int[] faceVertexIndices = [0, 1, 2, 3]\n        point3f[] points = [(-0.8, 0, -0.45), (-0.8, 0, 0.45), (0.8, 0, 0.45), (0.8, 0, -0.45)]\n    }\n");
    let mut piece = |name: String, radius: f64, height: f64, x: f64, z: f64| {
        text.push_str(&format!("    def Cylinder \"{name}\"\n    {{\n        double radius = {radius}\n        double height = {height}\n        uniform token axis = \"Y\"\n        double3 xformOp:translate = ({x}, {}, {z})\n        uniform token[] xformOpOrder = [\"xformOp:translate\"]\n    }}\n", height * 0.5));
    };
    piece("Pot".into(), 0.08, 0.16, 0.0, 0.0);
    piece("Bowl".into(), 0.04, 0.05, 0.0, 0.13);
    for (i, x) in [-0.42, -0.22, 0.22, 0.42].into_iter().enumerate() {
        let z = if i % 2 == 1 { 0.08 } else { -0.06 };
        piece(format!("Saucer{i}"), 0.07, 0.012, x, z);
        piece(format!("Cup{i}"), 0.04, 0.07, x, z);
    }
    text.push_str("}\n");
    let path = dir.join("tea_set.usda");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_wide_flat_object_is_framed_by_its_pieces_not_by_its_width() {
    let path = write_tea_set(&scratch("tea"));
    let host = HostScene::load(path.to_str().unwrap(), &options()).unwrap();
    assert_eq!(host.kind(), SceneKind::Object);
    // The shell surrounds the pieces (0.9 m across), not the table top (1.8 m).
    let CameraDomain::Orbit(shell) = host.stage().domain() else { panic!("an object's domain is an orbit shell") };
    assert!(shell.object_radius < 0.6 && shell.center.y > 0.05, "{shell:?}");
    let shots = host.shots(&ShotSpec { k: 4, samples: 128, generations: 3, ..ShotSpec::default() }).unwrap();
    let explained = host.stage().explain_poses(&shots.iter().map(|s| s.pose).collect::<Vec<_>>(), SIZE).unwrap();
    for (score, terms) in &explained {
        // Seen from the table's height, the pieces cover 2–4 % of the frame; framed by
        // their area, from higher up and closer, twice that at least.
        let object = terms["object_fraction"].as_f64().unwrap();
        assert!(object >= 0.07, "the tea set covers {object:.3} of the frame, score {score:.3}: {terms}");
        assert!(terms["edge_fraction"].as_f64().unwrap() <= MAX_EDGE, "{terms}");
    }
}
