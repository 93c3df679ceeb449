//! The USD importer checked against Pixar's usd-core: for every USD file of the USD Working
//! Group assets and for stages authored with pxr (tests/usd_reference/pxr_triangles.py: text
//! .usda, binary .usdc, a .usda composing .usdc layers, and .usdz packages), the world-space
//! triangles (+Y-up meters) must match pxr's: same triangle count per mesh prim, same
//! vertices within 1e-5 m, same winding. Implicit shapes must lie inside pxr's world bound
//! and fill it. The material pxr binds to each mesh must give the same linear base color
//! (1e-6) or the same texture (decoded, inside a .usdz too), and every camera must give a
//! start pose at pxr's world position (1e-5 m) looking along pxr's view direction (1e-5).
//! Meshes under time-sampled xform ops are moving subjects' parts: they must match pxr's
//! triangles at pxr's sample times. Files pxr cannot open must give an error naming the
//! file.
//!
//! Needs `GAIT_PYTHON` = a Python with usd-core (`pip install usd-core numpy`). Without it
//! the test is skipped, except under CI where it fails.

mod usd_core;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use gait_importers::{usd, LoadOptions};
use glam::Vec3;
use serde_json::Value;

const TOLERANCE: f32 = 1e-5;

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn vec3(v: &Value) -> Vec3 {
    let a = v.as_array().expect("a point is an array");
    Vec3::new(a[0].as_f64().unwrap() as f32, a[1].as_f64().unwrap() as f32, a[2].as_f64().unwrap() as f32)
}

type Tri = [Vec3; 3];

fn close(a: &Tri, b: &Tri) -> bool {
    (0..3).any(|r| (0..3).all(|k| (a[k] - b[(k + r) % 3]).abs().max_element() <= TOLERANCE))
}

/// Compares two triangle multisets (winding kept, starting corner free); `Err` says how
/// they differ.
fn compare(expected: &[Tri], got: &[Tri]) -> Result<(), String> {
    if expected.len() != got.len() {
        return Err(format!("{} triangles, pxr has {}", got.len(), expected.len()));
    }
    let mut used = vec![false; got.len()];
    for (i, e) in expected.iter().enumerate() {
        match got.iter().enumerate().find(|(j, g)| !used[*j] && close(e, g)) {
            Some((j, _)) => used[j] = true,
            None => return Err(format!("pxr triangle {i} {e:?} has no match")),
        }
    }
    Ok(())
}

