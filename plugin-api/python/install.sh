#!/usr/bin/env bash
# Builds the Python module `gait` in the test profile with the whole workspace's feature
# set and installs it into a venv, editable (what `maturin develop` does), so that it
# reuses every dependency `cargo test --workspace` built. `maturin develop` resolves the
# features of this one package, which differ in a few low-level crates from the
# workspace's, and so rebuilds the tree (16 minutes on 2 cores). For a wheel to ship,
# use `maturin build --release -m plugin-api/python/Cargo.toml`.
#
#   plugin-api/python/install.sh VENV
#
# Honours CARGO_TARGET_DIR and PYO3_PYTHON (default: VENV's python).
set -euo pipefail
venv="${1:?usage: plugin-api/python/install.sh VENV}"
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
export PYO3_PYTHON="${PYO3_PYTHON:-$venv/bin/python}"
# An extension module: pyo3 leaves libpython to the interpreter that imports it.
export PYO3_BUILD_EXTENSION_MODULE=1
# `--lib --tests` selects what `cargo test --workspace` selects, dev-dependencies
# included, so every feature matches and only gait-python's own crates compile.
cargo build --manifest-path "$root/Cargo.toml" --workspace --locked --lib --tests
target="${CARGO_TARGET_DIR:-$root/target}"
cp "$target/debug/lib_gait.so" "$here/python/gait/_gait.abi3.so"
site="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
# The package's Python files are used in place, as maturin's editable install does.
echo "$here/python" > "$site/gait.pth"
"$venv/bin/python" -c 'import gait; print("gait module:", gait.__file__)'
