"""Tests of examples/usd_batch/usd_batch.py, the USD batch-authoring script.

The script runs as a subprocess (sys.executable) on a folder with copies of USD Working
Group assets, a Z-up centimeter room authored here with pxr, and a broken file; the
layers it writes are then read back with Pixar's usd-core. Budgets are tiny so the
batch runs in seconds on 2 CPU cores.
"""

import hashlib
import importlib.util
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "examples" / "usd_batch" / "usd_batch.py"
WG = REPO.parent / "shared" / "usd-wg" / "test_assets"

#: Working Group assets copied into the batch folder (paths under test_assets).
WG_ASSETS = [
    "foundation/stage_configuration/metersPerUnit/metersPerUnit_mix.usda",
    # Sublayers of metersPerUnit_mix: copied so it composes; parts of it, and excluded
    # from the batch here besides (test_sublayers_are_parts_without_excludes).
    "foundation/stage_configuration/metersPerUnit/metersPerUnit_1.usda",
    "foundation/stage_configuration/metersPerUnit/metersPerUnit_10.usda",
]
EXCLUDES = ["metersPerUnit_1.usda", "metersPerUnit_10.usda"]
ROOM = "room/room_zup_cm.usda"
BROKEN = "broken.usda"
#: Planned assets, relative to the batch folder, and those expected to fail.
EXPECTED_OK = ["room/room_zup_cm.usda", "wg/foundation/stage_configuration/metersPerUnit/metersPerUnit_mix.usda"]
EXPECTED_FAILED = [BROKEN]
FAST = [
    "--popsize", "4", "--generations", "1", "-k", "2",
    "--start-candidates", "2", "--samples", "8", "--shot-generations", "1",
]
TOUR_FRAMES = 151


def load_script():
    """The script as a module (for its pure functions)."""
    spec = importlib.util.spec_from_file_location("usd_batch", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_script(*args, timeout=600):
    env = dict(os.environ)
    env.setdefault("XDG_RUNTIME_DIR", "/tmp")
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True, env=env, timeout=timeout)


def sha256_tree(folder):
    """{relative path: sha256} of every file under folder."""
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(Path(folder).rglob("*"))
        if p.is_file()
    }


# --------------------------------------------------------------------------------------
# Building the batch folder


def box_mesh(stage, path, lo, hi):
    """A closed axis-aligned box as a UsdGeom.Mesh with outward (right-handed) faces."""
    from pxr import Gf, UsdGeom

    corners = [Gf.Vec3f(hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2]) for i in range(8)]
    quads = [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]]
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(corners)
    mesh.CreateFaceVertexCountsAttr([4] * 6)
    mesh.CreateFaceVertexIndicesAttr([i for q in quads for i in q])
    mesh.CreateExtentAttr([Gf.Vec3f(*lo), Gf.Vec3f(*hi)])
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    return mesh


def author_room(path):
    """A Z-up, centimeter room: 4 x 3 m floor, four 2.5 m walls (meshes), a 60 cm cube
    in the middle."""
    from pxr import Gf, Usd, UsdGeom

    path.parent.mkdir(parents=True, exist_ok=True)
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    room = UsdGeom.Xform.Define(stage, "/Room")
    stage.SetDefaultPrim(room.GetPrim())
    slabs = {
        "Floor": ((-210, -160, -10), (210, 160, 0)),
        "WallNorth": ((-210, 150, 0), (210, 160, 250)),
        "WallSouth": ((-210, -160, 0), (210, -150, 250)),
        "WallEast": ((200, -150, 0), (210, 150, 250)),
        "WallWest": ((-210, -150, 0), (-200, 150, 250)),
    }
    for name, (lo, hi) in slabs.items():
        box_mesh(stage, f"/Room/{name}", lo, hi).CreateDisplayColorAttr([Gf.Vec3f(0.8, 0.75, 0.7)])
    box = UsdGeom.Cube.Define(stage, "/Room/Box")
    box.CreateSizeAttr(60.0)
    box.CreateDisplayColorAttr([Gf.Vec3f(0.7, 0.2, 0.1)])
    box.AddTranslateOp().Set(Gf.Vec3d(0, 0, 30))
    stage.GetRootLayer().Save()


def make_batch_folder(folder):
    """The batch input: Working Group copies under wg/, the room, a broken file."""
    for rel in WG_ASSETS:
        target = folder / "wg" / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(WG / rel, target)
    author_room(folder / ROOM)
    (folder / BROKEN).write_bytes(b"\x00\x9f garbage, not a USD layer \xff\xfe" * 8)


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    """One --jobs 1 run over the batch folder: its process, JSON summary and hashes."""
    pytest.importorskip("pxr")
    pytest.importorskip("gait")
    root = tmp_path_factory.mktemp("batch")
    folder = root / "assets"
    make_batch_folder(folder)
    before = sha256_tree(folder)
    summary = root / "summary.json"
    excludes = [a for pattern in EXCLUDES for a in ("--exclude", pattern)]
    proc = run_script(folder, *FAST, *excludes, "--json", summary)
    assert summary.exists(), proc.stderr
    document = json.loads(summary.read_text())
    results = {r["asset"]: r for r in document["assets"]}
    return SimpleNamespace(proc=proc, folder=folder, before=before, results=results, excludes=excludes)


