//! COLLADA (`.dae`, 1.4 and 1.5): a small reader of the subset robot descriptions and
//! interchange tools write, over `roxmltree` (no COLLADA crate is maintained). Read:
//!
//! - `<asset>`'s `<unit meter>` and `<up_axis>` (`Y_UP`, `Z_UP`; `X_UP` is read as
//!   `Y_UP` with a warning), which give the [`SourceFrame`];
//! - the visual scene's node tree with `<matrix>`, `<translate>`, `<rotate>` and `<scale>`
//!   in document order, and `<instance_geometry>` (and `<instance_node>`) in it; without a
//!   scene, every geometry once, untransformed;
//! - `<mesh>` `<triangles>`, `<polylist>` and `<polygons>` primitives (fan-triangulated)
//!   with their `VERTEX` positions and first `TEXCOORD` set;
//! - each primitive's material, bound by `<instance_material>`: the effect's diffuse
//!   `<color>`, or its `<texture>` through sampler, surface and image to a file.
//!
//! Lines, splines, skins, morphs, animation, lights and cameras are skipped.

use std::collections::HashMap;

use glam::{Mat4, Vec2, Vec3};
use gait_runtime::{SourceFrame, UpAxis};
use roxmltree::{Document, Node};

use super::{fan, Parsed, Part, Reader};
use crate::MeshFileError;

type Result<T> = std::result::Result<T, MeshFileError>;

/// A material as a primitive draws it: linear RGBA and an image file, if any.
#[derive(Clone, Debug)]
struct Look {
    color: [f32; 4],
    texture: Option<String>,
}

/// The largest `<input offset>` read.
const MAX_INPUT_OFFSET: usize = 255;

const DEFAULT_LOOK: Look = Look { color: [0.8, 0.8, 0.8, 1.0], texture: None };

/// Every element of the document by its `id`, for `#id` references.
struct Collada<'a, 'input> {
    ids: HashMap<&'a str, Node<'a, 'input>>,
}

fn children<'a, 'i>(node: Node<'a, 'i>, name: &'static str) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(move |c| c.has_tag_name(name))
}

fn child<'a, 'i>(node: Node<'a, 'i>, name: &'static str) -> Option<Node<'a, 'i>> {
    children(node, name).next()
}

fn descendant<'a, 'i>(node: Node<'a, 'i>, name: &'static str) -> Option<Node<'a, 'i>> {
    node.descendants().find(|c| c.has_tag_name(name))
}

fn numbers<T: std::str::FromStr>(node: Node<'_, '_>) -> std::result::Result<Vec<T>, String> {
    node.text().unwrap_or("").split_ascii_whitespace().map(|t| t.parse::<T>().map_err(|_| format!("<{}>: {t:?} is not a number", node.tag_name().name()))).collect()
}

impl<'a, 'i> Collada<'a, 'i> {
    /// The element a `#id` (or bare id) reference names.
    fn get(&self, reference: &str) -> Option<Node<'a, 'i>> {
        self.ids.get(reference.strip_prefix('#').unwrap_or(reference)).copied()
    }
}

pub(super) fn read(bytes: &[u8], reader: &mut Reader<'_>) -> Result<Parsed> {
    let text = std::str::from_utf8(bytes).map_err(|e| reader.invalid(format!("not UTF-8: {e}")))?;
    // No DTD (so no entity expansion), and no more nodes than bytes could describe.
    let options = roxmltree::ParsingOptions { allow_dtd: false, nodes_limit: u32::try_from(bytes.len() / 2).unwrap_or(u32::MAX).max(64), ..roxmltree::ParsingOptions::default() };
    let doc = Document::parse_with_options(text, options).map_err(|e| reader.invalid(e.to_string()))?;
    let root = doc.root_element();
    if !root.has_tag_name("COLLADA") {
        return Err(reader.invalid(format!("the root element is <{}>, not <COLLADA>", root.tag_name().name())));
    }
    let ids = doc.descendants().filter_map(|n| n.attribute("id").map(|id| (id, n))).collect();
    let dae = Collada { ids };
    let mut parsed = Parsed::default();
    // Without <asset>, COLLADA's defaults: meters, +Y up.
    parsed.frame = Some(match child(root, "asset") {
        Some(asset) => frame(asset, &mut parsed.warnings),
        None => SourceFrame::WORLD,
    });
    let scene = child(root, "scene").and_then(|s| child(s, "instance_visual_scene")).and_then(|i| i.attribute("url")).and_then(|u| dae.get(u));
    let scene = scene.or_else(|| descendant(root, "visual_scene"));
    match scene {
        Some(scene) => {
            for node in children(scene, "node") {
                walk(&dae, node, Mat4::IDENTITY, 0, reader, &mut parsed)?;
            }
        }
        None => {
            for geometry in root.descendants().filter(|n| n.has_tag_name("geometry")) {
                geometry_parts(&dae, geometry, Mat4::IDENTITY, &HashMap::new(), reader, &mut parsed)?;
            }
        }
    }
    Ok(parsed)
}

