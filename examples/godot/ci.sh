#!/usr/bin/env bash
# CI for the Godot addon (.ci/run calls it after the Rust tests): installs godot3-server
# when missing, builds the GDNative library with build.sh against plugin-api/include/gait.h
# and the workspace's libgait.so, checks that it uses the C ABI alone, and runs the
# headless tests (tests/run.gd, then the demo scene's tests/demo.gd).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
cd "$repo"

if ! command -v godot3-server >/dev/null; then
    echo "ci.sh: installing godot3-server" >&2
    if [ "$(id -u)" = 0 ]; then sudo=""; else sudo=sudo; fi
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq godot3-server
fi

"$here/build.sh"

# The C library uses gait.h alone: it was compiled with only gait.h's folder (and the
# GDNative headers) on the include path and linked with --no-undefined against libgait
# alone; here every gait_* symbol it imports must be a function gait.h declares, and it
# must load no shared library but libgait and the C library's.
plugin=$here/addons/gait/bin/libgait_godot.so
header=$repo/plugin-api/include/gait.h
imported=$(nm -D --undefined-only "$plugin" | awk '{print $2}' | grep '^gait_' | sort -u)
[ -n "$imported" ] || { echo "ci.sh: $plugin imports no gait_* function" >&2; exit 1; }
for symbol in $imported; do
    if ! grep -Eq "^[a-zA-Z].*[ *]$symbol\(" "$header"; then
        echo "ci.sh: $plugin imports $symbol, which gait.h does not declare" >&2
        exit 1
    fi
done
# (The C library's symbols are versioned @GLIBC; the weak _ITM_/__gmon_start__ ones are the toolchain's.)
other=$(nm -D --undefined-only "$plugin" | awk '{print $2}' | grep -v '^gait_' | grep -v '@GLIBC' | grep -v '^_' || true)
if [ -n "$other" ]; then
    echo "ci.sh: $plugin imports symbols from outside gait.h and the C library: $other" >&2
    exit 1
fi
needed=$(readelf -d "$plugin" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | grep -Ev '^(libgait\.so|libc\.so\.6|libm\.so\.6|libpthread\.so\.0)$' || true)
if [ -n "$needed" ]; then
    echo "ci.sh: $plugin needs libraries besides libgait and libc: $needed" >&2
    exit 1
fi
echo "ci.sh: $(echo "$imported" | wc -l) gait_* functions imported, all declared in gait.h"

# LANG=en: Godot 3.2 reports the C locale as an error; the tests are the same in any.
for test in tests/run.gd tests/demo.gd; do
    echo "ci.sh: godot3-server --path examples/godot -s $test" >&2
    LANG=en timeout 900 godot3-server --path "$here" -s "$test"
done
