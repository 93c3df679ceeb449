"""Tests of examples/usd_batch/usd_batch.py on asset libraries: root layers and parts,
assets without geometry, --pattern, contact sheets, object assets in centimeters and Z up.

The library is tests/data/usd_objects (written by its make_objects.py with pxr): a
teapot split over seven files (one root), a chair, a cup set that references one cup
three times. The script runs as a subprocess with tiny budgets; the layers and sheets it
writes are read back with pxr and pillow.
"""

import importlib.util
import json
import math
import shutil
from pathlib import Path
from types import SimpleNamespace

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "examples" / "usd_batch" / "usd_batch.py"
OBJECTS = REPO / "tests" / "data" / "usd_objects"
WG = REPO.parent / "shared" / "usd-wg" / "test_assets"
PRIMITIVES = WG / "schemaTests" / "usdGeom" / "primitives"

ROOTS = ["chair/chair.usda", "cup_set/cup_set.usda", "teapot/teapot.usda"]
#: Every part of the library and the root it belongs to.
PARTS = {
    "cup_set/cup.usda": "cup_set/cup_set.usda",
    "teapot/geo/body.usda": "teapot/teapot.usda",
    "teapot/geo/handle.usda": "teapot/teapot.usda",
    "teapot/geo/spout.usda": "teapot/teapot.usda",
    "teapot/geo/teapot_geometry.usda": "teapot/teapot.usda",
    "teapot/teapot_materials.usda": "teapot/teapot.usda",
    "teapot/teapot_payload.usda": "teapot/teapot.usda",
}
FAST = [
    "--popsize", "8", "--generations", "2", "-k", "2", "--start-candidates", "4",
    "--samples", "16", "--shot-generations", "1",
]
TOUR_FRAMES = 151
SHOTS = 2
#: The sheets' background (usd_batch.SHEET_BACKGROUND).
BACKGROUND = (34, 36, 40)


# The script as a module and as a process, as the batch's own tests run it.
from test_usd_batch import load_script, run_script  # noqa: E402


def usd_files(folder, suffix=".usda"):
    return sorted(p.relative_to(folder).as_posix() for p in Path(folder).rglob("*" + suffix))


def needs_gait():
    pytest.importorskip("pxr")
    pytest.importorskip("gait")
    pytest.importorskip("PIL")
    pytest.importorskip("numpy")


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    """One run over a copy of tests/data/usd_objects: its process, results and folder."""
    needs_gait()
    root = tmp_path_factory.mktemp("library")
    folder = root / "objects"
    shutil.copytree(OBJECTS, folder)
    summary = root / "summary.json"
    proc = run_script(folder, *FAST, "--json", summary)
    assert summary.exists(), proc.stdout + proc.stderr
    document = json.loads(summary.read_text())
    results = {r["asset"]: r for r in document["assets"]}
    return SimpleNamespace(proc=proc, folder=folder, document=document, results=results)


# --------------------------------------------------------------------------------------
# Roots and parts


def test_only_the_root_layers_get_camera_layers(library):
    assert library.proc.returncode == 0, library.proc.stdout + library.proc.stderr
    assert sorted(library.results) == sorted(ROOTS + list(PARTS))
    for rel in ROOTS:
        assert library.results[rel]["status"] == "ok", library.results[rel]["reason"]
    for rel, owner in PARTS.items():
        result = library.results[rel]
        assert (result["status"], result["reason"], result["layer"]) == ("skipped", f"part of {owner}", None)
    layers = usd_files(library.folder, ".gait.usda")
    assert layers == sorted(r[: -len(".usda")] + ".gait.usda" for r in ROOTS)
    assert "3 assets, done 3, failed 0, no geometry 0, parts skipped 7" in library.proc.stdout
    # Parts are reported, with their reason, on stderr and in the table.
    for rel, owner in PARTS.items():
        assert any(rel in line and f"part of {owner}" in line for line in library.proc.stderr.splitlines()), rel
        row = next(line for line in library.proc.stdout.splitlines() if line.startswith(rel + " "))
        assert row.split()[1:5] == ["skipped", "part", "of", owner]
    assert library.document["counts"] == {"files": 10, "assets": 3, "done": 3, "failed": 0, "no_geometry": 0,
                                          "parts": 7, "sheet_failed": 0}


