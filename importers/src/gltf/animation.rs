//! Animated nodes as moving subjects (docs/architecture.md § Moving subjects).
//!
//! A node that an animation channel moves by `translation` or `rotation` becomes one
//! [`Subject`](gait_runtime::Subject) with the meshes of its subtree as parts; this module
//! finds those channels ([`animated_nodes`]) and samples the node's world transform into
//! a [`RigidTrack`] ([`node_track`]). `scale` and `weights` channels are ignored with a
//! warning. Times are glTF seconds; translations meters (glTF's unit, +Y up, so no
//! conversion applies).
//!
//! Only indices the glTF crate has validated, or that are checked here, are followed:
//! animation channel targets are checked in [`super::parse`], and every accessor is read
//! through the bounds-checked [`Reader`], so a malformed animation gives a
//! [`GltfError`], never a panic.

use std::collections::HashMap;
use std::path::Path;

use gait_runtime::subject::{RigidTrack, MAX_TRACK_SAMPLES};
use glam::{Mat4, Quat, Vec3};
use gltf::animation::{Interpolation, Property};
use gltf::json::validation::Checked;

use super::{GltfError, Reader, Warnings};

/// One animation channel that moves a node, by document indices.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ChannelRef {
    /// Animation index in the document.
    animation: usize,
    /// Accessor of the key times (seconds, SCALAR float).
    input: usize,
    /// Accessor of the key values (VEC3 translations or VEC4 rotations).
    output: usize,
    /// How values between keys are found.
    interpolation: Interpolation,
}

/// The channels moving one node: at most one translation and one rotation channel (the
/// first animation's, in document order, when several animate the same property).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct NodeChannels {
    /// The `translation` channel.
    translation: Option<ChannelRef>,
    /// The `rotation` channel.
    rotation: Option<ChannelRef>,
}

/// The property a channel animates, read from the JSON (the glTF crate's accessor panics
/// on a path it does not know, e.g. `pointer`); `None` for an unknown one or a channel
/// that does not exist.
pub(crate) fn channel_property(document: &gltf::Document, animation: usize, channel: usize) -> Option<Property> {
    match document.as_json().animations.get(animation)?.channels.get(channel)?.target.path {
        Checked::Valid(p) => Some(p),
        Checked::Invalid => None,
    }
}

/// Every node moved by a `translation` or `rotation` channel of any animation, by node
/// index. Channels on `scale` or `weights`, of unknown paths, and second channels on a
/// property already animated are named in warnings and ignored. Reads indices only, no
/// accessor data.
pub(crate) fn animated_nodes(document: &gltf::Document, warnings: &mut Warnings) -> HashMap<usize, NodeChannels> {
    let json = document.as_json();
    let mut out: HashMap<usize, NodeChannels> = HashMap::new();
    for (a, animation) in json.animations.iter().enumerate() {
        for (c, channel) in animation.channels.iter().enumerate() {
            let node = channel.target.node.value();
            if node >= json.nodes.len() {
                // Refused by `parse`; skipped here too, so no index is followed unchecked.
                continue;
            }
            let Some(sampler) = animation.samplers.get(channel.sampler.value()) else { continue };
            let Checked::Valid(interpolation) = sampler.interpolation else { continue };
            let found = ChannelRef { animation: a, input: sampler.input.value(), output: sampler.output.value(), interpolation };
            let entry = out.entry(node);
            let slot = match channel_property(document, a, c) {
                Some(Property::Translation) => &mut entry.or_default().translation,
                Some(Property::Rotation) => &mut entry.or_default().rotation,
                Some(Property::Scale) => {
                    warnings.push(format!("animation {a} channel {c}: scale animation of node {node} is not supported; ignored"));
                    continue;
                }
                Some(Property::MorphTargetWeights) => {
                    warnings.push(format!("animation {a} channel {c}: morph-target weights of node {node} are not supported; ignored"));
                    continue;
                }
                None => {
                    warnings.push(format!("animation {a} channel {c}: unknown target path; ignored"));
                    continue;
                }
            };
            match slot {
                Some(first) => warnings.push(format!(
                    "animation {a} channel {c}: node {node} is already animated by animation {}; only that one is read",
                    first.animation
                )),
                None => *slot = Some(found),
            }
        }
    }
    out
}