/// The frame `<asset>` declares: `<unit meter>` (default 1) and `<up_axis>` (default Y).
fn frame(asset: Node<'_, '_>, warnings: &mut Vec<String>) -> SourceFrame {
    let meters = child(asset, "unit").and_then(|u| u.attribute("meter")).and_then(|m| m.trim().parse::<f64>().ok()).filter(|m| m.is_finite() && *m > 0.0).unwrap_or(1.0);
    let up = match child(asset, "up_axis").and_then(|u| u.text()).map(str::trim) {
        Some("Z_UP") => UpAxis::Z,
        Some("X_UP") => {
            warnings.push("up_axis X_UP is read as Y_UP".into());
            UpAxis::Y
        }
        _ => UpAxis::Y,
    };
    SourceFrame { up_axis: up, meters_per_unit: meters }
}

/// `node`'s transform elements, in document order.
fn local_transform(node: Node<'_, '_>, reader: &Reader<'_>) -> Result<Mat4> {
    let mut m = Mat4::IDENTITY;
    for t in node.children().filter(Node::is_element) {
        let values = || numbers::<f32>(t).map_err(|e| reader.invalid(e));
        let step = match t.tag_name().name() {
            "matrix" => {
                let v = values()?;
                let a: [f32; 16] = v.try_into().map_err(|_| reader.invalid("<matrix> needs 16 numbers"))?;
                // COLLADA writes matrices row by row.
                Mat4::from_cols_array(&a).transpose()
            }
            "translate" => match values()?[..] {
                [x, y, z] => Mat4::from_translation(Vec3::new(x, y, z)),
                _ => return Err(reader.invalid("<translate> needs 3 numbers")),
            },
            "scale" => match values()?[..] {
                [x, y, z] => Mat4::from_scale(Vec3::new(x, y, z)),
                _ => return Err(reader.invalid("<scale> needs 3 numbers")),
            },
            "rotate" => match values()?[..] {
                [x, y, z, degrees] => Mat4::from_axis_angle(Vec3::new(x, y, z).try_normalize().unwrap_or(Vec3::Z), degrees.to_radians()),
                _ => return Err(reader.invalid("<rotate> needs 4 numbers")),
            },
            _ => continue,
        };
        m *= step;
    }
    Ok(m)
}

fn walk(dae: &Collada<'_, '_>, node: Node<'_, '_>, parent: Mat4, depth: usize, reader: &mut Reader<'_>, parsed: &mut Parsed) -> Result<()> {
    reader.budget.check_depth(reader.path, depth)?;
    let world = parent * local_transform(node, reader)?;
    for item in node.children().filter(Node::is_element) {
        match item.tag_name().name() {
            "node" => walk(dae, item, world, depth + 1, reader, parsed)?,
            "instance_node" => {
                if let Some(target) = item.attribute("url").and_then(|u| dae.get(u)) {
                    // Counted as an instance, so nodes that instance each other twice a
                    // level stop at max_instances rather than after 2^depth walks.
                    reader.budget.add_mesh(reader.path, 0)?;
                    walk(dae, target, world, depth + 1, reader, parsed)?;
                }
            }
            "instance_geometry" => {
                let Some(geometry) = item.attribute("url").and_then(|u| dae.get(u)) else {
                    parsed.warnings.push(format!("instance_geometry {:?} names no geometry", item.attribute("url").unwrap_or("")));
                    continue;
                };
                let mut bound = HashMap::new();
                for m in item.descendants().filter(|n| n.has_tag_name("instance_material")) {
                    if let (Some(symbol), Some(target)) = (m.attribute("symbol"), m.attribute("target")) {
                        bound.insert(symbol.to_string(), look(dae, target));
                    }
                }
                geometry_parts(dae, geometry, world, &bound, reader, parsed)?;
            }
            _ => {}
        }
    }
    Ok(())
}