def ok_results(batch):
    return [batch.results[a] for a in EXPECTED_OK]


# --------------------------------------------------------------------------------------
# The batch run


def test_batch_reports_every_asset_and_fails_only_the_broken_file(batch):
    assert sorted(batch.results) == sorted(EXPECTED_OK + EXPECTED_FAILED), batch.proc.stderr
    for asset in EXPECTED_OK:
        assert batch.results[asset]["status"] == "ok", batch.results[asset]["reason"]
    assert batch.proc.returncode == 1, batch.proc.stdout + batch.proc.stderr
    lines = batch.proc.stdout.splitlines()
    assert lines[0].split()[:3] == ["asset", "status", "reason"]
    for asset in EXPECTED_OK + EXPECTED_FAILED:
        row = next(line for line in lines if line.startswith(asset + " "))
        assert row.split()[1] == batch.results[asset]["status"]
    assert "done 2, failed 1" in batch.proc.stdout
    # Without a terminal: one progress line per asset on stderr.
    assert sum(line.startswith("[") and "/3]" in line for line in batch.proc.stderr.splitlines()) == 3


def test_broken_file_is_reported_with_its_name(batch):
    broken = batch.results[BROKEN]
    assert broken["status"] == "failed"
    assert "broken.usda" in broken["reason"]
    assert "\n" not in broken["reason"]
    assert not (batch.folder / "broken.gait.usda").exists()
    row = next(line for line in batch.proc.stdout.splitlines() if line.startswith(BROKEN))
    assert "failed" in row and "broken.usda" in row[len(BROKEN):]


def test_originals_are_untouched_and_only_layers_are_added(batch):
    after = sha256_tree(batch.folder)
    assert {k: after[k] for k in batch.before} == batch.before
    added = sorted(set(after) - set(batch.before))
    stems = [a[: -len(Path(a).suffix)] for a in EXPECTED_OK]
    # A camera layer and a contact sheet per planned asset, one summary sheet.
    assert added == sorted([s + ".gait.usda" for s in stems] + [s + ".gait.png" for s in stems] + ["gait_summary.png"])


def test_tour_camera_is_sampled_at_every_frame(batch):
    from pxr import Gf, Sdf, Usd, UsdGeom

    for result in ok_results(batch):
        frames = result["tour"]["frames"]
        assert len(frames) == TOUR_FRAMES
        stage = Usd.Stage.Open(result["layer"])
        prim = stage.GetPrimAtPath("/GaitCameras/Tour")
        assert prim.IsA(UsdGeom.Camera), result["layer"]
        camera = UsdGeom.Camera(prim)
        ops = UsdGeom.Xformable(prim).GetOrderedXformOps()
        assert [op.GetOpType() for op in ops] == [UsdGeom.XformOp.TypeTransform]
        assert len(ops[0].GetAttr().GetTimeSamples()) == TOUR_FRAMES
        focal = camera.GetFocalLengthAttr()
        assert focal.GetTimeSamples() == [float(i) for i in range(TOUR_FRAMES)]
        assert camera.GetHorizontalApertureAttr().Get() == pytest.approx(20.955)
        assert camera.GetVerticalApertureAttr().Get() == pytest.approx(20.955)
        fov = camera.GetCamera(Usd.TimeCode(0)).GetFieldOfView(Gf.Camera.FOVVertical)
        assert fov == pytest.approx(60.0, abs=1e-3)
        mpu = result["stage"]["meters_per_unit"]
        near, far = camera.GetClippingRangeAttr().Get()
        assert (near, far) == (pytest.approx(0.05 / mpu, rel=1e-6), pytest.approx(1000 / mpu, rel=1e-6))
        layer = Sdf.Layer.FindOrOpen(result["layer"])
        fps = result["tour"]["fps"]
        assert (layer.timeCodesPerSecond, layer.framesPerSecond) == (fps, fps)
        assert (layer.startTimeCode, layer.endTimeCode) == (0, TOUR_FRAMES - 1)


def test_shot_cameras_exist(batch):
    from pxr import Usd, UsdGeom

    for result in ok_results(batch):
        stage = Usd.Stage.Open(result["layer"])
        shots = [p for p in stage.GetPrimAtPath("/GaitCameras").GetChildren() if p.GetName().startswith("Shot_")]
        assert [p.GetName() for p in shots] == [f"Shot_{i:02d}" for i in range(len(result["shot_poses"]))]
        assert 1 <= len(shots) == result["shots"] <= 2
        for prim in shots:
            assert prim.IsA(UsdGeom.Camera)
            assert not prim.GetAttribute("xformOp:transform").GetTimeSamples()