/// A keyed channel: strictly increasing times (seconds) and one value per time.
struct Keyed<T> {
    times: Vec<f32>,
    values: Vec<T>,
    step: bool,
}

impl<T: Copy> Keyed<T> {
    /// The value at `time`: held before the first key and after the last, the previous
    /// key's value under STEP, `mix(a, b, s)` between keys under LINEAR.
    fn at(&self, time: f32, mix: impl Fn(T, T, f32) -> T) -> T {
        let n = self.times.len().min(self.values.len());
        let i = self.times[..n].partition_point(|&t| t <= time);
        if i == 0 {
            return self.values[0];
        }
        if i >= n || self.step {
            return self.values[i - 1];
        }
        let (a, b) = (self.times[i - 1], self.times[i]);
        mix(self.values[i - 1], self.values[i], ((time - a) / (b - a)).clamp(0.0, 1.0))
    }
}

/// Reads one channel of `N`-component values for node `node` (named in errors).
fn read_channel<const N: usize>(reader: &Reader, document: &gltf::Document, c: &ChannelRef, node: &str, what: &str, warnings: &mut Warnings) -> Result<Keyed<[f32; N]>, GltfError> {
    let bad = |cause: String| bad_animation(reader.path, node, format!("animation {} {what}: {cause}", c.animation));
    let input = document.accessors().nth(c.input).ok_or_else(|| bad(format!("input accessor {} does not exist", c.input)))?;
    let output = document.accessors().nth(c.output).ok_or_else(|| bad(format!("output accessor {} does not exist", c.output)))?;
    let count = input.count();
    if count == 0 {
        return Err(bad("no keyframes".into()));
    }
    if count > MAX_TRACK_SAMPLES {
        return Err(bad(format!("{count} keyframes, more than the limit of {MAX_TRACK_SAMPLES}")));
    }
    let cubic = c.interpolation == Interpolation::CubicSpline;
    let expected = if cubic { count * 3 } else { count };
    if output.count() != expected {
        return Err(bad(format!("{count} key times need {expected} values, the output accessor holds {}", output.count())));
    }
    let times: Vec<f32> = reader.read_vectors::<1>(&input, "animation input")?.into_iter().map(|[t]| t).collect();
    if let Some(t) = times.iter().find(|t| !t.is_finite()) {
        return Err(bad(format!("key time {t} is not finite")));
    }
    if let Some(w) = times.windows(2).find(|w| w[1] <= w[0]) {
        return Err(bad(format!("key times must increase: {} then {}", w[0], w[1])));
    }
    let mut values = reader.read_vectors::<N>(&output, "animation output")?;
    if cubic {
        warnings.push(format!("node {node:?}: CUBICSPLINE {what} is read as linear between its keyframe values (tangents ignored)"));
        // Each key holds (in-tangent, value, out-tangent).
        values = values.chunks_exact(3).map(|k| k[1]).collect();
    }
    Ok(Keyed { times, values, step: c.interpolation == Interpolation::Step })
}

/// A finite unit quaternion from glTF `[x, y, z, w]`, identity when it has no direction.
pub(crate) fn unit_quat(q: [f32; 4]) -> Quat {
    let q = Quat::from_array(q);
    if q.is_finite() && q.length() > 1e-6 {
        q.normalize()
    } else {
        Quat::IDENTITY
    }
}

/// The sampled motion of animated node `node`, the top of a subject.
pub(crate) struct NodeTrack {
    /// World translation and rotation of the subject frame (the node's origin and axes,
    /// without scale) at the samples: meters, seconds.
    pub track: RigidTrack,
    /// The subject frame at the node's rest pose (rigid): part-local coordinates are
    /// `rest_frame⁻¹ · world_rest` of each mesh.
    pub rest_frame: Mat4,
}