/// The look of material `reference`: its effect's diffuse colour or texture.
fn look(dae: &Collada<'_, '_>, reference: &str) -> Look {
    let effect = dae.get(reference).and_then(|m| child(m, "instance_effect")).and_then(|e| e.attribute("url")).and_then(|u| dae.get(u));
    let Some(diffuse) = effect.and_then(|e| descendant(e, "diffuse")) else { return DEFAULT_LOOK };
    if let Some(color) = child(diffuse, "color") {
        if let Ok(v) = numbers::<f32>(color) {
            if let [r, g, b, ref rest @ ..] = v[..] {
                let a = rest.first().copied().unwrap_or(1.0);
                return Look { color: [r, g, b, a].map(|c| c.clamp(0.0, 1.0)), texture: None };
            }
        }
    }
    let texture = child(diffuse, "texture").and_then(|t| t.attribute("texture")).and_then(|sampler| image_file(dae, effect?, sampler));
    Look { color: if texture.is_some() { [1.0; 4] } else { DEFAULT_LOOK.color }, texture }
}

/// The image file a `<texture texture="…">` names: through the effect's sampler and
/// surface `<newparam>`s to an `<image>`, or an image id directly (as some exporters write).
fn image_file(dae: &Collada<'_, '_>, effect: Node<'_, '_>, sampler: &str) -> Option<String> {
    let param = |sid: &str| effect.descendants().find(|n| n.has_tag_name("newparam") && n.attribute("sid") == Some(sid));
    let mut image_id = sampler.to_string();
    if let Some(p) = param(sampler) {
        let source = descendant(p, "source").and_then(|s| s.text()).map(str::trim);
        let direct = descendant(p, "instance_image").and_then(|i| i.attribute("url")).map(str::to_string);
        image_id = match (direct, source.and_then(param)) {
            (Some(url), _) => url,
            (None, Some(surface)) => descendant(surface, "init_from").and_then(|i| i.text()).map(str::trim)?.to_string(),
            (None, None) => source?.to_string(),
        };
    }
    let image = dae.get(&image_id)?;
    let init = child(image, "init_from")?;
    // COLLADA 1.5 wraps the file in <ref>.
    let file = child(init, "ref").and_then(|r| r.text()).or(init.text())?.trim();
    let file = file.strip_prefix("file://").unwrap_or(file);
    (!file.is_empty()).then(|| percent_decode(file))
}

/// `%20` and the like decoded (COLLADA's file names are URIs).
fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The floats of `<source>` `reference` as `stride`-wide tuples, first `width` of each.
fn source_values(dae: &Collada<'_, '_>, reference: &str, width: usize, reader: &Reader<'_>) -> Result<Vec<f32>> {
    let source = dae.get(reference).ok_or_else(|| reader.invalid(format!("source {reference:?} does not exist")))?;
    // A <vertices> element points on to the positions' <source>.
    let source = if source.has_tag_name("vertices") {
        let input = children(source, "input").find(|i| i.attribute("semantic") == Some("POSITION")).and_then(|i| i.attribute("source"));
        input.and_then(|u| dae.get(u)).ok_or_else(|| reader.invalid(format!("vertices {reference:?} have no POSITION source")))?
    } else {
        source
    };
    let array = child(source, "float_array").ok_or_else(|| reader.invalid(format!("source {reference:?} has no <float_array>")))?;
    let values = numbers::<f32>(array).map_err(|e| reader.invalid(e))?;
    let stride = descendant(source, "accessor").and_then(|a| a.attribute("stride")).and_then(|s| s.parse::<usize>().ok()).unwrap_or(width).max(width);
    Ok(values.chunks_exact(stride).flat_map(|c| c[..width].iter().copied()).collect())
}

