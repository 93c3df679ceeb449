//! `tour.json`: the versioned JSON document of a tour (schema in docs/tours.md).

use serde_json::json;

use crate::env::EnvConfig;
use crate::plan::Tour;
use crate::domain::CameraDomain;

/// The `format` field of a tour document.
pub const TOUR_FORMAT: &str = "gait.tour";
/// The `version` field; bumped when a field changes meaning or disappears (new fields
/// may appear without a bump).
pub const TOUR_FORMAT_VERSION: u32 = 1;

/// The camera domain as JSON: its `kind` (`box` or `orbit`), the box enclosing it (`min`,
/// `max`, meters) and, for an orbit, the shell's parameters.
pub fn domain_json(domain: &CameraDomain) -> serde_json::Value {
    let b = domain.bounds();
    let mut v = json!({ "kind": match domain { CameraDomain::Box(_) => "box", CameraDomain::Orbit(_) => "orbit" }, "min": b.min.to_array(), "max": b.max.to_array() });
    if let CameraDomain::Orbit(o) = domain {
        v["orbit"] = json!(o);
    }
    v
}

/// The tour document: format and version, the scene (as given, its fingerprint and the
/// camera domain in meters), the units, the environment settings it was planned with,
/// and the [`Tour`] itself (keyframes with scores and reward parts, dense frames with
/// their times).
pub fn tour_document(scene_spec: &str, fingerprint: &str, domain: &CameraDomain, config: &EnvConfig, tour: &Tour) -> serde_json::Value {
    let times: Vec<f32> = (0..tour.frames.len()).map(|i| tour.frame_time(i)).collect();
    json!({
        "format": TOUR_FORMAT,
        "version": TOUR_FORMAT_VERSION,
        "scene": { "spec": scene_spec, "fingerprint": fingerprint, "camera_domain": domain_json(domain) },
        "units": {
            "position": "m",
            "angles": "rad",
            "time": "s",
            "world": "right-handed, +Y up; yaw 0 looks along -Z, yaw > 0 turns left; pitch > 0 looks up",
            "normalized": match domain {
                CameraDomain::Box(_) => "position: camera domain to [-1, 1]; yaw / pi; pitch / (pi / 2)",
                CameraDomain::Orbit(_) => "orbit: [truck, elevation, distance, yaw / pi, tilt], each in [-1, 1]",
            }
        },
        "env": config,
        "frame_times": times,
        "tour": tour,
    })
}