#[test]
fn triangles_match_pxr() {
    let Some(python) = usd_core::python() else { return };
    let root = repo_root();
    let wg = root.join("../shared/usd-wg/test_assets");
    assert!(wg.is_dir(), "missing {}", wg.display());
    let out = std::env::temp_dir().join(format!("gait-usd-reference-{}", std::process::id()));
    // The texture the authored material stages (and their .usdz packages) read.
    std::fs::create_dir_all(out.join("textures")).unwrap();
    let albedo = image::RgbaImage::from_fn(3, 2, |x, y| image::Rgba([(40 + 70 * x) as u8, (90 * y) as u8, (x * y * 50) as u8, 255 - (x * 20) as u8]));
    albedo.save(out.join("textures/albedo.png")).unwrap();
    let status = Command::new(&python)
        .arg(root.join("tests/usd_reference/pxr_triangles.py"))
        .arg(&out)
        .arg(&wg)
        .status()
        .expect("running GAIT_PYTHON");
    assert!(status.success(), "pxr_triangles.py failed: {status}");
    let json: Value = serde_json::from_str(&std::fs::read_to_string(out.join("reference.json")).unwrap()).unwrap();
    let authored: Vec<String> = json["authored"].as_array().unwrap().iter().map(|v| v.as_str().unwrap().to_string()).collect();

    // Files of the working group's library load under its root; the stages authored here
    // under their output folder (the texture they read lies beside them).
    let wg_root = wg.parent().unwrap().canonicalize().unwrap();
    let library_root = LoadOptions { asset_root: Some(wg_root.clone()), ..LoadOptions::default() };
    let authored_root = LoadOptions { asset_root: Some(out.clone()), ..LoadOptions::default() };
    let mut passed = Vec::new();
    let mut errored = Vec::new();
    let mut failures = Vec::new();
    let mut counts = Counts::default();
    for entry in json["entries"].as_array().unwrap() {
        let file = entry["file"].as_str().unwrap();
        let short = file.rsplit('/').take(2).collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join("/");
        // Loaded as a user would from the library's root folder: the library is the asset
        // root (the working group's `*_parent_folder` cases reach `..` inside it).
        let in_wg = Path::new(file).canonicalize().is_ok_and(|f| f.starts_with(&wg_root));
        let loaded = usd::load_with_options(Path::new(file), if in_wg { &library_root } else { &authored_root });
        if let Some(err) = entry["error"].as_str() {
            match loaded {
                Err(e) => {
                    let msg = e.to_string();
                    assert!(msg.contains(Path::new(file).file_name().unwrap().to_str().unwrap()), "{msg}");
                    errored.push(format!("{short}: pxr: {err} / here: {msg}"));
                }
                Ok(_) => failures.push(format!("{short}: pxr reports it broken ({err}) but it loaded")),
            }
            continue;
        }
        let scene = match loaded {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!("{short}: pxr opens it but here: {e}"));
                continue;
            }
        };
        let mut got: BTreeMap<&str, Vec<Tri>> = BTreeMap::new();
        for m in &scene.meshes {
            let tris = got.entry(m.name.as_str()).or_default();
            for t in m.indices.chunks_exact(3) {
                tris.push([t[0], t[1], t[2]].map(|i| m.positions[i as usize]));
            }
        }
        let mut problems = Vec::new();
        let meshes = entry["meshes"].as_object().unwrap();
        let shapes = entry["shapes"].as_object().unwrap();
        for (key, pts) in meshes {
            let pts: Vec<Vec3> = pts.as_array().unwrap().iter().map(vec3).collect();
            let expected: Vec<Tri> = pts.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            if let Err(e) = compare(&expected, got.get(key.as_str()).map_or(&[][..], |v| &v[..])) {
                problems.push(format!("{key}: {e}"));
            }
        }
        // Meshes under time-sampled xform ops move: each is a part of a subject, posed at
        // pxr's sample times (time code / timeCodesPerSecond seconds) and compared there.
        let per_second = entry["time_codes_per_second"].as_f64().unwrap_or(24.0) as f32;
        for (key, anim) in entry["animated"].as_object().into_iter().flatten() {
            let Some((subject, part)) = scene.subjects.iter().find_map(|s| s.parts.iter().position(|m| &m.name == key).map(|i| (s, i))) else {
                problems.push(format!("{key}: pxr animates it, but it is no subject's part"));
                continue;
            };
            counts.animated += 1;
            for (code, pts) in anim["times"].as_array().unwrap().iter().zip(anim["triangles"].as_array().unwrap()) {
                let t = code.as_f64().unwrap() as f32 / per_second;
                let mesh = &subject.posed_meshes(t)[part];
                let got: Vec<Tri> = mesh.indices.chunks_exact(3).map(|tri| [tri[0], tri[1], tri[2]].map(|i| mesh.positions[i as usize])).collect();
                let pts: Vec<Vec3> = pts.as_array().unwrap().iter().map(vec3).collect();
                let expected: Vec<Tri> = pts.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                if let Err(e) = compare(&expected, &got) {
                    problems.push(format!("{key} at time code {code}: {e}"));
                }
            }
        }
        let exact_bounds = authored.iter().any(|a| a == file);
        for (key, b) in shapes {
            let (min, max) = (vec3(&b["min"]), vec3(&b["max"]));
            let Some(tris) = got.get(key.as_str()) else {
                problems.push(format!("{key}: implicit shape missing"));
                continue;
            };
            let pts: Vec<Vec3> = tris.iter().flatten().copied().collect();
            let lo = pts.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
            let hi = pts.iter().fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
            let tol = 1e-4 * (1.0 + (max - min).max_element());
            if lo.cmplt(min - tol).any() || hi.cmpgt(max + tol).any() {
                problems.push(format!("{key}: tessellation [{lo}, {hi}] leaves pxr bound [{min}, {max}]"));
            } else if exact_bounds && ((lo - min).abs().max_element() > tol || (hi - max).abs().max_element() > tol) {
                problems.push(format!("{key}: tessellation [{lo}, {hi}] differs from pxr bound [{min}, {max}]"));
            } else if ((hi - lo) - (max - min) * 0.5).min_element() < -tol {
                problems.push(format!("{key}: tessellation [{lo}, {hi}] fills too little of pxr bound [{min}, {max}]"));
            }
        }
        for key in got.keys() {
            if !meshes.contains_key(*key) && !shapes.contains_key(*key) {
                problems.push(format!("{key}: drawn here but not by pxr"));
            }
        }
        compare_materials(&entry["materials"], &scene, &mut problems, &mut counts);
        if authored.iter().any(|a| a == file) {
            check_authored_textures(&entry["materials"], &scene, &albedo, &mut problems, &mut counts);
        }
        compare_cameras(&entry["cameras"], &scene, &mut problems, &mut counts);
        if problems.is_empty() {
            match Path::new(file).extension().and_then(|e| e.to_str()) {
                Some("usdc") => counts.usdc_files += 1,
                Some("usdz") => counts.usdz_files += 1,
                _ => {}
            }
        }
        if problems.is_empty() {
            passed.push(short);
        } else {
            failures.push(format!("{short}: {}", problems.join("; ")));
        }
    }
    eprintln!("USD reference: {} files match pxr:", passed.len());
    for p in &passed {
        eprintln!("  ok   {p}");
    }
    for e in &errored {
        eprintln!("  err  {e}");
    }
    for f in &failures {
        eprintln!("  FAIL {f}");
    }
    eprintln!(
        "  {} .usdc and {} .usdz files; {} mesh materials ({} textured, {} texture images checked pixel for pixel), {} cameras, {} moving meshes at their sample times",
        counts.usdc_files, counts.usdz_files, counts.materials, counts.textured, counts.pixel_checked, counts.cameras, counts.animated
    );
    let _ = std::fs::remove_dir_all(&out);
    assert!(failures.is_empty(), "{} of {} files differ from pxr", failures.len(), passed.len() + errored.len() + failures.len());
    assert!(passed.len() >= 110, "only {} files compared", passed.len());
    // Eight authored stages exported as .usdc, the two .usdz packages, and the .usda whose
    // sublayer, references and payload are .usdc.
    assert!(counts.usdc_files >= 8 && counts.usdz_files >= 2, "binary coverage: {counts:?}");
    assert!(counts.animated >= 4, "moving meshes compared: {counts:?}");
    assert!(passed.iter().any(|p| p.ends_with("/composition_crate.usda")), "composition over .usdc layers not compared");
    // materials.{usda,usdc,usdz} and materials_crate.usdz: a textured mesh each.
    assert!(counts.pixel_checked >= 4, "{counts:?}");
    assert!(counts.materials >= 16 && counts.cameras >= 10, "{counts:?}");
}

