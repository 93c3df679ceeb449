//! # gait-runtime
//!
//! The core of the GAIT automatic-cinematography runtime: the scene model, the camera,
//! the renderer, aesthetics, the environment, trained policies ([`policy`]) and planners.
//!
//! Conventions (docs/architecture.md § Conventions): right-handed world, **+Y up**,
//! meters. A camera pose is [`Pose5`] `(x, y, z, yaw, pitch)` in meters and radians; yaw 0
//! looks along −Z, positive yaw turns left (counter-clockwise seen from above), pitch > 0
//! looks up.
//!
//! This crate reads and writes no scene file format; `gait-importers` does. It writes
//! tour JSON, PNG images and MP4 video ([`export`]).

pub mod aabb;
pub mod aesthetics;
pub mod camera;
pub mod collide;
pub mod domain;
pub mod env;
pub mod export;
pub mod frame;
pub mod imitate;
pub mod panic;
pub mod plan;
pub mod policy;
pub mod render;
pub mod reward;
pub mod rig;
pub mod roles;
pub mod scene;
pub mod scene_kind;
pub mod seed;
pub mod subject;
mod tract_cpu;

pub use camera::{NormalizedPose, Pose5};
pub use domain::{CameraDomain, OrbitShell};
pub use frame::{SourceFrame, UpAxis};
pub use policy::{Policy, PolicyError, PolicyManifest};
pub use render::{Outputs, RenderError, RenderSettings, Renderer, Views};
pub use reward::{Exclusion, RewardParts};
pub use roles::{Role, RoleSource, SceneRoles, SubjectTable};
pub use scene_kind::SceneKind;
pub use subject::{Subject, SubjectMotion, SubjectState};
pub use scene::{Aabb, Material, Mesh, Scene, SceneError, SceneMetadata, Texture, TextureId};
