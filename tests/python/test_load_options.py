"""`gait.Scene.load`'s load options (docs/architecture.md § Hardening): the limits and
the asset root, the same options the CLI's `--max-*` / `--asset-root` /
`--allow-outside-assets` set."""

import json
import pathlib

import numpy as np
import pytest

gait = pytest.importorskip("gait")

# A 4 m x 4 m floor and a 1 m box standing on it (+Y up, meters): 14 triangles.
_FLOOR = [[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]]
_BOX = [[x, y, z] for y in (0, 1) for z in (-0.5, 0.5) for x in (-0.5, 0.5)]
_TRIANGLES = [[0, 2, 1], [0, 3, 2]]
for q in ([0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]):
    _TRIANGLES += [[4 + q[0], 4 + q[1], 4 + q[2]], [4 + q[0], 4 + q[2], 4 + q[3]]]
TRIANGLES = len(_TRIANGLES)


def write_gltf(gltf_path, buffer_path, uri):
    """A glTF at `gltf_path` whose one buffer, written to `buffer_path`, it names `uri`."""
    positions = np.array(_FLOOR + _BOX, np.float32)
    indices = np.array(_TRIANGLES, np.uint16).reshape(-1)
    data = positions.tobytes() + indices.tobytes()
    buffer_path.parent.mkdir(parents=True, exist_ok=True)
    buffer_path.write_bytes(data)
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "room"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"uri": uri, "byteLength": len(data)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": positions.nbytes},
            {"buffer": 0, "byteOffset": positions.nbytes, "byteLength": indices.nbytes},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3", "min": positions.min(0).tolist(), "max": positions.max(0).tolist()},
            {"bufferView": 1, "componentType": 5123, "count": len(indices), "type": "SCALAR"},
        ],
    }
    gltf_path.parent.mkdir(parents=True, exist_ok=True)
    gltf_path.write_text(json.dumps(doc))
    return gltf_path


@pytest.fixture
def outside_scene(tmp_path):
    """tmp_path/scene/s.gltf whose buffer is tmp_path/outside.bin ("../outside.bin")."""
    return write_gltf(tmp_path / "scene" / "s.gltf", tmp_path / "outside.bin", "../outside.bin")


def test_the_test_scene_loads_when_its_buffer_is_inside(tmp_path):
    # The control: the same scene with its buffer in its own folder loads by default,
    # so a refusal below is about where the buffer is, not about the file.
    path = write_gltf(tmp_path / "scene" / "s.gltf", tmp_path / "scene" / "inside.bin", "inside.bin")
    scene = gait.Scene.load(str(path), aesthetic_size=32)
    assert scene.triangle_count == TRIANGLES


def test_a_buffer_outside_the_scene_folder_is_refused_by_default(outside_scene):
    # Needs the glTF importer's asset-root enforcement (importers/src/gltf).
    with pytest.raises(gait.GaitError) as raised:
        gait.Scene.load(str(outside_scene), aesthetic_size=32)
    message = str(raised.value)
    assert "../outside.bin" in message and "outside" in message.replace("../outside.bin", ""), message
    assert "s.gltf" in message, message


def test_allow_outside_assets_loads_it(outside_scene):
    scene = gait.Scene.load(str(outside_scene), aesthetic_size=32, allow_outside_assets=True)
    assert scene.triangle_count == TRIANGLES
    assert scene.render([scene.sample_pose(0)], 16)["rgb"].shape == (1, 16, 16, 3)


def test_asset_root_names_the_library_that_holds_the_buffer(outside_scene, tmp_path):
    # tmp_path is the library: the scene's ../outside.bin lies inside it.
    for root in (str(tmp_path), tmp_path):
        assert gait.Scene.load(str(outside_scene), aesthetic_size=32, asset_root=root).triangle_count == TRIANGLES
    # A root that does not hold the scene is refused, naming the scene.
    beside = tmp_path / "beside"
    beside.mkdir()
    with pytest.raises(gait.GaitError, match="s.gltf.*not under the asset root"):
        gait.Scene.load(str(outside_scene), aesthetic_size=32, asset_root=beside)


