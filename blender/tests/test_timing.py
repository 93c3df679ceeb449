"""A default tour of the 35k-triangle living room from inside Blender against `gait
tour` on the same file: both printed; held to 1.5 x the CLI's time plus 2 s, loose
enough for a machine shared with other jobs (the figures are reported, not asserted
tightly)."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import bpy
import pytest

from conftest import LIVING_ROOM


def test_blender_tour_takes_about_as_long_as_the_cli(living_room):
    cli = os.environ.get("GAIT_BIN") or str(Path(os.environ.get("CARGO_TARGET_DIR", Path.home() / ".cache/gait/target")) / "debug" / "gait")
    if not Path(cli).is_file():
        pytest.fail(f"{cli}: the gait CLI is not built (GAIT_BIN or $CARGO_TARGET_DIR/debug/gait)")
    start = time.monotonic()
    assert bpy.ops.gait.suggest_tour() == {"FINISHED"}
    blender_s = time.monotonic() - start
    start = time.monotonic()
    subprocess.run([cli, "tour", "--scene", str(LIVING_ROOM)], check=True, capture_output=True, timeout=600)
    cli_s = time.monotonic() - start
    print(f"\nliving room tour: Blender add-on {blender_s:.2f} s (scene read, upload, plan, keys), gait tour {cli_s:.2f} s")
    assert blender_s <= 1.5 * cli_s + 2.0, f"the add-on took {blender_s:.1f} s, gait tour {cli_s:.1f} s"
