//! Hostile glTF files are refused with a clear error before they exhaust memory or read
//! outside the asset root (docs/architecture.md § Hardening). Every probe file is
//! written by the test itself.

mod gltf_support;

use std::path::{Path, PathBuf};

use gait_importers::gltf::{self, GltfError};
use gait_importers::{AssetAccess, AssetError, Limit, LimitError, LoadLimits, LoadOptions};
use gltf_support::{base64, png, Doc, LIVING_ROOM};
use serde_json::{json, Value};

/// A fresh folder under the system temp dir, unique to this process and test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gait-gltf-hardening-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn options(limits: LoadLimits, assets: AssetAccess) -> LoadOptions {
    LoadOptions { limits, assets, asset_root: None }
}

fn anywhere() -> LoadOptions {
    options(LoadLimits::default(), AssetAccess::Anywhere)
}

fn write_json(path: &Path, value: &Value) {
    std::fs::write(path, serde_json::to_vec(value).unwrap()).unwrap();
}

/// The error of loading `path` under `opts`; asserts that it names the file.
fn load_err(path: &Path, opts: &LoadOptions) -> GltfError {
    let err = match gltf::load_with_options(path, opts) {
        Ok(scene) => panic!("{} loaded ({} meshes) but should be refused", path.display(), scene.meshes.len()),
        Err(e) => e,
    };
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    assert!(err.to_string().contains(&name), "the message does not name {name}: {err}");
    err
}

fn limit_err(path: &Path, opts: &LoadOptions) -> LimitError {
    match load_err(path, opts) {
        GltfError::Limit(e) => e,
        other => panic!("expected a limit error, got {other}"),
    }
}

fn asset_err(path: &Path, opts: &LoadOptions) -> AssetError {
    match load_err(path, opts) {
        GltfError::Asset(e) => e,
        other => panic!("expected an asset error, got {other}"),
    }
}

/// A mesh of 5,000 triangles over four vertices (two triangles repeated through the
/// index buffer, so the file stays small) placed by `nodes` nodes.
fn shared_mesh_gltf(dir: &Path, name: &str, nodes: usize) -> PathBuf {
    let mut doc = Doc::default();
    let pos = doc.floats("VEC3", &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0, -1.0]);
    let ix: Vec<u16> = (0..2500).flat_map(|_| [0u16, 1, 2, 0, 2, 3]).collect();
    let idx = doc.indices(&ix);
    let rest = json!({
        "scenes": [{ "nodes": (0..nodes).collect::<Vec<_>>() }],
        "nodes": (0..nodes).map(|i| json!({ "mesh": 0, "translation": [i as f32, 0.0, 0.0] })).collect::<Vec<_>>(),
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": pos }, "indices": idx }] }]
    });
    // Compact JSON (the support's writer pretty-prints): the file stays small.
    let bin_name = format!("{name}.bin");
    std::fs::write(dir.join(&bin_name), &doc.bin).unwrap();
    let path = dir.join(format!("{name}.gltf"));
    write_json(&path, &doc.json(rest, Some(&bin_name)));
    path
}

