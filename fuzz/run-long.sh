#!/usr/bin/env bash
# Runs every fuzz target for an hour (or SECONDS each): the long run whose figures the
# closing notes report. Findings land in fuzz/artifacts/TARGET/ and become regression
# tests.
#
#   fuzz/run-long.sh              # one target after another, an hour each
#   fuzz/run-long.sh 3600 --all-at-once
#                                 # every target at the same time (they share the cores:
#                                 # compare executions, not hours)
set -uo pipefail
here="$(dirname "$0")"
seconds="${1:-3600}"
if [ "${2:-}" != "--all-at-once" ]; then
  exec "$here/run.sh" "$seconds"
fi
"$here/run.sh" 1 c_abi_structs >/dev/null # builds every target once, before they start
status=0
pids=()
for t in $(cd "$here" && RUSTC_BOOTSTRAP=1 PATH="$HOME/.cache/gait/tools/bin:$PATH" cargo fuzz list); do
  "$here/run.sh" "$seconds" "$t" &
  pids+=($!)
done
for p in "${pids[@]}"; do
  wait "$p" || status=1
done
exit $status
