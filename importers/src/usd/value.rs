//! Decoding composed USD attribute values ([`sdf::Value`]) into glam types, whatever
//! precision (half, float, double) the file authored.

use glam::{DQuat, DVec2, DVec3, DVec4};
use openusd::sdf::Value;
use openusd::usd::Prim;

/// True when `name` is a USD property name: identifiers (a letter or `_`, then letters,
/// digits or `_`) joined by `:` namespaces.
pub fn is_property_name(name: &str) -> bool {
    !name.is_empty()
        && name.split(':').all(|segment| {
            let mut chars = segment.chars();
            matches!(chars.next(), Some(c) if c.is_alphabetic() || c == '_') && chars.all(|c| c.is_alphanumeric() || c == '_')
        })
}

/// The composed default-time value of `prim.name`, or `None` when unauthored or blocked,
/// or when `name` is no property name (file data such as `xformOpOrder` entries name
/// properties; openusd's path walk never ends on some malformed ones, a fuzz finding).
/// Time samples are not consulted: USD's default time code reads the default value.
pub fn attr(prim: &Prim, name: &str) -> Option<Value> {
    if !is_property_name(name) {
        return None;
    }
    match prim.attribute(name).get::<Value>() {
        Ok(Some(Value::ValueBlock)) | Ok(None) | Err(_) => None,
        Ok(Some(v)) => Some(v),
    }
}

/// A scalar as f64 (float, double, half or an integer).
pub fn scalar(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(f64::from(*x)),
        Value::Double(x) => Some(*x),
        Value::Half(x) => Some(f64::from(x.to_f32())),
        Value::Int(x) => Some(f64::from(*x)),
        Value::Int64(x) => Some(*x as f64),
        Value::Uint(x) => Some(f64::from(*x)),
        _ => None,
    }
}

/// A 3-vector of any precision.
pub fn vec3(v: &Value) -> Option<DVec3> {
    match v {
        Value::Vec3f(p) => Some(DVec3::new(p.x.into(), p.y.into(), p.z.into())),
        Value::Vec3d(p) => Some(DVec3::new(p.x, p.y, p.z)),
        Value::Vec3h(p) => Some(DVec3::new(p.x.to_f32().into(), p.y.to_f32().into(), p.z.to_f32().into())),
        Value::Vec3i(p) => Some(DVec3::new(p.x.into(), p.y.into(), p.z.into())),
        _ => None,
    }
}

/// An array of 3-vectors of any precision.
pub fn vec3_array(v: &Value) -> Option<Vec<DVec3>> {
    match v {
        Value::Vec3fVec(a) => Some(a.iter().map(|p| DVec3::new(p.x.into(), p.y.into(), p.z.into())).collect()),
        Value::Vec3dVec(a) => Some(a.iter().map(|p| DVec3::new(p.x, p.y, p.z)).collect()),
        Value::Vec3hVec(a) => Some(a.iter().map(|p| DVec3::new(p.x.to_f32().into(), p.y.to_f32().into(), p.z.to_f32().into())).collect()),
        _ => None,
    }
}

/// An array of 2-vectors of any precision.
pub fn vec2_array(v: &Value) -> Option<Vec<DVec2>> {
    match v {
        Value::Vec2fVec(a) => Some(a.iter().map(|p| DVec2::new(p.x.into(), p.y.into())).collect()),
        Value::Vec2dVec(a) => Some(a.iter().map(|p| DVec2::new(p.x, p.y)).collect()),
        Value::Vec2hVec(a) => Some(a.iter().map(|p| DVec2::new(p.x.to_f32().into(), p.y.to_f32().into())).collect()),
        _ => None,
    }
}

/// A 4-vector of any precision.
pub fn vec4(v: &Value) -> Option<DVec4> {
    match v {
        Value::Vec4f(p) => Some(DVec4::new(p.x.into(), p.y.into(), p.z.into(), p.w.into())),
        Value::Vec4d(p) => Some(DVec4::new(p.x, p.y, p.z, p.w)),
        Value::Vec4h(p) => Some(DVec4::new(p.x.to_f32().into(), p.y.to_f32().into(), p.z.to_f32().into(), p.w.to_f32().into())),
        _ => None,
    }
}

/// An array of scalars of any precision.
pub fn scalar_array(v: &Value) -> Option<Vec<f64>> {
    match v {
        Value::FloatVec(a) => Some(a.iter().map(|&x| f64::from(x)).collect()),
        Value::DoubleVec(a) => Some(a.clone()),
        Value::HalfVec(a) => Some(a.iter().map(|x| f64::from(x.to_f32())).collect()),
        _ => None,
    }
}

/// An array of integers (int, int64 or uint).
pub fn int_array(v: &Value) -> Option<Vec<i64>> {
    match v {
        Value::IntVec(a) => Some(a.iter().map(|&x| i64::from(x)).collect()),
        Value::Int64Vec(a) => Some(a.clone()),
        Value::UintVec(a) => Some(a.iter().map(|&x| i64::from(x)).collect()),
        _ => None,
    }
}

/// A quaternion of any precision (USD stores real part first).
pub fn quat(v: &Value) -> Option<DQuat> {
    match v {
        Value::Quatf(q) => Some(DQuat::from_xyzw(q.x.into(), q.y.into(), q.z.into(), q.w.into())),
        Value::Quatd(q) => Some(DQuat::from_xyzw(q.x, q.y, q.z, q.w)),
        Value::Quath(q) => Some(DQuat::from_xyzw(q.x.to_f32().into(), q.y.to_f32().into(), q.z.to_f32().into(), q.w.to_f32().into())),
        _ => None,
    }
}

/// An array of quaternions of any precision.
pub fn quat_array(v: &Value) -> Option<Vec<DQuat>> {
    match v {
        Value::QuatfVec(a) => Some(a.iter().map(|q| DQuat::from_xyzw(q.x.into(), q.y.into(), q.z.into(), q.w.into())).collect()),
        Value::QuatdVec(a) => Some(a.iter().map(|q| DQuat::from_xyzw(q.x, q.y, q.z, q.w)).collect()),
        Value::QuathVec(a) => Some(a.iter().map(|q| DQuat::from_xyzw(q.x.to_f32().into(), q.y.to_f32().into(), q.z.to_f32().into(), q.w.to_f32().into())).collect()),
        _ => None,
    }
}

/// A token or string value.
pub fn token(v: &Value) -> Option<String> {
    match v {
        Value::Token(t) => Some(t.as_str().to_string()),
        Value::String(s) => Some(s.clone()),
        _ => None,
    }
}

/// A token array (xformOpOrder).
pub fn token_array(v: &Value) -> Option<Vec<String>> {
    match v {
        Value::TokenVec(a) => Some(a.iter().map(|t| t.as_str().to_string()).collect()),
        Value::StringVec(a) => Some(a.clone()),
        _ => None,
    }
}

/// A boolean.
pub fn boolean(v: &Value) -> Option<bool> {
    match v {
        Value::Bool(b) => Some(*b),
        Value::Int(i) => Some(*i != 0),
        _ => None,
    }
}

/// The composed `interpolation` metadata of a primvar (USD's fallback is "constant").
pub fn interpolation(prim: &Prim, name: &str) -> String {
    match prim.attribute(name).get_metadata::<Value>("interpolation") {
        Ok(Some(v)) => token(&v).unwrap_or_else(|| "constant".into()),
        _ => "constant".into(),
    }
}