#[test]
fn a_mesh_instanced_20000_times_hits_the_limits() {
    let dir = temp_dir("instances");
    let small = shared_mesh_gltf(&dir, "ten_instances", 10);
    let scene = gltf::load(&small).unwrap();
    assert_eq!((scene.meshes.len(), scene.triangle_count()), (10, 50_000));

    let path = shared_mesh_gltf(&dir, "twenty_thousand", 20_000);
    assert!(std::fs::metadata(&path).unwrap().len() < 1 << 20, "the probe file is small");
    // Defaults: 20,000 × 5,000 = 100 M triangles > 50 M; stops at the 10,001st instance.
    let e = limit_err(&path, &LoadOptions::default());
    assert_eq!((e.limit, e.needed, e.max), (Limit::Triangles, 50_005_000, 50_000_000));
    assert!(e.to_string().contains("max_triangles"), "{e}");
    assert_eq!(e.file, path);
    // Lowered limits in-process: whichever is reached first names itself.
    let few = LoadLimits { max_instances: 1_000, ..LoadLimits::default() };
    let e = limit_err(&path, &options(few, AssetAccess::InsideRoot));
    assert_eq!((e.limit, e.needed, e.max), (Limit::Instances, 1_001, 1_000));
    let tris = LoadLimits { max_triangles: 1_000_000, ..LoadLimits::default() };
    let e = limit_err(&path, &options(tris, AssetAccess::InsideRoot));
    assert_eq!((e.limit, e.needed), (Limit::Triangles, 1_005_000));
    // Exactly at the limit still loads.
    let exact = LoadLimits { max_triangles: 50_000, max_instances: 10, ..LoadLimits::default() };
    assert_eq!(gltf::load_with_options(&small, &options(exact, AssetAccess::InsideRoot)).unwrap().meshes.len(), 10);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unused_vertices_are_charged_too() {
    // A sparse POSITION accessor without a buffer view describes 4 M zeroed vertices in a
    // few bytes; three indices use them. Each instance is charged a third of its
    // vertices, so 1,000 instances cannot build 48 GB of vertex data.
    let dir = temp_dir("vertices");
    let mut doc = Doc::default();
    let idx = doc.indices(&[0, 1, 2]);
    let sparse_ix = doc.bytes_view(&0u32.to_le_bytes());
    let sparse_val = doc.bytes_view(&[0u8; 12]);
    doc.accessors.push(json!({
        "componentType": 5126, "count": 4_000_000, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [0.0, 0.0, 0.0],
        "sparse": { "count": 1, "indices": { "bufferView": sparse_ix, "componentType": 5125 }, "values": { "bufferView": sparse_val } }
    }));
    let pos = doc.accessors.len() - 1;
    let path = doc.write_gltf(&dir, "sparse_vertices", json!({
        "scenes": [{ "nodes": (0..1000).collect::<Vec<_>>() }],
        "nodes": (0..1000).map(|_| json!({ "mesh": 0 })).collect::<Vec<_>>(),
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": pos }, "indices": idx }] }]
    }));
    let e = limit_err(&path, &LoadOptions::default());
    assert_eq!(e.limit, Limit::Triangles);
    assert_eq!(e.needed, 38 * 1_333_334, "stops at the 38th instance");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn node_depth_is_limited() {
    let dir = temp_dir("depth");
    let mut doc = Doc::default();
    let pos = doc.floats("VEC3", &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0]);
    let chain = |name: &str, len: usize| {
        let nodes: Vec<Value> = (0..len).map(|i| if i + 1 < len { json!({ "children": [i + 1] }) } else { json!({ "mesh": 0 }) }).collect();
        doc.write_gltf(&dir, name, json!({
            "scenes": [{ "nodes": [0] }],
            "nodes": nodes,
            "meshes": [{ "primitives": [{ "attributes": { "POSITION": pos } }] }]
        }))
    };
    let six = chain("six", 6);
    let seven = chain("seven", 7);
    let deep = chain("deep", 300);
    let shallow = options(LoadLimits { max_nesting_depth: 5, ..LoadLimits::default() }, AssetAccess::InsideRoot);
    // The root is depth 0: six nodes reach depth 5.
    assert_eq!(gltf::load_with_options(&six, &shallow).unwrap().meshes.len(), 1);
    let e = limit_err(&seven, &shallow);
    assert_eq!((e.limit, e.needed, e.max), (Limit::NestingDepth, 6, 5));
    let e = limit_err(&deep, &LoadOptions::default());
    assert_eq!((e.limit, e.needed, e.max), (Limit::NestingDepth, 257, 256));
    assert!(e.to_string().contains("max_nesting_depth"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// One triangle whose buffer is `uri` (byteLength: the triangle's 36 bytes).
fn triangle_gltf(path: &Path, uri: &str) {
    let mut doc = Doc::default();
    doc.floats("VEC3", &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0]);
    let rest = json!({
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 } }] }]
    });
    write_json(path, &doc.json(rest, Some(uri)));
}

