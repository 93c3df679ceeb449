//! `gait info`: load a scene and report what it holds.

use std::time::Instant;

use std::path::PathBuf;

use clap::Args;
use gait_host::HostScene;
use gait_runtime::export::domain_json;
use gait_runtime::{Aabb, Scene};
use serde_json::json;

/// Arguments of `gait info`.
#[derive(Args)]
pub struct InfoArgs {
    /// Scene: a .gltf/.glb/.usd[a|c|z] path or `builtin:NAME[?seed=N]` (room, apartment, office).
    #[arg(long)]
    scene: String,
    #[command(flatten)]
    load: crate::scene::LoadArgs,
    /// Role overrides: {"structure": [names], "subject": [names]} (mesh name, label or id:N).
    #[arg(long)]
    roles: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

fn aabb_json(b: &Aabb) -> serde_json::Value {
    json!({ "min": b.min.to_array(), "max": b.max.to_array() })
}

/// Every instance's role, the reason for it and its mesh names (docs/architecture.md §
/// Roles).
fn roles_json(scene: &Scene) -> serde_json::Value {
    let roles = scene.roles();
    let list: Vec<_> = roles
        .by_instance
        .iter()
        .map(|(id, (role, source))| {
            let names: Vec<&str> = scene.meshes.iter().filter(|m| m.instance_id == *id).map(|m| m.name.as_str()).collect();
            let label = scene.meshes.iter().find(|m| m.instance_id == *id).map_or("", |m| m.label.as_str());
            json!({ "id": id, "role": role, "source": source, "label": label, "meshes": names })
        })
        .collect();
    serde_json::Value::Array(list)
}

/// Statistics of a loaded scene, as `gait info --json` prints them.
fn report(host: &HostScene, load_seconds: f64) -> anyhow::Result<serde_json::Value> {
    let scene = host.scene();
    let probe = host.kind_probe();
    let textured = scene.meshes.iter().filter(|m| m.material.base_color_texture.is_some()).count();
    Ok(json!({
        "name": scene.metadata.name,
        "source": scene.metadata.source,
        "unit_scale": scene.metadata.unit_scale,
        "meshes": scene.meshes.len(),
        "triangles": scene.triangle_count(),
        "vertices": scene.vertex_count(),
        "materials": scene.material_count(),
        "textures": scene.textures.len(),
        "textured_meshes": textured,
        "bounds": aabb_json(&scene.bounds()),
        "domain": domain_json(&host.stage().domain()),
        "start_poses": scene.start_poses.iter().map(|p| p.to_array()).collect::<Vec<_>>(),
        "subjects": scene.subjects.iter().map(|s| json!({ "name": s.name, "parts": s.parts.len(), "instance_id": s.instance_id, "duration_s": s.duration_s() })).collect::<Vec<_>>(),
        "fingerprint": scene.fingerprint(),
        "load_seconds": load_seconds,
        "warnings": scene.metadata.warnings,
        "roles": roles_json(scene),
        "kind": { "kind": host.kind().name(), "detected": probe.kind.name(), "enclosure": probe.enclosure, "ground": probe.ground, "site": probe.site, "probe_points": probe.points },
    }))
}

pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    // Importer errors name the file and the cause already.
    let host = HostScene::load(&args.scene, &args.load.scene_options(args.roles.as_deref())?)?;
    let load_seconds = t0.elapsed().as_secs_f64();
    let r = report(&host, load_seconds)?;
    let scene = host.scene();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    let fmt3 = |v: &serde_json::Value| {
        let a: Vec<String> = v.as_array().into_iter().flatten().map(|x| format!("{:.3}", x.as_f64().unwrap_or(f64::NAN))).collect();
        format!("({})", a.join(", "))
    };
    println!("scene       {} ({})", r["name"].as_str().unwrap_or(""), r["source"].as_str().unwrap_or(""));
    println!("meshes      {}", r["meshes"]);
    println!("triangles   {}", r["triangles"]);
    println!("vertices    {}", r["vertices"]);
    println!("materials   {}", r["materials"]);
    println!("textures    {} ({} textured meshes)", r["textures"], r["textured_meshes"]);
    println!("bounds      {} .. {} m", fmt3(&r["bounds"]["min"]), fmt3(&r["bounds"]["max"]));
    println!("domain      {} {} .. {} m", r["domain"]["kind"].as_str().unwrap_or(""), fmt3(&r["domain"]["min"]), fmt3(&r["domain"]["max"]));
    if let Some(o) = r["domain"].get("orbit") {
        println!("orbit       around {} m at {:.3} .. {:.3} m", fmt3(&o["center"]), o["distance"][0].as_f64().unwrap_or(0.0), o["distance"][1].as_f64().unwrap_or(0.0));
    }
    println!("start poses {}", scene.start_poses.len());
    println!("subjects    {}", scene.subjects.len());
    for subject in &scene.subjects {
        println!("  {:?}: {} parts, id {}, {:.2} s of motion", subject.name, subject.parts.len(), subject.instance_id, subject.duration_s());
    }
    println!("unit scale  {}", scene.metadata.unit_scale);
    println!("fingerprint {}", r["fingerprint"].as_str().unwrap_or(""));
    let k = &r["kind"];
    let how = if k["kind"] == k["detected"] { "detected".to_string() } else { format!("set; detected {}", k["detected"].as_str().unwrap_or("")) };
    let site = if k["site"] == true { ", a site's footprint" } else { "" };
    println!("kind        {} ({how}: rays blocked around free points {:.2}, ground seen from above {:.2}{site})", k["kind"].as_str().unwrap_or(""), k["enclosure"].as_f64().unwrap_or(0.0), k["ground"].as_f64().unwrap_or(0.0));
    println!("load time   {:.3} s", load_seconds);
    let roles = r["roles"].as_array().cloned().unwrap_or_default();
    let count = |role: &str| roles.iter().filter(|x| x["role"] == role).count();
    println!("roles       {} structure, {} subject instances", count("structure"), count("subject"));
    for x in &roles {
        let meshes: Vec<&str> = x["meshes"].as_array().into_iter().flatten().filter_map(|m| m.as_str()).collect();
        let shown = if meshes.len() > 3 { format!("{}, … ({} meshes)", meshes[..3].join(", "), meshes.len()) } else { meshes.join(", ") };
        println!("  id {:>4} {:<9} ({:<8}) {}", x["id"], x["role"].as_str().unwrap_or(""), x["source"].as_str().unwrap_or(""), shown);
    }
    for w in &scene.metadata.warnings {
        println!("warning     {w}");
    }
    Ok(())
}