def test_the_working_directory_is_the_default_asset_root(outside_scene, tmp_path, monkeypatch):
    # Run from the library's root folder, its scenes read anything under it by default,
    # given as a relative path too; nothing above it.
    monkeypatch.chdir(tmp_path)
    assert gait.Scene.load("scene/s.gltf", aesthetic_size=32).triangle_count == TRIANGLES
    monkeypatch.chdir(tmp_path / "scene")
    with pytest.raises(gait.GaitError, match="outside the asset root"):
        gait.Scene.load("s.gltf", aesthetic_size=32)


def test_max_triangles_refuses_a_bigger_scene(tmp_path):
    # Needs the glTF importer's budget (importers/src/gltf).
    path = write_gltf(tmp_path / "s.gltf", tmp_path / "s.bin", "s.bin")
    assert gait.Scene.load(str(path), aesthetic_size=32, max_triangles=TRIANGLES).triangle_count == TRIANGLES
    with pytest.raises(gait.GaitError, match="max_triangles") as raised:
        gait.Scene.load(str(path), aesthetic_size=32, max_triangles=TRIANGLES - 1)
    assert "s.gltf" in str(raised.value)


def test_max_file_bytes_refuses_a_bigger_buffer(tmp_path):
    # Needs the glTF importer's budget (importers/src/gltf).
    path = write_gltf(tmp_path / "s.gltf", tmp_path / "s.bin", "s.bin")
    with pytest.raises(gait.GaitError, match="max_file_bytes"):
        gait.Scene.load(str(path), aesthetic_size=32, max_file_bytes=64)


def test_none_and_generous_limits_load_as_the_defaults(tmp_path):
    path = write_gltf(tmp_path / "s.gltf", tmp_path / "s.bin", "s.bin")
    plain = gait.Scene.load(str(path), aesthetic_size=32)
    explicit = gait.Scene.load(str(path), aesthetic_size=32, max_file_bytes=None, max_triangles=10**12, max_instances=2**64 - 1, max_texture_bytes=10**12, max_nesting_depth=2**32 - 1)
    assert explicit.fingerprint == plain.fingerprint


@pytest.mark.parametrize(
    "name, value",
    [
        ("max_triangles", -1),
        ("max_file_bytes", 2**64),
        ("max_instances", 1.5),
        ("max_texture_bytes", "10"),
        ("max_nesting_depth", 2**32),
        ("max_nesting_depth", True),
        ("max_texture_side", 2**32),
    ],
)
def test_a_bad_limit_is_a_gait_error_naming_it(tmp_path, name, value):
    path = write_gltf(tmp_path / "s.gltf", tmp_path / "s.bin", "s.bin")
    with pytest.raises(gait.GaitError, match=name) as raised:
        gait.Scene.load(str(path), **{name: value})
    assert repr(value) in str(raised.value)


def test_builtin_scenes_take_the_options():
    # Built-in scenes read no files: the options are accepted and change nothing.
    a = gait.Scene.load("builtin:room", aesthetic_size=32)
    b = gait.Scene.load("builtin:room", aesthetic_size=32, max_triangles=1, allow_outside_assets=True)
    assert a.fingerprint == b.fingerprint



MESHES = pathlib.Path(__file__).resolve().parents[1] / "data" / "meshes"


@pytest.mark.parametrize("file,meshes,triangles", [("table.obj", 5, 60), ("bracket.stl", 1, 24), ("pyramid.ply", 1, 6)])
def test_obj_stl_and_ply_scenes_load(file, meshes, triangles):
    # tests/data/meshes: a table with its MTL, a CAD bracket (+Z up), a coloured scan.
    scene = gait.Scene.load(str(MESHES / file), aesthetic_size=32)
    assert (scene.mesh_count, scene.triangle_count) == (meshes, triangles)
    assert scene.kind == "object"
    assert scene.render([scene.sample_pose(0)], 16)["rgb"].shape == (1, 16, 16, 3)