/// What the material and camera comparisons covered.
#[derive(Debug, Default)]
struct Counts {
    usdc_files: usize,
    usdz_files: usize,
    materials: usize,
    textured: usize,
    pixel_checked: usize,
    cameras: usize,
    animated: usize,
}

const COLOR_TOLERANCE: f32 = 1e-6;

/// The file name at the end of a resolved path, also of one inside a package
/// (`/a/b.usdz[0/albedo.png]` -> `albedo.png`).
fn resolved_file_name(resolved: &str) -> &str {
    resolved.trim_end_matches(']').rsplit(['/', '[', '\\']).next().unwrap_or(resolved)
}

/// Every mesh of pxr's `materials` map must carry the base color (or texture) pxr resolves
/// for its bound UsdPreviewSurface; all copies of a path (PointInstancer) are checked.
fn compare_materials(materials: &Value, scene: &gait_runtime::Scene, problems: &mut Vec<String>, counts: &mut Counts) {
    for (key, expected) in materials.as_object().unwrap() {
        if expected.is_null() {
            continue;
        }
        for m in scene.meshes.iter().filter(|m| &m.name == key) {
            let mat = &m.material;
            if let Some(c) = expected.get("color") {
                let c = vec3(c);
                let got = Vec3::new(mat.base_color[0], mat.base_color[1], mat.base_color[2]);
                if (got - c).abs().max_element() > COLOR_TOLERANCE || mat.base_color_texture.is_some() {
                    problems.push(format!("{key}: base color {got} texture {:?}, pxr diffuseColor {c}", mat.base_color_texture));
                }
            } else if let Some(resolved) = expected["texture"].as_str() {
                counts.textured += 1;
                let got = mat.base_color_texture.and_then(|t| scene.textures.get(t.0 as usize));
                match (resolved.is_empty(), got) {
                    (true, None) => {}
                    (true, Some(t)) => problems.push(format!("{key}: texture {} found, pxr resolves none", t.name)),
                    (false, None) => problems.push(format!("{key}: no texture, pxr resolves {resolved}")),
                    (false, Some(t)) if t.name != resolved_file_name(resolved) || t.rgba8.len() != (t.width * t.height * 4) as usize => {
                        problems.push(format!("{key}: texture {} ({}x{}), pxr resolves {resolved}", t.name, t.width, t.height))
                    }
                    (false, Some(_)) => {}
                }
            }
            counts.materials += 1;
        }
    }
}