/// Samples node `node`'s world transform at the union of its channels' key times.
///
/// `parent` is the rest world matrix of its parent chain and `parent_rotation` the
/// product of the chain's rotations. The subject frame at time `t` is the node's origin
/// `parent · p(t)` (meters) with rotation `parent_rotation · q(t)`: exact when the chain
/// scales uniformly (the scale is baked into the parts), approximated (with a warning)
/// when it scales unevenly. STEP channels add a sample just before each key so the
/// track holds and then jumps. `used` counts the samples of the file's tracks so far:
/// more than [`MAX_TRACK_SAMPLES`] in all is an error (a small file naming one long
/// accessor from many animated nodes cannot multiply it).
#[allow(clippy::too_many_arguments)]
pub(crate) fn node_track(
    reader: &Reader,
    document: &gltf::Document,
    node: &gltf::Node,
    name: &str,
    channels: &NodeChannels,
    parent: Mat4,
    parent_rotation: Quat,
    used: &mut usize,
    warnings: &mut Warnings,
) -> Result<NodeTrack, GltfError> {
    let path = reader.path;
    let translation = channels.translation.as_ref().map(|c| read_channel::<3>(reader, document, c, name, "translation", warnings)).transpose()?;
    let rotation = channels.rotation.as_ref().map(|c| read_channel::<4>(reader, document, c, name, "rotation", warnings)).transpose()?;
    let (t0, r0, _) = node.transform().decomposed();

    let mut times: Vec<f32> = Vec::new();
    let keyed_times = translation.iter().map(|k| (&k.times, k.step)).chain(rotation.iter().map(|k| (&k.times, k.step)));
    for (keys, step) in keyed_times {
        times.extend_from_slice(keys);
        if step {
            // The last instant before each key holds the previous value.
            times.extend(keys.iter().skip(1).map(|t| t.next_down()));
        }
    }
    times.sort_by(f32::total_cmp);
    times.dedup();
    if times.len() > MAX_TRACK_SAMPLES {
        return Err(bad_animation(path, name, format!("{} samples, more than the limit of {MAX_TRACK_SAMPLES}", times.len())));
    }
    *used += times.len();
    if *used > MAX_TRACK_SAMPLES {
        return Err(bad_animation(path, name, format!("the file's animated nodes need {} samples up to this one, more than the limit of {MAX_TRACK_SAMPLES} in all", *used)));
    }
    if times.is_empty() {
        return Err(bad_animation(path, name, "no keyframes".into()));
    }

    let linear = glam::Mat3::from_mat4(parent);
    let lengths = [linear.x_axis.length(), linear.y_axis.length(), linear.z_axis.length()];
    let (lo, hi) = (lengths.iter().copied().fold(f32::INFINITY, f32::min), lengths.iter().copied().fold(0.0, f32::max));
    let skew = [(linear.x_axis, linear.y_axis), (linear.y_axis, linear.z_axis), (linear.x_axis, linear.z_axis)].iter().map(|(a, b)| a.normalize_or_zero().dot(b.normalize_or_zero()).abs()).fold(0.0, f32::max);
    if hi.is_nan() || lo.is_nan() || hi > lo * 1.001 || skew > 1e-3 {
        warnings.push(format!("node {name:?}: its parents scale unevenly; the animated motion is approximated as rigid"));
    }

    let rest_translation = Vec3::from_array(t0);
    let rest_rotation = unit_quat(r0);
    let translation = translation.map(|k| Keyed { values: k.values.into_iter().map(Vec3::from_array).collect(), times: k.times, step: k.step });
    let rotation = match rotation {
        Some(k) => {
            // Normalized-integer outputs are not unit; a zero or non-finite key has no
            // direction and is refused.
            if let Some(i) = k.values.iter().position(|q| { let q = Quat::from_array(*q); !(q.is_finite() && q.length() > 1e-6) }) {
                return Err(bad_animation(path, name, format!("rotation key {i} is {:?}, not a rotation", k.values[i])));
            }
            Some(Keyed { values: k.values.into_iter().map(|q| Quat::from_array(q).normalize()).collect(), times: k.times, step: k.step })
        }
        None => None,
    };
    let frame = |p: Vec3, q: Quat| (parent.transform_point3(p), parent_rotation * q);
    let mut translations = Vec::with_capacity(times.len());
    let mut rotations = Vec::with_capacity(times.len());
    for &t in &times {
        let p = translation.as_ref().map_or(rest_translation, |k| k.at(t, Vec3::lerp));
        let q = rotation.as_ref().map_or(rest_rotation, |k| k.at(t, Quat::slerp));
        let (wp, wq) = frame(p, q);
        translations.push(wp);
        rotations.push(wq);
    }
    let track = RigidTrack::new(name, times, translations, rotations).map_err(|source| GltfError::Subject { path: path.to_path_buf(), node: name.to_string(), source })?;
    let (rp, rq) = frame(rest_translation, rest_rotation);
    Ok(NodeTrack { track, rest_frame: Mat4::from_rotation_translation(rq.normalize(), rp) })
}

