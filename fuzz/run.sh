#!/usr/bin/env bash
# Runs every fuzz target (or those named) under libFuzzer, coverage-guided and with
# AddressSanitizer, for SECONDS each, from the committed seeds, the seeds derived from
# the USD working group's assets, and the corpus earlier runs kept. Fails when a target
# finds a crash (saved under fuzz/artifacts/TARGET/). The instrumented build is a build
# of the whole tree of its own (in ~/.cache/gait/fuzz-target); .ci/run does not make it
# and runs the smoke test (fuzz/tests/smoke.rs) in the test profile instead.
#
#   fuzz/run.sh 20                 # every target for 20 s
#   fuzz/run.sh 3600 usda_import   # one target for an hour (fuzz/run-long.sh: all)
#
# Needs cargo-fuzz (installed under ~/.cache/gait/tools when missing). RUSTC_BOOTSTRAP=1
# lets cargo-fuzz's nightly-only flags run on the stable toolchain.
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:?usage: fuzz/run.sh SECONDS [TARGET...]}"
shift
cache="${HOME}/.cache/gait"
export CARGO_TARGET_DIR="${GAIT_FUZZ_TARGET_DIR:-$cache/fuzz-target}"
export RUSTC_BOOTSTRAP=1
export PATH="$cache/tools/bin:$PATH"
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "== installing cargo-fuzz"
  cargo install -q cargo-fuzz --locked --root "$cache/tools"
fi
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(cargo fuzz list)
fi

shared="../../shared"
seeds="$cache/fuzz/seeds"
if [ ! -d "$seeds/policy_manifest" ]; then
  # usd-core warns about every unresolved reference of the working group's cases.
  "${GAIT_PYTHON:-python3}" make_seeds.py "$seeds" "$shared/usd-wg" 2>/dev/null
fi

# Seed folders of each target: committed, derived, and from the shared data (the smoke
# test reads the same: gait_fuzz::smoke::shared_seed_dirs).
seed_dirs() {
  local t="$1"
  [ -d "seeds/$t" ] && echo "seeds/$t"
  [ -d "$seeds/$t" ] && echo "$seeds/$t"
  case "$t" in
    usda_import) echo "$shared/usd-wg/test_assets" ;;
    gltf_import) echo "$shared/scenes" ;;
  esac
  return 0
}

echo "== building the fuzz targets"
cargo fuzz build -O --debug-assertions --features libfuzzer

status=0
for t in "${targets[@]}"; do
  corpus="$cache/fuzz/corpus/$t"
  mkdir -p "$corpus" "artifacts/$t"
  mapfile -t extra < <(seed_dirs "$t")
  log="$cache/fuzz/$t.log"
  echo "== fuzzing $t for ${seconds}s"
  if cargo fuzz run -O --debug-assertions --features libfuzzer "$t" "$corpus" "${extra[@]}" -- \
      -max_total_time="$seconds" -rss_limit_mb=3072 -malloc_limit_mb=2048 -timeout=60 \
      -print_final_stats=1 >"$log" 2>&1; then
    result=ok
  else
    result=FAILED
    status=1
  fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  echo "   $result: $execs executions, coverage $cov edges (log: $log)"
  if [ "$result" = FAILED ]; then
    tail -40 "$log"
  fi
done
exit $status