/// In the authored stages every textured material reads the test's albedo.png (directly or
/// from inside the .usdz): the decoded pixels must be exactly the ones written.
fn check_authored_textures(materials: &Value, scene: &gait_runtime::Scene, albedo: &image::RgbaImage, problems: &mut Vec<String>, counts: &mut Counts) {
    for (key, expected) in materials.as_object().unwrap() {
        if expected.get("texture").is_none() {
            continue;
        }
        let Some(t) = scene.meshes.iter().find(|m| &m.name == key).and_then(|m| m.material.base_color_texture).and_then(|t| scene.textures.get(t.0 as usize)) else {
            problems.push(format!("{key}: textured material without a texture"));
            continue;
        };
        if (t.width, t.height) != albedo.dimensions() || t.rgba8 != albedo.as_raw()[..] || !t.srgb {
            problems.push(format!("{key}: texture {} {}x{} differs from the albedo.png written", t.name, t.width, t.height));
        }
        counts.pixel_checked += 1;
    }
}

/// Each pxr camera must have a start pose at its position looking along its view direction;
/// poses and cameras pair one to one.
fn compare_cameras(cameras: &Value, scene: &gait_runtime::Scene, problems: &mut Vec<String>, counts: &mut Counts) {
    let cameras = cameras.as_array().unwrap();
    if cameras.len() != scene.start_poses.len() {
        problems.push(format!("{} start poses, pxr has {} cameras", scene.start_poses.len(), cameras.len()));
        return;
    }
    let mut used = vec![false; cameras.len()];
    for cam in cameras {
        let (position, forward) = (vec3(&cam["position"]), vec3(&cam["forward"]));
        let found = scene.start_poses.iter().enumerate().find(|(i, p)| {
            !used[*i] && (p.position - position).abs().max_element() <= TOLERANCE && (p.forward() - forward).abs().max_element() <= TOLERANCE
        });
        match found {
            Some((i, _)) => used[i] = true,
            None => problems.push(format!(
                "camera {}: pxr at {position} looking {forward}; poses here: {:?}",
                cam["path"],
                scene.start_poses.iter().map(|p| (p.position, p.forward())).collect::<Vec<_>>()
            )),
        }
        counts.cameras += 1;
    }
}
