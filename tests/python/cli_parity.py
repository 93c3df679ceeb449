"""Helpers of the tests that compare the Python module's results with the `gait` CLI's,
bit for bit."""

import os
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def gait_binary():
    """The `gait` CLI built by `cargo test` (CI exports GAIT_BIN), or None."""
    candidates = [os.environ.get("GAIT_BIN", "")]
    target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
    candidates += [str(Path(target) / profile / "gait") for profile in ("debug", "release")]
    return next((c for c in candidates if c and Path(c).is_file()), None)


def f32(value):
    """`value` with every float as the float32 it was (the CLI's JSON prints a float32
    exactly, the module its shortest form), for bit-for-bit comparisons."""
    if isinstance(value, float):
        return float(np.float32(value))
    if isinstance(value, (list, tuple)):
        return [f32(v) for v in value]
    if isinstance(value, dict):
        return {k: f32(v) for k, v in value.items()}
    return value


def without_timing(shot):
    """A moving-subject shot's document less what depends on the machine (the planning
    time) and what only the module adds (each frame's "pose_tuple", "export")."""
    doc = {k: v for k, v in shot.items() if k != "export"}
    doc["metrics"] = {k: v for k, v in shot["metrics"].items() if k != "planning_s"}
    doc["frames"] = [{k: v for k, v in f.items() if k != "pose_tuple"} for f in shot["frames"]]
    return doc
