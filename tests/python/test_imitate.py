"""Learned camera styles from Python (docs/architecture.md § Style imitation, § Moving
subjects in the C ABI and Python): `gait.write_references` writes the reference shots a
style network learns from (`gait references`), `gait.write_user_references` turns
follow.json exports into a reference set (`gait references --from`), and `Scene.imitate`
makes the shot `gait imitate` makes, answering with its follow.json document plus "style"
and "imitation" and, with `out=`, writing its exports. No trained model ships yet: the
shots here run a tiny untrained network exported by the trainer (`gait_trainer.style`),
which is deterministic all the same."""

import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from cli_parity import f32, gait_binary, without_timing

gait = pytest.importorskip("gait")

ROOT = Path(__file__).resolve().parents[2]
#: The styles of the test model (a style it lacks: "rise").
MODEL_STYLES = ["orbit", "side"]
#: The shot every test compares with: 2 s at 12 fps (25 frames, 17 network steps at 8 Hz).
SHOT = dict(duration=2.0, fps=12)


def poses(shot):
    return [f["pose_tuple"] for f in shot["frames"]]


@pytest.fixture(scope="module")
def walk():
    return gait.Scene.load("builtin:room", figure="walk")


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    """A tiny untrained style network of MODEL_STYLES, exported as `gait-train style
    export` exports one (style_model.onnx + style_model.json)."""
    try:
        import torch
        from gait_trainer.style import ModelConfig, StyleNet
        from gait_trainer.style.export import export_model
    except ImportError as e:
        assert os.environ.get("CI") is None, f"the trainer is not installed: {e}"
        pytest.skip(f"no gait_trainer (pip install -e trainer): {e}")
    torch.manual_seed(0)
    net = StyleNet(ModelConfig(styles=MODEL_STYLES, channels=(4, 4), hidden=4))
    out = tmp_path_factory.mktemp("style_model")
    export_model(net, out, {"note": "untrained, for tests/python/test_imitate.py"}, check=False)
    return out


@pytest.fixture(scope="module")
def filmed(walk, tmp_path_factory):
    """An orbit of the walking figure exported by `suggest_follow(out=...)`: (its
    follow.json, the document)."""
    out = tmp_path_factory.mktemp("filmed")
    doc = walk.suggest_follow("orbit", duration=2.0, out=out, frame_width=0)
    return out / "follow.json", doc


@pytest.fixture(scope="module")
def shot(walk, model_dir):
    return walk.imitate("orbit", model=str(model_dir), **SHOT)


def test_write_references_writes_every_style_of_every_walk(tmp_path):
    out = tmp_path / "refs"
    summary = gait.write_references(out, train=["builtin:room"], styles=["orbit", "side"], walks=1, duration=3)
    assert summary["skipped"] == [] and summary["index"] == str(out / "references.json")
    refs = summary["references"]
    assert [r["style"] for r in refs] == ["orbit", "side"] and len({r["name"] for r in refs}) == 2
    index = json.loads((out / "references.json").read_text())
    assert index["format"] == "gait-references" and index["references"] == refs
    assert index["feature"]["channels"] == 18 and len(index["feature"]["names"]) == 18
    for r in refs:
        assert r["scene"] == "builtin:room" and r["split"] == "train" and r["steps"] == 3 * 8 + 1
        features = np.load(out / f"{r['name']}.features.npy")
        camera = np.load(out / f"{r['name']}.camera.npy")
        step = np.load(out / f"{r['name']}.step.npy")
        assert features.shape == (r["steps"], 18, 20, 40) and features.dtype == np.float32
        assert camera.shape == step.shape == (r["steps"], 5) and camera.dtype == step.dtype == np.float32
        assert np.isfinite(features).all() and np.isfinite(camera).all() and not step[0].any()
        assert features[:, :13].max() > 0.5, "the figure's keypoints are in view"


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(styles=["zoom"]), ValueError, r"^styles\[0\]: unknown style \"zoom\" \(follow, side, lead, orbit, zoom-out, rise\)"),
        (dict(styles=[]), ValueError, r"^styles: "),
        (dict(duration=float("nan")), ValueError, r"^duration: NaN is out of range"),
        (dict(duration=1.0), ValueError, r"^duration: "),
        (dict(walks=0), ValueError, r"^walks: "),
        (dict(walks=-1), ValueError, r"^walks: -1 is out of range"),
        (dict(seed=-1), ValueError, r"^seed: -1 is out of range"),
        (dict(train=[]), ValueError, r"^train: give at least one scene"),
    ],
)
def test_reference_errors_name_the_argument(tmp_path, kwargs, error, match):
    out = tmp_path / "refs"
    with pytest.raises(error, match=match):
        gait.write_references(out, **{"train": ["builtin:room"], "walks": 1, "duration": 3, **kwargs})
    assert not out.exists(), "the arguments are checked before the folder is made"


