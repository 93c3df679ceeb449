//! A glTF with an animated node is a moving subject the host films
//! (docs/architecture.md § Moving subjects): a closed 8 × 3 × 8 m room (floor, walls,
//! ceiling facing inward) and a 0.5 m box "cart" animated from x = −2 to x = +2 m over
//! 4 s on the floor, written here as glTF JSON with an embedded buffer. The cart leaves
//! the static scene, becomes the scene's only subject, and a follow shot keeps it framed
//! from free, moving camera positions.

use std::path::{Path, PathBuf};

use gait_host::prelude::*;
use glam::Vec3;
use serde_json::{json, Value};

/// Room half-width (x and z) and height, meters.
const HALF: f32 = 4.0;
const HEIGHT: f32 = 3.0;

/// Standard base64 with padding (the embedded buffer's data URI).
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16) | (u32::from(*c.get(1).unwrap_or(&0)) << 8) | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            out.push(if k <= c.len() { A[((n >> (18 - 6 * k)) & 63) as usize] as char } else { '=' });
        }
    }
    out
}

/// A glTF buffer under construction: bytes, views and accessors.
#[derive(Default)]
struct Buf {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Buf {
    fn view(&mut self, bytes: &[u8]) -> usize {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.views.push(json!({ "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len() }));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// A float accessor of `ty` (`SCALAR`, `VEC3`); VEC3 ones get their bounds.
    fn floats(&mut self, ty: &str, values: &[f32]) -> usize {
        let dims = if ty == "VEC3" { 3 } else { 1 };
        let view = self.view(&values.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>());
        let mut acc = json!({ "bufferView": view, "componentType": 5126, "count": values.len() / dims, "type": ty });
        if dims == 3 {
            let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
            for p in values.chunks_exact(3) {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            acc["min"] = json!(lo);
            acc["max"] = json!(hi);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    /// A triangle mesh from quads given as `(center, normal, half-extent along u, u)`:
    /// each is wound counter-clockwise seen from its normal side.
    fn quads(&mut self, quads: &[(Vec3, Vec3, Vec3)]) -> Value {
        let (mut positions, mut indices) = (Vec::new(), Vec::new());
        for &(center, normal, u) in quads {
            let v = normal.cross(u);
            let base = (positions.len() / 3) as u32;
            for p in [center - u - v, center + u - v, center + u + v, center - u + v] {
                positions.extend_from_slice(&p.to_array());
            }
            indices.extend([0, 1, 2, 0, 2, 3].map(|k| base + k));
        }
        let p = self.floats("VEC3", &positions);
        let view = self.view(&indices.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>());
        self.accessors.push(json!({ "bufferView": view, "componentType": 5125, "count": indices.len(), "type": "SCALAR" }));
        json!({ "primitives": [{ "attributes": { "POSITION": p }, "indices": self.accessors.len() - 1 }] })
    }
}

/// Writes the room and its cart to `dir/cart_room.gltf`.
fn write_room(dir: &Path) -> PathBuf {
    let mut b = Buf::default();
    let (h, y) = (HALF, HEIGHT);
    let floor = b.quads(&[(Vec3::ZERO, Vec3::Y, Vec3::new(0.0, 0.0, h))]);
    let walls = b.quads(&[
        (Vec3::new(-h, y / 2.0, 0.0), Vec3::X, Vec3::new(0.0, y / 2.0, 0.0)),
        (Vec3::new(h, y / 2.0, 0.0), Vec3::NEG_X, Vec3::new(0.0, y / 2.0, 0.0)),
        (Vec3::new(0.0, y / 2.0, -h), Vec3::Z, Vec3::new(0.0, y / 2.0, 0.0)),
        (Vec3::new(0.0, y / 2.0, h), Vec3::NEG_Z, Vec3::new(0.0, y / 2.0, 0.0)),
    ]);
    let ceiling = b.quads(&[(Vec3::new(0.0, y, 0.0), Vec3::NEG_Y, Vec3::new(0.0, 0.0, h))]);
    // The cart: a 0.5 m box standing on its node's origin, faces outward.
    let c = 0.25;
    let cart = b.quads(&[
        (Vec3::new(0.0, 0.5, 0.0), Vec3::Y, Vec3::new(0.0, 0.0, c)),
        (Vec3::new(0.0, 0.0, 0.0), Vec3::NEG_Y, Vec3::new(0.0, 0.0, c)),
        (Vec3::new(c, c, 0.0), Vec3::X, Vec3::new(0.0, c, 0.0)),
        (Vec3::new(-c, c, 0.0), Vec3::NEG_X, Vec3::new(0.0, c, 0.0)),
        (Vec3::new(0.0, c, c), Vec3::Z, Vec3::new(0.0, c, 0.0)),
        (Vec3::new(0.0, c, -c), Vec3::NEG_Z, Vec3::new(0.0, c, 0.0)),
    ]);
    let times = b.floats("SCALAR", &[0.0, 4.0]);
    let moves = b.floats("VEC3", &[-2.0, 0.0, 0.0, 2.0, 0.0, 0.0]);
    let doc = json!({
        "asset": { "version": "2.0", "generator": "gait host follow test" },
        "scene": 0,
        "scenes": [{ "nodes": [0, 1, 2, 3] }],
        "nodes": [
            { "name": "floor", "mesh": 0 },
            { "name": "walls", "mesh": 1 },
            { "name": "ceiling", "mesh": 2 },
            { "name": "cart", "mesh": 3, "translation": [-2.0, 0.0, 0.0] }
        ],
        "meshes": [floor, walls, ceiling, cart],
        "animations": [{
            "name": "drive",
            "channels": [{ "sampler": 0, "target": { "node": 3, "path": "translation" } }],
            "samplers": [{ "input": times, "output": moves, "interpolation": "LINEAR" }]
        }],
        "buffers": [{ "byteLength": b.bin.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&b.bin)) }],
        "bufferViews": b.views,
        "accessors": b.accessors
    });
    let path = dir.join("cart_room.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    path
}

#[test]
fn an_animated_gltf_node_is_followed_inside_a_room() {
    let dir = std::env::temp_dir().join(format!("gait-follow-gltf-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = write_room(&dir);
    let scene = HostScene::load(path.to_str().unwrap(), &SceneOptions { scene_kind: Some(SceneKind::Interior), ..Default::default() }).unwrap();

    // The cart moves: it is the scene's only subject and no longer static geometry.
    let subjects: Vec<&str> = scene.scene().subjects.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(subjects, ["cart"]);
    assert!(scene.scene().meshes.iter().all(|m| m.name != "cart"));
    let cart = scene.subject(None).unwrap();
    assert!((cart.duration_s() - 4.0).abs() < 1e-6);
    assert!((cart.state_at(2.0).center() - Vec3::new(0.0, 0.25, 0.0)).length() < 1e-4, "{:?}", cart.state_at(2.0).center());

    let shot = scene.follow(&FollowSpec { mode: ShotMode::Follow, ..Default::default() }).unwrap();
    eprintln!("{} frames, {:?}", shot.frames.len(), shot.metrics);
    assert_eq!(shot.subject, "cart");
    assert!(!shot.frames.is_empty());
    assert_eq!(shot.framing.len(), shot.frames.len());
    for (i, pose) in shot.frames.iter().enumerate() {
        let free = scene.stage().collision().check_point(pose.position);
        assert!(free.is_ok(), "frame {i}: camera at {:?} is not free: {free:?}", pose.position);
    }
    let cuts: Vec<usize> = shot.framing.iter().enumerate().filter(|(_, f)| f.cut).map(|(i, _)| i).collect();
    assert!(cuts.is_empty(), "frames with the cart cut by the frame edge: {cuts:?}");
    assert!(shot.metrics.framing_error_p95 < 0.05, "framing error p95 {}", shot.metrics.framing_error_p95);
    let (first, last) = (shot.frames[0].position, shot.frames[shot.frames.len() - 1].position);
    assert!(first.distance(last) > 1.0, "the camera stays put: {first:?} → {last:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
