#!/usr/bin/env bash
# The Blender add-on's CI: its own venv with Blender as a Python module (bpy 4.5 LTS pins
# numpy 1.26 and Python 3.11; the main venv's packages want numpy 2), the gait wheel
# assembled from the workspace's debug build, the extension zip, and the add-on's tests
# under headless bpy. .ci/run calls it after the Python tests, when the workspace debug
# build (plugin-api/python/install.sh) is done. Reuses ~/.cache/gait (venv, pip cache,
# downloaded wheels); fast when warm.
#
#   bash blender/ci.sh [pytest args]
set -euo pipefail
cd "$(dirname "$0")/.."

cache="${HOME}/.cache/gait"
target="${CARGO_TARGET_DIR:-$cache/target}"
venv="$cache/blender-venv"
wheelhouse="$cache/blender-wheelhouse"
dist="$cache/blender-dist"
pip_flags=(-q --disable-pip-version-check --cache-dir "$cache/pip")
lib="$target/debug/lib_gait.so"

if [ ! -f "$lib" ]; then
  echo "blender/ci.sh: $lib is missing: build the workspace first (plugin-api/python/install.sh VENV or cargo build --workspace --locked --lib --tests)" >&2
  exit 1
fi

# bpy 4.5 is built for CPython 3.11 only.
python=""
for candidate in python3.11 python3; do
  if command -v "$candidate" >/dev/null && [ "$("$candidate" -c 'import sys; print(sys.version_info[:2] == (3, 11))')" = True ]; then
    python="$(command -v "$candidate")"
    break
  fi
done
if [ -z "$python" ]; then
  echo "blender/ci.sh: needs Python 3.11 (bpy 4.5's); none found" >&2
  exit 1
fi
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
# One pip call; a warm venv answers "already satisfied" in a few seconds.
"$venv/bin/pip" install "${pip_flags[@]}" "bpy==4.5.*" "gymnasium==1.4.0" pytest

# The pure-Python wheels gait imports, bundled in the extension beside gait's (Blender's
# own Python brings numpy).
mkdir -p "$wheelhouse"
deps="$("$venv/bin/python" -c 'import importlib.metadata as m; print(" ".join(f"{n}=={m.version(n)}" for n in ("gymnasium", "cloudpickle", "farama-notifications", "typing-extensions")))')"
rm -f "$wheelhouse"/*.whl
# shellcheck disable=SC2086
"$venv/bin/pip" download "${pip_flags[@]}" --no-deps --only-binary=:all: -d "$wheelhouse" $deps

mapfile -t built < <("$venv/bin/python" blender/build.py --lib "$lib" --deps "$wheelhouse" --out "$dist")
wheel="${built[0]}"
zip="${built[1]}"
"$venv/bin/pip" install "${pip_flags[@]}" --no-deps --force-reinstall "$wheel"
echo "gait wheel: $wheel"
echo "extension:  $zip"

export GAIT_BLENDER_ZIP="$zip"
export GAIT_BIN="${GAIT_BIN:-$target/debug/gait}"
export CARGO_TARGET_DIR="$target"
"$venv/bin/python" -m pytest blender/tests -q -p no:cacheprovider --durations=8 "$@"
