//! Hostile glTF files through the real `gait` binary, under a 4 GiB address-space cap and
//! a 60 s wall clock: each must end with exit code 1 (not a signal, not an abort) and one
//! error line that names the file and the cause (docs/architecture.md § Hardening).
//! The probe files are written by the test; the binary runs with its default limits.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// A fresh folder under the system temp dir, unique to this process and test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gait-cli-hardening-gltf-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `gait info --scene SCENE` under `ulimit -v 4194304` (KiB), killed after 60 s. Returns
/// the exit code (`None`: a signal) and stderr.
fn info_capped(scene: &Path) -> (Option<i32>, String) {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(r#"ulimit -v 4194304; exec "$0" "$@""#)
        .arg(env!("CARGO_BIN_EXE_gait"))
        .args(["info", "--scene"])
        .arg(scene)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    let mut stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("gait info --scene {} ran past 60 s", scene.display());
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    (status.code(), reader.join().unwrap())
}

/// Asserts that `gait info` refuses `scene` cleanly, naming it and `cause`.
fn assert_refused(scene: &Path, cause: &str) {
    let (code, err) = info_capped(scene);
    let name = scene.file_name().unwrap().to_string_lossy();
    assert_eq!(code, Some(1), "{}: exit code {code:?} (None: killed by a signal); stderr: {err}", scene.display());
    assert!(err.starts_with("error: "), "{name}: {err}");
    assert!(err.contains(&*name), "{name}: the message does not name the file: {err}");
    assert!(err.contains(cause), "{name}: the message does not say {cause:?}: {err}");
    assert!(!err.contains("panicked") && !err.contains("internal error"), "{name}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{name}: one line: {err}");
}

fn write_json(path: &Path, value: &Value) {
    std::fs::write(path, serde_json::to_vec(value).unwrap()).unwrap();
}

fn le_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// `dir/NAME.gltf`: one triangle with texture coordinates, drawn once per image file in
/// `images` (a primitive, material and texture each), its buffer in `dir/NAME.bin`.
fn textured_triangle(dir: &Path, name: &str, images: &[&str]) -> PathBuf {
    let quad = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, -1.0];
    let uvs = [0.0f32, 1.0, 1.0, 1.0, 1.0, 0.0];
    let mut bin = le_bytes(&quad);
    bin.extend_from_slice(&le_bytes(&uvs));
    std::fs::write(dir.join(format!("{name}.bin")), &bin).unwrap();
    let scene = dir.join(format!("{name}.gltf"));
    write_json(&scene, &json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "byteLength": bin.len(), "uri": format!("{name}.bin") }],
        "bufferViews": [{ "buffer": 0, "byteLength": 36 }, { "buffer": 0, "byteOffset": 36, "byteLength": 24 }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, -1.0], "max": [1.0, 0.0, 0.0] },
            { "bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2" }
        ],
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": (0..images.len()).map(|i| json!({ "attributes": { "POSITION": 0, "TEXCOORD_0": 1 }, "material": i })).collect::<Vec<_>>() }],
        "materials": (0..images.len()).map(|i| json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": i } } })).collect::<Vec<_>>(),
        "textures": (0..images.len()).map(|i| json!({ "source": i })).collect::<Vec<_>>(),
        "images": images.iter().map(|uri| json!({ "uri": uri })).collect::<Vec<_>>()
    }));
    scene
}

/// One triangle whose buffer (36 bytes declared) is `uri`.
fn triangle_gltf(path: &Path, uri: &str) {
    write_json(path, &json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "byteLength": 36, "uri": uri }],
        "bufferViews": [{ "buffer": 0, "byteLength": 36 }],
        "accessors": [{ "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, -1.0], "max": [1.0, 0.0, 0.0] }],
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 } }] }]
    }));
}

const TRIANGLE: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0];

