//! Policies compiled into the runtime: trained with `gait-train` on a built-in scene
//! (`policies/` in the repository) and chosen by [`crate::PolicyChoice::Auto`] on that
//! scene, unless the host names another policy or asks for the planner.

use std::path::Path;
use std::sync::Arc;

use gait_runtime::policy::{parse_manifest, Policy, PolicyError, PolicyManifest, SceneIdentity};
use gait_runtime::reward::REWARD_VERSION;

/// One built-in policy: what it serves (a `builtin:` scene, or "interior scenes") and
/// its two files.
struct BundledPolicy {
    /// What it serves, as labels say it: a `builtin:` scene, or "interior scenes".
    scene: &'static str,
    /// A scene it serves, for benchmarks and demonstrations (an unseen one for a
    /// multi-scene policy).
    example: &'static str,
    folder: &'static str,
    onnx: &'static [u8],
    manifest: &'static str,
}

/// Scene-bound policies first: [`policy_for`] prefers the one trained on the very scene.
const BUNDLED: &[BundledPolicy] = &[
    BundledPolicy {
        scene: "builtin:room",
        example: "builtin:room",
        folder: "policies/builtin-room",
        onnx: include_bytes!("../../policies/builtin-room/policy.onnx"),
        manifest: include_str!("../../policies/builtin-room/policy.json"),
    },
    BundledPolicy {
        scene: "interior scenes",
        example: "builtin:apartment?seed=900000",
        folder: "policies/interior",
        onnx: include_bytes!("../../policies/interior/policy.onnx"),
        manifest: include_str!("../../policies/interior/policy.json"),
    },
];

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

/// The built-in policy for `scene` on this runtime's reward ([`REWARD_VERSION`]), if
/// there is one: the policy trained on that very scene (its fingerprint), else the one
/// trained for its kind (the interior policy on every interior).
pub fn policy_for(scene: &SceneIdentity) -> Result<Option<BuiltinPolicy>, PolicyError> {
    let mut manifests = Vec::with_capacity(BUNDLED.len());
    for b in BUNDLED {
        manifests.push(parse_manifest(b.manifest, &Path::new(b.folder).join("policy.json"))?);
    }
    let current = |m: &PolicyManifest| m.reward_version == REWARD_VERSION;
    let exact = BUNDLED.iter().zip(&manifests).find(|(_, m)| current(m) && m.scene_fingerprint.eq_ignore_ascii_case(&scene.fingerprint));
    let for_kind = || BUNDLED.iter().zip(&manifests).find(|(_, m)| current(m) && m.scene_kind == Some(scene.kind));
    exact.or_else(for_kind).map(|(b, _)| b.open()).transpose()
}

/// Every built-in policy with a scene it serves (the one it was trained on, or for a
/// multi-scene policy an unseen one), in the order they ship.
pub fn all() -> Result<Vec<(&'static str, BuiltinPolicy)>, PolicyError> {
    BUNDLED.iter().map(|b| Ok((b.example, b.open()?))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_room_policy_matches_the_built_in_room_and_nothing_else() {
        let room = gait_importers::load_scene("builtin:room").unwrap();
        let b = policy_for(&SceneIdentity::of(&room).unwrap()).unwrap().expect("a policy for builtin:room");
        assert!(b.label.contains("builtin:room"), "{}", b.label);
        assert_eq!(b.policy.manifest().scene_fingerprint, room.fingerprint());
        let shipped = all().unwrap();
        assert!(shipped.iter().any(|(scene, p)| *scene == "builtin:room" && p.label == b.label), "{:?}", shipped.iter().map(|(s, _)| s).collect::<Vec<_>>());
    }

    #[test]
    fn every_other_interior_gets_the_interior_policy_and_an_object_none() {
        for spec in ["builtin:office", "builtin:apartment?seed=900001", "builtin:room?seed=5"] {
            let scene = gait_importers::load_scene(spec).unwrap();
            let b = policy_for(&SceneIdentity::of(&scene).unwrap()).unwrap().unwrap_or_else(|| panic!("{spec}: no policy"));
            assert_eq!(b.label.split(" (").next(), Some("built-in policy for interior scenes"), "{spec}: {}", b.label);
            assert_eq!(b.policy.manifest().scene_kind, Some(gait_runtime::SceneKind::Interior));
        }
        let sphere = gait_importers::load_scene(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/usd-wg/test_assets/schemaTests/usdGeom/primitives/sphere.usda")).unwrap();
        let identity = SceneIdentity::of(&sphere).unwrap();
        assert_eq!(identity.kind, gait_runtime::SceneKind::Object);
        assert!(policy_for(&identity).unwrap().is_none());
    }
}

/// Folder of the built-in style model in the repository.
pub const STYLE_MODEL_FOLDER: &str = "policies/styles";

/// The style model compiled into the runtime (`policies/styles/`: the six styles,
/// conditioned on a style id, trained with `gait-train style` on generated references;
/// docs/architecture.md § Style imitation), loaded once per process.
pub fn style_model() -> Result<Arc<gait_runtime::imitate::StyleModel>, gait_runtime::imitate::ModelError> {
    static MODEL: std::sync::OnceLock<Result<Arc<gait_runtime::imitate::StyleModel>, String>> = std::sync::OnceLock::new();
    let folder = Path::new(STYLE_MODEL_FOLDER);
    let loaded = MODEL.get_or_init(|| {
        let onnx = include_bytes!("../../policies/styles/style_model.onnx");
        let manifest = include_str!("../../policies/styles/style_model.json");
        gait_runtime::imitate::StyleModel::from_bytes(onnx, manifest, &folder.join("style_model.onnx"), &folder.join("style_model.json")).map(Arc::new).map_err(|e| e.to_string())
    });
    loaded.clone().map_err(|message| gait_runtime::imitate::ModelError::Network { path: folder.to_path_buf(), message })
}