def test_layer_sublayers_the_original_and_keeps_its_units(batch):
    from pxr import Sdf, Usd, UsdGeom

    for result in ok_results(batch):
        layer = Sdf.Layer.FindOrOpen(result["layer"])
        assert len(layer.subLayerPaths) == 1
        sub = layer.subLayerPaths[0]
        assert not os.path.isabs(sub)
        assert os.path.samefile(layer.ComputeAbsolutePath(sub), result["path"])
        original = Usd.Stage.Open(result["path"])
        composed = Usd.Stage.Open(result["layer"])
        assert UsdGeom.GetStageUpAxis(composed) == UsdGeom.GetStageUpAxis(original)
        assert UsdGeom.GetStageMetersPerUnit(composed) == UsdGeom.GetStageMetersPerUnit(original)
        assert composed.GetDefaultPrim().GetPath() == original.GetDefaultPrim().GetPath()
        paths = [p.GetPath() for p in original.Traverse()]
        assert paths
        assert all(composed.GetPrimAtPath(p).IsValid() for p in paths)
    room = batch.results[EXPECTED_OK[0]]["stage"]
    assert (room["up_axis"], room["meters_per_unit"]) == ("Z", 0.01)


def stage_vector(v, up_axis):
    """A +Y-up world vector in a stage's axes (the importer's (x, y, z) -> (x, z, -y),
    inverted)."""
    x, y, z = v
    return (x, -z, y) if up_axis == "Z" else (x, y, z)


def forward(pose):
    """World view direction of a gait pose (yaw 0 looks along -Z, yaw > 0 turns left)."""
    yaw, pitch = pose["yaw"], pose["pitch"]
    return (-math.sin(yaw) * math.cos(pitch), math.sin(pitch), -math.cos(yaw) * math.cos(pitch))


def assert_camera_at(prim, time, pose, units):
    from pxr import Gf, UsdGeom

    m = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(time)
    mpu = units["meters_per_unit"]
    expected = [c / mpu for c in stage_vector(pose["position"], units["up_axis"])]
    got = m.ExtractTranslation()
    scale = max(1.0, max(abs(c) for c in expected))
    assert list(got) == pytest.approx(expected, abs=1e-5 * scale), prim.GetPath()
    view = m.TransformDir(Gf.Vec3d(0, 0, -1)).GetNormalized()
    assert list(view) == pytest.approx(stage_vector(forward(pose), units["up_axis"]), abs=1e-5)