#[test]
fn twenty_thousand_instances_of_one_mesh_stop_at_the_triangle_limit() {
    // A 5,000-triangle mesh over four vertices (the index buffer repeats two triangles)
    // placed by 20,000 nodes: 100 M triangles, twice the default max_triangles, from a
    // file of a few hundred KB.
    let dir = temp_dir("instances");
    let mut bin = le_bytes(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0, -1.0]);
    let indices: Vec<u8> = (0..2500).flat_map(|_| [0u16, 1, 2, 0, 2, 3]).flat_map(u16::to_le_bytes).collect();
    bin.extend_from_slice(&indices);
    std::fs::write(dir.join("instances.bin"), &bin).unwrap();
    let n = 20_000;
    let scene = dir.join("instances.gltf");
    write_json(&scene, &json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "byteLength": bin.len(), "uri": "instances.bin" }],
        "bufferViews": [{ "buffer": 0, "byteLength": 48 }, { "buffer": 0, "byteOffset": 48, "byteLength": indices.len() }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 0.0, -1.0], "max": [1.0, 0.0, 0.0] },
            { "bufferView": 1, "componentType": 5123, "count": 15_000, "type": "SCALAR" }
        ],
        "scenes": [{ "nodes": (0..n).collect::<Vec<_>>() }],
        "nodes": (0..n).map(|i| json!({ "mesh": 0, "translation": [i as f32, 0.0, 0.0] })).collect::<Vec<_>>(),
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 1 }] }]
    }));
    assert!(std::fs::metadata(&scene).unwrap().len() < 1 << 20);
    assert_refused(&scene, "load limit max_triangles exceeded");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_deep_node_chain_stops_at_the_nesting_limit() {
    let dir = temp_dir("depth");
    std::fs::write(dir.join("tri.bin"), le_bytes(&TRIANGLE)).unwrap();
    let scene = dir.join("deep.gltf");
    triangle_gltf(&scene, "tri.bin");
    let mut j: Value = serde_json::from_slice(&std::fs::read(&scene).unwrap()).unwrap();
    let len = 300;
    j["nodes"] = json!((0..len).map(|i| if i + 1 < len { json!({ "children": [i + 1] }) } else { json!({ "mesh": 0 }) }).collect::<Vec<_>>());
    write_json(&scene, &j);
    assert_refused(&scene, "load limit max_nesting_depth exceeded");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn buffers_outside_the_scene_folder_are_refused() {
    let dir = temp_dir("outside");
    let scene_dir = dir.join("scene");
    std::fs::create_dir_all(&scene_dir).unwrap();
    std::fs::write(dir.join("outside.bin"), le_bytes(&TRIANGLE)).unwrap();
    for (name, uri) in [("passwd", "/etc/passwd"), ("passwd_uri", "file:///etc/passwd"), ("dotdot", "../outside.bin"), ("zero", "/dev/zero")] {
        let scene = scene_dir.join(format!("{name}.gltf"));
        triangle_gltf(&scene, uri);
        assert_refused(&scene, "is outside the asset root");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn buffers_that_are_not_regular_files_are_refused() {
    let dir = temp_dir("not_regular");
    std::fs::create_dir_all(dir.join("folder.bin")).unwrap();
    let mut cases = vec![("folder", "folder.bin")];
    // A FIFO inside the folder: opening it would block, reading it would never end.
    if Command::new("mkfifo").arg(dir.join("pipe.bin")).status().is_ok_and(|s| s.success()) {
        cases.push(("fifo", "pipe.bin"));
    }
    for (name, uri) in cases {
        let scene = dir.join(format!("{name}.gltf"));
        triangle_gltf(&scene, uri);
        assert_refused(&scene, "is not a regular file");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_short_buffer_file_names_both_sizes() {
    let dir = temp_dir("short");
    std::fs::write(dir.join("short.bin"), &le_bytes(&TRIANGLE)[..20]).unwrap();
    let scene = dir.join("short.gltf");
    triangle_gltf(&scene, "short.bin");
    assert_refused(&scene, "holds 20 bytes but its byteLength is 36");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// CRC-32 (ISO-HDLC), as PNG chunks use.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

#[test]
fn a_png_claiming_100k_by_100k_pixels_stops_at_the_texture_limit() {
    let dir = temp_dir("huge_png");
    // Signature, IHDR (100,000 × 100,000 RGBA8: 40 GB decoded), the start of an IDAT (a
    // zlib header), IEND: 71 bytes.
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    for (kind, data) in [(&b"IHDR"[..], [&100_000u32.to_be_bytes()[..], &100_000u32.to_be_bytes(), &[8, 6, 0, 0, 0]].concat()), (&b"IDAT"[..], vec![0x78, 0x9c]), (&b"IEND"[..], Vec::new())] {
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let body = [kind, &data].concat();
        png.extend_from_slice(&body);
        png.extend_from_slice(&crc32(&body).to_be_bytes());
    }
    std::fs::write(dir.join("huge.png"), &png).unwrap();
    let scene = textured_triangle(&dir, "huge_png", &["huge.png"]);
    assert_refused(&scene, "load limit max_texture_bytes exceeded");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_scene_path_that_is_not_a_regular_file_is_refused() {
    let dir = temp_dir("scene_kind");
    let folder = dir.join("folder.gltf");
    std::fs::create_dir_all(&folder).unwrap();
    assert_refused(&folder, "not a regular file");
    let fifo = dir.join("pipe.gltf");
    if Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()) {
        assert_refused(&fifo, "not a regular file");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Eight 11000 × 11000 textures (3.9 GB decoded at full size, under the 4 GiB texture
/// budget) in a process limited to 6 GB of address space, as an engine may run: each is
/// decoded in turn and kept filtered down to 1024 a side, so the load ends well, never in
/// an abort (`memory allocation of … bytes failed`).
#[test]
fn eight_huge_textures_load_downscaled_under_a_6_gb_address_space() {
    let dir = temp_dir("huge_textures");
    // Stripes, so the PNG is small but every row decodes.
    let side = 11_000;
    let stripes = image::RgbImage::from_fn(side, side, |x, _| image::Rgb([(x % 251) as u8, 90, 160]));
    let mut png = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new_with_quality(&mut png, image::codecs::png::CompressionType::Fast, image::codecs::png::FilterType::Sub);
    image::ImageEncoder::write_image(encoder, stripes.as_raw(), side, side, image::ExtendedColorType::Rgb8).unwrap();
    drop(stripes);
    let images: Vec<String> = (0..8).map(|i| format!("t{i}.png")).collect();
    for image in &images {
        std::fs::write(dir.join(image), &png).unwrap();
    }
    let scene = textured_triangle(&dir, "huge_textures", &images.iter().map(String::as_str).collect::<Vec<_>>());
    let info_under_6_gb = |extra: &[&str]| {
        Command::new("sh")
            .arg("-c")
            .arg(r#"ulimit -v 6000000; exec "$0" "$@""#)
            .arg(env!("CARGO_BIN_EXE_gait"))
            .args(["info", "--json"])
            .args(extra)
            .arg("--scene")
            .arg(&scene)
            .output()
            .expect("sh runs")
    };
    let out = info_under_6_gb(&[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "killed or failed under 6 GB: {stderr}");
    let info: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)));
    assert_eq!(info["textures"], 8, "{info}");
    // Kept at full size on request (3.9 GB in the scene), the renderer still reduces
    // each to its layer from the bytes: the load ends, with the scene or a clear error.
    let out = info_under_6_gb(&["--max-texture-side", "11000"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("full-size textures under 6 GB: exit {:?} {stderr}", out.status.code());
    match out.status.code() {
        Some(0) => assert_eq!(serde_json::from_slice::<Value>(&out.stdout).unwrap()["textures"], 8),
        Some(_) => assert!(stderr.contains("t0.png") || stderr.contains("huge_textures"), "an error that names the file: {stderr}"),
        None => panic!("killed by a signal under 6 GB with full-size textures: {stderr}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Run from a folder above the scene (the working directory is then the asset root), a
/// glTF's relative buffers and images are still taken from its own folder.
#[test]
fn a_scene_below_the_working_directory_reads_files_beside_it() {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/scenes");
    let out = Command::new(env!("CARGO_BIN_EXE_gait")).current_dir(&shared).args(["info", "--json", "--scene", "living-room/furnished_living_room.gltf"]).output().expect("gait runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let info: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((info["triangles"].as_u64(), info["textures"].as_u64().is_some_and(|t| t > 0)), (Some(35_447), true), "{info}");
}
