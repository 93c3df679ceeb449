//! What the tests checked against Pixar's usd-core share.

/// `GAIT_PYTHON`, a Python with usd-core (`pip install usd-core numpy`); `None` when it
/// is not set, and the test skips with a note, except under CI, where that fails.
pub fn python() -> Option<String> {
    match std::env::var("GAIT_PYTHON") {
        Ok(p) if !p.is_empty() => Some(p),
        _ => {
            assert!(std::env::var_os("CI").is_none(), "GAIT_PYTHON is not set: this test needs a Python with usd-core (pip install usd-core numpy)");
            eprintln!("skipped: GAIT_PYTHON is not set (a Python with usd-core)");
            None
        }
    }
}
