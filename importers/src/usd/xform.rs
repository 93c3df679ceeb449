//! UsdGeom.Xformable: a prim's local transform from its `xformOpOrder`.
//!
//! USD composes ops in row-vector form, `p' = p · op_n · … · op_1`; in glam's column-vector
//! form the local matrix is `op_1 · op_2 · … · op_n` (the last op listed acts first).

use glam::{DMat3, DMat4, DQuat, DVec3};
use openusd::sdf::Value;
use openusd::usd::Prim;

use super::value;

/// A prim's local transform and whether it discards its parents' (`!resetXformStack!`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalXform {
    /// Local-to-parent matrix in stage units (column vectors).
    pub matrix: DMat4,
    /// True when `!resetXformStack!` is the first entry of `xformOpOrder`.
    pub resets_stack: bool,
}

/// The local transform of `prim` (identity when it has no `xformOpOrder`). Ops that
/// cannot be read are reported in `warnings` and treated as identity.
pub fn local_xform(prim: &Prim, warnings: &mut Vec<String>) -> LocalXform {
    let mut out = LocalXform { matrix: DMat4::IDENTITY, resets_stack: false };
    let Some(order) = value::attr(prim, "xformOpOrder").as_ref().and_then(value::token_array) else {
        return out;
    };
    for entry in order {
        if entry == "!resetXformStack!" {
            // Only its position at the front matters; ops before it are discarded as USD does.
            out.matrix = DMat4::IDENTITY;
            out.resets_stack = true;
            continue;
        }
        let (inverse, name) = match entry.strip_prefix("!invert!") {
            Some(rest) => (true, rest),
            None => (false, entry.as_str()),
        };
        // Checked before openusd is asked about it (docs/architecture.md § Hardening).
        if !value::is_property_name(name) {
            warnings.push(format!("{}: xform op {entry:?} is not a property name; treated as identity", prim.path().as_str()));
            continue;
        }
        match op_matrix(prim, name) {
            Some(m) => {
                let m = if inverse { m.inverse() } else { m };
                out.matrix *= m;
            }
            // USD reads the default time code: an op with time samples but no default value
            // has no value there and contributes identity (pxr's XformCache does the same).
            None if prim.attribute(name).num_time_samples().unwrap_or(0) > 0 && value::attr(prim, name).is_none() => {
                warnings.push(format!("{}: xform op {entry} has only time samples; identity at the default time code", prim.path().as_str()))
            }
            None => warnings.push(format!("{}: xform op {entry} could not be read; treated as identity", prim.path().as_str())),
        }
    }
    out
}

/// The matrix of one op attribute, e.g. `xformOp:rotateXYZ:spin`.
fn op_matrix(prim: &Prim, name: &str) -> Option<DMat4> {
    let kind = name.strip_prefix("xformOp:")?.split(':').next()?;
    let v = value::attr(prim, name)?;
    let deg = |v: &Value| value::scalar(v).map(f64::to_radians);
    let m = match kind {
        "translate" => DMat4::from_translation(value::vec3(&v)?),
        "scale" => DMat4::from_scale(value::vec3(&v)?),
        "rotateX" => DMat4::from_rotation_x(deg(&v)?),
        "rotateY" => DMat4::from_rotation_y(deg(&v)?),
        "rotateZ" => DMat4::from_rotation_z(deg(&v)?),
        "orient" => DMat4::from_quat(value::quat(&v)?.normalize()),
        "transform" => matrix4(&v)?,
        k if k.starts_with("rotate") && k.len() == 9 => {
            let angles = value::vec3(&v)? * std::f64::consts::PI / 180.0;
            DMat4::from_mat3(euler(&k[6..], angles)?)
        }
        _ => return None,
    };
    Some(m)
}

/// `rotateABC`: rotate about A first, then B, then C (angles in radians, by axis x, y, z).
fn euler(axes: &str, angles: DVec3) -> Option<DMat3> {
    let mut m = DMat3::IDENTITY;
    for axis in axes.chars() {
        let r = match axis {
            'X' => DMat3::from_rotation_x(angles.x),
            'Y' => DMat3::from_rotation_y(angles.y),
            'Z' => DMat3::from_rotation_z(angles.z),
            _ => return None,
        };
        m = r * m;
    }
    Some(m)
}

/// A USD `matrix4d` (row-major, row vectors, translation in the last row) as a glam
/// column-vector matrix: the row-major array of M is the column-major array of Mᵀ.
pub fn matrix4(v: &Value) -> Option<DMat4> {
    match v {
        Value::Matrix4d(m) => Some(DMat4::from_cols_array(&m.0)),
        _ => None,
    }
}

/// A rotation-translation-scale instance transform (PointInstancer): scale, then
/// orientation, then translation.
pub fn instance_matrix(position: DVec3, orientation: DQuat, scale: DVec3) -> DMat4 {
    DMat4::from_scale_rotation_translation(scale, orientation.normalize(), position)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_order_applies_first_axis_first() {
        let a = DVec3::new(90f64.to_radians(), 90f64.to_radians(), 0.0);
        // X then Y: +Y -> +Z (about X) -> +X... rotating +Z by 90 deg about Y gives +X.
        let p = euler("XYZ", a).unwrap() * DVec3::Y;
        assert!((p - DVec3::X).length() < 1e-12, "{p:?}");
        let q = euler("YXZ", a).unwrap() * DVec3::Y;
        assert!((q - DVec3::Z).length() < 1e-12, "{q:?}");
    }
}
