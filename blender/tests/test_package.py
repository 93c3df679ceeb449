"""The extension zip: its structure, a valid wheel inside, and Blender's own "Install
from Disk" (extensions.package_install_files) installing and enabling it in a fresh
user folder, where the operators then run on the wheels it brought."""

from __future__ import annotations

import base64
import hashlib
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def extension(tmp_path_factory) -> Path:
    """The zip blender/ci.sh built (GAIT_BLENDER_ZIP), else one built here."""
    given = os.environ.get("GAIT_BLENDER_ZIP")
    if given:
        return Path(given)
    out = tmp_path_factory.mktemp("dist")
    lines = subprocess.run([sys.executable, str(HERE.parent / "build.py"), "--out", str(out)], check=True, capture_output=True, text=True).stdout.split()
    return Path(lines[-1])


def test_zip_holds_the_manifest_the_addon_and_its_wheels(extension):
    with zipfile.ZipFile(extension) as z:
        names = set(z.namelist())
        manifest = tomllib.loads(z.read("blender_manifest.toml").decode())
        assert manifest["id"] == "gait_blender" and manifest["type"] == "add-on"
        assert manifest["blender_version_min"] >= "4.2.0" and manifest["schema_version"] == "1.0.0"
        assert {"__init__.py", "convert.py", "core.py", "extract.py", "planning.py"} <= names
        wheels = [w.removeprefix("./") for w in manifest["wheels"]]
        assert wheels and set(wheels) <= names
        gait_wheel = next(w for w in wheels if Path(w).name.startswith("gait-"))
        assert gait_wheel.endswith("-cp39-abi3-linux_x86_64.whl")
        z.extract(gait_wheel, extension.parent / "check")
    with zipfile.ZipFile(extension.parent / "check" / gait_wheel) as w:
        record = w.read(next(n for n in w.namelist() if n.endswith(".dist-info/RECORD"))).decode().splitlines()
        listed = {line.split(",")[0] for line in record}
        assert listed == set(w.namelist())
        for line in record:
            name, digest, size = line.split(",")
            if not digest:
                continue
            data = w.read(name)
            assert digest == "sha256=" + base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
            assert int(size) == len(data)
        assert "gait/_gait.abi3.so" in listed and "gait/__init__.py" in listed
        metadata = w.read(next(n for n in w.namelist() if n.endswith("METADATA"))).decode()
        assert "Name: gait" in metadata and "Requires-Dist: numpy" in metadata


INSTALL = """
import sys, bpy
r = bpy.ops.extensions.package_install_files(filepath=sys.argv[-1], repo="user_default", enable_on_install=True)
assert r == {"FINISHED"}, r
assert hasattr(bpy.types.Scene, "gait"), "the add-on registered its settings"
print("installed")
"""

# Runs on the wheels the extension installed, put first on the path, not the venv's.
RUN = """
import sys, glob
site = glob.glob(sys.argv[-1] + "/extensions/.local/lib/python3*/site-packages")[0]
sys.path.insert(0, site)
import bpy, addon_utils
bpy.ops.wm.read_factory_settings(use_empty=True)
addon_utils.enable("bl_ext.user_default.gait_blender", default_set=True)
import gait, gymnasium
assert gait.__file__.startswith(site) and gymnasium.__file__.startswith(site), (gait.__file__, gymnasium.__file__)
bpy.ops.mesh.primitive_cube_add(size=6, location=(0, 0, 1.5))
bpy.ops.mesh.primitive_monkey_add(location=(1, 1, 0.5))
assert bpy.ops.gait.suggest_tour(planner="GREEDY", popsize=6, generations=2) == {"FINISHED"}
print("gait from", gait.__file__, "keys", len(bpy.data.objects["GAIT Tour"].animation_data.action.fcurves[0].keyframe_points))
"""


def test_blender_installs_and_enables_the_zip(extension, tmp_path):
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path))
    done = subprocess.run([sys.executable, "-c", INSTALL, str(extension)], env=env, capture_output=True, text=True, timeout=600)
    assert "installed" in done.stdout, done.stdout[-3000:] + done.stderr[-3000:]
    assert list(tmp_path.glob("extensions/.local/lib/python3*/site-packages/gait/_gait.abi3.so"))
    assert (tmp_path / "extensions" / "user_default" / "gait_blender" / "__init__.py").is_file()
    if not os.environ.get("GAIT_BLENDER_ZIP"):
        pytest.skip("the zip built here bundles no gymnasium wheels (blender/ci.sh's does); the run on its wheels alone is left to that")
    ran = subprocess.run([sys.executable, "-c", RUN, str(tmp_path)], env=env, capture_output=True, text=True, timeout=600)
    assert "keys 121" in ran.stdout  # factory settings: 24 fps, 5 s, ran.stdout[-3000:] + ran.stderr[-3000:]
