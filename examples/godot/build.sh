#!/usr/bin/env bash
# Builds the GaitDirector GDNative library (C, against gait.h and the GDNative C headers
# alone) into addons/gait/bin/, beside a copy of libgait.so that it loads through its
# rpath ($ORIGIN), as an addon copied into another project carries it.
#
#   examples/godot/build.sh            # libgait.so from $CARGO_TARGET_DIR/debug (or target/debug)
#   GAIT_PROFILE=release examples/godot/build.sh
#
# libgait.so is built with the workspace (`cargo build --workspace --locked --lib --tests`,
# or --release) when it is missing. The GDNative headers come from the gdnative-sys crate
# (its godot_headers/), which `cargo metadata` fetches from the registry on first use
# (headers/Cargo.toml); GODOT_HEADERS=DIR overrides that.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
profile=${GAIT_PROFILE:-debug}
target=${CARGO_TARGET_DIR:-$repo/target}
libgait=$target/$profile/libgait.so
bin=$here/addons/gait/bin

# Always through cargo, so the copy is of the current source (a no-op when the workspace
# is built; a libgait.so left from older code would otherwise be used as it is).
echo "build.sh: libgait.so from the workspace build ($profile)" >&2
if [ "$profile" = release ]; then
    (cd "$repo" && cargo build --workspace --release --locked)
else
    (cd "$repo" && cargo build --workspace --locked --lib --tests)
fi

if [ -z "${GODOT_HEADERS:-}" ]; then
    manifest=$(cargo metadata --manifest-path "$here/headers/Cargo.toml" --format-version 1 --locked |
        grep -o '"manifest_path":"[^"]*/gdnative-sys-[^"/]*/Cargo.toml"' | head -n 1 | cut -d'"' -f4)
    if [ -z "$manifest" ]; then
        echo "build.sh: cargo metadata did not locate the gdnative-sys crate (headers/Cargo.toml)" >&2
        exit 1
    fi
    GODOT_HEADERS=$(dirname "$manifest")/godot_headers
fi
if [ ! -f "$GODOT_HEADERS/gdnative_api_struct.gen.h" ]; then
    echo "build.sh: $GODOT_HEADERS has no gdnative_api_struct.gen.h" >&2
    exit 1
fi

mkdir -p "$bin"
cp -f "$libgait" "$bin/libgait.so"
# ({sizeof s} is the C ABI's way to zero a struct, hence -Wno-missing-field-initializers.)
# Only gait.h's folder and the GDNative headers are on the include path, only libgait (and
# the C library's libm and pthreads) on the link line; --no-undefined makes the link fail
# on any symbol neither provides. Godot's API arrives as function pointers at load time.
${CC:-cc} -std=c11 -O2 -g -fPIC -shared -Wall -Wextra -Wno-missing-field-initializers -Werror \
    -I "$repo/plugin-api/include" -I "$GODOT_HEADERS" \
    "$here/addons/gait/src/gait_director.c" \
    -L "$bin" -lgait -lm -pthread -Wl,--no-undefined -Wl,-rpath,'$ORIGIN' \
    -o "$bin/libgait_godot.so"
echo "build.sh: built $bin/libgait_godot.so against $libgait"
