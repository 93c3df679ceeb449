"""Moving subjects from Python (docs/architecture.md § Moving subjects): `Scene.load`
takes the built-in figure (`figure=`, the CLI's --figure, --figure-path, --path-seed,
--speed) and meshes moved on a path (`subject_paths=`, the CLI's --subject-path), and
`Scene.suggest_follow` plans the shot `gait follow` plans, answering with its follow.json
document and, with `out=`, writing its exports. The walking figure in builtin:apartment,
filmed in every mode."""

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
MODES = ["follow", "side", "lead", "orbit", "dronie", "rise", "reveal", "lock-off"]


@pytest.fixture(scope="module")
def walk():
    return gait.Scene.load("builtin:apartment", figure="walk")


@pytest.fixture(scope="module")
def shots(walk):
    """One shot per mode, planned once for the module."""
    return {mode: walk.suggest_follow(mode) for mode in MODES}


def test_the_figure_joins_the_scene_as_its_only_subject(walk):
    (figure,) = walk.subjects
    assert figure["name"] == "figure" and len(figure["keypoint_names"]) >= 13
    assert 2.0 < figure["duration_s"] < 60.0
    assert gait.Scene.load("builtin:room").subjects == []


@pytest.mark.parametrize("mode", MODES)
def test_every_mode_films_the_walking_figure_without_a_cut_frame(shots, mode):
    shot = shots[mode]
    assert shot["format"] == "gait-follow" and shot["mode"] == mode and shot["subject"] == "figure"
    assert shot["scene"] == "builtin:apartment" and len(shot["fingerprint"]) == 64
    request = shot["request"]
    assert request["mode"] == mode and request["fps"] == 24.0
    assert 2.0 <= request["duration_s"] <= 10.0
    frames = shot["frames"]
    assert len(frames) == round(request["duration_s"] * request["fps"]) + 1
    assert not any(f["framing"]["cut"] for f in frames), [i for i, f in enumerate(frames) if f["framing"]["cut"]]
    m = shot["metrics"]
    assert m["cut_frames"] == 0
    assert m["occluded_frames"] == sum(f["framing"]["occluded"] for f in frames) or mode == "reveal"
    assert 0.0 <= m["framing_score_mean"] <= 1.0 and m["framing_error_mean"] <= m["framing_error_p95"] + 1e-6
    assert m["min_clearance_m"] > 0.0 and m["max_speed_mps"] <= request["max_speed_mps"] + 1e-3
    # Per frame: the time, a pose in meters and radians, its tuple, the keypoints.
    times = np.array([f["time_s"] for f in frames])
    assert np.all(np.diff(times) > 0) and times[0] == pytest.approx(request["start_s"])
    for f in frames:
        x, y, z = f["pose"]["position"]
        assert f["pose_tuple"] == pytest.approx((x, y, z, f["pose"]["yaw"], f["pose"]["pitch"]))
        assert all(math.isfinite(v) for v in f["pose_tuple"]) and abs(f["pose"]["pitch"]) <= math.radians(89) + 1e-6
        assert len(f["keypoints"]) == len(shot["keypoint_names"]) and len(f["subject_center"]) == 3
    if mode == "reveal":
        assert shot["revealed_at"] is not None and 0 < shot["revealed_at"] < len(frames)
    else:
        assert shot["revealed_at"] is None
    if mode == "lock-off":
        positions = np.array([f["pose"]["position"] for f in frames])
        assert np.ptp(positions, axis=0).max() < 1e-5, "a lock-off stands still"


def test_a_seeded_shot_repeats_exactly_and_another_seed_walks_elsewhere(walk, shots):
    again = walk.suggest_follow("orbit")
    assert without_timing(again) == without_timing(shots["orbit"])
    # A fresh scene with the same figure spelled out: the same shot.
    same = gait.Scene.load("builtin:apartment", figure={"gait": "walk", "seed": 0, "name": "figure"})
    assert without_timing(same.suggest_follow("orbit")) == without_timing(shots["orbit"])
    seeded = [gait.Scene.load("builtin:apartment", figure={"seed": 3}) for _ in range(2)]
    a, b = (s.suggest_follow("follow", distance=2.5, thirds=True) for s in seeded)
    assert without_timing(a) == without_timing(b)
    assert a["request"]["distance_m"] == 2.5 and a["request"]["framing"]["anchor"] == "thirds"
    assert a["metrics"]["cut_frames"] == 0
    assert a["frames"][0]["subject_center"] != shots["follow"]["frames"][0]["subject_center"], "seed 3 walks another path"