/// The triangle's vertex bytes.
fn triangle_bin() -> Vec<u8> {
    [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0].iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A triangle in a `data:` buffer plus a second, unused buffer of `byte_length` bytes at
/// `uri`: loading it reads `uri` and nothing else depends on its content.
fn extra_buffer_gltf(path: &Path, uri: &str, byte_length: usize) {
    let bin = triangle_bin();
    write_json(path, &json!({
        "asset": { "version": "2.0" },
        "buffers": [
            { "byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&bin)) },
            { "byteLength": byte_length, "uri": uri }
        ],
        "bufferViews": [{ "buffer": 0, "byteLength": bin.len() }],
        "accessors": [{ "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, -1.0], "max": [1.0, 0.0, 0.0] }],
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 } }] }]
    }));
}

#[test]
fn buffers_outside_the_scene_folder_are_refused_by_default() {
    let dir = temp_dir("outside");
    let scene_dir = dir.join("scene");
    std::fs::create_dir_all(&scene_dir).unwrap();
    let outside = dir.join("outside.bin");
    std::fs::write(&outside, triangle_bin()).unwrap();
    let outside_abs = outside.canonicalize().unwrap();
    let abs = outside_abs.to_str().unwrap().to_string();
    let mut cases = vec![
        ("dotdot", "../outside.bin".to_string()),
        ("absolute", abs.clone()),
        ("file_uri", format!("file://{abs}")),
    ];
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&outside_abs, scene_dir.join("link.bin")).unwrap();
        cases.push(("symlink", "link.bin".into()));
    }
    for (name, uri) in cases {
        let path = scene_dir.join(format!("{name}.gltf"));
        triangle_gltf(&path, &uri);
        match asset_err(&path, &LoadOptions::default()) {
            e @ AssetError::OutsideRoot { .. } => assert!(e.to_string().contains("outside the asset root"), "{e}"),
            e => panic!("{name}: {e}"),
        }
        // The host may trust the scene: then the same regular file is read.
        let scene = gltf::load_with_options(&path, &anywhere()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(scene.triangle_count(), 1, "{name}");
        assert_eq!(scene.meshes[0].positions[1], glam::Vec3::X, "{name}");
    }
    // A system file: refused by default (its first bytes are never used as vertices);
    // with Anywhere it is a regular file and is read.
    if Path::new("/etc/passwd").is_file() && std::fs::metadata("/etc/passwd").unwrap().len() >= 4 {
        for (name, uri) in [("passwd", "/etc/passwd"), ("passwd_uri", "file:///etc/passwd")] {
            let path = scene_dir.join(format!("{name}.gltf"));
            extra_buffer_gltf(&path, uri, 4);
            assert!(matches!(asset_err(&path, &LoadOptions::default()), AssetError::OutsideRoot { .. }), "{name}");
            gltf::load_with_options(&path, &anywhere()).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        let path = scene_dir.join("passwd_mesh.gltf");
        triangle_gltf(&path, "/etc/passwd");
        assert!(matches!(asset_err(&path, &LoadOptions::default()), AssetError::OutsideRoot { .. }));
    }
    // Inside the folder is fine by default, subfolders included.
    std::fs::create_dir_all(scene_dir.join("sub")).unwrap();
    std::fs::write(scene_dir.join("sub/inside.bin"), triangle_bin()).unwrap();
    let path = scene_dir.join("inside.gltf");
    triangle_gltf(&path, "sub/./inside.bin");
    assert_eq!(gltf::load(&path).unwrap().triangle_count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn devices_folders_and_fifos_are_never_read() {
    let dir = temp_dir("devices");
    std::fs::create_dir_all(dir.join("folder.bin")).unwrap();
    let mut uris = vec![("zero", "/dev/zero"), ("zero_uri", "file:///dev/zero"), ("folder", "folder.bin")];
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("/dev/zero", dir.join("zero.bin")).unwrap();
        uris.push(("zero_link", "zero.bin"));
    }
    let fifo = mkfifo(&dir.join("pipe.bin"));
    if fifo {
        uris.push(("fifo", "pipe.bin"));
    }
    for (name, uri) in uris {
        let path = dir.join(format!("{name}.gltf"));
        extra_buffer_gltf(&path, uri, 1 << 20);
        for opts in [LoadOptions::default(), anywhere()] {
            let e = asset_err(&path, &opts);
            let inside = matches!(name, "folder" | "fifo");
            match e {
                AssetError::NotRegularFile { .. } => assert!(e.to_string().contains("not a regular file"), "{e}"),
                // Outside the folder is refused before the kind of file is even looked at.
                AssetError::OutsideRoot { .. } if opts.assets == AssetAccess::InsideRoot && !inside => {}
                e => panic!("{name} {:?}: {e}", opts.assets),
            }
        }
    }
    // Images too.
    let path = dir.join("zero_image.gltf");
    textured_gltf(&path, json!({ "uri": "/dev/zero" }));
    assert!(matches!(asset_err(&path, &anywhere()), AssetError::NotRegularFile { .. }));
    assert!(matches!(asset_err(&path, &LoadOptions::default()), AssetError::OutsideRoot { .. }));
    // And the scene file itself.
    let folder_scene = dir.join("scene_is_a_folder.gltf");
    std::fs::create_dir_all(&folder_scene).unwrap();
    assert!(matches!(load_err(&folder_scene, &LoadOptions::default()), GltfError::NotRegularFile { .. }));
    assert!(matches!(gltf::load(Path::new("/dev/zero")), Err(GltfError::NotRegularFile { .. })));
    if fifo && mkfifo(&dir.join("pipe.gltf")) {
        // Refused without opening it (opening a FIFO with no writer would block forever).
        assert!(matches!(load_err(&dir.join("pipe.gltf"), &anywhere()), GltfError::NotRegularFile { .. }));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Makes a FIFO at `path` with the system's `mkfifo`; false where there is none.
fn mkfifo(path: &Path) -> bool {
    std::process::Command::new("mkfifo").arg(path).status().is_ok_and(|s| s.success())
}

#[test]
fn a_buffer_file_is_read_only_up_to_its_byte_length() {
    let dir = temp_dir("byte_length");
    let exact = dir.join("exact.gltf");
    std::fs::write(dir.join("exact.bin"), triangle_bin()).unwrap();
    triangle_gltf(&exact, "exact.bin");
    let want = gltf::load(&exact).unwrap();

    // Longer than byteLength: the rest is never read. The file is 3 GiB (sparse), more
    // than max_file_bytes, and still loads, because only the declared 36 bytes are read.
    let longer = dir.join("longer.gltf");
    let mut bytes = triangle_bin();
    bytes.extend_from_slice(b"trailing bytes that are not the buffer");
    std::fs::write(dir.join("longer.bin"), &bytes).unwrap();
    std::fs::OpenOptions::new().write(true).open(dir.join("longer.bin")).unwrap().set_len(3 << 30).unwrap();
    triangle_gltf(&longer, "longer.bin");
    let got = gltf::load(&longer).unwrap();
    assert_eq!(got.meshes[0].positions, want.meshes[0].positions);

    // Shorter than byteLength: a clear error that gives both sizes.
    let shorter = dir.join("shorter.gltf");
    std::fs::write(dir.join("shorter.bin"), &triangle_bin()[..20]).unwrap();
    triangle_gltf(&shorter, "shorter.bin");
    match load_err(&shorter, &LoadOptions::default()) {
        e @ GltfError::BadBuffer { buffer: 0, .. } => {
            let msg = e.to_string();
            assert!(msg.contains("shorter.bin") && msg.contains("holds 20 bytes") && msg.contains("byteLength is 36"), "{msg}");
        }
        e => panic!("{e}"),
    }

    // A byteLength above max_file_bytes is refused before anything is allocated.
    let huge = dir.join("huge_length.gltf");
    extra_buffer_gltf(&huge, "longer.bin", 1 << 31);
    let small_files = options(LoadLimits { max_file_bytes: 1 << 30, ..LoadLimits::default() }, AssetAccess::InsideRoot);
    let e = limit_err(&huge, &small_files);
    assert_eq!((e.limit, e.needed), (Limit::FileBytes, 1 << 31));

    // Two buffers naming one file share it.
    let shared = dir.join("shared.gltf");
    let bin = triangle_bin();
    write_json(&shared, &json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "byteLength": 36, "uri": "exact.bin" }, { "byteLength": 24, "uri": "exact.bin" }],
        "bufferViews": [{ "buffer": 0, "byteLength": bin.len() }, { "buffer": 1, "byteOffset": 12, "byteLength": 12 }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, -1.0], "max": [1.0, 0.0, 0.0] },
            { "bufferView": 1, "componentType": 5126, "count": 1, "type": "VEC3", "min": [1.0, 0.0, 0.0], "max": [1.0, 0.0, 0.0] }
        ],
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 } }] }]
    }));
    assert_eq!(gltf::load(&shared).unwrap().triangle_count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_scene_file_itself_is_bounded() {
    let dir = temp_dir("scene_file");
    let path = dir.join("exact.gltf");
    std::fs::write(dir.join("exact.bin"), triangle_bin()).unwrap();
    triangle_gltf(&path, "exact.bin");
    let size = std::fs::metadata(&path).unwrap().len();
    let tight = |max_file_bytes| options(LoadLimits { max_file_bytes, ..LoadLimits::default() }, AssetAccess::InsideRoot);
    assert!(gltf::load_with_options(&path, &tight(size)).is_ok());
    let e = limit_err(&path, &tight(size - 1));
    assert_eq!((e.limit, e.needed, e.max), (Limit::FileBytes, size, size - 1));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The textured quad of the other tests with `image` as its only image.
fn textured_gltf(path: &Path, image: Value) {
    let mut doc = Doc::default();
    let prim = gltf_support::textured_quad(&mut doc);
    let rest = json!({
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [prim] }],
        "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }],
        "textures": [{ "source": 0 }],
        "images": [image]
    });
    let bin_name = format!("{}.bin", path.file_stem().unwrap().to_string_lossy());
    std::fs::write(path.with_file_name(&bin_name), &doc.bin).unwrap();
    write_json(path, &doc.json(rest, Some(&bin_name)));
}

