//! PLY through `ply-rs-bw` (the maintained fork of `ply-rs`, which has had no release
//! since 2020): ASCII and binary, `vertex` elements (`x y z`, optional `red green blue`
//! [`alpha`] colours and `s t` / `u v` texture coordinates), `face` elements
//! (`vertex_indices` or `vertex_index` lists, fan-triangulated). Vertex colours become
//! the mesh's base colour, their mean (PLY colours are sRGB-encoded bytes); other
//! elements are read past.

use std::io::{BufReader, Cursor};

use glam::{Vec2, Vec3};
use ply_rs_bw::parser::{Parser, Reader as PlyReader};
use ply_rs_bw::ply::{Property, PropertyAccess, PropertyAccessResult};

use super::{fan, srgb_to_linear, Parsed, Part, Reader};
use crate::MeshFileError;

/// A vertex's properties this reader uses.
#[derive(Default)]
struct Vertex {
    position: [f32; 3],
    /// RGB(A) as read: 0..=255 for integer types, 0..=1 for floats.
    color: [f32; 4],
    has_color: bool,
    uv: [f32; 2],
    has_uv: bool,
}

fn scalar(p: &Property) -> Option<f32> {
    Some(match *p {
        Property::Char(v) => f32::from(v),
        Property::UChar(v) => f32::from(v),
        Property::Short(v) => f32::from(v),
        Property::UShort(v) => f32::from(v),
        Property::Int(v) => v as f32,
        Property::UInt(v) => v as f32,
        Property::Float(v) => v,
        Property::Double(v) => v as f32,
        _ => return None,
    })
}

/// A colour channel in 0..=1: integer channels count to 255, float ones to 1.
fn channel(p: &Property) -> Option<f32> {
    let v = scalar(p)?;
    Some(if matches!(p, Property::Float(_) | Property::Double(_)) { v } else { v / 255.0 })
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Self { color: [1.0; 4], ..Self::default() }
    }

    fn set_property(&mut self, name: &str, p: Property) -> PropertyAccessResult {
        let slot = match name {
            "x" => &mut self.position[0],
            "y" => &mut self.position[1],
            "z" => &mut self.position[2],
            "s" | "u" | "texture_u" | "texture_s" => {
                self.has_uv = true;
                &mut self.uv[0]
            }
            "t" | "v" | "texture_v" | "texture_t" => &mut self.uv[1],
            "red" | "diffuse_red" | "r" => {
                self.has_color = true;
                return set(&mut self.color[0], channel(&p));
            }
            "green" | "diffuse_green" | "g" => return set(&mut self.color[1], channel(&p)),
            "blue" | "diffuse_blue" | "b" => return set(&mut self.color[2], channel(&p)),
            "alpha" | "a" => return set(&mut self.color[3], channel(&p)),
            _ => return PropertyAccessResult::Ignored,
        };
        set(slot, scalar(&p))
    }
}

fn set(slot: &mut f32, value: Option<f32>) -> PropertyAccessResult {
    match value {
        Some(v) => {
            *slot = v;
            PropertyAccessResult::Set
        }
        None => PropertyAccessResult::UnsupportedType,
    }
}

/// A face's corner indices.
#[derive(Default)]
struct Face {
    corners: Vec<u32>,
}

impl PropertyAccess for Face {
    fn new() -> Self {
        Self::default()
    }

    fn set_property(&mut self, name: &str, p: Property) -> PropertyAccessResult {
        if !matches!(name, "vertex_indices" | "vertex_index") {
            return PropertyAccessResult::Ignored;
        }
        match p.to_u32_list() {
            Some(list) => {
                self.corners = list;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::UnsupportedType,
        }
    }
}

/// An element read past.
struct Skipped;

impl PropertyAccess for Skipped {
    fn new() -> Self {
        Self
    }
}

pub(super) fn read(bytes: &[u8], reader: &mut Reader<'_>) -> Result<Parsed, MeshFileError> {
    let mut input = PlyReader::new(BufReader::new(Cursor::new(bytes)));
    let vertex_parser = Parser::<Vertex>::new();
    let header = vertex_parser.read_header(&mut input).map_err(|e| reader.invalid(format!("header: {e}")))?;
    // The header's counts are checked before any element is read: a face is at least one
    // triangle, and every element at least one byte of the file.
    let count = |name: &str| header.elements.get(name).map_or(0, |e| e.count as u64);
    reader.budget.add_mesh(reader.path, count("face"))?;
    if let Some(e) = header.elements.values().find(|e| e.count as u64 > bytes.len() as u64) {
        return Err(reader.invalid(format!("its header counts {} {} elements in a file of {} bytes", e.count, e.name, bytes.len())));
    }
    let (mut vertices, mut faces) = (Vec::new(), Vec::new());
    for element in header.elements.values() {
        let failed = |e: ply_rs_bw::parser::ParseError| reader.invalid(format!("element {}: {e}", element.name));
        match element.name.as_str() {
            "vertex" => vertices = vertex_parser.read_payload_for_element(&mut input, element, &header).map_err(failed)?,
            "face" => faces = Parser::<Face>::new().read_payload_for_element(&mut input, element, &header).map_err(failed)?,
            _ => drop(Parser::<Skipped>::new().read_payload_for_element(&mut input, element, &header).map_err(failed)?),
        }
    }
    let mut indices = Vec::new();
    for (i, face) in faces.iter().enumerate() {
        if let Some(&bad) = face.corners.iter().find(|&&c| c as usize >= vertices.len()) {
            return Err(reader.invalid(format!("face {i} names vertex {bad} of {}", vertices.len())));
        }
        // Corners are gathered in order, so the fan indexes the face's own list.
        let first = indices.len();
        fan(0, face.corners.len() as u32, &mut indices);
        for k in &mut indices[first..] {
            *k = face.corners[*k as usize];
        }
    }
    let positions: Vec<Vec3> = vertices.iter().map(|v| Vec3::from(v.position)).collect();
    // Texture coordinates run up from the bottom row, as in OBJ.
    let uvs = if vertices.iter().all(|v| v.has_uv) { vertices.iter().map(|v| Vec2::new(v.uv[0], 1.0 - v.uv[1])).collect() } else { Vec::new() };
    let colored: Vec<&Vertex> = vertices.iter().filter(|v| v.has_color).collect();
    let color = if colored.is_empty() {
        [0.8, 0.8, 0.8, 1.0]
    } else {
        let n = colored.len() as f32;
        let mean = |c: usize| colored.iter().map(|v| v.color[c].clamp(0.0, 1.0)).sum::<f32>() / n;
        [srgb_to_linear(mean(0)), srgb_to_linear(mean(1)), srgb_to_linear(mean(2)), mean(3)]
    };
    let mut warnings = Vec::new();
    let varied = colored.windows(2).any(|w| w[0].color.iter().zip(w[1].color).any(|(a, b)| (a - b).abs() > 0.05));
    if varied {
        warnings.push("vertex colours vary; the mesh is drawn in their mean colour".to_string());
    }
    let name = reader.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    Ok(Parsed { parts: vec![Part { name, positions, uvs, indices, color, texture: None }], frame: None, warnings })
}