def test_arguments_reach_the_request_in_meters_seconds_and_radians(walk):
    shot = walk.suggest_follow("side", distance=2.5, height=1.2, side="right", start=0.5, duration=2.0, fps=12, fov=math.radians(50), aspect=1.5)
    r = shot["request"]
    assert (r["side"], r["start_s"], r["duration_s"], r["fps"], r["aspect"]) == ("right", 0.5, 2.0, 12.0, 1.5)
    assert (r["distance_m"], r["height_m"]) == pytest.approx((2.5, 1.2))
    assert r["vertical_fov"] == pytest.approx(math.radians(50))
    assert len(shot["frames"]) == 25 and shot["frames"][0]["time_s"] == pytest.approx(0.5)
    # The same shot from the package-level spelling.
    assert without_timing(gait.suggest_follow(walk, "side", distance=2.5, height=1.2, side="right", start=0.5, duration=2.0, fps=12, fov=math.radians(50), aspect=1.5)) == without_timing(shot)


def test_a_figure_on_its_own_path_and_meshes_on_a_path():
    jog = gait.Scene.load("builtin:room", figure={"gait": "jog", "path": [[0.7, 0.0, 0.7], [3.0, 0.0, 0.7]], "name": "runner", "height_m": 1.6})
    (runner,) = jog.subjects
    assert runner["name"] == "runner"
    shot = jog.suggest_follow("side", "runner")
    assert shot["subject"] == "runner" and shot["metrics"]["cut_frames"] == 0
    # The tables of builtin:room moved 1.5 m at 0.5 m/s: one subject, filmed standing still.
    moved = gait.Scene.load("builtin:room", subject_paths=[{"select": "table", "points": [[1.0, 0.0, 1.0], [2.5, 0.0, 1.0]], "speed_mps": 0.5}], figure=np.str_("stretch"))
    assert [s["name"] for s in moved.subjects] == ["table", "figure"], "path subjects first, then the figure"
    table = moved.suggest_follow("lock-off", "table")
    assert table["request"]["duration_s"] == pytest.approx(3.0) and table["metrics"]["cut_frames"] == 0
    assert len(table["keypoint_names"]) == 8
    with pytest.raises(gait.GaitError, match="several subjects"):
        moved.suggest_follow("orbit")


def test_a_path_file_is_read_as_the_cli_reads_it(tmp_path):
    path = tmp_path / "table.json"
    path.write_text(json.dumps({"select": "table", "name": "cart", "points": [[1.0, 0.0, 1.0], [2.0, 0.0, 1.0]], "times_s": [0.0, 2.0]}))
    scene = gait.Scene.load("builtin:room", subject_paths=path)
    assert [s["name"] for s in scene.subjects] == ["cart"] and scene.subjects[0]["duration_s"] == pytest.approx(2.0)
    with pytest.raises(gait.GaitError, match=r"^subject_paths: .*missing\.json"):
        gait.Scene.load("builtin:room", subject_paths=tmp_path / "missing.json")


