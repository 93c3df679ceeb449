#!/usr/bin/env bash
# Runs every fuzz target for an hour (or SECONDS each): the long run whose figures the
# closing notes report. Findings land in fuzz/artifacts/TARGET/ and become regression
# tests.
set -uo pipefail
exec "$(dirname "$0")/run.sh" "${1:-3600}"