def test_a_folder_that_cannot_be_made_or_a_scene_that_cannot_be_loaded(tmp_path):
    (tmp_path / "file").write_text("not a folder")
    with pytest.raises(OSError, match=r"file/refs"):
        gait.write_references(tmp_path / "file" / "refs", train=["builtin:room"], styles=["side"], walks=1, duration=3)
    with pytest.raises(gait.GaitError, match=r"builtin:nowhere"):
        gait.write_references(tmp_path / "refs", train=["builtin:nowhere"], styles=["side"], walks=1, duration=3)


def test_user_references_from_a_follow_export(filmed, tmp_path):
    follow_json, doc = filmed
    out = tmp_path / "user"
    summary = gait.write_user_references(out, [follow_json], style="orbit", holdout=[str(follow_json)], figure="walk")
    refs = summary["references"]
    assert [(r["name"], r["style"], r["split"]) for r in refs] == [("u0000", "orbit", "train"), ("u0001", "orbit", "holdout")]
    assert summary["index"] == str(out / "references.json") and summary["skipped"] == []
    for r in refs:
        assert r["scene"] == "builtin:room" and r["steps"] == 2 * 8 + 1
        features = np.load(out / f"{r['name']}.features.npy")
        camera = np.load(out / f"{r['name']}.camera.npy")
        assert features.shape == (r["steps"], 18, 20, 40) and camera.shape == (r["steps"], 5)
        assert np.isfinite(features).all()
        # The camera at the first network step is the shot's first frame.
        assert camera[0] == pytest.approx(doc["frames"][0]["pose_tuple"], abs=1e-5)
    # The same file, the same reference.
    train, holdout = (np.load(out / f"u000{i}.features.npy") for i in range(2))
    assert np.array_equal(train, holdout)


@pytest.mark.parametrize(
    "files, kwargs, error, match",
    [
        (["missing.json"], dict(style="orbit"), FileNotFoundError, r"^files: .*missing\.json"),
        (["SHOT"], dict(style="orbit", holdout=["gone.json"]), FileNotFoundError, r"^holdout: .*gone\.json"),
        ([], dict(style="orbit"), ValueError, r"^files: 0 is out of range"),
        (["SHOT"], dict(style="zoom"), ValueError, r"^style: unknown style \"zoom\""),
        (["SHOT"], dict(style="orbit", figure="fly"), ValueError, r"^figure: unknown figure motion \"fly\""),
        (["SHOT"], dict(style="orbit", path_seed=3), ValueError, r"^path_seed: given without figure"),
        (["SHOT"], dict(style="orbit", figure="walk", path_seed=-1), ValueError, r"^path_seed: -1 is out of range"),
        (["notes.json"], dict(style="orbit"), ValueError, r"^files: .*notes\.json: not a follow\.json document"),
        (["SHOT"], dict(style="orbit", holdout=["notes.json"]), ValueError, r"^holdout: .*notes\.json: not a follow\.json document"),
    ],
)
def test_user_reference_errors_name_the_argument_or_file(filmed, tmp_path, files, kwargs, error, match):
    (tmp_path / "notes.json").write_text(json.dumps({"notes": "mine"}))
    where = lambda name: str(filmed[0]) if name == "SHOT" else str(tmp_path / name)
    kwargs = {k: [where(f) for f in v] if k == "holdout" else v for k, v in kwargs.items()}
    out = tmp_path / "user"
    with pytest.raises(error, match=match):
        gait.write_user_references(out, [where(f) for f in files], **kwargs)
    if not any(h.endswith("notes.json") for h in kwargs.get("holdout", [])):
        assert not out.exists(), "nothing is written before the first file reads (a good training file does)"


