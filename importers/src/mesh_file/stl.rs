//! STL: ASCII (`solid … facet … endsolid`) through `stl_io`, binary (an 80-byte header, a
//! triangle count, 50 bytes a triangle) read here, because `stl_io` takes any file whose
//! header starts with "solid " for ASCII, and some exporters write binary headers that do.
//! The file is binary when its length is what its count declares. Triangles only, no
//! colour; vertices shared by bit-identical position.

use std::collections::HashMap;
use std::io::Cursor;

use glam::Vec3;

use super::{Parsed, Part, Reader};
use crate::MeshFileError;

/// Bytes of a binary STL's header and triangle count, and of one triangle.
const BINARY_HEADER: u64 = 84;
const BINARY_TRIANGLE: u64 = 50;

pub(super) fn read(bytes: &[u8], reader: &mut Reader<'_>) -> Result<Parsed, MeshFileError> {
    let ascii = bytes.starts_with(b"solid") && !binary_length_matches(bytes);
    let mut part = Part { name: reader.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(), color: [0.8, 0.8, 0.8, 1.0], ..Part::default() };
    let mut shared: HashMap<[u32; 3], u32> = HashMap::new();
    let mut add = |p: Vec3, part: &mut Part| {
        let next = part.positions.len() as u32;
        let index = *shared.entry(p.to_array().map(f32::to_bits)).or_insert(next);
        if index == next {
            part.positions.push(p);
        }
        part.indices.push(index);
    };
    if ascii {
        let mut cursor = Cursor::new(bytes);
        let triangles = stl_io::create_stl_reader(&mut cursor).map_err(|e| reader.invalid(e.to_string()))?;
        for triangle in triangles {
            let triangle = triangle.map_err(|e| reader.invalid(format!("facet {}: {e}", part.indices.len() / 3)))?;
            for v in triangle.vertices {
                add(Vec3::from(v.0), &mut part);
            }
        }
        // An ASCII facet takes some 90 bytes, so what was built is bounded by the file.
        reader.budget.add_mesh(reader.path, (part.indices.len() / 3) as u64)?;
    } else {
        // The declared count must match the length; checked (and charged) before any
        // triangle is read, so a header claiming billions allocates nothing.
        let count = binary_count(bytes).ok_or_else(|| reader.invalid("shorter than a binary STL's 84-byte header, and not ASCII (no \"solid\")"))?;
        let expected = BINARY_HEADER + BINARY_TRIANGLE * count;
        if bytes.len() as u64 != expected {
            return Err(reader.invalid(format!("its header counts {count} triangles ({expected} bytes) but the file has {} bytes", bytes.len())));
        }
        reader.budget.add_mesh(reader.path, count)?;
        for record in bytes[BINARY_HEADER as usize..].chunks_exact(BINARY_TRIANGLE as usize) {
            // 12 bytes of normal (recomputed from the winding), three vertices, 2 attribute bytes.
            let f = |at: usize| f32::from_le_bytes([record[at], record[at + 1], record[at + 2], record[at + 3]]);
            for corner in 0..3 {
                let at = 12 + 12 * corner;
                add(Vec3::new(f(at), f(at + 4), f(at + 8)), &mut part);
            }
        }
    }
    Ok(Parsed { parts: vec![part], ..Parsed::default() })
}

fn binary_count(bytes: &[u8]) -> Option<u64> {
    let count: [u8; 4] = bytes.get(80..84)?.try_into().ok()?;
    Some(u64::from(u32::from_le_bytes(count)))
}

/// Whether `bytes` has exactly the length its binary header declares (a binary file whose
/// 80-byte header happens to start with "solid", as some exporters write).
fn binary_length_matches(bytes: &[u8]) -> bool {
    binary_count(bytes).is_some_and(|n| bytes.len() as u64 == BINARY_HEADER + BINARY_TRIANGLE * n)
}
