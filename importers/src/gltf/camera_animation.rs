//! Camera animations in and out: a tour's dense path as a `.glb` with one animated
//! camera node, and the reader that turns an animated camera node back into poses.
//!
//! The written node has a perspective camera (the tour's vertical FOV, square aspect)
//! and an animation with LINEAR translation and rotation channels, one key per dense
//! frame at `i / fps` seconds. glTF is +Y up in meters, as the runtime, so poses are
//! written unchanged.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use gait_runtime::render::{DEFAULT_VERTICAL_FOV, NEAR_PLANE};
use gait_runtime::Pose5;
use glam::{Mat4, Quat, Vec3};
use gltf::animation::{Interpolation, Property};
use serde_json::json;

use super::accessor::Reader;
use super::uri::Files;
use super::{load_buffers, parse, read_scene_file, GltfError};
use crate::{AssetAccess, AssetRoot, LoadBudget, LoadLimits};

/// Name of the camera node [`camera_glb`] writes.
pub const CAMERA_NODE: &str = "GaitTourCamera";

/// The rotation of `pose` as a glTF node rotation (camera looks along its −Z).
pub fn pose_rotation(pose: &Pose5) -> Quat {
    Quat::from_rotation_y(pose.yaw) * Quat::from_rotation_x(pose.pitch)
}