fn bad_animation(path: &Path, node: &str, cause: String) -> GltfError {
    GltfError::BadAnimation { path: path.to_path_buf(), node: node.to_string(), cause }
}

#[cfg(test)]
mod tests {
    use serde_json::{json, Value};

    use super::super::{load_from_slice, GltfError};
    use gait_runtime::{Scene, Subject};
    use glam::Vec3;

    /// Standard base64 with padding (the test's embedded buffer).
    fn base64(bytes: &[u8]) -> String {
        const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for c in bytes.chunks(3) {
            let n = (u32::from(c[0]) << 16) | (u32::from(*c.get(1).unwrap_or(&0)) << 8) | u32::from(*c.get(2).unwrap_or(&0));
            for k in 0..4 {
                if k <= c.len() {
                    out.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }

    /// One binary buffer with its views and accessors, written as a data URI.
    #[derive(Default)]
    struct Buf {
        bin: Vec<u8>,
        views: Vec<Value>,
        accessors: Vec<Value>,
    }

    impl Buf {
        /// Adds f32 values as an accessor of `ty` (`SCALAR`, `VEC3`, `VEC4`); its index.
        fn floats(&mut self, ty: &str, values: &[f32]) -> usize {
            let dims = match ty {
                "SCALAR" => 1,
                "VEC3" => 3,
                _ => 4,
            };
            let offset = self.bin.len();
            self.bin.extend(values.iter().flat_map(|v| v.to_le_bytes()));
            self.views.push(json!({ "buffer": 0, "byteOffset": offset, "byteLength": values.len() * 4 }));
            let mut acc = json!({ "bufferView": self.views.len() - 1, "componentType": 5126, "count": values.len() / dims, "type": ty });
            if dims == 3 {
                // POSITION accessors need their bounds.
                let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
                for p in values.chunks_exact(3) {
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                if values.iter().all(|v| v.is_finite()) {
                    acc["min"] = json!(lo);
                    acc["max"] = json!(hi);
                }
            }
            self.accessors.push(acc);
            self.accessors.len() - 1
        }

        /// Adds u16 indices (padded to 4 bytes); the accessor's index.
        fn indices(&mut self, values: &[u16]) -> usize {
            let offset = self.bin.len();
            self.bin.extend(values.iter().flat_map(|v| v.to_le_bytes()));
            while !self.bin.len().is_multiple_of(4) {
                self.bin.push(0);
            }
            self.views.push(json!({ "buffer": 0, "byteOffset": offset, "byteLength": values.len() * 2 }));
            self.accessors.push(json!({ "bufferView": self.views.len() - 1, "componentType": 5123, "count": values.len(), "type": "SCALAR" }));
            self.accessors.len() - 1
        }

        /// A box mesh `[-h, h]³`: `{ "primitives": [...] }`.
        fn cube(&mut self, h: f32) -> Value {
            let corners: Vec<f32> = (0..8).flat_map(|k| [if k & 1 == 0 { -h } else { h }, if k & 2 == 0 { -h } else { h }, if k & 4 == 0 { -h } else { h }]).collect();
            let quads = [[0u16, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
            let ix: Vec<u16> = quads.iter().flat_map(|q| [q[0], q[1], q[2], q[0], q[2], q[3]]).collect();
            let (p, i) = (self.floats("VEC3", &corners), self.indices(&ix));
            json!({ "primitives": [{ "attributes": { "POSITION": p }, "indices": i }] })
        }

        /// The document: `rest` plus asset, buffer (a data URI), views and accessors.
        fn document(&self, mut rest: Value) -> Vec<u8> {
            rest["asset"] = json!({ "version": "2.0" });
            rest["buffers"] = json!([{ "byteLength": self.bin.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&self.bin)) }]);
            rest["bufferViews"] = json!(self.views);
            rest["accessors"] = json!(self.accessors);
            serde_json::to_vec(&rest).unwrap()
        }
    }

    const SIN45: f32 = std::f32::consts::FRAC_1_SQRT_2;

    /// A floor quad (its scale animated: ignored), a "slider" box (scale 0.5, under a
    /// static parent 1 m up) translated from x = 0 to x = 4 over 2 s, and a "spinner"
    /// box at z = −3 turned 90° about +Y over 1 s, with an "arm" child box 1 m along its
    /// +X whose own translation animation is ignored. `interpolation` is the slider's.
    fn animated_file(interpolation: &str) -> Vec<u8> {
        let mut b = Buf::default();
        let cube = b.cube(1.0);
        let floor_p = b.floats("VEC3", &[-5.0, 0.0, -5.0, -5.0, 0.0, 5.0, 5.0, 0.0, 5.0, 5.0, 0.0, -5.0]);
        let floor_i = b.indices(&[0, 1, 2, 0, 2, 3]);
        let t2 = b.floats("SCALAR", &[0.0, 2.0]);
        let slide = b.floats("VEC3", &[0.0, 0.0, 0.0, 4.0, 0.0, 0.0]);
        let t1 = b.floats("SCALAR", &[0.0, 1.0]);
        let turn = b.floats("VEC4", &[0.0, 0.0, 0.0, 1.0, 0.0, SIN45, 0.0, SIN45]);
        let grow = b.floats("VEC3", &[1.0, 1.0, 1.0, 2.0, 2.0, 2.0]);
        let lift = b.floats("VEC3", &[1.0, 0.0, 0.0, 1.0, 1.0, 0.0]);
        b.document(json!({
            "scene": 0,
            "scenes": [{ "nodes": [0, 1, 3] }],
            "nodes": [
                { "name": "floor", "mesh": 1 },
                { "name": "rig", "translation": [0.0, 1.0, 0.0], "children": [2] },
                { "name": "slider", "mesh": 0, "scale": [0.5, 0.5, 0.5] },
                { "name": "spinner", "mesh": 0, "translation": [0.0, 0.0, -3.0], "children": [4] },
                { "name": "arm", "mesh": 0, "translation": [1.0, 0.0, 0.0], "scale": [0.25, 0.25, 0.25] }
            ],
            "meshes": [cube, { "primitives": [{ "attributes": { "POSITION": floor_p }, "indices": floor_i }] }],
            "animations": [{
                "channels": [
                    { "sampler": 0, "target": { "node": 2, "path": "translation" } },
                    { "sampler": 1, "target": { "node": 3, "path": "rotation" } },
                    { "sampler": 2, "target": { "node": 0, "path": "scale" } },
                    { "sampler": 3, "target": { "node": 4, "path": "translation" } }
                ],
                "samplers": [
                    { "input": t2, "output": slide, "interpolation": interpolation },
                    { "input": t1, "output": turn },
                    { "input": t1, "output": grow },
                    { "input": t1, "output": lift }
                ]
            }]
        }))
    }

    fn subject<'a>(scene: &'a Scene, name: &str) -> &'a Subject {
        scene.subjects.iter().find(|s| s.name == name).unwrap_or_else(|| panic!("no subject {name:?} in {:?}", scene.subjects.iter().map(|s| &s.name).collect::<Vec<_>>()))
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-4
    }

    #[test]
    fn animated_nodes_become_subjects_that_move_as_authored() {
        let scene = load_from_slice(&animated_file("LINEAR"), None, "animated.gltf").unwrap();
        // The static scene keeps the floor only; the scale animation is ignored.
        let statics: Vec<&str> = scene.meshes.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(statics, ["floor"]);
        assert_eq!(scene.subjects.len(), 2);
        let w = scene.metadata.warnings.join("\n");
        assert!(w.contains("scale animation of node 0"), "{w}");
        assert!(w.contains("animated below animated node \"spinner\""), "{w}");

        let slider = subject(&scene, "slider");
        assert_eq!(slider.parts.len(), 1);
        // The node's scale is baked into the part: a 1 m box.
        let b = slider.local_bounds();
        assert!(close(b.min, Vec3::splat(-0.5)) && close(b.max, Vec3::splat(0.5)), "{b:?}");
        assert!(close(slider.state_at(0.0).center(), Vec3::new(0.0, 1.0, 0.0)));
        assert!(close(slider.state_at(1.0).center(), Vec3::new(2.0, 1.0, 0.0)), "{:?}", slider.state_at(1.0).center());
        assert!(close(slider.state_at(5.0).center(), Vec3::new(4.0, 1.0, 0.0)));
        assert!((slider.duration_s() - 2.0).abs() < 1e-6);
        assert!(close(slider.state_at(1.0).heading, Vec3::X));

        let spinner = subject(&scene, "spinner");
        assert_eq!(spinner.parts.len(), 2);
        let center = |m: &gait_runtime::Mesh| m.bounds().center();
        let rest = spinner.posed_meshes(0.0);
        assert!(close(center(&rest[1]), Vec3::new(1.0, 0.0, -3.0)), "{:?}", center(&rest[1]));
        // Half way, 45°; at the end, 90° about +Y: the arm's +X offset points along −Z.
        let half = spinner.posed_meshes(0.5);
        assert!(close(center(&half[1]), Vec3::new(SIN45, 0.0, -3.0 - SIN45)), "{:?}", center(&half[1]));
        let end = spinner.posed_meshes(1.0);
        assert!(close(center(&end[1]), Vec3::new(0.0, 0.0, -4.0)), "{:?}", center(&end[1]));
        // The arm keeps its own scale: a 0.5 m box.
        let arm = end[1].bounds();
        assert!(close(arm.max - arm.min, Vec3::splat(0.5)), "{arm:?}");

        // Every part carries its subject's id, above the static meshes'.
        let floor_id = scene.meshes[0].instance_id;
        for s in &scene.subjects {
            assert!(s.instance_id > floor_id);
            assert!(s.parts.iter().all(|m| m.instance_id == s.instance_id));
        }
        assert_ne!(slider.instance_id, spinner.instance_id);
    }

    #[test]
    fn step_channels_hold_then_jump() {
        let scene = load_from_slice(&animated_file("STEP"), None, "step.gltf").unwrap();
        let slider = subject(&scene, "slider");
        assert!(close(slider.state_at(1.9).center(), Vec3::new(0.0, 1.0, 0.0)), "{:?}", slider.state_at(1.9).center());
        assert!(close(slider.state_at(2.0).center(), Vec3::new(4.0, 1.0, 0.0)));
        // CUBICSPLINE needs 3 values a key: this file's 2 are refused, by file and node.
        let err = load_from_slice(&animated_file("CUBICSPLINE"), None, "cubic.gltf").unwrap_err();
        assert!(matches!(err, GltfError::BadAnimation { .. }), "{err}");
        let msg = err.to_string();
        assert!(msg.contains("cubic.gltf") && msg.contains("\"slider\"") && msg.contains("need 6 values"), "{msg}");
    }

    #[test]
    fn cubic_spline_keys_are_read_as_linear() {
        let mut b = Buf::default();
        let cube = b.cube(0.5);
        let t = b.floats("SCALAR", &[0.0, 2.0]);
        // (in-tangent, value, out-tangent) per key.
        let v = b.floats("VEC3", &[9.0, 9.0, 9.0, 0.0, 0.0, 0.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0, 4.0, 0.0, 0.0, 9.0, 9.0, 9.0]);
        let file = b.document(json!({
            "scenes": [{ "nodes": [0] }],
            "nodes": [{ "mesh": 0 }],
            "meshes": [cube],
            "animations": [{ "channels": [{ "sampler": 0, "target": { "node": 0, "path": "translation" } }], "samplers": [{ "input": t, "output": v, "interpolation": "CUBICSPLINE" }] }]
        }));
        let scene = load_from_slice(&file, None, "cubic.gltf").unwrap();
        assert!(scene.meshes.is_empty());
        let s = subject(&scene, "node_0");
        assert!(close(s.state_at(1.0).center(), Vec3::new(2.0, 0.0, 0.0)));
        assert!(scene.metadata.warnings.iter().any(|w| w.contains("CUBICSPLINE")), "{:?}", scene.metadata.warnings);
    }

    /// A one-box file whose translation channel has key times `times`, values `values`
    /// and target node `node`.
    fn one_channel(times: &[f32], values: &[f32], node: usize) -> Vec<u8> {
        let mut b = Buf::default();
        let cube = b.cube(0.5);
        let t = b.floats("SCALAR", times);
        let v = b.floats("VEC3", values);
        b.document(json!({
            "scenes": [{ "nodes": [0] }],
            "nodes": [{ "name": "cart", "mesh": 0 }],
            "meshes": [cube],
            "animations": [{ "channels": [{ "sampler": 0, "target": { "node": node, "path": "translation" } }], "samplers": [{ "input": t, "output": v }] }]
        }))
    }

    #[test]
    fn malformed_animations_are_errors_naming_file_and_node() {
        let ok = load_from_slice(&one_channel(&[0.0, 1.0], &[0.0; 6], 0), None, "ok.gltf").unwrap();
        assert_eq!(ok.subjects.len(), 1);
        let cases: [(Vec<u8>, &str); 4] = [
            (one_channel(&[1.0, 0.0], &[0.0; 6], 0), "increase"),
            (one_channel(&[0.0, 1.0], &[0.0; 3], 0), "need 2 values"),
            (one_channel(&[0.0, f32::NAN], &[0.0; 6], 0), "not finite"),
            (one_channel(&[0.0, 1.0], &[0.0, 0.0, 0.0, f32::INFINITY, 0.0, 0.0], 0), "not finite"),
        ];
        for (file, want) in cases {
            let err = load_from_slice(&file, None, "bad.gltf").unwrap_err();
            let msg = err.to_string();
            assert!(msg.contains("bad.gltf") && msg.contains("\"cart\"") && msg.contains(want), "{msg}");
        }
        // A channel on a node that does not exist.
        let err = load_from_slice(&one_channel(&[0.0, 1.0], &[0.0; 6], 7), None, "dangling.gltf").unwrap_err();
        assert!(matches!(err, GltfError::Invalid { .. }) && err.to_string().contains("target node 7"), "{err}");
    }

    #[test]
    fn too_many_samples_are_refused() {
        let n = gait_runtime::subject::MAX_TRACK_SAMPLES + 1;
        let times: Vec<f32> = (0..n).map(|i| i as f32 * 1e-3).collect();
        let err = load_from_slice(&one_channel(&times, &vec![0.0; 3 * n], 0), None, "long.gltf").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("long.gltf") && msg.contains("limit"), "{msg}");

        // Two nodes sharing one channel of just over half the limit: the file's total counts.
        let n = gait_runtime::subject::MAX_TRACK_SAMPLES / 2 + 1;
        let mut b = Buf::default();
        let cube = b.cube(0.5);
        let t = b.floats("SCALAR", &(0..n).map(|i| i as f32 * 1e-3).collect::<Vec<_>>());
        let v = b.floats("VEC3", &vec![0.0; 3 * n]);
        let file = b.document(json!({
            "scenes": [{ "nodes": [0, 1] }],
            "nodes": [{ "name": "a", "mesh": 0 }, { "name": "b", "mesh": 0 }],
            "meshes": [cube],
            "animations": [{
                "channels": [{ "sampler": 0, "target": { "node": 0, "path": "translation" } }, { "sampler": 0, "target": { "node": 1, "path": "translation" } }],
                "samplers": [{ "input": t, "output": v }]
            }]
        }));
        let msg = load_from_slice(&file, None, "twice.gltf").unwrap_err().to_string();
        assert!(msg.contains("twice.gltf") && msg.contains("\"b\"") && msg.contains("in all"), "{msg}");
    }
}
