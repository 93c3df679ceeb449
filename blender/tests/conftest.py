"""Fixtures for the add-on's tests under headless bpy (Blender as a Python module).

The add-on is imported from blender/ (the same files the extension zip holds) and
registered once; each test starts from Blender's empty factory scene.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import bpy  # noqa: E402

import gait_blender  # noqa: E402

ROOT = HERE.parent.parent
LIVING_ROOM = ROOT.parent / "shared" / "scenes" / "living-room" / "furnished_living_room.gltf"


@pytest.fixture(scope="session", autouse=True)
def registered():
    gait_blender.register()
    yield
    gait_blender.unregister()


@pytest.fixture
def empty():
    """Blender's empty factory scene, 30 fps, 1 m per unit."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 30, 1.0
    return scene


def add(kind: str, name: str, **kw):
    getattr(bpy.ops.mesh, f"primitive_{kind}_add")(**kw)
    obj = bpy.context.active_object
    obj.name = name
    return obj


def flat_material(name: str, rgba):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    material.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = rgba
    return material


@pytest.fixture
def room(empty):
    """A 6 x 6 x 3 m room (a cube seen from inside) with a red monkey, a green sphere
    and a blue cone on its floor."""
    walls = add("cube", "Room", size=1, location=(0, 0, 1.5))
    walls.scale = (6, 6, 3)
    walls.data.materials.append(flat_material("walls", (0.7, 0.7, 0.65, 1)))
    monkey = add("monkey", "Suzanne", size=1.0, location=(1.2, 1.0, 0.6))
    monkey.data.materials.append(flat_material("red", (0.8, 0.05, 0.05, 1)))
    sphere = add("uv_sphere", "Ball", radius=0.5, location=(-1.4, -0.8, 0.5))
    sphere.data.materials.append(flat_material("green", (0.05, 0.7, 0.1, 1)))
    cone = add("cone", "Cone", radius1=0.5, depth=1.2, location=(-1.2, 1.6, 0.6))
    cone.data.materials.append(flat_material("blue", (0.05, 0.1, 0.8, 1)))
    bpy.context.view_layer.update()
    return empty


@pytest.fixture
def living_room(empty):
    """The shared furnished living room (35k triangles), imported with Blender's glTF
    importer."""
    if not LIVING_ROOM.is_file():
        pytest.fail(f"{LIVING_ROOM}: missing (the shared scenes folder beside the repository)")
    bpy.ops.import_scene.gltf(filepath=str(LIVING_ROOM))
    bpy.context.view_layer.update()
    return empty


#: Options that keep a test's plan small on 2 cores.
SMALL = dict(planner="GREEDY", popsize=6, generations=2)