/// A `.glb` holding one camera node animated through `frames` at `fps` frames per
/// second (30 where `fps` is not positive) with vertical field of view `vertical_fov`
/// radians (the renderer's 60° for `None`).
pub fn camera_glb(frames: &[Pose5], fps: f32, vertical_fov: Option<f32>) -> Vec<u8> {
    let fps = if fps.is_finite() && fps > 0.0 { fps } else { 30.0 };
    let n = frames.len();
    let times: Vec<f32> = (0..n).map(|i| i as f32 / fps).collect();
    let mut rotations: Vec<Quat> = frames.iter().map(pose_rotation).collect();
    // Keep consecutive quaternions in one hemisphere so that slerp takes the short way.
    for i in 1..rotations.len() {
        if rotations[i].dot(rotations[i - 1]) < 0.0 {
            rotations[i] = -rotations[i];
        }
    }
    let mut bin: Vec<u8> = Vec::with_capacity(n * 32);
    for t in &times {
        bin.extend_from_slice(&t.to_le_bytes());
    }
    let translations_at = bin.len();
    for p in frames {
        for v in p.position.to_array() {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let rotations_at = bin.len();
    for q in &rotations {
        for v in q.to_array() {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let first = frames.first().copied().unwrap_or_else(|| Pose5::new(Vec3::ZERO, 0.0, 0.0));
    let end = times.last().copied().unwrap_or(0.0);
    let mut node = json!({ "name": CAMERA_NODE, "camera": 0, "translation": first.position.to_array(), "rotation": pose_rotation(&first).to_array() });
    let mut root = json!({
        "asset": { "version": "2.0", "generator": concat!("gait ", env!("CARGO_PKG_VERSION")) },
        "scene": 0,
        "scenes": [{ "name": "GaitTour", "nodes": [0] }],
        "cameras": [{ "type": "perspective", "perspective": { "yfov": vertical_fov.unwrap_or(DEFAULT_VERTICAL_FOV), "aspectRatio": 1.0, "znear": NEAR_PLANE, "zfar": 1000.0 } }],
    });
    if n > 0 {
        root["buffers"] = json!([{ "byteLength": bin.len() }]);
        root["bufferViews"] = json!([
            { "buffer": 0, "byteOffset": 0, "byteLength": translations_at },
            { "buffer": 0, "byteOffset": translations_at, "byteLength": rotations_at - translations_at },
            { "buffer": 0, "byteOffset": rotations_at, "byteLength": bin.len() - rotations_at },
        ]);
        root["accessors"] = json!([
            { "bufferView": 0, "componentType": 5126, "count": n, "type": "SCALAR", "min": [0.0], "max": [end] },
            { "bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3" },
            { "bufferView": 2, "componentType": 5126, "count": n, "type": "VEC4" },
        ]);
        root["animations"] = json!([{
            "name": "GaitTour",
            "samplers": [
                { "input": 0, "output": 1, "interpolation": "LINEAR" },
                { "input": 0, "output": 2, "interpolation": "LINEAR" },
            ],
            "channels": [
                { "sampler": 0, "target": { "node": 0, "path": "translation" } },
                { "sampler": 1, "target": { "node": 0, "path": "rotation" } },
            ],
        }]);
    } else {
        node = json!({ "name": CAMERA_NODE, "camera": 0 });
    }
    root["nodes"] = json!([node]);
    glb(&root.to_string(), &bin)
}

/// A GLB container: the 12-byte header, the JSON chunk padded with spaces and the BIN
/// chunk padded with zeros, each to 4 bytes.
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut json = json.as_bytes().to_vec();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let bin_chunk = if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = 12 + 8 + json.len() + bin_chunk;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

/// One animated camera node read back from a glTF file.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraPath {
    /// The node's name, or `node N`.
    pub node: String,
    /// Key times in seconds.
    pub times: Vec<f32>,
    /// The camera pose at each key time (meters, radians; roll dropped), with the
    /// static transforms of the node's ancestors applied.
    pub poses: Vec<Pose5>,
}

/// Reads every camera node that an animation moves (translation and/or rotation
/// channels; keys at the translation channel's times, else the rotation's). Errors
/// name the file; a file without such a node is [`GltfError::NoCameraAnimation`].
pub fn load_camera_paths(path: &Path) -> Result<Vec<CameraPath>, GltfError> {
    // The same bounded reads and asset root as a scene load, under the default options.
    let budget = LoadBudget::new(LoadLimits::default());
    let bytes = read_scene_file(path, &budget)?;
    let root = AssetRoot::for_scene(path, AssetAccess::default(), None)?;
    let (document, blob) = parse(&bytes, path)?;
    let buffers = load_buffers(&document, blob, Files { root: Some(&root) }, path, &budget)?;
    let reader = Reader { path, buffers: &buffers };
    let mut parents = HashMap::new();
    for node in document.nodes() {
        for child in node.children() {
            parents.insert(child.index(), node.index());
        }
    }
    let nodes: Vec<gltf::Node> = document.nodes().collect();
    let parent_world = |mut index: usize| {
        let mut m = Mat4::IDENTITY;
        let mut guard = 0;
        while let Some(&p) = parents.get(&index) {
            m = Mat4::from_cols_array_2d(&nodes[p].transform().matrix()) * m;
            index = p;
            guard += 1;
            if guard > nodes.len() {
                break; // a cycle: invalid glTF, stop climbing
            }
        }
        m
    };
    let mut paths = Vec::new();
    for animation in document.animations() {
        let mut tracks: HashMap<usize, (Option<(Vec<f32>, Vec<Vec3>)>, Option<(Vec<f32>, Vec<Quat>)>)> = HashMap::new();
        for (c, channel) in animation.channels().enumerate() {
            let node = channel.target().node();
            if node.camera().is_none() {
                continue;
            }
            let sampler = channel.sampler();
            if sampler.interpolation() == Interpolation::CubicSpline {
                return Err(invalid(path, format!("animation {}: CUBICSPLINE camera channels are not supported", animation.index())));
            }
            let times: Vec<f32> = reader.read_vectors::<1>(&sampler.input(), "animation input")?.into_iter().map(|[t]| t).collect();
            let keyed = |count: usize| {
                if times.is_empty() || count != times.len() {
                    Err(invalid(path, format!("animation {}: {} key times but {count} values", animation.index(), times.len())))
                } else {
                    Ok(())
                }
            };
            let entry = tracks.entry(node.index()).or_default();
            // An unknown target path (`pointer`, ...) is skipped: the glTF crate panics on it.
            match super::animation::channel_property(&document, animation.index(), c) {
                Some(Property::Translation) => {
                    let v = reader.read_vectors::<3>(&sampler.output(), "translation output")?;
                    keyed(v.len())?;
                    entry.0 = Some((times, v.into_iter().map(Vec3::from_array).collect()));
                }
                Some(Property::Rotation) => {
                    let v = reader.read_vectors::<4>(&sampler.output(), "rotation output")?;
                    keyed(v.len())?;
                    entry.1 = Some((times, v.into_iter().map(|q| Quat::from_array(q).normalize()).collect()));
                }
                _ => {}
            }
        }
        let mut indices: Vec<usize> = tracks.keys().copied().collect();
        indices.sort_unstable();
        for index in indices {
            let (translation, rotation) = tracks.remove(&index).unwrap_or_default();
            let node = &nodes[index];
            let (t0, r0, s0) = node.transform().decomposed();
            let times = match (&translation, &rotation) {
                (Some((t, _)), _) | (None, Some((t, _))) => t.clone(),
                (None, None) => continue,
            };
            let parent = parent_world(index);
            let mut poses = Vec::with_capacity(times.len());
            for &time in &times {
                let p = translation.as_ref().map_or(Vec3::from_array(t0), |(t, v)| sample(t, v, time, |a, b, s| a.lerp(b, s)));
                let q = rotation.as_ref().map_or(Quat::from_array(r0), |(t, v)| sample(t, v, time, |a, b, s| a.slerp(b, s)));
                let world = parent * Mat4::from_scale_rotation_translation(Vec3::from_array(s0), q, p);
                let pose = Pose5::looking_along(world.transform_point3(Vec3::ZERO), world.transform_vector3(Vec3::NEG_Z))
                    .ok_or_else(|| invalid(path, format!("node {index}: degenerate camera transform at {time} s")))?;
                poses.push(pose);
            }
            paths.push(CameraPath { node: node.name().map_or_else(|| format!("node {index}"), str::to_string), times, poses });
        }
    }
    if paths.is_empty() {
        return Err(GltfError::NoCameraAnimation { path: path.to_path_buf() });
    }
    Ok(paths)
}

fn invalid(path: &Path, cause: String) -> GltfError {
    GltfError::Invalid { path: PathBuf::from(path), cause }
}

/// The value of a keyed track at `time`: clamped outside the keys, `mix` between them.
fn sample<T: Copy>(times: &[f32], values: &[T], time: f32, mix: impl Fn(T, T, f32) -> T) -> T {
    let n = times.len().min(values.len());
    let i = times[..n].partition_point(|&t| t <= time);
    match i {
        0 => values[0],
        i if i >= n => values[n - 1],
        i => {
            let (a, b) = (times[i - 1], times[i]);
            let s = if b > a { (time - a) / (b - a) } else { 0.0 };
            mix(values[i - 1], values[i], s)
        }
    }
}
