//! UsdGeom.Xformable: a prim's local transform from its `xformOpOrder`.
//!
//! USD composes ops in row-vector form, `p' = p · op_n · … · op_1`; in glam's column-vector
//! form the local matrix is `op_1 · op_2 · … · op_n` (the last op listed acts first).
//!
//! A prim whose translate, rotate, orient or transform ops hold time samples is animated
//! ([`sampled_times`]); [`SampledXform`] reads its transform at any time code.

use glam::{DMat3, DMat4, DQuat, DVec3};
use openusd::sdf::Value;
use openusd::usd::{AttributeQuery, Prim};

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

/// The ops of an animated prim, read once, for its local transform at many time codes
/// ([`SampledXform::at`]): a time-sampled op through an [`AttributeQuery`] (the stage's
/// interpolation between its samples, held outside them), any other op at its default.
pub struct SampledXform {
    /// `xformOpOrder` in order: `None` for `!resetXformStack!`.
    ops: Vec<Option<SampledOp>>,
}

struct SampledOp {
    /// The `xformOpOrder` entry, for warnings.
    entry: String,
    inverse: bool,
    /// The op kind (`translate`, `rotateXYZ`, `scale`, ...).
    kind: String,
    /// Time samples: their query; otherwise the default value (`None`: unauthored).
    source: OpSource,
}

enum OpSource {
    Sampled(AttributeQuery),
    Default(Option<Value>),
}

impl SampledXform {
    /// Reads `prim`'s `xformOpOrder` and each op's value source.
    pub fn new(prim: &Prim) -> Self {
        let Some(order) = value::attr(prim, "xformOpOrder").as_ref().and_then(value::token_array) else {
            return Self { ops: Vec::new() };
        };
        let mut ops = Vec::with_capacity(order.len());
        for entry in order {
            if entry == "!resetXformStack!" {
                ops.push(None);
                continue;
            }
            let (inverse, name) = match entry.strip_prefix("!invert!") {
                Some(rest) => (true, rest.to_string()),
                None => (false, entry.clone()),
            };
            if !value::is_property_name(&name) {
                continue;
            }
            let kind = op_kind(&name).unwrap_or("").to_string();
            let attr = prim.attribute(&name);
            let source = if attr.num_time_samples().unwrap_or(0) > 0 { OpSource::Sampled(attr.query()) } else { OpSource::Default(value::attr(prim, &name)) };
            ops.push(Some(SampledOp { entry, inverse, kind, source }));
        }
        Self { ops }
    }

    /// The local transform at time code `time`; time-sampled scale ops are held at
    /// `scale_time` (scale animation is not a rigid motion). Ops that cannot be read are
    /// named in `warnings` (with `path`, the prim's) and treated as identity.
    pub fn at(&self, path: &str, time: f64, scale_time: f64, warnings: &mut Vec<String>) -> LocalXform {
        let mut out = LocalXform { matrix: DMat4::IDENTITY, resets_stack: false };
        for op in &self.ops {
            let Some(op) = op else {
                out.matrix = DMat4::IDENTITY;
                out.resets_stack = true;
                continue;
            };
            let v = match &op.source {
                OpSource::Default(v) => v.clone(),
                OpSource::Sampled(q) => {
                    let t = if op.kind == "scale" { scale_time } else { time };
                    match q.get_at::<Value>(openusd::usd::TimeCode::new(t)) {
                        Ok(Some(Value::ValueBlock)) | Ok(None) | Err(_) => None,
                        Ok(Some(v)) => Some(v),
                    }
                }
            };
            match v.as_ref().and_then(|v| value_matrix(&op.kind, v)) {
                Some(m) => out.matrix *= if op.inverse { m.inverse() } else { m },
                None => warnings.push(format!("{path}: xform op {} could not be read at time code {time}; treated as identity", op.entry)),
            }
        }
        out
    }
}

/// The op kind of an op attribute name (`translate` for `xformOp:translate:pivot`).
fn op_kind(name: &str) -> Option<&str> {
    name.strip_prefix("xformOp:")?.split(':').next()
}

/// Op attribute names of `prim`'s `xformOpOrder` (`!invert!` stripped, the
/// `!resetXformStack!` marker and entries that are no property names left out).
fn op_names(prim: &Prim) -> Vec<String> {
    let Some(order) = value::attr(prim, "xformOpOrder").as_ref().and_then(value::token_array) else {
        return Vec::new();
    };
    order.iter().map(|e| e.strip_prefix("!invert!").unwrap_or(e)).filter(|n| *n != "!resetXformStack!" && value::is_property_name(n)).map(str::to_string).collect()
}

/// The time codes at which `prim`'s motion is authored: the sorted union of the sample
/// times of its time-sampled translate, rotate, orient and transform ops, or `None` when
/// none has samples. Time-sampled scale ops are named in `warnings` (held, not animated).
/// More than `max_samples` samples on one op or in the union, or a non-finite time
/// code, is an `Err` with the reason.
pub fn sampled_times(prim: &Prim, max_samples: usize, warnings: &mut Vec<String>) -> Result<Option<Vec<f64>>, String> {
    let mut times: Vec<f64> = Vec::new();
    let mut moving = false;
    for name in op_names(prim) {
        let attr = prim.attribute(&name);
        let n = attr.num_time_samples().unwrap_or(0);
        if n == 0 {
            continue;
        }
        if op_kind(&name) == Some("scale") {
            warnings.push(format!("{}: time-sampled {name} is not supported; held at the first sample of the motion", prim.path().as_str()));
            continue;
        }
        if n > max_samples {
            return Err(format!("{name} has {n} time samples, more than the limit of {max_samples}"));
        }
        moving = true;
        let sampled = attr.time_sample_times().map_err(|e| format!("{name}: time samples unreadable: {e}"))?;
        if let Some(t) = sampled.iter().find(|t| !t.is_finite()) {
            return Err(format!("{name} has a time sample at {t}, not a finite time code"));
        }
        times.extend(sampled);
        times.sort_by(f64::total_cmp);
        times.dedup();
        if times.len() > max_samples {
            return Err(format!("its ops have {} time samples, more than the limit of {max_samples}", times.len()));
        }
    }
    Ok(if moving && !times.is_empty() { Some(times) } else { None })
}

/// The matrix of one op attribute, e.g. `xformOp:rotateXYZ:spin`, at the default time.
fn op_matrix(prim: &Prim, name: &str) -> Option<DMat4> {
    value_matrix(op_kind(name)?, &value::attr(prim, name)?)
}

/// The matrix of an op of `kind` whose value is `v`.
fn value_matrix(kind: &str, v: &Value) -> Option<DMat4> {
    let deg = |v: &Value| value::scalar(v).map(f64::to_radians);
    let m = match kind {
        "translate" => DMat4::from_translation(value::vec3(v)?),
        "scale" => DMat4::from_scale(value::vec3(v)?),
        "rotateX" => DMat4::from_rotation_x(deg(v)?),
        "rotateY" => DMat4::from_rotation_y(deg(v)?),
        "rotateZ" => DMat4::from_rotation_z(deg(v)?),
        "orient" => DMat4::from_quat(value::quat(v)?.normalize()),
        "transform" => matrix4(v)?,
        k if k.starts_with("rotate") && k.len() == 9 => {
            let angles = value::vec3(v)? * std::f64::consts::PI / 180.0;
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
