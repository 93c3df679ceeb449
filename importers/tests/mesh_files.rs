//! STL, OBJ (+ MTL), PLY and COLLADA as scenes (importers/src/mesh_file): geometry in
//! +Y-up meters through each format's frame, colours and textures, the asset root, the
//! load limits checked on declared counts before anything is built, and a clear error
//! naming the file for broken input.

use std::path::{Path, PathBuf};

use gait_importers::{load_scene, load_scene_with, AssetError, ImportError, LimitError, LoadLimits, LoadOptions, MeshFileError};
use gait_runtime::Scene;
use glam::Vec3;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gait-mesh-files-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn load(path: &Path) -> Scene {
    load_scene(path.to_str().unwrap()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn error(path: &Path) -> String {
    match load_scene(path.to_str().unwrap()) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

fn bounds(scene: &Scene) -> (Vec3, Vec3) {
    let b = scene.bounds();
    (b.min, b.max)
}

fn near(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-5
}

/// A box `lo`..`hi`: 8 corners, 12 outward triangles.
fn box_mesh(lo: Vec3, hi: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let corners = (0..8).map(|i| Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z })).collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    (corners, quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect())
}

fn binary_stl(header: &[u8], (corners, triangles): &(Vec<Vec3>, Vec<[u32; 3]>)) -> Vec<u8> {
    let mut out = header.to_vec();
    out.resize(80, b' ');
    out.extend((triangles.len() as u32).to_le_bytes());
    for t in triangles {
        out.extend([0f32; 3].iter().flat_map(|v| v.to_le_bytes()));
        out.extend(t.iter().flat_map(|&i| corners[i as usize].to_array()).flat_map(f32::to_le_bytes));
        out.extend([0u8; 2]);
    }
    out
}

fn ascii_stl((corners, triangles): &(Vec<Vec3>, Vec<[u32; 3]>)) -> String {
    let mut s = String::from("solid box\n");
    for t in triangles {
        s += "  facet normal 0 0 0\n    outer loop\n";
        for &i in t {
            let p = corners[i as usize];
            s += &format!("      vertex {} {} {}\n", p.x, p.y, p.z);
        }
        s += "    endloop\n  endfacet\n";
    }
    s + "endsolid box\n"
}

#[test]
fn stl_binary_and_ascii_are_z_up_meters() {
    let d = dir("stl");
    let lo = Vec3::new(0.0, 0.0, 0.0);
    let hi = Vec3::new(2.0, 1.0, 0.5);
    let m = box_mesh(lo, hi);
    // A binary file whose header starts with "solid", as some exporters write it.
    std::fs::write(d.join("solid_header.stl"), binary_stl(b"solid exported by a CAD tool", &m)).unwrap();
    std::fs::write(d.join("ascii.stl"), ascii_stl(&m)).unwrap();
    for file in ["solid_header.stl", "ascii.stl"] {
        let scene = load(&d.join(file));
        assert_eq!(scene.triangle_count(), 12, "{file}");
        assert_eq!(scene.vertex_count(), 8, "{file}: shared corners");
        // Source +Z up: (x, y, z) -> (x, z, -y).
        let (min, max) = bounds(&scene);
        assert!(near(min, Vec3::new(0.0, 0.0, -1.0)) && near(max, Vec3::new(2.0, 0.5, 0.0)), "{file}: {min} .. {max}");
        assert!(scene.meshes[0].normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4));
    }
    // A header that claims 4 billion triangles in a 84-byte file: refused before reading.
    let mut liar = vec![0u8; 80];
    liar.extend(u32::MAX.to_le_bytes());
    std::fs::write(d.join("liar.stl"), &liar).unwrap();
    let msg = error(&d.join("liar.stl"));
    assert!(msg.contains("liar.stl") && msg.contains("4294967295 triangles") && msg.contains("84 bytes"), "{msg}");
    // A real binary file past the triangle limit names the limit.
    let tight = LoadOptions { limits: LoadLimits { max_triangles: 11, ..LoadLimits::default() }, ..LoadOptions::default() };
    match load_scene_with(d.join("solid_header.stl").to_str().unwrap(), &tight) {
        Err(ImportError::MeshFile(MeshFileError::Limit(LimitError { needed: 12, max: 11, .. }))) => {}
        other => panic!("{:?}", other.map(|s| s.triangle_count())),
    }
    std::fs::write(d.join("short.stl"), b"\x00\x01").unwrap();
    assert!(error(&d.join("short.stl")).contains("84-byte header"));
    std::fs::write(d.join("broken.stl"), "solid x\n facet normal 0 0 1\n outer loop\n vertex 1 2\n").unwrap();
    let msg = error(&d.join("broken.stl"));
    assert!(msg.contains("broken.stl") && msg.contains("not a valid STL file"), "{msg}");
}

