//! Policies compiled into the runtime: trained with `gait-train` on a built-in scene
//! (`policies/` in the repository) and chosen by [`crate::PolicyChoice::Auto`] on that
//! scene, unless the host names another policy or asks for the planner.

use std::path::Path;
use std::sync::Arc;

use gait_runtime::policy::{parse_manifest, Policy, PolicyError};
use gait_runtime::reward::REWARD_VERSION;

/// One built-in policy: the scene it was trained on and its two files.
struct BundledPolicy {
    scene: &'static str,
    folder: &'static str,
    onnx: &'static [u8],
    manifest: &'static str,
}

const BUNDLED: &[BundledPolicy] = &[BundledPolicy {
    scene: "builtin:room",
    folder: "policies/builtin-room",
    onnx: include_bytes!("../../policies/builtin-room/policy.onnx"),
    manifest: include_str!("../../policies/builtin-room/policy.json"),
}];

/// A built-in policy with the label messages use (`built-in policy for builtin:room
/// (drqv2, 75000 training steps)`).
#[derive(Clone)]
pub struct BuiltinPolicy {
    /// The policy.
    pub policy: Arc<Policy>,
    /// What messages call it.
    pub label: String,
}

impl BundledPolicy {
    fn open(&self) -> Result<BuiltinPolicy, PolicyError> {
        let onnx = Path::new(self.folder).join("policy.onnx");
        let json = Path::new(self.folder).join("policy.json");
        let manifest = parse_manifest(self.manifest, &json)?;
        let label = format!("built-in policy for {} ({}, {} training steps)", self.scene, manifest.algorithm, manifest.training.steps);
        Ok(BuiltinPolicy { policy: Arc::new(Policy::from_bytes(self.onnx, self.manifest, &onnx, &json)?), label })
    }
}

/// The built-in policy trained on the scene with `fingerprint` on this runtime's reward
/// ([`REWARD_VERSION`]), if there is one.
pub fn policy_for(fingerprint: &str) -> Result<Option<BuiltinPolicy>, PolicyError> {
    for b in BUNDLED {
        let manifest = parse_manifest(b.manifest, &Path::new(b.folder).join("policy.json"))?;
        if manifest.scene_fingerprint.eq_ignore_ascii_case(fingerprint) && manifest.reward_version == REWARD_VERSION {
            return b.open().map(Some);
        }
    }
    Ok(None)
}

/// Every built-in policy with the scene it was trained on (a `builtin:` name), in the
/// order they ship.
pub fn all() -> Result<Vec<(&'static str, BuiltinPolicy)>, PolicyError> {
    BUNDLED.iter().map(|b| Ok((b.scene, b.open()?))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_room_policy_matches_the_built_in_room_and_nothing_else() {
        let room = gait_importers::load_scene("builtin:room").unwrap();
        let b = policy_for(&room.fingerprint()).unwrap().expect("a policy for builtin:room");
        assert!(b.label.contains("builtin:room"), "{}", b.label);
        assert_eq!(b.policy.manifest().scene_fingerprint, room.fingerprint());
        let office = gait_importers::load_scene("builtin:office").unwrap();
        assert!(policy_for(&office.fingerprint()).unwrap().is_none());
        let shipped = all().unwrap();
        assert!(shipped.iter().any(|(scene, p)| *scene == "builtin:room" && p.label == b.label), "{:?}", shipped.iter().map(|(s, _)| s).collect::<Vec<_>>());
    }
}
