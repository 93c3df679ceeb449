//! What can go wrong in a host request.

use gait_runtime::plan::{FollowError, PlanError};
use gait_runtime::policy::PolicyError;

/// A failed host request. Every message names the scene, the argument or the file.
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    /// An argument is out of range (the front end's name for it is in `name`).
    #[error("{name}: {reason}")]
    Argument {
        /// The argument's name in the host layer (`aesthetic_size`, `k`, …).
        name: &'static str,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// The scene could not be loaded, is malformed, or could not be prepared.
    #[error("scene {scene}: {cause}")]
    Scene {
        /// The scene's source (a path, `builtin:NAME` or `host`).
        scene: String,
        /// What went wrong, with its causes.
        cause: String,
    },
    /// The policy could not be loaded or does not fit the scene.
    #[error("{what} does not fit scene {scene}: {source}")]
    Policy {
        /// Which policy (`the built-in policy for builtin:room …` or `policy PATH`).
        what: String,
        /// The scene's source.
        scene: String,
        /// Why.
        source: PolicyError,
    },
    /// Planning failed.
    #[error("scene {scene}: {source}")]
    Plan {
        /// The scene's source.
        scene: String,
        /// Why.
        source: PlanError,
    },
    /// A moving-subject shot could not be planned.
    #[error("scene {scene}: {source}")]
    Follow {
        /// The scene's source.
        scene: String,
        /// Why.
        source: FollowError,
    },
    /// An export file or folder could not be written (`gait_host::export`).
    #[error("cannot write {what}: {cause}")]
    Export {
        /// The file or folder (its path), or the export (`the tour export to DIR`).
        what: String,
        /// What went wrong, with its causes (naming the file where it is another).
        cause: String,
    },
}

impl HostError {
    pub(crate) fn argument(name: &'static str, reason: impl Into<String>) -> Self {
        Self::Argument { name, reason: reason.into() }
    }

    pub(crate) fn export(what: impl Into<String>, cause: impl Into<String>) -> Self {
        Self::Export { what: what.into(), cause: cause.into() }
    }

    /// A numeric argument outside its documented range: `value` as given, `allowed` the
    /// range (`1..=64`, `(0, 86400] seconds`). One wording for every limit, so every
    /// front end reports them alike (docs/architecture.md § Hardening).
    pub(crate) fn out_of_range(name: &'static str, value: impl std::fmt::Display, allowed: impl std::fmt::Display) -> Self {
        Self::Argument { name, reason: format!("{value} is out of range (allowed: {allowed})") }
    }
}

/// `e` and its sources, joined with ": " (a source whose text the message already holds is
/// left out): the one-line message every front end shows.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut next = e.source();
    while let Some(s) = next {
        let text = s.to_string();
        if !out.contains(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
        next = s.source();
    }
    out
}