def test_a_shot_in_a_learned_style(shot, model_dir):
    assert shot["format"] == "gait-follow" and shot["style"] == "orbit" and shot["subject"] == "figure"
    assert shot["scene"] == "builtin:room" and shot["export"] is None
    request = shot["request"]
    assert request["fps"] == 12.0 and request["duration_s"] == 2.0
    frames = shot["frames"]
    assert len(frames) == round(SHOT["duration"] * SHOT["fps"]) + 1
    times = np.array([f["time_s"] for f in frames])
    assert np.all(np.diff(times) > 0) and times[0] == pytest.approx(0.0)
    for f in frames:
        x, y, z = f["pose"]["position"]
        assert f["pose_tuple"] == pytest.approx((x, y, z, f["pose"]["yaw"], f["pose"]["pitch"]))
        assert all(math.isfinite(v) for v in f["pose_tuple"]) and abs(f["pose"]["pitch"]) <= math.radians(89) + 1e-6
    imitation = shot["imitation"]
    assert imitation["model"] == str(model_dir / "style_model.onnx")
    assert imitation["motion"] == "flow" and imitation["framing_assist"] == pytest.approx(0.3)
    steps = imitation["steps"]
    assert len(steps) == 2 * 8 + 1 and imitation["warm_steps"] == 8 and 0 <= imitation["corrected_steps"] <= len(steps)
    assert all(math.isfinite(v) for s in steps for v in [*s["position"], s["yaw"], s["pitch"]])
    m = shot["metrics"]
    assert m["min_clearance_m"] > 0.0 and m["max_speed_mps"] <= request["max_speed_mps"] + 1e-3


def test_the_same_call_gives_the_same_shot_with_a_path_or_a_loaded_model(walk, model_dir, shot):
    again = walk.imitate("orbit", model=model_dir, **SHOT)
    assert poses(again) == poses(shot) and without_timing(again) == without_timing(shot)
    loaded = gait.StyleModel.load(model_dir)
    assert loaded.styles == MODEL_STYLES
    from_object = walk.imitate("orbit", model=loaded, **SHOT)
    assert poses(from_object) == poses(shot) and without_timing(from_object) == without_timing(shot)
    # The package-level spelling.
    assert without_timing(gait.imitate(walk, "orbit", model=loaded, **SHOT)) == without_timing(shot)


def test_motion_and_framing_assist_reach_the_request(walk, model_dir, shot):
    regressed = walk.imitate("side", model=model_dir, motion="regressed", framing_assist=0.0, start=0.5, fov=math.radians(50), aspect=1.5, **SHOT)
    assert regressed["style"] == "side" and regressed["imitation"]["motion"] == "regressed" and regressed["imitation"]["framing_assist"] == 0.0
    r = regressed["request"]
    assert (r["start_s"], r["aspect"]) == (0.5, 1.5) and r["vertical_fov"] == pytest.approx(math.radians(50))
    assert regressed["frames"][0]["time_s"] == pytest.approx(0.5) and len(regressed["frames"]) == 25
    assert all(math.isfinite(v) for p in poses(regressed) for v in p)


def test_out_writes_the_exports_of_gait_imitate(walk, model_dir, shot, tmp_path):
    out = tmp_path / "imitate"
    exported = walk.imitate("orbit", model=model_dir, out=out, frame_width=32, **SHOT)
    export = exported["export"]
    assert export["dir"] == str(out) and export["frames"] == str(out / "frames")
    for name in ["follow.json", "follow.usda", "follow.glb", "contact_sheet.png", "gait-export.json"]:
        assert (out / name).is_file(), name
    assert str(out / "follow.json") in export["written"]
    assert len(list((out / "frames").glob("frame_*.png"))) == len(shot["frames"])
    written = json.loads((out / "follow.json").read_text())
    mine = without_timing(exported)
    del mine["style"], mine["imitation"]  # what `gait imitate --json` adds; follow.json is write_follow's
    assert f32(without_timing(written)) == f32(mine)
    assert poses(exported) == poses(shot)


