"""Camera rigs from Python (docs/architecture.md § Rigs): `suggest_tour` and
`suggest_shots` take a rig as the CLI's --rig, --attach, --rig-base, --camera-link and
--package do (the base's yaw in radians, as every pose of the module), and a rig tour
carries its joint track. The UR3e arm with the RealSense D415 on its flange (the real
files under ../shared/rigs) on a pedestal in builtin:room."""

import json
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from cli_parity import f32, gait_binary

gait = pytest.importorskip("gait")

ROOT = Path(__file__).resolve().parents[2]
RIGS = ROOT.parent / "shared/rigs"
UR3E = RIGS / "ur3e_cylinders_collision.urdf"
D415 = RIGS / "d415.urdf"
# On a 0.8 m pedestal, free of the furniture (meters, radians).
BASE = (2.6, 0.8, 2.5, 0.0)
# A small CMA-ES tour: quick under lavapipe, still a planned tour.
SMALL = dict(no_policy=True, popsize=8, generations=2, start_candidates=2, plan_size=24)


@pytest.fixture(scope="module")
def room():
    return gait.Scene.load("builtin:room", aesthetic_size=64)


def ur3e(base=BASE):
    return dict(rig=UR3E, attach=[D415], rig_base=base)


def test_a_rig_tour_carries_its_joints_within_the_velocity_limits(room):
    tour = gait.suggest_tour(room, seed=1, **SMALL, **ur3e())
    track = tour["rig"]
    assert track["rig"] == "ur3e" and track["base"] == pytest.approx(list(BASE))
    assert len(track["joints"]) == 6 and track["joints"][0] == "ur_shoulder_pan_joint"
    assert track["units"] == ["rad"] * 6
    limits = np.array(track["velocity_limits"])
    assert limits.shape == (6,) and np.all(limits > 0)
    # One joint row per dense frame, every value finite.
    q = np.array(track["frames"])
    assert q.shape == (len(tour["frames"]), 6) and np.all(np.isfinite(q))
    # The tour's timing is the rig's.
    assert track["requested_duration_s"] == 5.0 and track["duration_s"] >= 5.0
    assert tour["duration_s"] == track["duration_s"]
    assert track["retimed"] == (track["duration_s"] > track["requested_duration_s"])
    assert (track["limiting_joint"] in track["joints"]) if track["retimed"] else track["limiting_joint"] is None
    dt = track["duration_s"] / (len(q) - 1)
    assert tour["fps"] == pytest.approx(1.0 / dt, rel=1e-5)
    speeds = np.abs(np.diff(q, axis=0)) / dt
    assert np.all(speeds <= limits * 1.0001), (speeds.max(axis=0), limits)
    assert np.allclose(speeds.max(axis=0), track["peak_velocity"], rtol=1e-3, atol=1e-4)
    assert all(isinstance(f, int) and 0 <= f < len(q) for f in track["blocked_frames"])
    # Every keyframe's joints are its dense frame's.
    step = len(q) // (len(tour["keyframes"]) - 1)
    for k, key in enumerate(tour["keyframes"]):
        assert len(key["joints"]) == 6
        assert np.allclose(key["joints"], q[k * step], atol=1e-6), k
    # Seeded: the same track again.
    again = gait.suggest_tour(room, seed=1, **SMALL, **ur3e())
    assert again["rig"] == track


def test_a_tour_without_a_rig_has_no_track(room):
    tour = gait.suggest_tour(room, seed=1, **SMALL)
    assert tour["rig"] is None
    assert all(k["joints"] is None for k in tour["keyframes"])


def test_rig_shots_are_views_the_arm_reaches(room):
    # One attachment may be given as a path, as the CLI's --attach takes one.
    shots = gait.suggest_shots(room, 3, samples=32, generations=0, seed=2, **dict(ur3e(), attach=D415))
    assert len(shots) == 3
    scores = [s["score"] for s in shots]
    assert scores == sorted(scores, reverse=True)
    for s in shots:
        assert room.check_pose(s["pose_tuple"]) is None
        # The UR3e reaches 0.5 m from its shoulder; the D415 adds a few centimeters.
        assert np.linalg.norm(np.subtract(s["pose"]["position"], BASE[:3])) < 0.8, s


def test_bad_rig_arguments_name_the_file_or_argument(room):
    missing = ROOT / "no/such/arm.urdf"
    with pytest.raises(gait.GaitError, match=re.escape(str(missing))):
        gait.suggest_tour(room, **SMALL, rig=missing)
    with pytest.raises(gait.GaitError, match=re.escape(str(missing))):
        gait.suggest_shots(room, 1, samples=4, generations=0, rig=str(missing))
    # A rig's companions need the rig.
    for given in (dict(attach=[D415]), dict(rig_base=BASE), dict(camera_link="camera_link"), dict(packages={"ur": str(RIGS)})):
        (name,) = given
        with pytest.raises(gait.GaitError, match=f"^{name}: given without rig"):
            gait.suggest_tour(room, **SMALL, **given)
        with pytest.raises(gait.GaitError, match=f"^{name}: given without rig"):
            gait.suggest_shots(room, 1, **given)
    with pytest.raises(gait.GaitError, match="^rig_base: .*not finite"):
        gait.suggest_tour(room, **SMALL, **ur3e((2.6, float("nan"), 2.5, 0.0)))
    with pytest.raises(gait.GaitError, match="^rig_base: .*out of range"):
        gait.suggest_shots(room, 1, **ur3e((1e6, 0.8, 2.5, 0.0)))
    with pytest.raises(gait.GaitError, match='camera link "lens"'):
        gait.suggest_tour(room, **SMALL, **ur3e(), camera_link="lens")
    with pytest.raises(gait.GaitError, match="^packages:"):
        gait.suggest_tour(room, **SMALL, **ur3e(), packages={"": str(RIGS)})
    with pytest.raises(gait.GaitError, match="^presets:"):
        gait.suggest_shots(room, presets=["hero"], **ur3e())


def test_a_rig_tour_through_python_is_the_clis_bit_for_bit(room):
    binary = gait_binary()
    if binary is None:
        pytest.skip("the gait binary is not built (cargo test builds it)")
    # The CLI's --rig-base takes degrees, Python radians: 90 degrees there is pi/2 here.
    args = dict(seed=3, popsize=8, generations=2, start_candidates=2, plan_size=24, aesthetic_size=64)
    cli = subprocess.run(
        [binary, "tour", "--scene", "builtin:room", "--no-policy", "--json", "--rig", str(UR3E), "--attach", str(D415), "--rig-base", "2.6,0.8,2.5,90"]
        + [f"--{k.replace('_', '-')}={v}" for k, v in args.items()],
        check=True, capture_output=True, text=True,
    )
    from_cli = json.loads(cli.stdout)["tour"]
    yaw = from_cli["rig"]["base"][3]
    assert yaw == pytest.approx(math.pi / 2, rel=1e-6)
    del args["aesthetic_size"]
    # The yaw the CLI converted, so both plan from the same float32.
    from_python = gait.suggest_tour(room, no_policy=True, **args, **ur3e((2.6, 0.8, 2.5, yaw)))
    track = dict(from_python["rig"])
    assert track.pop("retimed") == (track["duration_s"] > track["requested_duration_s"])
    assert f32(track) == f32(from_cli["rig"])
    assert f32(from_python["frames"]) == f32(from_cli["frames"])
    assert f32([k["joints"] for k in from_python["keyframes"]]) == f32([k["joints"] for k in from_cli["keyframes"]])