/// The parts of `geometry`'s mesh primitives, placed by `world`.
fn geometry_parts(dae: &Collada<'_, '_>, geometry: Node<'_, '_>, world: Mat4, bound: &HashMap<String, Look>, reader: &mut Reader<'_>, parsed: &mut Parsed) -> Result<()> {
    let Some(mesh) = child(geometry, "mesh") else { return Ok(()) };
    let name = geometry.attribute("name").or(geometry.attribute("id")).unwrap_or("geometry");
    for primitive in mesh.children().filter(|c| matches!(c.tag_name().name(), "triangles" | "polylist" | "polygons")) {
        let inputs: Vec<Node> = children(primitive, "input").collect();
        let offset = |i: &Node| i.attribute("offset").and_then(|o| o.parse::<usize>().ok()).unwrap_or(0);
        // Offsets number a primitive's inputs; no file has more than a few.
        if let Some(i) = inputs.iter().find(|&i| offset(i) > MAX_INPUT_OFFSET) {
            return Err(reader.invalid(format!("{name}: input offset {} is past {MAX_INPUT_OFFSET}", offset(i))));
        }
        let stride = inputs.iter().map(|i| offset(i) + 1).max().unwrap_or(1);
        let vertex = inputs.iter().find(|i| i.attribute("semantic") == Some("VERTEX")).ok_or_else(|| reader.invalid(format!("{name}: a primitive without a VERTEX input")))?;
        let texcoord = inputs.iter().filter(|i| i.attribute("semantic") == Some("TEXCOORD")).min_by_key(|i| i.attribute("set").and_then(|s| s.parse::<u32>().ok()).unwrap_or(0));
        let declared = primitive.attribute("count").and_then(|c| c.parse::<u64>().ok()).unwrap_or(0);
        reader.budget.add_mesh(reader.path, declared)?;
        let positions_src = source_values(dae, vertex.attribute("source").unwrap_or(""), 3, reader)?;
        let uv_src = match texcoord {
            Some(t) => source_values(dae, t.attribute("source").unwrap_or(""), 2, reader)?,
            None => Vec::new(),
        };
        // Polygons as index lists into the primitive's <p> streams.
        let mut polygons: Vec<(Vec<u32>, u32)> = Vec::new();
        match primitive.tag_name().name() {
            "polygons" => {
                for p in children(primitive, "p") {
                    let idx = numbers::<u32>(p).map_err(|e| reader.invalid(format!("{name}: {e}")))?;
                    let n = (idx.len() / stride) as u32;
                    polygons.push((idx, n));
                }
            }
            kind => {
                let idx = match child(primitive, "p") {
                    Some(p) => numbers::<u32>(p).map_err(|e| reader.invalid(format!("{name}: {e}")))?,
                    None => Vec::new(),
                };
                let counts: Vec<u32> = if kind == "polylist" {
                    child(primitive, "vcount").map(numbers::<u32>).transpose().map_err(|e| reader.invalid(format!("{name}: {e}")))?.unwrap_or_default()
                } else {
                    vec![3; idx.len() / (3 * stride)]
                };
                let corners: u64 = counts.iter().map(|&c| u64::from(c)).sum();
                if corners.saturating_mul(stride as u64) > idx.len() as u64 {
                    return Err(reader.invalid(format!("{name}: <p> holds {} indices, its faces need {}", idx.len(), corners * stride as u64)));
                }
                let mut at = 0usize;
                for c in counts {
                    let len = c as usize * stride;
                    polygons.push((idx[at..at + len].to_vec(), c));
                    at += len;
                }
            }
        }
        let charged: u64 = polygons.iter().map(|(_, n)| u64::from(n.saturating_sub(2))).sum();
        if charged > declared {
            reader.budget.add_mesh(reader.path, charged - declared)?;
        }
        let look = primitive.attribute("material").and_then(|m| bound.get(m)).cloned().unwrap_or(DEFAULT_LOOK);
        let mut part = Part { name: name.to_string(), color: look.color, texture: look.texture, ..Part::default() };
        let mut corners: HashMap<(u32, u32), u32> = HashMap::new();
        let (v_off, t_off) = (offset(vertex), texcoord.map(offset));
        for (idx, n) in polygons {
            let mut fan_corners = Vec::with_capacity(n as usize);
            for k in 0..n as usize {
                let pi = idx[k * stride + v_off];
                let ti = t_off.map_or(0, |o| idx[k * stride + o]);
                let p = positions_src.get(3 * pi as usize..3 * pi as usize + 3).ok_or_else(|| reader.invalid(format!("{name}: position {pi} does not exist")))?;
                let next = part.positions.len() as u32;
                let index = *corners.entry((pi, ti)).or_insert(next);
                if index == next {
                    part.positions.push(world.transform_point3(Vec3::new(p[0], p[1], p[2])));
                    if t_off.is_some() {
                        let t = uv_src.get(2 * ti as usize..2 * ti as usize + 2).unwrap_or(&[0.0, 0.0][..]);
                        // COLLADA's t runs up from the image's bottom row.
                        part.uvs.push(Vec2::new(t[0], 1.0 - t[1]));
                    }
                }
                fan_corners.push(index);
            }
            let start = part.indices.len();
            fan(0, n, &mut part.indices);
            for i in &mut part.indices[start..] {
                *i = fan_corners[*i as usize];
            }
        }
        // A mirroring node transform turns the winding over.
        if world.determinant() < 0.0 {
            for t in part.indices.chunks_exact_mut(3) {
                t.swap(1, 2);
            }
        }
        parsed.parts.push(part);
    }
    Ok(())
}
