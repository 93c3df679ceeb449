//! # gait-host
//!
//! The host layer of the GAIT runtime (docs/architecture.md § Host layer): what the CLI,
//! the C ABI and the Python module share. A front end translates its arguments into
//! these types and calls them; every default and every validation a host sees is
//! written here, once.
//!
//! - [`HostScene`]: a scene loaded from a file or built by the host, prepared for
//!   rendering, collision and judging ([`SceneOptions`]), with its fingerprint and the
//!   exclusions successive requests keep.
//! - [`TourSpec`] and [`ShotSpec`]: a tour or shot request with its defaults, checked
//!   once; [`PolicyChoice`] says who picks a tour's actions; [`RigSpec`] the rig that
//!   carries the camera.
//! - [`FollowSpec`]: a moving-subject shot ([`HostScene::follow`]); [`SubjectSpec`] adds
//!   the built-in figure or a path-driven instance to a scene ([`SceneOptions::subjects`]).
//! - [`bundled`]: the policies compiled into the runtime (`policies/` in the
//!   repository), chosen by default on the scene they were trained on.
//! - [`export`]: a tour's or shots' file exports in one folder ([`write_tour`],
//!   [`write_shots`]), with progress through a callback and nothing printed.
//!
//! ```no_run
//! use gait_host::prelude::*;
//!
//! let scene = HostScene::load("builtin:office", &SceneOptions::default())?;
//! let tour = scene.tour(&TourSpec { seed: 7, ..TourSpec::default() })?;
//! println!("{} keyframes, return {:.2}", tour.tour.keyframes.len(), tour.tour.total_return);
//! # Ok::<(), gait_host::HostError>(())
//! ```

pub mod bundled;
mod error;
mod follow;
pub mod imitate;
pub mod export;
mod request;
mod rig;
mod scene;
pub mod subject;

pub use error::{error_chain, HostError};
pub use export::{write_follow, write_shots, write_tour, FollowExportOptions, TourExport, TourExportOptions};
pub use follow::FollowSpec;
pub use imitate::{load_style_model, write_references, ImitateSpec, ReferenceSetSpec};
pub use subject::{FigureSpec, PathSubjectSpec, SubjectSpec};
pub use request::{PolicyChoice, ShotSpec, TourSpec, MAX_SHOTS};
pub use rig::RigSpec;
pub use scene::{HostScene, HostTour, SceneOptions, AESTHETIC_SIZE_RANGE};

/// The types a front end needs.
pub mod prelude {
    pub use crate::{FigureSpec, FollowSpec, HostError, HostScene, HostTour, PolicyChoice, RigSpec, SceneOptions, ShotSpec, SubjectSpec, TourSpec};
    pub use gait_runtime::plan::{FollowShot, ShotMode, ShotSide};
    pub use gait_runtime::subject::Gait;
    pub use gait_runtime::plan::{Interpolation, ObjectMove, PlannerMode, PolicySearch, Shot, ShotPreset, Tour};
    pub use gait_runtime::{Pose5, Role, SceneKind, SourceFrame, UpAxis};
}
