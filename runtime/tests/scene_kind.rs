//! Scene kinds detected from geometry (docs/architecture.md § Scene kinds): the built-in
//! interiors over seeds and the living room are interiors, USD objects are objects, a
//! ground with blocks on it is open.

use gait_runtime::scene_kind::{detect, SceneKind};

const SHARED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared");

fn kind_of(spec: &str) -> gait_runtime::scene_kind::KindProbe {
    let scene = gait_importers::load_scene(spec).unwrap_or_else(|e| panic!("{spec}: {e}"));
    detect(&scene).unwrap_or_else(|e| panic!("{spec}: {e}"))
}

#[test]
fn built_in_scenes_and_the_living_room_are_interiors() {
    let mut specs: Vec<String> = ["room", "apartment", "office"].iter().flat_map(|k| [0u64, 7, 900_000].map(|s| format!("builtin:{k}?seed={s}"))).collect();
    specs.push(format!("{SHARED}/scenes/living-room/furnished_living_room.gltf"));
    for spec in specs {
        let p = kind_of(&spec);
        eprintln!("{spec}: {p:?}");
        assert_eq!(p.kind, SceneKind::Interior, "{spec}: {p:?}");
        assert!(p.points > 0 && p.enclosure >= 0.8, "{spec}: {p:?}");
    }
}

#[test]
fn usd_primitives_are_objects() {
    for name in ["sphere", "cube", "all_primitives"] {
        let spec = format!("{SHARED}/usd-wg/test_assets/schemaTests/usdGeom/primitives/{name}.usda");
        let p = kind_of(&spec);
        eprintln!("{name}: {p:?}");
        assert_eq!(p.kind, SceneKind::Object, "{name}: {p:?}");
    }
}

#[test]
fn a_ground_with_blocks_on_it_is_open() {
    let dir = std::env::temp_dir().join(format!("gait-kind-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("yard.usda");
    let mut text = String::from("#usda 1.0\n(\n    upAxis = \"Y\"\n    metersPerUnit = 1\n)\n\ndef Xform \"Yard\"\n{\n");
    text.push_str("    def Mesh \"Ground\"\n    {\n        int[] faceVertexCounts = [4]\n        int[] faceVertexIndices = [0, 1, 2, 3]\n        point3f[] points = [(-10, 0, -10), (-10, 0, 10), (10, 0, 10), (10, 0, -10)]\n    }\n");
    for (i, (x, z)) in [(-4.0, -3.0), (3.0, 2.0), (0.0, 5.0), (-6.0, 6.0)].iter().enumerate() {
        text.push_str(&format!("    def Cube \"Block{i}\"\n    {{\n        double size = 1.5\n        double3 xformOp:translate = ({x}, 0.75, {z})\n        uniform token[] xformOpOrder = [\"xformOp:translate\"]\n    }}\n"));
    }
    text.push_str("}\n");
    std::fs::write(&path, text).unwrap();
    let p = kind_of(path.to_str().unwrap());
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("yard: {p:?}");
    assert_eq!(p.kind, SceneKind::Open, "{p:?}");
    assert!(p.ground >= 0.5, "{p:?}");
}

/// Blocks standing on nothing, spread over `side` meters (a site model without a ground).
fn groundless_blocks(side: f32, block: f32) -> gait_runtime::scene_kind::KindProbe {
    let dir = std::env::temp_dir().join(format!("gait-site-{}-{side}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("site.usda");
    let mut text = String::from("#usda 1.0\n(\n    upAxis = \"Y\"\n    metersPerUnit = 1\n)\n\ndef Xform \"Site\"\n{\n");
    for i in 0..5 {
        for j in 0..5 {
            let (x, z) = ((i as f32 - 2.0) * side / 4.5, (j as f32 - 2.0) * side / 4.5);
            let scale = if (i, j) == (2, 2) { 3.0 } else { 1.0 };
            text.push_str(&format!("    def Cube \"B{i}_{j}\"\n    {{\n        double size = {block}\n        double3 xformOp:translate = ({x}, {}, {z})\n        double3 xformOp:scale = (1, {scale}, 1)\n        uniform token[] xformOpOrder = [\"xformOp:translate\", \"xformOp:scale\"]\n    }}\n", block * scale * 0.5));
        }
    }
    text.push_str("}\n");
    std::fs::write(&path, text).unwrap();
    let p = kind_of(path.to_str().unwrap());
    let _ = std::fs::remove_dir_all(&dir);
    p
}

#[test]
fn a_large_site_without_a_ground_is_open_and_a_small_spread_an_object() {
    // 25 buildings of 8 m over 100 m, the middle one 24 m tall: a temple or a town block.
    let site = groundless_blocks(100.0, 8.0);
    eprintln!("site: {site:?}");
    assert_eq!(site.kind, SceneKind::Open, "{site:?}");
    assert!(site.site && site.ground < 0.5, "{site:?}");
    // The same layout at 1:100 (a chess set, a tea set): an object.
    let model = groundless_blocks(1.0, 0.08);
    eprintln!("model: {model:?}");
    assert_eq!(model.kind, SceneKind::Object, "{model:?}");
    assert!(!model.site, "{model:?}");
    // A tower 40 m tall on a 30 m footprint is filmed whole: an object.
    assert!(!gait_runtime::scene_kind::is_site(glam::Vec3::new(30.0, 40.0, 20.0)));
}

#[test]
fn kinds_have_names_both_ways() {
    for k in SceneKind::ALL {
        assert_eq!(SceneKind::from_name(k.name()), Some(k));
        assert_eq!(SceneKind::from_name(&k.name().to_uppercase()), Some(k));
    }
    assert_eq!(SceneKind::from_name("room"), None);
}
