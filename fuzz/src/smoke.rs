//! The fuzz smoke run: every target fed its whole seed corpus, then seeded random
//! mutations of it, in the ordinary test profile (`fuzz/tests/smoke.rs`, what `.ci/run`
//! runs). It needs no instrumented build of the tree, so CI builds the dependencies
//! once; the coverage-guided, sanitized fuzzing is `fuzz/run.sh` and `fuzz/run-long.sh`
//! (CONTRIBUTING.md § Fuzz). A panic in a target is a finding: the input is saved under
//! `fuzz/artifacts/TARGET/`, where libFuzzer puts its own, and the run reports it.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::targets::Target;

/// Seed files larger than this are skipped (libFuzzer's `-max_len` default is smaller
/// still; the scenes' binary buffers and textures are not parser inputs of interest).
pub const MAX_SEED_BYTES: u64 = 4 << 20;

/// How long and how hard one target is fuzzed after its seeds are replayed.
#[derive(Clone, Debug)]
pub struct SmokeConfig {
    /// Wall-clock time for the mutated inputs of one target, after the replay (seconds).
    pub seconds: f64,
    /// At most this many mutated inputs, whatever time is left.
    pub max_mutations: usize,
    /// Seeds the mutation stream; with the same corpus the same inputs are tried in the
    /// same order.
    pub seed: u64,
}

impl Default for SmokeConfig {
    /// 5 s or 200,000 mutated inputs per target, stream seed 0.
    fn default() -> Self {
        Self { seconds: 5.0, max_mutations: 200_000, seed: 0 }
    }
}

/// What one target's smoke run did.
#[derive(Clone, Debug)]
pub struct SmokeReport {
    /// The target's name.
    pub target: &'static str,
    /// Seed inputs replayed as they are.
    pub seeds: usize,
    /// Mutated inputs run after the replay.
    pub mutations: usize,
    /// The saved input of the first panic, if one panicked (the run stops there).
    pub finding: Option<PathBuf>,
}

/// Every file (recursively, sorted by path, at most [`MAX_SEED_BYTES`] each) under the
/// existing folders of `dirs`.
pub fn read_seeds(dirs: &[PathBuf]) -> Vec<Vec<u8>> {
    fn walk(dir: &Path, files: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for entry in entries.flatten() {
            let path = entry.path();
            match entry.file_type() {
                Ok(t) if t.is_dir() => walk(&path, files),
                Ok(t) if t.is_file() && entry.metadata().is_ok_and(|m| m.len() <= MAX_SEED_BYTES) => files.push(path),
                _ => {}
            }
        }
    }
    let mut files = Vec::new();
    for dir in dirs {
        walk(dir, &mut files);
    }
    files.sort();
    files.iter().filter_map(|f| std::fs::read(f).ok()).collect()
}

