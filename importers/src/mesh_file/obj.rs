//! Wavefront OBJ through `tobj`, with the MTL files its `mtllib` lines name (read under
//! the asset root): one part per object/group and material, polygons fan-triangulated,
//! `Kd` as the linear base colour (as Blender reads it), `d` as its alpha, `map_Kd` as the
//! base-colour texture (relative to the MTL file). Points and lines are skipped.

use std::cell::RefCell;
use std::io::Cursor;
use std::path::Path;

use glam::{Vec2, Vec3};

use super::{Parsed, Part, Reader};
use crate::{AssetError, MeshFileError};

pub(super) fn read(bytes: &[u8], reader: &mut Reader<'_>) -> Result<Parsed, MeshFileError> {
    // Charged before tobj builds anything: a face of n corners is n - 2 triangles.
    reader.budget.add_mesh(reader.path, face_triangles(bytes))?;
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true, ..tobj::LoadOptions::default() };
    let refused: RefCell<Option<AssetError>> = RefCell::new(None);
    let warnings: RefCell<Vec<String>> = RefCell::new(Vec::new());
    let shared = &*reader;
    let load_mtl = |name: &Path| -> tobj::MTLLoadResult {
        let named = name.to_string_lossy();
        match shared.read_named(&named) {
            Ok(mtl) => {
                let (mut materials, names) = tobj::load_mtl_buf(&mut Cursor::new(mtl)).inspect_err(|e| warnings.borrow_mut().push(format!("material library {named:?}: {e}")))?;
                // Texture names are relative to the MTL file's folder.
                let folder = Path::new(&*named).parent().unwrap_or(Path::new(""));
                for m in &mut materials {
                    m.diffuse_texture = m.diffuse_texture.take().map(|t| folder.join(map_file(&t)).to_string_lossy().into_owned());
                }
                Ok((materials, names))
            }
            Err(e @ AssetError::OutsideRoot { .. }) => {
                refused.borrow_mut().get_or_insert(e);
                Err(tobj::LoadError::OpenFileFailed)
            }
            Err(e) => {
                warnings.borrow_mut().push(format!("material library {named:?} not read: {e}"));
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    };
    let parsed = gait_runtime::panic::quietly(|| tobj::load_obj_buf(&mut Cursor::new(bytes), &options, load_mtl))
        .map_err(|p| reader.invalid(format!("the OBJ reader failed: {}", gait_runtime::panic::panic_message(p.as_ref()))))?;
    if let Some(e) = refused.into_inner() {
        return Err(e.into());
    }
    let (models, materials) = parsed.map_err(|e| reader.invalid(e.to_string()))?;
    let materials = materials.unwrap_or_default();
    let mut warnings = warnings.into_inner();
    let mut parts = Vec::with_capacity(models.len());
    for (i, model) in models.into_iter().enumerate() {
        if i > 0 {
            reader.budget.add_mesh(reader.path, 0)?;
        }
        let mesh = model.mesh;
        let positions: Vec<Vec3> = mesh.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])).collect();
        // OBJ's v runs up from the image's bottom row; textures here are top row first.
        let uvs: Vec<Vec2> = mesh.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], 1.0 - t[1])).collect();
        let uvs = if uvs.len() == positions.len() { uvs } else { Vec::new() };
        let material = mesh.material_id.and_then(|m| materials.get(m));
        if mesh.material_id.is_some() && material.is_none() {
            warnings.push(format!("{}: its material is not in any material library read", model.name));
        }
        let [r, g, b] = material.and_then(|m| m.diffuse).unwrap_or([0.8, 0.8, 0.8]);
        let alpha = material.and_then(|m| m.dissolve).unwrap_or(1.0);
        let name = match material {
            Some(m) if !m.name.is_empty() => format!("{} ({})", model.name, m.name),
            _ => model.name,
        };
        parts.push(Part { name, positions, uvs, indices: mesh.indices, color: [r, g, b, alpha].map(|c| c.clamp(0.0, 1.0)), texture: material.and_then(|m| m.diffuse_texture.clone()) });
    }
    Ok(Parsed { parts, frame: None, warnings })
}

/// The triangles an OBJ's face lines describe (`f a b c d` is two), counted before it
/// is parsed.
fn face_triangles(bytes: &[u8]) -> u64 {
    bytes
        .split(|&b| b == b'\n')
        .filter_map(|line| line.trim_ascii_start().strip_prefix(b"f"))
        .filter(|rest| rest.first().is_some_and(u8::is_ascii_whitespace))
        .map(|rest| (rest.split(u8::is_ascii_whitespace).filter(|t| !t.is_empty()).count() as u64).saturating_sub(2))
        .sum()
}

/// The file of a `map_Kd` value: the last word when options (`-s 1 1 1 file.png`) lead.
fn map_file(value: &str) -> &str {
    if value.starts_with('-') {
        value.split_whitespace().last().unwrap_or(value)
    } else {
        value
    }
}