def test_layers_hold_the_tour_and_shots_in_centimeters_and_z_up(library):
    from pxr import Gf, Usd, UsdGeom

    for rel in ROOTS:
        result = library.results[rel]
        assert result["kind"] == "object"
        assert result["stage"]["up_axis"] == "Z" and result["stage"]["meters_per_unit"] == 0.01
        stage = Usd.Stage.Open(result["layer"])
        assert (UsdGeom.GetStageUpAxis(stage), UsdGeom.GetStageMetersPerUnit(stage)) == ("Z", 0.01)
        tour = stage.GetPrimAtPath("/GaitCameras/Tour")
        assert tour.IsA(UsdGeom.Camera)
        assert len(tour.GetAttribute("xformOp:transform").GetTimeSamples()) == TOUR_FRAMES
        shots = [p for p in stage.GetPrimAtPath("/GaitCameras").GetChildren() if p.GetName().startswith("Shot_")]
        assert [p.GetName() for p in shots] == [f"Shot_{i:02d}" for i in range(SHOTS)]
        for prim, shot in zip(shots, result["shot_poses"]):
            assert prim.GetCustomDataByKey("gait")["score"] == pytest.approx(shot["score"])
        # The object as composed from the original (payloads and references loaded).
        original = Usd.Stage.Open(result["path"])
        box = UsdGeom.BBoxCache(Usd.TimeCode.Default(), [UsdGeom.Tokens.default_]).ComputeWorldBound(
            original.GetPseudoRoot()).ComputeAlignedRange()
        center, diagonal = box.GetMidpoint(), box.GetSize().GetLength()
        assert 30 < diagonal < 150, (rel, diagonal)  # centimeters
        cameras = [(tour, Usd.TimeCode(i)) for i in (0, TOUR_FRAMES // 2, TOUR_FRAMES - 1)]
        cameras += [(p, Usd.TimeCode.Default()) for p in shots]
        for prim, time in cameras:
            m = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(time)
            position = m.ExtractTranslation()
            to_object = center - position
            # In the asset's units: a camera a few object sizes away, not 100 times off.
            assert 0.3 * diagonal < to_object.GetLength() < 6 * diagonal, (rel, prim.GetPath(), position)
            # In the asset's up axis: the camera looks at the object.
            view = m.TransformDir(Gf.Vec3d(0, 0, -1)).GetNormalized()
            assert Gf.Dot(view, to_object.GetNormalized()) > 0.7, (rel, prim.GetPath())
            # Level in the stage's up axis: the camera's right (+X) stays horizontal in Z up
            # and its up (+Y) never points down.
            assert abs(m.TransformDir(Gf.Vec3d(1, 0, 0)).GetNormalized()[2]) < 1e-4, (rel, prim.GetPath())
            assert m.TransformDir(Gf.Vec3d(0, 1, 0))[2] > -1e-6, (rel, prim.GetPath())


def test_originals_and_parts_are_untouched(library):
    for rel in ROOTS + list(PARTS):
        assert (library.folder / rel).read_bytes() == (OBJECTS / rel).read_bytes(), rel


# --------------------------------------------------------------------------------------
# Contact sheets


def content_fraction(image):
    """Fraction of pixels that are neither the sheet's background nor the void."""
    import numpy as np

    a = np.asarray(image.convert("RGB")).astype(int)
    return float(((np.abs(a - np.array(BACKGROUND)).max(-1) > 12) & (a.max(-1) > 12)).mean())


def test_per_asset_sheets_show_the_renders(library):
    import numpy as np
    from PIL import Image

    usd_batch = load_script()
    assert usd_batch.SHEET_BACKGROUND == BACKGROUND
    sheets = usd_files(library.folder, ".gait.png")
    assert sheets == sorted(r[: -len(".usda")] + ".gait.png" for r in ROOTS)
    # The same layout with black views: what titles and labels alone cover.
    black = np.zeros((128, 128, 3), np.uint8)
    blank = usd_batch.asset_sheet(
        ["teapot/teapot.usda", "object scene, 3 meshes, 2200 triangles; upAxis Z, metersPerUnit 0.01",
         "tour CmaEsGreedy return 4.330, 151 frames at 30 fps; 2 shots, best 0.788; planned in 0.8 s"],
        {"keyframes": [(black, [f"k{i:02d}  {i / 3:.1f} s", "aesthetic 0.77"]) for i in range(16)],
         "shots": [(black, [f"Shot_0{i}", "score 0.812"]) for i in range(SHOTS)], "best": 0, "presets": False})
    for rel in ROOTS:
        result = library.results[rel]
        assert result["sheet"] == result["layer"][: -len(".gait.usda")] + ".gait.png"
        with Image.open(result["sheet"]) as image:
            assert image.format == "PNG"
            assert image.size == blank.size
            # Every view shows its object: thin ones (a chair's legs) cover a few % of a tile.
            assert content_fraction(image) > content_fraction(blank) + 0.02, rel


def test_summary_sheet_has_a_row_per_asset(library):
    import numpy as np
    from PIL import Image

    path = library.folder / "gait_summary.png"
    assert library.document["summary_sheet"] == str(path)
    assert f"summary sheet: {path}" in library.proc.stdout
    with Image.open(path) as image:
        assert image.width >= 800
        # Three rows of 96-pixel views and seven one-line rows, at least.
        assert image.height >= 3 * 96 + 7 * 15
        a = np.asarray(image.convert("RGB")).astype(int)
    # The chair's wood (only the chair is brown): its thumbnails are on the sheet.
    brown = (a[..., 0] > a[..., 1] + 20) & (a[..., 1] > a[..., 2] + 20)
    assert brown.sum() > 2000
    # The teapot's glaze-blue handle.
    blue = (a[..., 2] > a[..., 0] + 50) & (a[..., 2] > 90)
    assert blue.sum() > 50


def test_seconds_and_reasons_in_the_summary_table(library):
    lines = library.proc.stdout.splitlines()
    assert lines[0].split() == ["asset", "status", "reason", "seconds", "tour", "return", "shots", "kind"]
    for rel in ROOTS:
        row = next(line for line in lines if line.startswith(rel + " "))
        cells = row.split()
        assert cells[1] == "ok" and cells[-1] == "object"
        assert float(cells[2]) == pytest.approx(library.results[rel]["seconds"], abs=0.006)
        assert 0 < library.results[rel]["seconds"] < 60
    assert "s per done asset" in lines[-2]


def test_summary_pages_put_roots_first_and_split_long_batches():
    usd_batch = load_script()

    def result(asset, status="ok", reason=None):
        return {"asset": asset, "status": status, "reason": reason}

    results = [result("a.usda"), result("b.usda", "skipped", "part of a.usda"), result("c.usda", "failed", "x"),
               result("d.usda"), result("e.usda", "skipped", "no geometry")]
    thumbs = {"a.usda": {"best": None, "keyframes": []}, "d.usda": {"best": None, "keyframes": []}}
    (page,) = usd_batch.summary_pages(results, thumbs)
    assert [r["asset"] for r in page] == ["a.usda", "c.usda", "d.usda", "e.usda", "b.usda"]
    pages = usd_batch.summary_pages(results, thumbs, page_height=usd_batch.SUMMARY_THUMB_ROW_H + usd_batch.SUMMARY_TEXT_ROW_H)
    assert [[r["asset"] for r in p] for p in pages] == [["a.usda", "c.usda"], ["d.usda", "e.usda"], ["b.usda"]]
    assert usd_batch.summary_pages([], {}) == [[]]


# --------------------------------------------------------------------------------------
# --pattern, object moves and presets, --no-sheets


def test_pattern_selects_roots_explicitly(tmp_path):
    needs_gait()
    from pxr import Usd

    folder = tmp_path / "objects"
    shutil.copytree(OBJECTS, folder)
    out = tmp_path / "cameras"
    summary = tmp_path / "summary.json"
    proc = run_script(folder, *FAST, "--pattern", "cup.usda", "--pattern", "chair/*", "--out-dir", out,
                      "--object-move", "turntable", "--object-presets", "--no-sheets", "--json", summary)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    results = {r["asset"]: r for r in json.loads(summary.read_text())["assets"]}
    # Exactly the matches, the part cup.usda included; nothing else reported.
    assert sorted(results) == ["chair/chair.usda", "cup_set/cup.usda"]
    assert usd_files(out, ".gait.usda") == ["chair/chair.gait.usda", "cup_set/cup.gait.usda"]
    assert not list(out.rglob("*.png")) and not list(folder.rglob("*.png")) and not list(folder.rglob("*.gait.usda"))
    for result in results.values():
        assert result["status"] == "ok", result["reason"]
        assert result["tour"]["source"] == "ObjectMove"
        assert [s["preset"] for s in result["shot_poses"]] == ["hero", "front", "side", "top"]
        assert result["sheet"] is None
        stage = Usd.Stage.Open(result["layer"])
        assert [stage.GetPrimAtPath(f"/GaitCameras/Shot_{i:02d}").GetCustomDataByKey("gait")["preset"]
                for i in range(4)] == ["hero", "front", "side", "top"]
    # A full turn that loops: the tour ends where it starts.
    frames = results["chair/chair.usda"]["tour"]["frames"]
    assert frames[0]["position"] == pytest.approx(frames[-1]["position"], abs=1e-3)


def test_pattern_matching_nothing_is_a_usage_error(tmp_path):
    proc = run_script(tmp_path, "--pattern", "*.usdz", "--no-sheets")
    assert proc.returncode == 2
    assert "--pattern matches no USD file" in proc.stderr


def test_sheet_options_are_checked(tmp_path, monkeypatch, capsys):
    usd_batch = load_script()
    with pytest.raises(SystemExit) as exit_info:
        usd_batch.parse_args([str(tmp_path), "--no-sheets", "--sheet", str(tmp_path / "s.png")])
    assert exit_info.value.code == 2 and "alternatives" in capsys.readouterr().err
    real = importlib.util.find_spec
    monkeypatch.setattr(usd_batch.importlib.util, "find_spec", lambda name, *a: None if name == "PIL" else real(name, *a))
    with pytest.raises(SystemExit) as exit_info:
        usd_batch.parse_args([str(tmp_path)])
    assert exit_info.value.code == 2 and "pillow" in capsys.readouterr().err
    args = usd_batch.parse_args([str(tmp_path), "--no-sheets"])
    assert usd_batch.make_jobs(args, ["a.usda"])[0]["sheet"] is None
    monkeypatch.undo()
    args = usd_batch.parse_args([str(tmp_path), "--out-dir", str(tmp_path / "out")])
    assert usd_batch.summary_sheet_path(args) == str(tmp_path / "out" / "gait_summary.png")
    assert usd_batch.make_jobs(args, ["x/a.usda"])[0]["sheet"] == str(tmp_path / "out" / "x" / "a.gait.png")
    args = usd_batch.parse_args([str(tmp_path)])
    assert usd_batch.summary_sheet_path(args) == str(tmp_path / "gait_summary.png")


# --------------------------------------------------------------------------------------
# Root detection and geometry (pxr only)


def write_layer(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("#usda 1.0\n" + text)


def test_find_parts_follows_sublayers_references_and_payloads(tmp_path):
    pytest.importorskip("pxr")
    usd_batch = load_script()
    lib = tmp_path / "lib"
    outside = tmp_path / "outside.usda"
    write_layer(outside, 'def Cube "C" {\n}\n')
    write_layer(lib / "a.usda", '(\n subLayers = [@./b.usda@]\n)\ndef "A" (payload = @sub/c.usdc@) {\n}\n')
    write_layer(lib / "b.usda", 'def "B" (references = @../lib/sub/d.usda@</D>) {\n}\n')
    (lib / "sub").mkdir()
    (lib / "sub" / "c.usdc").write_bytes(b"")  # unreadable: a leaf, still a part
    write_layer(lib / "sub" / "d.usda", 'def "D" (references = @../../outside.usda@) {\n}\n')
    # Search-path style (no ./) and an absolute path into the library.
    write_layer(lib / "e.usda", f'def "E" (references = [@f.usda@, @{lib / "sub" / "g.usda"}@, @missing.usda@]) {{\n}}\n')
    write_layer(lib / "f.usda", 'def Cube "F" {\n}\n')
    write_layer(lib / "sub" / "g.usda", 'def Cube "G" {\n}\n')
    # A cycle without a root: each is a part of the other.
    write_layer(lib / "x.usda", '(\n subLayers = [@y.usda@]\n)\n')
    write_layer(lib / "y.usda", '(\n subLayers = [@x.usda@]\n)\n')
    # This script's own layers never make a file a part; a broken file is a root.
    write_layer(lib / "h.usda", 'def Cube "H" {\n}\n')
    write_layer(lib / "h2.gait.usda", '(\n subLayers = [@h.usda@]\n)\n')
    (lib / "broken.usda").write_bytes(b"\x00\xff not usd")
    files = usd_batch.find_usd_files(str(lib))
    assert "h2.gait.usda" not in files
    parts = usd_batch.find_parts(str(lib), files)
    assert parts == {
        "b.usda": ["a.usda"],
        "sub/c.usdc": ["a.usda"],
        "sub/d.usda": ["a.usda"],
        "f.usda": ["e.usda"],
        "sub/g.usda": ["e.usda"],
        "x.usda": ["y.usda"],
        "y.usda": ["x.usda"],
    }
    assert usd_batch.part_reason(["a.usda", "b.usda", "c.usda", "d.usda"]) == "part of a.usda, b.usda and 2 more"


def test_wg_composition_parts(tmp_path):
    """The Working Group's payload tests: the payloaded stages are parts, the payloading
    files roots (the parent-folder one's target lies outside FOLDER: ignored)."""
    pytest.importorskip("pxr")
    folder = WG / "foundation" / "stage_composition" / "payload"
    if not folder.is_dir():
        pytest.skip(f"{folder} is not there (../shared)")
    usd_batch = load_script()
    parts = usd_batch.find_parts(str(folder), usd_batch.find_usd_files(str(folder)))
    assert parts == {"_children/_child_stage.usda": ["payload_child_folder.usda"], "_stage.usda": ["payload_same_folder.usda"]}


def test_geometry_is_decided_with_pxr(tmp_path):
    pytest.importorskip("pxr")
    usd_batch = load_script()
    cases = {
        "xform.usda": ('def Xform "W" {\n def Scope "S" {\n }\n}\n', False),
        "empty_mesh.usda": ('def Mesh "M" {\n}\n', False),
        "over_only.usda": ('over "O" {\n over Cube "C" {\n }\n}\n', False),
        "class_only.usda": ('class Cube "C" {\n}\n', False),
        "cube.usda": ('def Xform "W" {\n def Cube "C" {\n }\n}\n', True),
        "mesh.usda": ('def Mesh "M" {\n point3f[] points = [(0,0,0), (1,0,0), (0,1,0)]\n int[] faceVertexCounts = [3]\n'
                      ' int[] faceVertexIndices = [0, 1, 2]\n}\n', True),
        "payload.usda": ('def "P" (payload = @cube.usda@</W>) {\n}\n', True),
        "missing_sublayer.usda": ('(\n subLayers = [@../../_common/axis.usda@]\n)\n', False),
    }
    for name, (text, _) in cases.items():
        write_layer(tmp_path / name, text)
    (tmp_path / "broken.usda").write_bytes(b"\x00\xff not usd")
    for name, (_, expected) in cases.items():
        assert usd_batch.has_geometry(str(tmp_path / name)) is expected, name
    assert usd_batch.has_geometry(str(tmp_path / "broken.usda")) is None


def test_no_geometry_roots_are_skipped_not_failed(tmp_path):
    needs_gait()
    folder = tmp_path / "lib"
    write_layer(folder / "config_only.usda", '(\n upAxis = "Z"\n subLayers = [@../../_common/axis.usda@]\n)\n')
    write_layer(folder / "empty_mesh.usda", 'def Mesh "M" {\n}\n')
    shutil.copytree(OBJECTS / "chair", folder / "chair")
    proc = run_script(folder, *FAST, "--no-sheets")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = {line.split()[0]: line.split() for line in proc.stdout.splitlines()[2:-1]}
    assert rows["config_only.usda"][1:4] == ["skipped", "no", "geometry"]
    assert rows["empty_mesh.usda"][1:4] == ["skipped", "no", "geometry"]
    assert rows["chair/chair.usda"][1] == "ok"
    assert "3 assets, done 1, failed 0, no geometry 2, parts skipped 0" in proc.stdout
    assert usd_files(folder, ".gait.usda") == ["chair/chair.gait.usda"]


def test_assets_may_use_files_anywhere_in_the_library_but_not_outside(tmp_path):
    """A layer in another folder of the library (../shared/...) is allowed, one outside
    FOLDER is refused by gait's load guard, with a reason naming it."""
    needs_gait()
    folder = tmp_path / "lib"
    write_layer(tmp_path / "outside.usda", '(\n defaultPrim = "C"\n)\ndef Cube "C" {\n}\n')
    write_layer(folder / "shared" / "cube.usda", '(\n defaultPrim = "C"\n)\ndef Cube "C" {\n}\n')
    write_layer(folder / "assets" / "thing.usda", 'def "Thing" (references = @../shared/cube.usda@) {\n}\n')
    write_layer(folder / "assets" / "escape.usda", 'def "Escape" (references = @../../outside.usda@) {\n}\n')
    summary = tmp_path / "summary.json"
    proc = run_script(folder, *FAST, "--no-sheets", "--json", summary)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    results = {r["asset"]: r for r in json.loads(summary.read_text())["assets"]}
    assert results["shared/cube.usda"]["reason"] == "part of assets/thing.usda"
    assert results["assets/thing.usda"]["status"] == "ok", results["assets/thing.usda"]["reason"]
    escape = results["assets/escape.usda"]
    assert escape["status"] == "failed"
    assert "outside" in escape["reason"] and "outside.usda" in escape["reason"]
    assert "done 1, failed 1" in proc.stdout


# --------------------------------------------------------------------------------------
# Working Group primitives


def test_every_wg_primitive_gets_a_layer(tmp_path):
    needs_gait()
    from pxr import Usd, UsdGeom

    if not PRIMITIVES.is_dir():
        pytest.skip(f"{PRIMITIVES} is not there (../shared)")
    before = sorted(p.name for p in PRIMITIVES.iterdir())
    out = tmp_path / "cameras"
    summary = tmp_path / "summary.json"
    proc = run_script(PRIMITIVES, *FAST, "--out-dir", out, "--json", summary)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    results = {r["asset"]: r for r in json.loads(summary.read_text())["assets"]}
    with_geometry = []
    for rel in usd_files(PRIMITIVES):
        stage = Usd.Stage.Open(str(PRIMITIVES / rel))
        if any(p.IsA(UsdGeom.Gprim) for p in stage.Traverse()):
            with_geometry.append(rel)
    assert len(with_geometry) == 6
    assert sorted(results) == with_geometry
    for rel in with_geometry:
        result = results[rel]
        assert result["status"] == "ok", (rel, result["reason"])
        layer = out / (rel[: -len(".usda")] + ".gait.usda")
        assert result["layer"] == str(layer) and layer.exists()
        assert (out / (rel[: -len(".usda")] + ".gait.png")).exists()
        stage = Usd.Stage.Open(str(layer))
        assert stage.GetPrimAtPath("/GaitCameras/Tour").IsA(UsdGeom.Camera)
        assert stage.GetPrimAtPath("/GaitCameras/Shot_00").IsA(UsdGeom.Camera)
        distance = math.dist(result["tour"]["frames"][0]["position"], (0, 0, 0))
        assert distance < 2.0, (rel, distance)  # meters: a few centimeters of primitives
    assert (out / "gait_summary.png").exists()
    # Nothing is written into the shared library.
    assert sorted(p.name for p in PRIMITIVES.iterdir()) == before


# --------------------------------------------------------------------------------------
# The committed assets


def test_committed_assets_are_what_make_objects_writes(tmp_path):
    pytest.importorskip("pxr")
    from pxr import Sdf, Usd, UsdGeom

    spec = importlib.util.spec_from_file_location("make_objects", OBJECTS / "make_objects.py")
    make_objects = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_objects)
    assert make_objects.main([str(tmp_path)]) == 0
    written = usd_files(tmp_path)
    assert written == usd_files(OBJECTS)
    assert sorted(ROOTS + list(PARTS)) == written
    for rel in written:
        fresh = Sdf.Layer.OpenAsAnonymous(str(tmp_path / rel)).ExportToString()
        committed = Sdf.Layer.OpenAsAnonymous(str(OBJECTS / rel)).ExportToString()
        assert fresh == committed, f"{rel} differs from make_objects.py's output; rerun it"
        layer = Sdf.Layer.FindOrOpen(str(OBJECTS / rel))
        assert (layer.pseudoRoot.GetInfo("metersPerUnit"), layer.pseudoRoot.GetInfo("upAxis")) == (0.01, "Z"), rel
    sizes = {"teapot/teapot.usda": (25, 35), "chair/chair.usda": (89, 91), "cup_set/cup_set.usda": (9, 12)}
    for rel, (lo, hi) in sizes.items():
        stage = Usd.Stage.Open(str(OBJECTS / rel))
        box = UsdGeom.BBoxCache(Usd.TimeCode.Default(), [UsdGeom.Tokens.default_]).ComputeWorldBound(
            stage.GetPseudoRoot()).ComputeAlignedRange()
        size = box.GetSize()
        # Teapot: its length; chair and cups: their height (Z up, centimeters).
        measured = size[0] if rel.startswith("teapot") else size[2]
        assert lo <= measured <= hi, (rel, tuple(size))
        assert box.GetMin()[2] == pytest.approx(0.0, abs=1e-6), rel  # resting on z = 0
