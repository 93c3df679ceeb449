//! The fuzz smoke test (what `.ci/run` fuzzes with): each target replays its seed
//! corpora (committed, derived by `fuzz/make_seeds.py`, the shared scenes and USD assets,
//! and what libFuzzer runs kept) and then `GAIT_FUZZ_SECONDS` (default 5) of seeded
//! mutations, in the test profile. A panic fails the test and names the saved input.

use std::path::PathBuf;
use std::sync::OnceLock;

use gait_fuzz::smoke::{self, SmokeConfig};
use gait_fuzz::targets::TARGETS;

/// The repository's fuzz folder.
fn fuzz_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `~/.cache/gait/fuzz`, where `fuzz/run.sh` keeps the derived seeds and the corpus.
fn cache_dir() -> PathBuf {
    PathBuf::from(std::env::var_os("HOME").unwrap_or_default()).join(".cache/gait/fuzz")
}

/// The derived seeds, made once per test run with `GAIT_PYTHON` (a Python with usd-core)
/// when missing; required on CI.
fn derived_seeds() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = cache_dir().join("seeds");
        if !dir.join("policy_manifest").is_dir() {
            if let Some(python) = std::env::var_os("GAIT_PYTHON") {
                let status = std::process::Command::new(python).arg(fuzz_dir().join("make_seeds.py")).arg(&dir).arg(fuzz_dir().join("../../shared/usd-wg")).current_dir(fuzz_dir()).stderr(std::process::Stdio::null()).status();
                assert!(status.is_ok_and(|s| s.success()), "fuzz/make_seeds.py failed");
            }
        }
        if !dir.join("policy_manifest").is_dir() {
            assert!(std::env::var_os("CI").is_none(), "no derived fuzz seeds in {}: set GAIT_PYTHON to a Python with usd-core", dir.display());
            eprintln!("note: no derived fuzz seeds (set GAIT_PYTHON to a Python with usd-core)");
        }
        dir
    })
}

/// Runs one target's smoke run and asserts it found nothing.
fn smoke(name: &str) {
    let target = *TARGETS.iter().find(|(n, _)| *n == name).expect("a target of that name");
    let mut dirs = vec![fuzz_dir().join("seeds").join(name), derived_seeds().join(name), cache_dir().join("corpus").join(name)];
    dirs.extend(smoke::shared_seed_dirs(name, &fuzz_dir().join("../../shared")));
    let seeds = smoke::read_seeds(&dirs);
    let mut config = SmokeConfig::default();
    if let Some(s) = std::env::var("GAIT_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()) {
        config.seconds = s;
    }
    let report = smoke::run(target, &seeds, &config, &fuzz_dir().join("artifacts"));
    println!("{name}: {} seeds, {} mutated inputs", report.seeds, report.mutations);
    assert!(report.finding.is_none(), "{name} panicked on {}", report.finding.unwrap().display());
    assert_eq!(report.seeds, seeds.len());
    assert!(report.mutations > 0, "{name}: no mutated input ran");
}

macro_rules! smoke_tests {
    ($($name:ident),* $(,)?) => {
        $(#[test]
        fn $name() {
            smoke(stringify!($name));
        })*

        #[test]
        fn every_target_has_a_smoke_test() {
            let tested = [$(stringify!($name)),*];
            for (name, _) in TARGETS {
                assert!(tested.contains(&name), "no smoke test for {name}");
            }
        }
    };
}

smoke_tests!(c_abi_structs, dae_import, follow_reference, gltf_external, gltf_import, obj_import, ply_import, policy_manifest, stl_import, subject_path, urdf_rig, usda_import, usdc_import, usdz_import);