def test_cameras_stand_where_the_tour_and_shots_say(batch):
    from pxr import Usd

    for result in ok_results(batch):
        stage = Usd.Stage.Open(result["layer"])
        units = result["stage"]
        frames = result["tour"]["frames"]
        tour = stage.GetPrimAtPath("/GaitCameras/Tour")
        for i in (0, len(frames) // 2, len(frames) - 1):
            assert_camera_at(tour, Usd.TimeCode(i), frames[i], units)
        for i, shot in enumerate(result["shot_poses"]):
            assert_camera_at(stage.GetPrimAtPath(f"/GaitCameras/Shot_{i:02d}"), Usd.TimeCode.Default(), shot["pose"], units)


def test_parallel_jobs_give_the_same_results(batch, tmp_path):
    folder = tmp_path / "assets"
    make_batch_folder(folder)
    summary = tmp_path / "summary.json"
    proc = run_script(folder, *FAST, *batch.excludes, "--jobs", "2", "--json", summary)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    results = {r["asset"]: r for r in json.loads(summary.read_text())["assets"]}
    assert sorted(results) == sorted(batch.results)
    for asset, serial in batch.results.items():
        parallel = results[asset]
        assert parallel["status"] == serial["status"]
        if serial["status"] != "ok":
            continue
        for key in ("tour", "shot_poses", "tour_return", "shots", "stage"):
            assert parallel[key] == serial[key], (asset, key)
        assert Path(parallel["layer"]).read_bytes() == Path(serial["layer"]).read_bytes(), asset


def test_out_dir_layers_still_resolve(tmp_path):
    pytest.importorskip("pxr")
    pytest.importorskip("gait")
    from pxr import Usd

    folder = tmp_path / "assets"
    folder.mkdir()
    author_room(folder / ROOM)
    out = tmp_path / "cameras"
    proc = run_script(folder, *FAST, "-k", "1", "--out-dir", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    layer = out / "room" / "room_zup_cm.gait.usda"
    assert layer.exists() and not (folder / "room" / "room_zup_cm.gait.usda").exists()
    composed = Usd.Stage.Open(str(layer))
    assert composed.GetPrimAtPath("/Room/Box").IsValid()
    assert composed.GetPrimAtPath("/GaitCameras/Tour").IsValid()


# --------------------------------------------------------------------------------------
# Without gait


def test_missing_folder_is_a_usage_error(tmp_path):
    proc = run_script(tmp_path / "nowhere")
    assert proc.returncode == 2
    assert "does not exist" in proc.stderr


def test_ray_without_ray_installed_is_a_clear_error(tmp_path):
    if importlib.util.find_spec("ray") is not None:
        pytest.skip("ray is installed")
    proc = run_script(tmp_path, "--ray", "auto")
    assert proc.returncode == 2
    assert "ray package" in proc.stderr


def test_assets_are_found_sorted_without_own_layers(tmp_path):
    usd_batch = load_script()
    for rel in ["b/z.usdc", "a.usda", "b/a.USD", "c/x.gait.usda", "c/x.usdz", "notes.txt", "c/x.usda.tmp", "_skip/s.usd"]:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_bytes(b"")
    assert usd_batch.find_assets(str(tmp_path)) == ["_skip/s.usd", "a.usda", "b/a.USD", "b/z.usdc", "c/x.usdz"]
    assert usd_batch.find_assets(str(tmp_path), ["_skip/*", "z.usdc"]) == ["a.usda", "b/a.USD", "c/x.usdz"]
    layer = usd_batch.layer_path_for(str(tmp_path), "b/z.usdc", str(tmp_path / "out"))
    assert layer == str(tmp_path / "out" / "b" / "z.gait.usda")
    assert usd_batch.sublayer_path(layer, str(tmp_path / "b" / "z.usdc")) == "../../b/z.usdc"


def test_sublayers_are_parts_without_excludes(tmp_path):
    """Without --exclude the mix's sublayers are found as parts of it, not assets."""
    pytest.importorskip("pxr")
    usd_batch = load_script()
    make_batch_folder(tmp_path)
    files = usd_batch.find_usd_files(str(tmp_path))
    mix = "wg/" + WG_ASSETS[0]
    assert usd_batch.find_parts(str(tmp_path), files) == {"wg/" + rel: [mix] for rel in WG_ASSETS[1:]}
    args = usd_batch.parse_args([str(tmp_path), "--no-sheets"])
    roots, parts = usd_batch.select_assets(args)
    assert roots == sorted([BROKEN, ROOM, mix])
    assert [(r["asset"], r["status"], r["reason"]) for r in parts] == [
        ("wg/" + rel, "skipped", f"part of {mix}") for rel in WG_ASSETS[1:]]
    args = usd_batch.parse_args([str(tmp_path), "--no-sheets", "--pattern", "*_1.usda", "--pattern", "room_*"])
    assert usd_batch.select_assets(args) == (sorted([ROOM, "wg/" + WG_ASSETS[1]]), [])


def test_layer_authoring_with_pxr_only(tmp_path):
    """build_layer on hand-made matrices: a Z-up centimeter stage with 3 frames."""
    pytest.importorskip("pxr")
    from pxr import Usd, UsdGeom

    usd_batch = load_script()
    author_room(tmp_path / "room.usda")
    units = usd_batch.stage_units(str(tmp_path / "room.usda"))
    assert units == {"up_axis": "Z", "meters_per_unit": 0.01, "default_prim": "Room"}
    frames = [[[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [10.0 * i, -20, 150, 1]] for i in range(3)]
    shot = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [5, 6, 7, 1]]
    text = usd_batch.build_layer("room.usda", units, 30.0, frames, [shot], 18.15, note={"seed": 3})
    usd_batch.write_atomically(str(tmp_path / "room.gait.usda"), text)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["room.gait.usda", "room.usda"]
    stage = Usd.Stage.Open(str(tmp_path / "room.gait.usda"))
    assert stage.GetPrimAtPath("/Room/Box").IsValid()
    assert (UsdGeom.GetStageUpAxis(stage), UsdGeom.GetStageMetersPerUnit(stage)) == ("Z", 0.01)
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode(), stage.GetTimeCodesPerSecond()) == (0, 2, 30)
    tour = UsdGeom.Xformable(stage.GetPrimAtPath("/GaitCameras/Tour"))
    assert list(tour.ComputeLocalToWorldTransform(Usd.TimeCode(2)).ExtractTranslation()) == [20, -20, 150]
    shot_prim = UsdGeom.Xformable(stage.GetPrimAtPath("/GaitCameras/Shot_00"))
    assert list(shot_prim.ComputeLocalToWorldTransform(Usd.TimeCode.Default()).ExtractTranslation()) == [5, 6, 7]
    assert stage.GetRootLayer().customLayerData == {"gaitUsdBatch": {"seed": 3}}