def test_a_model_lacking_the_style_names_it(walk, model_dir):
    with pytest.raises(ValueError, match=r"^style: .*knows the styles \[\"orbit\", \"side\"\], not \"rise\""):
        walk.imitate("rise", model=model_dir, **SHOT)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(style="zoom"), r"^style: unknown style \"zoom\" \(follow, side, lead, orbit, zoom-out, rise\)"),
        (dict(subject="bob"), r"^subject: \"bob\" is not a subject of the scene \(subjects: \"figure\"\)"),
        (dict(subject=""), r"^subject: "),
        (dict(start=-1.0), r"^start: "),
        (dict(duration=0.5), r"^duration: .*past steps"),
        (dict(duration=float("nan")), r"^duration: "),
        (dict(fps=1000), r"^fps: "),
        (dict(fov=4.0), r"^fov: "),
        (dict(aspect=100.0), r"^aspect: "),
        (dict(motion="fast"), r"^motion: expected \"flow\" or \"regressed\""),
        (dict(framing_assist=1.5), r"^framing_assist: "),
        (dict(framing_assist=float("nan")), r"^framing_assist: "),
        (dict(frame_width=64), r"^frame_width: given without out"),
        (dict(force=True), r"^force: given without out"),
        (dict(out="never_written", frame_width=10**5), r"^frame_width: "),
    ],
)
def test_imitate_errors_name_the_argument_before_a_model_is_looked_for(walk, kwargs, match):
    # model=None: the request is checked before the built-in model is loaded, so these
    # errors name the argument whether or not a model is bundled.
    with pytest.raises(ValueError, match=match):
        walk.imitate(**{"style": "orbit", "model": None, **kwargs})


def test_model_errors_name_the_model(walk, tmp_path):
    with pytest.raises(TypeError, match=r"^model: expected a model folder"):
        walk.imitate("orbit", model=3)
    with pytest.raises(FileNotFoundError, match=r"^model: .*missing"):
        walk.imitate("orbit", model=tmp_path / "missing")
    with pytest.raises(ValueError, match=r"^model: .*style_model\.json"):
        walk.imitate("orbit", model=tmp_path)


def test_a_scene_without_subjects_says_how_to_add_one(model_dir):
    with pytest.raises(ValueError, match=r"^subject: the scene has no moving subjects"):
        gait.Scene.load("builtin:room").imitate("orbit", model=model_dir)


def test_the_built_in_model_films_or_says_there_is_none(walk):
    """model=None is the built-in model: a shot once one is bundled (policies/styles),
    until then an error naming `model`."""
    try:
        made = walk.imitate("orbit", **SHOT)
    except (ValueError, OSError, gait.GaitError) as e:
        assert "model" in str(e), e
    else:
        assert made["style"] == "orbit" and len(made["frames"]) == 25
        assert all(math.isfinite(v) for p in poses(made) for v in p)


def test_the_shot_is_the_clis_bit_for_bit(shot, model_dir):
    """`gait imitate --json` prints the same document (the CLI `cargo test` built)."""
    cli = gait_binary()
    if cli is None or subprocess.run([cli, "imitate", "--help"], capture_output=True).returncode != 0:
        assert os.environ.get("CI") is None, "the gait CLI (with `gait imitate`) is not built"
        pytest.skip("no gait CLI with `gait imitate` (cargo test builds it)")
    args = ["--scene", "builtin:room", "--figure", "walk", "--style", "orbit", "--model", str(model_dir), "--duration", "2", "--fps", "12", "--json"]
    run = subprocess.run([cli, "imitate", *args], capture_output=True, text=True, env={**os.environ, "XDG_RUNTIME_DIR": os.environ.get("XDG_RUNTIME_DIR", "/tmp")})
    assert run.returncode == 0, run.stderr
    assert f32(without_timing(json.loads(run.stdout))) == f32(without_timing(shot))