def test_out_writes_the_exports_of_gait_follow(walk, shots, tmp_path):
    out = tmp_path / "orbit"
    shot = walk.suggest_follow("orbit", duration=2.0, out=out, frame_width=64)
    export = shot["export"]
    assert export["dir"] == str(out) and export["frames"] == str(out / "frames")
    for name in ["follow.json", "follow.usda", "follow.glb", "contact_sheet.png", "gait-export.json"]:
        assert (out / name).is_file(), name
    assert len(list((out / "frames").glob("frame_*.png"))) == len(shot["frames"])
    assert (export["mp4"] is None) == export["no_ffmpeg"]
    assert str(out / "follow.json") in export["written"]
    written = json.loads((out / "follow.json").read_text())
    assert f32(without_timing(written)) == f32(without_timing(shot))
    assert shots["orbit"]["export"] is None
    # No frames; an earlier export of ours is replaced; a foreign folder is refused.
    again = walk.suggest_follow("orbit", duration=2.0, out=out, frame_width=0)
    assert again["export"]["frames"] is None and not list((out / "frames").glob("*.png"))
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    with pytest.raises(gait.GaitError, match="foreign"):
        walk.suggest_follow("orbit", duration=2.0, out=foreign, frame_width=0)
    walk.suggest_follow("orbit", duration=2.0, out=foreign, frame_width=0, force=True)
    assert (foreign / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(mode="zoom"), r"^mode: unknown mode 'zoom'|^mode: unknown mode \"zoom\""),
        (dict(side="up"), r"^side: "),
        (dict(subject="bob"), r"^subject: \"bob\" is not a subject of the scene \(subjects: \"figure\"\)"),
        (dict(subject=""), r"^subject: "),
        (dict(distance=-1.0), r"^distance: "),
        (dict(distance=float("nan")), r"^distance: "),
        (dict(height=1e9), r"^height: "),
        (dict(start=-1.0), r"^start: "),
        (dict(duration=0.0), r"^duration: "),
        (dict(fps=1000), r"^fps: "),
        (dict(fov=4.0), r"^fov: "),
        (dict(aspect=100.0), r"^aspect: "),
        (dict(orbit_rate=50.0), r"^orbit_rate: "),
        (dict(frame_width=64), r"^frame_width: given without out"),
        (dict(force=True), r"^force: given without out"),
        (dict(out="never_written", frame_width=10**5), r"^frame_width: "),
    ],
)
def test_follow_errors_name_the_argument(walk, kwargs, match):
    with pytest.raises(gait.GaitError, match=match):
        walk.suggest_follow(**kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(figure="fly"), r"^figure: unknown figure motion \"fly\" \(walk, jog, turn or stretch\)"),
        (dict(figure={"speed": 2.0}), r"^figure: unknown field `speed`"),
        (dict(figure={"gait": "walk", "speed_mps": -2.0}), r"^figure: .*speed -2 m/s"),
        (dict(figure={"height_m": 9.0}), r"^figure: .*height 9 m"),
        (dict(figure={"path": [[0.0, 0.0, 0.0]]}), r"^figure: .*path points"),
        (dict(figure={"path": "nowhere"}), r"^figure: invalid type"),
        (dict(figure=3), r"^figure: expected a dict"),
        (dict(subject_paths={"select": "nothing", "points": [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]}), r"^subject_paths: \"nothing\": no mesh"),
        (dict(subject_paths=[{"select": "table", "points": [[1.0, 0.0, 1.0]]}, {"points": []}]), r"^subject_paths\[1\]: missing field `select`"),
        (dict(subject_paths={"select": "table", "points": [[1.0, 0.0, 1.0], [2.0, 0.0, 1.0]], "times_s": [0.0]}), r"^subject_paths: .*1 times for 2 points"),
        (dict(subject_paths=5), r"^subject_paths: expected a dict"),
        (dict(figure="walk", subject_paths={"select": "table", "name": "figure", "points": [[1.0, 0.0, 1.0], [2.0, 0.0, 1.0]]}), r"^subjects: two subjects are called \"figure\""),
    ],
)
def test_subject_errors_name_the_argument(kwargs, match):
    with pytest.raises(gait.GaitError, match=match):
        gait.Scene.load("builtin:room", **kwargs)


def test_a_scene_without_subjects_says_how_to_add_one():
    with pytest.raises(gait.GaitError, match=r"^subject: the scene has no moving subjects"):
        gait.Scene.load("builtin:room").suggest_follow()


def test_the_shot_is_the_clis_bit_for_bit(shots):
    """`gait follow --json` prints the same document (the CLI `cargo test` built)."""
    cli = gait_binary()
    if cli is None or subprocess.run([cli, "follow", "--help"], capture_output=True).returncode != 0:
        assert os.environ.get("CI") is None, "the gait CLI (with `gait follow`) is not built"
        pytest.skip("no gait CLI with `gait follow` (cargo test builds it)")
    run = subprocess.run([cli, "follow", "--scene", "builtin:apartment", "--figure", "walk", "--mode", "orbit", "--json"], capture_output=True, text=True, env={**os.environ, "XDG_RUNTIME_DIR": os.environ.get("XDG_RUNTIME_DIR", "/tmp")})
    assert run.returncode == 0, run.stderr
    assert f32(without_timing(json.loads(run.stdout))) == f32(without_timing(shots["orbit"]))
