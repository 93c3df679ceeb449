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

#[test]
fn kinds_have_names_both_ways() {
    for k in SceneKind::ALL {
        assert_eq!(SceneKind::from_name(k.name()), Some(k));
        assert_eq!(SceneKind::from_name(&k.name().to_uppercase()), Some(k));
    }
    assert_eq!(SceneKind::from_name("room"), None);
}
