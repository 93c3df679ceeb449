#!/usr/bin/env python3
"""Builds the fuzz seed corpora that are derived at run time rather than committed.

usage: make_seeds.py OUT_DIR USD_WG_DIR

- OUT_DIR/usdc_import: every .usda under USD_WG_DIR (the USD working group's test assets)
  written as binary crate files by Pixar's usd-core;
- OUT_DIR/usdz_import: the same layers packaged as .usdz (stored entries);
- OUT_DIR/policy_manifest: the shipped policies' manifests (policies/*/policy.json);
- OUT_DIR/gltf_external: the committed glTF seeds with their data: buffers moved into an
  external `a.bin`, joined with the separator the gltf_external target splits at.

Without usd-core (import pxr fails) the USD corpora are skipped with a message.
"""
import base64
import json
import pathlib
import sys

SEPARATOR = b"\n--gait-fuzz-file--\n"  # gait_fuzz::FILE_SEPARATOR


def usd_seeds(out: pathlib.Path, usd_wg: pathlib.Path) -> None:
    try:
        from pxr import Sdf, UsdUtils
    except ImportError:
        print("make_seeds: usd-core is not installed; no usdc/usdz seeds", file=sys.stderr)
        return
    usdc, usdz = out / "usdc_import", out / "usdz_import"
    usdc.mkdir(parents=True, exist_ok=True)
    usdz.mkdir(parents=True, exist_ok=True)
    made = 0
    for i, src in enumerate(sorted(usd_wg.rglob("*.usda"))):
        # Some of the working group's files are invalid on purpose; usd-core refuses them.
        try:
            layer = Sdf.Layer.FindOrOpen(str(src))
            crate = usdc / f"{i:03}.usdc"
            if layer is None or not layer.Export(str(crate)):
                continue
            UsdUtils.CreateNewUsdzPackage(str(crate), str(usdz / f"{i:03}.usdz"))
            made += 1
        except Exception:  # pxr.Tf.ErrorException and friends: skip that file
            continue
    print(f"make_seeds: {made} usdc and usdz seeds in {out}")


def gltf_seeds(out: pathlib.Path, committed: pathlib.Path) -> None:
    target = out / "gltf_external"
    target.mkdir(parents=True, exist_ok=True)
    for src in sorted(committed.glob("*.gltf")):
        doc = json.loads(src.read_text())
        external = b""
        for buffer in doc.get("buffers", []):
            uri = buffer.get("uri", "")
            if uri.startswith("data:") and ";base64," in uri and not external:
                external = base64.b64decode(uri.split(";base64,", 1)[1])
                buffer["uri"] = "a.bin"
        (target / src.name).write_bytes(json.dumps(doc).encode() + SEPARATOR + external + SEPARATOR)


def manifest_seeds(out: pathlib.Path, policies: pathlib.Path) -> None:
    target = out / "policy_manifest"
    target.mkdir(parents=True, exist_ok=True)
    for manifest in sorted(policies.glob("*/policy.json")):
        (target / f"{manifest.parent.name}.json").write_bytes(manifest.read_bytes())


def main() -> None:
    out, usd_wg = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    here = pathlib.Path(__file__).resolve().parent
    usd_seeds(out, usd_wg)
    gltf_seeds(out, here / "seeds" / "gltf_import")
    manifest_seeds(out, here.parent / "policies")


if __name__ == "__main__":
    main()