/// Runs `target` on each of `seeds`, then on mutations of them for `config`'s time or
/// count, stopping at the first panic, whose input is written to `artifacts/TARGET/`.
pub fn run(target: Target, seeds: &[Vec<u8>], config: &SmokeConfig, artifacts: &Path) -> SmokeReport {
    let (name, body) = target;
    let mut report = SmokeReport { target: name, seeds: 0, mutations: 0, finding: None };
    let try_one = |input: &[u8]| -> Option<PathBuf> {
        if catch_unwind(AssertUnwindSafe(|| body(input))).is_ok() {
            return None;
        }
        let dir = artifacts.join(name);
        let file = dir.join(format!("smoke-{}", blake3::hash(input).to_hex()));
        std::fs::create_dir_all(&dir).and_then(|_| std::fs::write(&file, input)).map(|_| file).ok().or_else(|| Some(PathBuf::from("(could not save the input)")))
    };
    for seed in seeds {
        report.seeds += 1;
        if let Some(found) = try_one(seed) {
            report.finding = Some(found);
            return report;
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed ^ u64::from_le_bytes(blake3::hash(name.as_bytes()).as_bytes()[..8].try_into().expect("8 bytes")));
    let end = Instant::now() + Duration::from_secs_f64(config.seconds.max(0.0));
    while report.mutations < config.max_mutations && Instant::now() < end {
        let input = mutated(&mut rng, seeds);
        report.mutations += 1;
        if let Some(found) = try_one(&input) {
            report.finding = Some(found);
            break;
        }
    }
    report
}

/// Byte values that sit on boundaries parsers check: zero, sign bits, all ones, and the
/// characters that open and close JSON, USD and XML structures or numbers.
const INTERESTING_BYTES: &[u8] = b"\x00\x01\x7f\x80\xff\"'{}[]()<>/\\:,=.-+0123456789eE\n";

/// 32-bit values that sit on boundaries: lengths and counts a reader must not trust.
const INTERESTING_WORDS: [u32; 8] = [0, 1, 0x7f, 0xff, 0x7fff_ffff, 0x8000_0000, 0xffff_ffff, 0x10000];

/// Text fragments that numbers and sizes in text formats can become.
const INTERESTING_TOKENS: [&[u8]; 10] = [b"-1", b"0", b"1e39", b"-1e39", b"nan", b"inf", b"4294967296", b"99999999999999999999", b"0.0", b"\"\""];

/// One to four stacked random edits of a random seed (random bytes when there is none).
fn mutated(rng: &mut ChaCha8Rng, seeds: &[Vec<u8>]) -> Vec<u8> {
    let mut data = if seeds.is_empty() {
        let len = rng.random_range(0..512);
        (0..len).map(|_| rng.random()).collect()
    } else {
        seeds[rng.random_range(0..seeds.len())].clone()
    };
    for _ in 0..rng.random_range(1..=4) {
        edit(rng, &mut data, seeds);
    }
    data
}

/// One random edit of `data`, in the manner of libFuzzer's mutators: bit flips, byte and
/// word overwrites with boundary values, deletions, duplications, token insertions and
/// splices with another seed.
fn edit(rng: &mut ChaCha8Rng, data: &mut Vec<u8>, seeds: &[Vec<u8>]) {
    let len = data.len();
    let at = |rng: &mut ChaCha8Rng| if len == 0 { 0 } else { rng.random_range(0..len) };
    match rng.random_range(0..8) {
        0 if len > 0 => {
            let i = at(rng);
            data[i] ^= 1 << rng.random_range(0..8);
        }
        1 if len > 0 => {
            let i = at(rng);
            data[i] = INTERESTING_BYTES[rng.random_range(0..INTERESTING_BYTES.len())];
        }
        2 if len >= 4 => {
            let i = rng.random_range(0..=len - 4);
            let word = INTERESTING_WORDS[rng.random_range(0..INTERESTING_WORDS.len())];
            data[i..i + 4].copy_from_slice(&word.to_le_bytes());
        }
        3 if len > 0 => {
            let i = at(rng);
            let n = rng.random_range(1..=(len - i).min(64));
            data.drain(i..i + n);
        }
        4 if len > 0 => {
            let i = at(rng);
            let n = rng.random_range(1..=(len - i).min(64));
            let chunk = data[i..i + n].to_vec();
            let j = rng.random_range(0..=len);
            data.splice(j..j, chunk);
        }
        5 => {
            let token = INTERESTING_TOKENS[rng.random_range(0..INTERESTING_TOKENS.len())];
            let j = rng.random_range(0..=len);
            data.splice(j..j, token.iter().copied());
        }
        6 if !seeds.is_empty() => {
            let other = &seeds[rng.random_range(0..seeds.len())];
            let keep = rng.random_range(0..=len);
            let from = rng.random_range(0..=other.len());
            data.truncate(keep);
            data.extend_from_slice(&other[from..]);
        }
        _ => {
            let keep = rng.random_range(0..=len);
            data.truncate(keep);
            let n = rng.random_range(0..16);
            data.extend((0..n).map(|_| rng.random::<u8>()));
        }
    }
}

/// The folders of the shared data (`shared`, the folder beside the repository) that
/// seed `target`: the USD working group's test assets for the USD text reader, the
/// scenes for the glTF reader (`fuzz/run.sh` passes libFuzzer the same).
pub fn shared_seed_dirs(target: &str, shared: &Path) -> Vec<PathBuf> {
    match target {
        "usda_import" => vec![shared.join("usd-wg/test_assets")],
        "gltf_import" => vec![shared.join("scenes")],
        _ => vec![],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A target that panics on any input holding the byte 0xff.
    fn fragile(data: &[u8]) {
        assert!(!data.contains(&0xff), "0xff");
    }

    #[test]
    fn a_panic_is_found_by_mutation_and_its_input_saved() {
        let artifacts = std::env::temp_dir().join(format!("gait-fuzz-smoke-{}", std::process::id()));
        let seeds = vec![b"{\"a\": 1}".to_vec()];
        let report = run(("fragile", fragile), &seeds, &SmokeConfig { seconds: 30.0, max_mutations: 100_000, seed: 1 }, &artifacts);
        assert_eq!(report.seeds, 1);
        let found = report.finding.expect("a mutation with 0xff");
        assert!(std::fs::read(&found).unwrap().contains(&0xff), "{}", found.display());
        assert!(found.starts_with(artifacts.join("fragile")));
        // The same stream finds it at the same input.
        let again = run(("fragile", fragile), &seeds, &SmokeConfig { seconds: 30.0, max_mutations: 100_000, seed: 1 }, &artifacts);
        assert_eq!(again.mutations, report.mutations);
        std::fs::remove_dir_all(&artifacts).ok();
    }

    #[test]
    fn seeds_are_read_recursively_in_path_order() {
        let dir = std::env::temp_dir().join(format!("gait-fuzz-seeds-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("b")).unwrap();
        std::fs::write(dir.join("b/one"), b"1").unwrap();
        std::fs::write(dir.join("a"), b"0").unwrap();
        assert_eq!(read_seeds(&[dir.clone(), dir.join("missing")]), vec![b"0".to_vec(), b"1".to_vec()]);
        std::fs::remove_dir_all(&dir).ok();
    }
}
