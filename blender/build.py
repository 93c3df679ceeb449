#!/usr/bin/env python3
"""Packages the Blender extension: the gait wheel and the add-on zip.

    python3 blender/build.py [--lib PATH] [--deps DIR] [--out DIR]

The wheel is assembled from the workspace build's Python module (`lib_gait.so`, what
plugin-api/python/install.sh copies; `maturin build` would resolve gait-python's own
feature set and rebuild the dependency tree) and plugin-api/python/python/gait/*: a
plain abi3 wheel (dist-info METADATA, WHEEL, RECORD with sha256 hashes) tagged for this
platform, the library's debug info stripped when objcopy is there. The zip is what
Blender's "Install from Disk" takes: blender_manifest.toml at its root with
`wheels = [...]` naming every wheel under wheels/ (gait and the pure-Python wheels it
imports, from --deps), and the add-on's modules beside it. Prints the two paths.
"""

from __future__ import annotations

import argparse
import base64
import hashlib
import io
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import tomllib
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PACKAGE = ROOT / "plugin-api" / "python" / "python" / "gait"
ADDON = HERE / "gait_blender"
# A fixed timestamp, so the same inputs give the same bytes.
EPOCH = (2024, 1, 1, 0, 0, 0)


def workspace_version() -> str:
    """The workspace's package version (Cargo.toml [workspace.package] version)."""
    with open(ROOT / "Cargo.toml", "rb") as f:
        return tomllib.load(f)["workspace"]["package"]["version"]


def python_requirements() -> list[str]:
    """gait's Requires-Dist, from plugin-api/python/pyproject.toml."""
    with open(ROOT / "plugin-api" / "python" / "pyproject.toml", "rb") as f:
        return list(tomllib.load(f)["project"]["dependencies"])


def platform_tag() -> str:
    """This machine's wheel platform tag, e.g. linux_x86_64."""
    return re.sub(r"[-.]", "_", sysconfig.get_platform())


def record_line(name: str, data: bytes) -> str:
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{name},sha256={digest},{len(data)}"


def stripped(lib: Path) -> bytes:
    """The library's bytes without debug sections (objcopy --strip-debug), or as built
    where objcopy is missing."""
    if shutil.which("objcopy") is None:
        return lib.read_bytes()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / lib.name
        subprocess.run(["objcopy", "--strip-debug", str(lib), str(out)], check=True)
        return out.read_bytes()


def write_zip(path: Path, files: list[tuple[str, bytes]]) -> None:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in files:
            info = zipfile.ZipInfo(name, EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if name.endswith(".so") else 0o644) << 16
            z.writestr(info, data)


def build_wheel(lib: Path, out: Path) -> Path:
    """The gait wheel from `lib` (the built lib_gait.so) and the package's Python files,
    written to `out`; returns its path."""
    if not lib.is_file():
        raise SystemExit(f"{lib}: no such file (build the workspace first: cargo build --workspace --locked --lib --tests)")
    version = workspace_version()
    tag = f"cp39-abi3-{platform_tag()}"
    dist = f"gait-{version}.dist-info"
    files: list[tuple[str, bytes]] = []
    for source in sorted(PACKAGE.iterdir()):
        if source.suffix in (".py", ".pyi") or source.name == "py.typed":
            files.append((f"gait/{source.name}", source.read_bytes()))
    files.append(("gait/_gait.abi3.so", stripped(lib)))
    metadata = [
        "Metadata-Version: 2.1",
        "Name: gait",
        f"Version: {version}",
        "Summary: GAIT automatic cinematography: scenes, rendering, camera tours, shots and Gymnasium environments",
        "License: MIT OR Apache-2.0",
        "Requires-Python: >=3.9",
        *[f"Requires-Dist: {r}" for r in python_requirements()],
    ]
    files.append((f"{dist}/METADATA", ("\n".join(metadata) + "\n").encode()))
    wheel = ["Wheel-Version: 1.0", "Generator: gait blender/build.py", "Root-Is-Purelib: false", f"Tag: {tag}"]
    files.append((f"{dist}/WHEEL", ("\n".join(wheel) + "\n").encode()))
    record = [record_line(n, d) for n, d in files] + [f"{dist}/RECORD,,"]
    files.append((f"{dist}/RECORD", ("\n".join(record) + "\n").encode()))
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"gait-{version}-{tag}.whl"
    write_zip(path, files)
    return path


def build_extension(wheels: list[Path], out: Path) -> Path:
    """The extension zip: the manifest with `wheels` filled, the add-on's modules at the
    root, the wheels under wheels/; returns its path."""
    manifest = (HERE / "blender_manifest.toml").read_text()
    with open(HERE / "blender_manifest.toml", "rb") as f:
        meta = tomllib.load(f)
    listed = ", ".join(f'"./wheels/{w.name}"' for w in wheels)
    manifest, n = re.subn(r"(?m)^wheels = \[\]$", f"wheels = [{listed}]", manifest)
    if n != 1:
        raise SystemExit("blender/blender_manifest.toml: expected one line `wheels = []` to fill")
    files = [("blender_manifest.toml", manifest.encode())]
    for source in sorted(ADDON.glob("*.py")):
        files.append((source.name, source.read_bytes()))
    files += [(f"wheels/{w.name}", w.read_bytes()) for w in wheels]
    path = out / f"{meta['id']}-{meta['version']}.zip"
    write_zip(path, files)
    return path


def main() -> int:
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    cache = Path.home() / ".cache" / "gait"
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--lib", type=Path, default=target / "debug" / "lib_gait.so", help="the built Python module (default: $CARGO_TARGET_DIR/debug/lib_gait.so)")
    parser.add_argument("--deps", type=Path, help="a folder of wheels gait imports (gymnasium and its own), bundled too")
    parser.add_argument("--out", type=Path, default=cache / "blender-dist", help="where the wheel and the zip go (default: ~/.cache/gait/blender-dist)")
    args = parser.parse_args()
    wheel = build_wheel(args.lib, args.out)
    deps = sorted(args.deps.glob("*.whl")) if args.deps else []
    if args.deps and not deps:
        raise SystemExit(f"--deps {args.deps}: no wheels there")
    extension = build_extension([wheel, *deps], args.out)
    print(wheel)
    print(extension)
    return 0


if __name__ == "__main__":
    sys.exit(main())