#[test]
fn obj_reads_its_mtl_colours_and_textures_under_the_asset_root() {
    let d = dir("obj");
    std::fs::create_dir_all(d.join("scene/maps")).unwrap();
    image::RgbaImage::from_fn(2, 2, |x, y| image::Rgba([(x * 200) as u8, (y * 200) as u8, 50, 255])).save(d.join("scene/maps/wood.png")).unwrap();
    std::fs::write(d.join("scene/room.mtl"), "newmtl red\nKd 0.8 0.1 0.1\nd 1\n\nnewmtl wood\nKd 1 1 1\nmap_Kd -s 1 1 1 maps/wood.png\n").unwrap();
    // A floor quad (textured) and a red triangle; +Y up.
    let obj = "mtllib room.mtl\no floor\nv -2 0 -2\nv 2 0 -2\nv 2 0 2\nv -2 0 2\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl wood\nf 1/1 4/4 3/3 2/2\no marker\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 5 6 7\nl 5 6\n";
    std::fs::write(d.join("scene/room.obj"), obj).unwrap();
    let scene = load(&d.join("scene/room.obj"));
    assert_eq!(scene.triangle_count(), 3);
    let (min, max) = bounds(&scene);
    assert!(near(min, Vec3::new(-2.0, 0.0, -2.0)) && near(max, Vec3::new(2.0, 1.0, 2.0)), "{min} .. {max}");
    let floor = scene.meshes.iter().find(|m| m.name.starts_with("floor")).unwrap();
    let marker = scene.meshes.iter().find(|m| m.name.starts_with("marker")).unwrap();
    assert_eq!(marker.material.base_color, [0.8, 0.1, 0.1, 1.0]);
    let tex = floor.material.base_color_texture.expect("map_Kd is the base-colour texture");
    assert_eq!((scene.textures[tex.0 as usize].width, scene.textures[tex.0 as usize].height), (2, 2));
    // OBJ's v = 0 is the image's bottom row.
    assert!(floor.uvs.iter().any(|uv| (uv.y - 1.0).abs() < 1e-6), "{:?}", floor.uvs);
    assert!(scene.metadata.warnings.is_empty(), "{:?}", scene.metadata.warnings);

    // An MTL outside the asset root is refused by name; a missing one is a warning.
    std::fs::write(d.join("outside.mtl"), "newmtl x\nKd 1 0 0\n").unwrap();
    std::fs::write(d.join("scene/escape.obj"), "mtllib ../outside.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    match load_scene(d.join("scene/escape.obj").to_str().unwrap()) {
        Err(ImportError::MeshFile(MeshFileError::Asset(AssetError::OutsideRoot { asset, .. }))) => assert_eq!(asset, "../outside.mtl"),
        other => panic!("{:?}", other.map(|s| s.triangle_count())),
    }
    std::fs::write(d.join("scene/missing.obj"), "mtllib nothere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n").unwrap();
    let scene = load(&d.join("scene/missing.obj"));
    assert!(scene.metadata.warnings.iter().any(|w| w.contains("nothere.mtl")), "{:?}", scene.metadata.warnings);

    // Faces are charged before they are built.
    let tight = LoadOptions { limits: LoadLimits { max_triangles: 2, ..LoadLimits::default() }, ..LoadOptions::default() };
    assert!(matches!(load_scene_with(d.join("scene/room.obj").to_str().unwrap(), &tight), Err(ImportError::MeshFile(MeshFileError::Limit(LimitError { needed: 3, .. })))));
    std::fs::write(d.join("scene/empty.obj"), "# nothing\nv 0 0 0\n").unwrap();
    let msg = error(&d.join("scene/empty.obj"));
    assert!(msg.contains("empty.obj") && msg.contains("no triangles"), "{msg}");
    std::fs::write(d.join("scene/bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    let msg = error(&d.join("scene/bad.obj"));
    assert!(msg.contains("bad.obj"), "{msg}");
}

fn ply_header(format: &str, vertices: usize, faces: usize) -> String {
    format!("ply\nformat {format} 1.0\ncomment a unit square and a triangle\nelement vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face {faces}\nproperty list uchar int vertex_indices\nend_header\n")
}

#[test]
fn ply_ascii_and_binary_with_vertex_colours() {
    let d = dir("ply");
    let vertices = [([0.0f32, 0.0, 0.0], [255u8, 0, 0]), ([1.0, 0.0, 0.0], [255, 0, 0]), ([1.0, 1.0, 0.0], [255, 0, 0]), ([0.0, 1.0, 0.0], [255, 0, 0]), ([0.0, 0.0, 1.0], [255, 0, 0])];
    let faces: [&[i32]; 2] = [&[0, 1, 2, 3], &[0, 1, 4]];
    let mut ascii = ply_header("ascii", 5, 2);
    for (p, c) in vertices {
        ascii += &format!("{} {} {} {} {} {}\n", p[0], p[1], p[2], c[0], c[1], c[2]);
    }
    for f in faces {
        ascii += &format!("{} {}\n", f.len(), f.iter().map(i32::to_string).collect::<Vec<_>>().join(" "));
    }
    std::fs::write(d.join("ascii.ply"), ascii).unwrap();
    let mut binary = ply_header("binary_little_endian", 5, 2).into_bytes();
    for (p, c) in vertices {
        binary.extend(p.iter().flat_map(|v| v.to_le_bytes()));
        binary.extend(c);
    }
    for f in faces {
        binary.push(f.len() as u8);
        binary.extend(f.iter().flat_map(|i| i.to_le_bytes()));
    }
    std::fs::write(d.join("binary.ply"), binary).unwrap();
    for file in ["ascii.ply", "binary.ply"] {
        let scene = load(&d.join(file));
        assert_eq!(scene.triangle_count(), 3, "{file}");
        let (min, max) = bounds(&scene);
        assert!(near(min, Vec3::ZERO) && near(max, Vec3::ONE), "{file}: {min} .. {max}");
        // sRGB 255, 0, 0 is linear 1, 0, 0.
        assert_eq!(scene.meshes[0].material.base_color, [1.0, 0.0, 0.0, 1.0], "{file}");
    }
    // Counts a header cannot hold in its file, and a face past the vertices.
    std::fs::write(d.join("bomb.ply"), ply_header("binary_little_endian", 4_000_000_000, 0)).unwrap();
    let msg = error(&d.join("bomb.ply"));
    assert!(msg.contains("bomb.ply") && msg.contains("4000000000 vertex elements"), "{msg}");
    std::fs::write(d.join("faces.ply"), ply_header("ascii", 0, 3_000_000)).unwrap();
    let tight = LoadOptions { limits: LoadLimits { max_triangles: 1_000_000, ..LoadLimits::default() }, ..LoadOptions::default() };
    assert!(matches!(load_scene_with(d.join("faces.ply").to_str().unwrap(), &tight), Err(ImportError::MeshFile(MeshFileError::Limit(_)))));
    std::fs::write(d.join("past.ply"), ply_header("ascii", 1, 1) + "0 0 0 1 2 3\n3 0 1 7\n").unwrap();
    let msg = error(&d.join("past.ply"));
    assert!(msg.contains("past.ply") && msg.contains("face 0 names vertex 1 of 1"), "{msg}");
}

#[test]
fn collada_honours_unit_up_axis_nodes_and_materials() {
    let d = dir("dae");
    image::RgbaImage::from_pixel(4, 4, image::Rgba([10, 200, 30, 255])).save(d.join("leaf.png")).unwrap();
    let (corners, triangles) = box_mesh(Vec3::new(0.0, 0.0, 0.0), Vec3::new(100.0, 50.0, 20.0));
    let floats: Vec<String> = corners.iter().flat_map(|p| p.to_array()).map(|v| v.to_string()).collect();
    let uvs = "0 0 1 0 1 1 0 1";
    // Triangles as a polylist of quads' halves, position and texcoord interleaved.
    let p: Vec<String> = triangles.iter().flatten().flat_map(|&i| [i.to_string(), (i % 4).to_string()]).collect();
    let dae = format!(
        r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_images><image id="leaf-image"><init_from>leaf.png</init_from></image></library_images>
  <library_effects>
    <effect id="red-fx"><profile_COMMON><technique sid="t"><lambert><diffuse><color>0.5 0.25 0 1</color></diffuse></lambert></technique></profile_COMMON></effect>
    <effect id="leaf-fx"><profile_COMMON>
      <newparam sid="leaf-surface"><surface type="2D"><init_from>leaf-image</init_from></surface></newparam>
      <newparam sid="leaf-sampler"><sampler2D><source>leaf-surface</source></sampler2D></newparam>
      <technique sid="t"><phong><diffuse><texture texture="leaf-sampler" texcoord="UVMap"/></diffuse></phong></technique>
    </profile_COMMON></effect>
  </library_effects>
  <library_materials>
    <material id="red" name="red"><instance_effect url="#red-fx"/></material>
    <material id="leaf" name="leaf"><instance_effect url="#leaf-fx"/></material>
  </library_materials>
  <library_geometries><geometry id="box" name="box"><mesh>
    <source id="pos"><float_array id="pos-a" count="{n}">{floats}</float_array><technique_common><accessor source="#pos-a" count="8" stride="3"/></technique_common></source>
    <source id="uv"><float_array id="uv-a" count="8">{uvs}</float_array><technique_common><accessor source="#uv-a" count="4" stride="2"/></technique_common></source>
    <vertices id="verts"><input semantic="POSITION" source="#pos"/></vertices>
    <polylist count="12" material="mat"><input semantic="VERTEX" source="#verts" offset="0"/><input semantic="TEXCOORD" source="#uv" offset="1" set="0"/><vcount>{vcount}</vcount><p>{p}</p></polylist>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s">
    <node name="red box"><translate>0 0 100</translate><instance_geometry url="#box"><bind_material><technique_common><instance_material symbol="mat" target="#red"/></technique_common></bind_material></instance_geometry></node>
    <node name="leaf box"><matrix>1 0 0 200 0 1 0 0 0 0 1 0 0 0 0 1</matrix><instance_geometry url="#box"><bind_material><technique_common><instance_material symbol="mat" target="#leaf"/></technique_common></bind_material></instance_geometry></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"##,
        n = floats.len(),
        floats = floats.join(" "),
        vcount = vec!["3"; 12].join(" "),
        p = p.join(" ")
    );
    std::fs::write(d.join("boxes.dae"), dae).unwrap();
    let scene = load(&d.join("boxes.dae"));
    assert_eq!(scene.triangle_count(), 24);
    // Centimetres, +Z up: the red box 1 m up, the leaf box 2 m along x; 1 x 0.5 x 0.2 m each.
    let red = scene.meshes.iter().find(|m| m.material.base_color_texture.is_none()).unwrap();
    let leaf = scene.meshes.iter().find(|m| m.material.base_color_texture.is_some()).unwrap();
    let b = red.bounds();
    assert!(near(b.min, Vec3::new(0.0, 1.0, -0.5)) && near(b.max, Vec3::new(1.0, 1.2, 0.0)), "{:?}", b);
    let b = leaf.bounds();
    assert!(near(b.min, Vec3::new(2.0, 0.0, -0.5)) && near(b.max, Vec3::new(3.0, 0.2, 0.0)), "{:?}", b);
    assert_eq!(red.material.base_color, [0.5, 0.25, 0.0, 1.0]);
    assert_eq!(scene.textures[leaf.material.base_color_texture.unwrap().0 as usize].name, "leaf.png");
    assert_eq!(leaf.uvs.len(), leaf.positions.len());

    std::fs::write(d.join("html.dae"), "<html><body/></html>").unwrap();
    let msg = error(&d.join("html.dae"));
    assert!(msg.contains("html.dae") && msg.contains("not <COLLADA>"), "{msg}");
    std::fs::write(d.join("entity.dae"), "<?xml version=\"1.0\"?><!DOCTYPE x [<!ENTITY a \"aaaa\">]><COLLADA>&a;</COLLADA>").unwrap();
    assert!(error(&d.join("entity.dae")).contains("entity.dae"));
    std::fs::write(d.join("short.dae"), "<COLLADA><library_geometries><geometry id=\"g\"><mesh><source id=\"p\"><float_array>0 0 0</float_array></source><vertices id=\"v\"><input semantic=\"POSITION\" source=\"#p\"/></vertices><triangles count=\"1\"><input semantic=\"VERTEX\" source=\"#v\" offset=\"0\"/><p>0 0</p></triangles></mesh></geometry></library_geometries></COLLADA>").unwrap();
    let msg = error(&d.join("short.dae"));
    assert!(msg.contains("short.dae"), "{msg}");
}
