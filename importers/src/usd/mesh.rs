//! UsdGeom.Mesh: polygons fan-triangulated into world-space triangles. Subdivision surfaces
//! are taken as their control cage.

use glam::{DMat3, DMat4, DVec2, DVec3, Vec2, Vec3};
use openusd::usd::Prim;

use super::value;

/// Triangles of one mesh prim: one vertex per used face corner so that face-varying
/// normals and UVs survive. Positions and normals are in world space (meters, +Y up).
#[derive(Debug, Default)]
pub struct Triangles {
    /// World-space positions, meters.
    pub positions: Vec<Vec3>,
    /// World-space unit normals, or empty when the mesh authored none.
    pub normals: Vec<Vec3>,
    /// primvars:st, or empty.
    pub uvs: Vec<Vec2>,
    /// Counter-clockwise triangle list.
    pub indices: Vec<u32>,
}

/// A primvar expanded to one value per face corner.
struct CornerValues<T> {
    values: Vec<T>,
}

/// Reads `prim`'s mesh and fan-triangulates it with `world` (stage units already converted
/// to meters, +Y up). `charge` is given the triangle count before any triangle is built
/// and may refuse it. `Err` says why the mesh is malformed (it is then skipped) or that
/// `charge` refused it.
///
/// Every count is checked arithmetic (docs/architecture.md § Hardening): `int64` face
/// counts whose sum wraps would otherwise pass the corner check and make a "uniform"
/// primvar expand to terabytes.
pub fn triangulate(prim: &Prim, world: DMat4, mut charge: impl FnMut(u64) -> Result<(), ()>) -> Result<Triangles, String> {
    let points = value::attr(prim, "points").as_ref().and_then(value::vec3_array).unwrap_or_default();
    let counts = value::attr(prim, "faceVertexCounts").as_ref().and_then(value::int_array).unwrap_or_default();
    let indices = value::attr(prim, "faceVertexIndices").as_ref().and_then(value::int_array).unwrap_or_default();
    let holes = value::attr(prim, "holeIndices").as_ref().and_then(value::int_array).unwrap_or_default();
    let left_handed = value::attr(prim, "orientation").as_ref().and_then(value::token).as_deref() == Some("leftHanded");
    if points.is_empty() && prim.attribute("points").num_time_samples().unwrap_or(0) > 0 {
        return Err("points has only time samples, so no value at the default time code".into());
    }
    if let Some(bad) = counts.iter().find(|&&c| c < 0) {
        return Err(format!("faceVertexCounts holds the negative count {bad}"));
    }
    let corner_total = counts.iter().try_fold(0u64, |sum, &c| sum.checked_add(c as u64));
    if corner_total != Some(indices.len() as u64) {
        let total = corner_total.map_or("more than 2^64".to_string(), |t| t.to_string());
        return Err(format!("faceVertexCounts sum to {total} but there are {} faceVertexIndices", indices.len()));
    }
    // Each count is now at most the number of indices, so usize arithmetic below cannot
    // overflow.
    let holes: std::collections::HashSet<i64> = holes.into_iter().collect();
    let triangles: u64 = counts.iter().enumerate().filter(|&(f, &n)| n >= 3 && !holes.contains(&(f as i64))).map(|(_, &n)| n as u64 - 2).sum();
    if triangles.saturating_mul(3) > u64::from(u32::MAX) {
        return Err(format!("{triangles} triangles do not fit 32-bit indices"));
    }
    if let Some(bad) = indices.iter().find(|&&i| i < 0 || i as usize >= points.len()) {
        return Err(format!("faceVertexIndex {bad} is out of range for {} points", points.len()));
    }
    if charge(triangles).is_err() {
        return Err("over the load budget".into());
    }
    let flip = left_handed != (world.determinant() < 0.0);
    let normal_matrix = DMat3::from_mat4(world).inverse().transpose();
    let corners: Vec<usize> = indices.iter().map(|&i| i as usize).collect();
    // Counts as usize, each at most corners.len() (checked above).
    let counts: Vec<usize> = counts.iter().map(|&c| c as usize).collect();
    let normals = primvar_corners(prim, &["primvars:normals", "normals"], &counts, &corners, points.len(), value::vec3_array);
    let uvs = primvar_corners(prim, &["primvars:st", "primvars:st0", "primvars:UVMap"], &counts, &corners, points.len(), value::vec2_array);

    let mut out = Triangles::default();
    let mut offset = 0usize;
    for (face, &n) in counts.iter().enumerate() {
        if n >= 3 && !holes.contains(&(face as i64)) {
            let base = out.positions.len() as u32;
            for k in 0..n {
                let c = offset + k;
                // Projective like USD's GfMatrix4d::Transform, for matrices with a non-affine column.
                out.positions.push(world.project_point3(points[corners[c]]).as_vec3());
                if let Some(nv) = &normals {
                    let v = (normal_matrix * nv.values[c]).normalize_or_zero();
                    out.normals.push(v.as_vec3());
                }
                if let Some(uv) = &uvs {
                    let t: DVec2 = uv.values[c];
                    out.uvs.push(t.as_vec2());
                }
            }
            for i in 1..n - 1 {
                let (a, b, c) = (base, base + i as u32, base + i as u32 + 1);
                if flip {
                    out.indices.extend([a, c, b]);
                } else {
                    out.indices.extend([a, b, c]);
                }
            }
        }
        offset += n;
    }
    Ok(out)
}