/// A PNG that is only a signature, an IHDR claiming `w`×`h` RGBA8 pixels, the start of
/// an IDAT (a zlib header and nothing to inflate) and IEND.
fn png_header_only(w: u32, h: u32) -> Vec<u8> {
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8; 4], data: &[u8]| {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc32(&body).to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &[0x78, 0x9c]);
    chunk(b"IEND", &[]);
    out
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
fn a_png_claiming_huge_dimensions_is_refused_before_decoding() {
    let dir = temp_dir("huge_png");
    let header = png_header_only(100_000, 100_000);
    assert!(header.len() < 100);
    // The header reads as a real PNG header.
    let dims = image::ImageReader::new(std::io::Cursor::new(&header)).with_guessed_format().unwrap().into_dimensions().unwrap();
    assert_eq!(dims, (100_000, 100_000));
    std::fs::write(dir.join("huge.png"), &header).unwrap();
    let file = dir.join("huge_file.gltf");
    textured_gltf(&file, json!({ "uri": "huge.png" }));
    let inline = dir.join("huge_inline.gltf");
    textured_gltf(&inline, json!({ "uri": format!("data:image/png;base64,{}", base64(&header)) }));
    for path in [&file, &inline] {
        let e = limit_err(path, &LoadOptions::default());
        assert_eq!((e.limit, e.needed, e.max), (Limit::TextureBytes, 40_000_000_000, 4 << 30), "{e}");
        assert!(e.to_string().contains("max_texture_bytes"), "{e}");
    }

    // A real 64×64 texture is 16 KiB decoded: the limit is exact.
    // Noise, so that the PNG is larger than the glTF (for the file-size check below).
    let noise = |x: u32, y: u32| {
        let v = (x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77)).wrapping_mul(0xC2B2_AE3D);
        [v as u8, (v >> 8) as u8, (v >> 16) as u8, 255]
    };
    std::fs::write(dir.join("small.png"), png(64, 64, noise)).unwrap();
    let small = dir.join("small.gltf");
    textured_gltf(&small, json!({ "uri": "small.png" }));
    let tex = |max_texture_bytes| options(LoadLimits { max_texture_bytes, ..LoadLimits::default() }, AssetAccess::InsideRoot);
    let scene = gltf::load_with_options(&small, &tex(64 * 64 * 4)).unwrap();
    assert_eq!((scene.textures[0].width, scene.textures[0].height), (64, 64));
    let e = limit_err(&small, &tex(64 * 64 * 4 - 1));
    assert_eq!((e.limit, e.needed), (Limit::TextureBytes, 64 * 64 * 4));

    // A texture larger than max_texture_side is kept filtered down to it, aspect kept;
    // its full-size decode must fit max_texture_bytes all the same.
    std::fs::write(dir.join("wide.png"), png(2000, 500, noise)).unwrap();
    let wide = dir.join("wide.gltf");
    textured_gltf(&wide, json!({ "uri": "wide.png" }));
    assert_eq!(limit_err(&wide, &tex(2000 * 500 * 4 - 1)).needed, 2000 * 500 * 4);
    let scene = gltf::load_with_options(&wide, &tex(2000 * 500 * 4)).unwrap();
    assert_eq!((scene.textures[0].width, scene.textures[0].height, scene.textures[0].rgba8.len()), (1024, 256, 1024 * 256 * 4));
    let side = |max_texture_side| options(LoadLimits { max_texture_side, ..LoadLimits::default() }, AssetAccess::InsideRoot);
    let scene = gltf::load_with_options(&wide, &side(64)).unwrap();
    assert_eq!((scene.textures[0].width, scene.textures[0].height), (64, 16));

    // An image file above max_file_bytes is not read.
    let size = std::fs::metadata(dir.join("small.png")).unwrap().len();
    assert!(size > std::fs::metadata(&small).unwrap().len());
    let files = options(LoadLimits { max_file_bytes: size - 1, ..LoadLimits::default() }, AssetAccess::InsideRoot);
    assert!(matches!(asset_err(&small, &files), AssetError::TooLarge { .. }));

    // Images outside the folder are refused like buffers.
    let outside = dir.join("outside_image.gltf");
    textured_gltf(&outside, json!({ "uri": "../elsewhere.png" }));
    std::fs::write(dir.parent().unwrap().join("elsewhere.png"), png(2, 2, |_, _| [0, 0, 0, 255])).ok();
    if dir.parent().unwrap().join("elsewhere.png").is_file() {
        assert!(matches!(asset_err(&outside, &LoadOptions::default()), AssetError::OutsideRoot { .. }));
        assert_eq!(gltf::load_with_options(&outside, &anywhere()).unwrap().textures.len(), 1);
        let _ = std::fs::remove_file(dir.parent().unwrap().join("elsewhere.png"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn counts_read_from_the_file_cannot_overflow() {
    let dir = temp_dir("counts");
    let mut doc = Doc::default();
    let pos = doc.floats("VEC3", &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0]);
    let base = json!({
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": pos } }] }]
    });
    type Edit = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Edit)> = vec![
        ("count_times_stride", Box::new(|j: &mut Value| {
            j["accessors"][0]["count"] = json!(u64::MAX / 8);
            j["bufferViews"][0]["byteStride"] = json!(252);
        })),
        ("huge_count", Box::new(|j: &mut Value| j["accessors"][0]["count"] = json!(u64::MAX / 2))),
        ("huge_offset", Box::new(|j: &mut Value| j["accessors"][0]["byteOffset"] = json!(u64::MAX - 3))),
        ("huge_view", Box::new(|j: &mut Value| {
            j["bufferViews"][0]["byteOffset"] = json!(u64::MAX - 8);
            j["bufferViews"][0]["byteLength"] = json!(36);
        })),
        ("sparse_count", Box::new(|j: &mut Value| {
            j["accessors"][0]["sparse"] = json!({ "count": u64::MAX / 4, "indices": { "bufferView": 0, "componentType": 5125 }, "values": { "bufferView": 0 } });
        })),
        ("viewless", Box::new(|j: &mut Value| {
            let acc = j["accessors"][0].as_object_mut().unwrap();
            acc.remove("bufferView");
            acc.insert("count".into(), json!(1u64 << 40));
            acc.insert("sparse".into(), json!({ "count": 1, "indices": { "bufferView": 0, "componentType": 5125 }, "values": { "bufferView": 0 } }));
        })),
    ];
    for (name, edit) in cases {
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(dir.join(format!("{name}.bin")), &doc.bin).unwrap();
        let mut j = doc.json(base.clone(), Some(&format!("{name}.bin")));
        edit(&mut j);
        write_json(&path, &j);
        let result = std::panic::catch_unwind(|| gltf::load(&path));
        let err = match result {
            Ok(Ok(_)) => panic!("{name} loaded"),
            Ok(Err(e)) => e,
            Err(_) => panic!("{name}: the importer panicked"),
        };
        assert!(err.to_string().contains(&format!("{name}.gltf")), "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn in_memory_loads_keep_external_files_out() {
    let dir = temp_dir("memory");
    std::fs::create_dir_all(dir.join("scene")).unwrap();
    std::fs::write(dir.join("scene/tri.bin"), triangle_bin()).unwrap();
    std::fs::write(dir.join("outside.bin"), triangle_bin()).unwrap();
    let path = dir.join("scene/tri.gltf");
    triangle_gltf(&path, "tri.bin");
    let bytes = std::fs::read(&path).unwrap();
    // Without a folder, no file at all; with one, only files inside it.
    let e = gltf::load_from_slice(&bytes, None, "memory.gltf").unwrap_err();
    assert!(e.to_string().contains("memory.gltf") && e.to_string().contains("loaded from memory"), "{e}");
    assert_eq!(gltf::load_from_slice(&bytes, Some(&dir.join("scene")), "memory.gltf").unwrap().triangle_count(), 1);
    triangle_gltf(&path, "../outside.bin");
    let e = gltf::load_from_slice(&std::fs::read(&path).unwrap(), Some(&dir.join("scene")), "memory.gltf").unwrap_err();
    assert!(matches!(e, GltfError::Asset(AssetError::OutsideRoot { .. })), "{e}");
    assert!(e.to_string().contains("memory.gltf"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_living_room_loads_unchanged_under_every_policy() {
    let default = gltf::load(Path::new(LIVING_ROOM)).unwrap();
    let trusted = gltf::load_with_options(Path::new(LIVING_ROOM), &anywhere()).unwrap();
    assert_eq!((default.meshes.len(), default.triangle_count()), (27, 35_447));
    assert_eq!(default.fingerprint(), trusted.fingerprint());
    // Its textures fit a budget of their own decoded size, and no less.
    let bytes: u64 = default.textures.iter().map(|t| t.rgba8.len() as u64).sum();
    let tex = |max_texture_bytes| options(LoadLimits { max_texture_bytes, ..LoadLimits::default() }, AssetAccess::InsideRoot);
    assert!(gltf::load_with_options(Path::new(LIVING_ROOM), &tex(bytes)).is_ok());
    assert_eq!(limit_err(Path::new(LIVING_ROOM), &tex(bytes - 1)).limit, Limit::TextureBytes);
}