/// The first authored primvar among `names`, expanded to one value per face corner by
/// its interpolation (constant, uniform, varying/vertex, faceVarying) and optional
/// `:indices`. `None` when none is authored or its length does not fit.
fn primvar_corners<T: Copy>(
    prim: &Prim,
    names: &[&str],
    counts: &[usize],
    corners: &[usize],
    point_count: usize,
    decode: fn(&openusd::sdf::Value) -> Option<Vec<T>>,
) -> Option<CornerValues<T>> {
    let (name, raw) = names.iter().find_map(|n| value::attr(prim, n).as_ref().and_then(decode).map(|v| (*n, v)))?;
    let data = match value::attr(prim, &format!("{name}:indices")).as_ref().and_then(value::int_array) {
        Some(ix) => ix.iter().map(|&i| usize::try_from(i).ok().and_then(|i| raw.get(i).copied())).collect::<Option<Vec<T>>>()?,
        None => raw,
    };
    let interp = value::interpolation(prim, name);
    let mut values = Vec::with_capacity(corners.len());
    match interp.as_str() {
        "constant" => values.resize(corners.len(), *data.first()?),
        "uniform" => {
            if data.len() != counts.len() {
                return None;
            }
            for (f, &n) in counts.iter().enumerate() {
                values.extend(std::iter::repeat_n(data[f], n));
            }
        }
        "faceVarying" => {
            if data.len() != corners.len() {
                return None;
            }
            values = data;
        }
        _ => {
            if data.len() < point_count {
                return None;
            }
            values.extend(corners.iter().map(|&p| data[p]));
        }
    }
    Some(CornerValues { values })
}

/// `primvars:displayColor` and `primvars:displayOpacity` reduced to one linear RGBA color
/// (their mean when not constant), or `None` when neither is authored.
pub fn display_color(prim: &Prim) -> Option<[f32; 4]> {
    let colors = value::attr(prim, "primvars:displayColor").as_ref().and_then(value::vec3_array);
    let opacity = value::attr(prim, "primvars:displayOpacity").as_ref().and_then(value::scalar_array);
    if colors.is_none() && opacity.is_none() {
        return None;
    }
    let rgb = colors
        .filter(|c| !c.is_empty())
        .map(|c| c.iter().copied().sum::<DVec3>() / c.len() as f64)
        .unwrap_or(DVec3::splat(0.5));
    let a = opacity.filter(|o| !o.is_empty()).map(|o| o.iter().sum::<f64>() / o.len() as f64).unwrap_or(1.0);
    Some([rgb.x as f32, rgb.y as f32, rgb.z as f32, a as f32])
}
