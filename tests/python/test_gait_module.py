"""The Python module `gait` on the real renderer: scenes, rendering, tours, shots,
exclusions, policies and the Gymnasium environments."""

import json
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

gait = pytest.importorskip("gait")
gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402
from cli_parity import gait_binary  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
LIVING_ROOM = ROOT.parent / "shared/scenes/living-room/furnished_living_room.gltf"
POLICY = ROOT / "runtime/tests/data/policy"


@pytest.fixture(scope="module")
def room():
    return gait.Scene.load("builtin:room", aesthetic_size=64)


def test_scene_facts_and_rendering(room):
    assert room.mesh_count > 10 and room.triangle_count > 500
    assert len(room.fingerprint) == 64
    lo, hi = room.camera_domain
    assert all(a < b for a, b in zip(lo, hi))
    pose = room.sample_pose(3)
    assert room.check_pose(pose) is None
    assert room.check_pose((100.0, 1.0, 0.0, 0.0, 0.0)) == "OutsideDomain"
    views = room.render(np.array([pose, pose]), 48, depth=True, ids=True)
    assert views["rgb"].shape == (2, 48, 48, 3) and views["rgb"].dtype == np.uint8
    assert views["depth"].shape == (2, 48, 48) and views["depth"].dtype == np.float32
    assert views["ids"].dtype == np.uint32 and views["ids"].max() > 0
    assert np.array_equal(views["rgb"][0], views["rgb"][1]), "the same pose renders the same"
    assert views["rgb"][0].std() > 5, "a real view, not a flat image"
    score = room.score([pose])
    assert score.shape == (1,) and 0.0 <= score[0] <= 1.0


def test_living_room_loads_from_its_file():
    scene = gait.Scene.load(str(LIVING_ROOM), aesthetic_size=64)
    assert scene.mesh_count == 27 and scene.triangle_count == 35_447


def test_scene_from_numpy_arrays_z_up_centimeters():
    # A 4 m x 4 m floor and one 1 m box, Z up, in centimeters.
    floor = np.array([[-200, -200, 0], [200, -200, 0], [200, 200, 0], [-200, 200, 0]], np.float64)
    box = np.array([[x, y, z] for z in (0, 100) for y in (-50, 50) for x in (-50, 50)], np.float64)
    positions = np.vstack([floor, box])
    tris = [[0, 1, 2], [0, 2, 3]]
    b = 4
    for q in ([0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]):
        tris += [[b + q[0], b + q[1], b + q[2]], [b + q[0], b + q[2], b + q[3]]]
    scene = gait.Scene.from_arrays(positions, np.array(tris), up_axis="Z", meters_per_unit=0.01, label="box")
    (lo, hi) = scene.bounds
    assert abs(hi[1] - 1.0) < 1e-5, "Z up in cm: the box top is 1 m up +Y"
    assert abs(hi[0] - 2.0) < 1e-5 and abs(lo[2] + 2.0) < 1e-5
    with pytest.raises(gait.GaitError, match="indices"):
        gait.Scene.from_arrays(positions, np.array([[0, 1, 99]]))
    with pytest.raises(gait.GaitError, match="up_axis"):
        gait.Scene.from_arrays(positions, np.array(tris), up_axis="X")


def test_poses_normalize_as_the_environment_does(room):
    (x0, y0, z0), (x1, y1, z1) = room.camera_domain
    assert np.allclose(room.normalize((x0, y0, z0, 0.0, 0.0)), (-1, -1, -1, 0, 0))
    assert np.allclose(room.normalize(((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2, np.pi / 2, np.pi / 4)), (0, 0, 0, 0.5, 0.5), atol=1e-6)
    # Yaw wraps into [-1, 1).
    assert np.isclose(room.normalize((x1, y1, z1, 1.5 * np.pi, 0.0))[3], -0.5)
    assert np.isclose(room.normalize((x1, y1, z1, np.pi, 0.0))[3], -1.0)
    # The normalized start pose is what the environment observes.
    core = gait.VecEnvCore(room, 1, aesthetic_size=64)
    start = room.sample_pose(4)
    obs = core.reset([0], [None], [start], [None])
    assert np.allclose(obs["pose"][0], room.normalize(start), atol=1e-6)


def test_the_camera_domain_can_be_given():
    default = gait.Scene.load("builtin:room", aesthetic_size=64)
    lo, hi = default.camera_domain
    # A box around the room's center, 1.2 m tall at eye height.
    c = [(a + b) / 2 for a, b in zip(lo, hi)]
    box = ((c[0] - 0.5, 1.2, c[2] - 0.5), (c[0] + 0.5, 1.8, c[2] + 0.5))
    room = gait.Scene.load("builtin:room", aesthetic_size=64, camera_domain=box)
    assert np.allclose(room.camera_domain, box)
    for seed in range(20):
        x, y, z, _, _ = room.sample_pose(seed)
        assert box[0][0] <= x <= box[1][0] and box[0][1] <= y <= box[1][1] and box[0][2] <= z <= box[1][2]
    # Outside the given box though inside the room.
    assert room.check_pose((c[0] + 1.0, 1.5, c[2], 0.0, 0.0)) == "OutsideDomain"
    tri = gait.Scene.from_arrays(np.array([[0, 0, -5], [1, 0, -5], [0, 1, -5]], dtype=np.float32), np.array([0, 1, 2]), camera_domain=((-1, -1, -1), (1, 1, 1)))
    assert np.allclose(tri.camera_domain, ((-1, -1, -1), (1, 1, 1)))
    with pytest.raises(gait.GaitError, match="camera_domain"):
        gait.Scene.load("builtin:room", camera_domain=((0, 0, 0), (0, 1, 1)))
    with pytest.raises(gait.GaitError, match="camera_domain"):
        gait.Scene.load("builtin:room", camera_domain=((0, float("nan"), 0), (1, 1, 1)))


def test_roles_are_inferred_and_can_be_overridden():
    default = gait.Scene.load("builtin:room", aesthetic_size=64)
    roles = {i: (r, src) for i, r, src in default.roles}
    assert {r for r, _ in roles.values()} == {"structure", "subject"}
    sources = {src for _, src in roles.values()}
    assert "name" in sources and "host" not in sources and sources <= {"name", "geometry", "default"}, sources
    # The sofa becomes structure when the host says so, and the judge then sees less subject.
    moved = gait.Scene.load("builtin:room", aesthetic_size=64, roles={"sofa": "structure"})
    changed = [(i, r, src) for i, r, src in moved.roles if roles[i][0] != r]
    assert changed and all(r == "structure" and src == "host" for _, r, src in changed)
    with pytest.raises(gait.GaitError, match="roles"):
        gait.Scene.load("builtin:room", roles={"sofa": "furniture"})
    assert gait.REWARD_VERSION >= 2


def test_errors_name_the_file_or_argument(room):
    with pytest.raises(gait.GaitError, match="no/such/file.gltf"):
        gait.Scene.load("no/such/file.gltf")
    with pytest.raises(gait.GaitError, match="castle"):
        gait.Scene.load("builtin:castle")
    with pytest.raises(gait.GaitError, match="poses"):
        room.render(np.zeros((2, 4)), 32)
    with pytest.raises(gait.GaitError, match="not finite"):
        room.render([[np.nan, 1, 1, 0, 0]], 32)
    with pytest.raises(gait.GaitError, match="policy.json|missing"):
        gait.Policy.load(str(ROOT / "no-such-policy"))


def test_tours_shots_and_exclusions(room):
    # The planner's options; without no_policy the built-in policy would tour builtin:room.
    small = dict(popsize=4, generations=1, start_candidates=2, plan_size=24, no_policy=True)
    a = gait.suggest_tour(room, seed=5, **small)
    b = gait.suggest_tour(room, seed=5, **small)
    assert a["keyframes"] == b["keyframes"], "seeded tours repeat"
    assert len(a["keyframes"]) == 16 and len(a["frames"]) == 151
    assert a["source"] == "CmaEsGreedy", "greedy CMA-ES is the default planner"
    for f in a["frames"]:
        assert room.check_pose(gait.pose_tuple(f)) is None
    room.clear_exclusions()
    remembered = gait.suggest_tour(room, seed=5, remember=True, **small)
    ex = room.exclusions()
    assert len(ex) == 1 and ex[0]["remembered"]
    end = remembered["keyframes"][-1]["pose"]["position"]
    assert np.allclose(ex[0]["pose"]["position"], end)
    i = room.add_exclusion(room.sample_pose(9), 0.5)
    assert len(room.exclusions()) == 2
    room.remove_exclusion(i)
    with pytest.raises(gait.GaitError):
        room.remove_exclusion(i)
    with pytest.raises(gait.GaitError, match="radius"):
        room.add_exclusion(room.sample_pose(9), -1.0)
    room.clear_exclusions()
    assert room.exclusions() == []
    shots = gait.suggest_shots(room, 3, samples=24, generations=0, seed=2)
    assert len(shots) == 3
    scores = [s["score"] for s in shots]
    assert scores == sorted(scores, reverse=True)


def test_the_built_in_policy_tours_the_built_in_room_unless_opted_out(room):
    tour = gait.suggest_tour(room, seed=1, start_candidates=2)
    assert tour["source"] == "Policy" and tour["policy"].startswith("built-in policy for builtin:room")
    planner = gait.suggest_tour(room, seed=1, start_candidates=2, popsize=4, generations=1, no_policy=True)
    assert planner["source"] == "CmaEsGreedy" and planner["policy"] is None
    # Every other interior: greedy CMA-ES with small steps, the host's default there.
    office = gait.Scene.load("builtin:office", aesthetic_size=64)
    assert office.kind == "interior" and room.kind == "interior"
    tour = gait.suggest_tour(office, seed=1, start_candidates=2)
    assert tour["source"] == "CmaEsGreedy" and tour["policy"] is None, tour["policy"]
    # The view budget: 24 × 6 candidates judged a step over 15 steps; refused moves are
    # not rendered, and every view rendered is counted by part.
    assert tour["planning"]["evaluations"] == 24 * 6 * 15, tour["planning"]
    assert tour["views"]["search"] == tour["planning"]["views"] <= 24 * 6 * 15 + 2 * 24, tour["views"]
    assert tour["views"]["start"] == 2
    policy = gait.Policy.load(str(POLICY), any_scene=True)
    with pytest.raises(gait.GaitError, match="no_policy"):
        gait.suggest_tour(room, policy=policy, no_policy=True)


def test_a_tour_through_python_is_the_clis_tour_bit_for_bit():
    binary = gait_binary()
    if binary is None:
        pytest.skip("the gait binary is not built (cargo test builds it)")
    args = dict(seed=11, popsize=8, generations=2, start_candidates=4)
    cli = subprocess.run(
        [binary, "tour", "--scene", "builtin:office?seed=1", "--no-policy", "--planner", "sequence", "--json"]
        + [f"--{k.replace('_', '-')}={v}" for k, v in args.items()],
        check=True, capture_output=True, text=True,
    )
    from_cli = json.loads(cli.stdout)["tour"]["keyframes"]
    scene = gait.Scene.load("builtin:office?seed=1")
    from_python = gait.suggest_tour(scene, greedy=False, no_policy=True, **args)["keyframes"]
    f32 = lambda k: np.array(gait.pose_tuple(k["pose"]) + ((k["reward"] or 0.0),), np.float32)
    assert len(from_cli) == len(from_python) == 16
    for a, b in zip(from_cli, from_python):
        assert np.array_equal(f32(a), f32(b)), (a, b)


def test_policy_tour_and_act():
    scene = gait.Scene.load("builtin:room")
    policy = gait.Policy.load(str(POLICY), any_scene=True)
    assert policy.manifest["steps"] == 15
    tour = gait.suggest_tour(scene, policy=policy, seed=1, start_candidates=2)
    assert tour["source"] == "Policy" and len(tour["keyframes"]) == 16
    # The policy acts on the environment's observations exactly as the tour rollout does.
    env = gait.VecTourEnv(scene, 2)
    obs, _ = env.reset(seed=4)
    actions = policy.act(obs["image"], obs["pose"], obs["t"], obs["exclusions"], obs["recent_actions"])
    assert actions.shape == (2, 5) and np.all(np.abs(actions) <= 1.0)
    again = policy.act(obs["image"], obs["pose"], obs["t"], obs["exclusions"], obs["recent_actions"])
    assert np.array_equal(actions, again)


def test_tour_env_passes_gymnasiums_checker(room):
    env = gait.TourEnv(room, aesthetic_size=64)
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    total, steps, terminated = 0.0, 0, False
    while not terminated:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert not truncated and set(info) >= {"aesthetic", "smoothness", "diversity", "valid", "invalid"}
        assert reward == -10.0 or (reward >= 0.0 and info["valid"])
        total += reward
        steps += 1
    assert steps == 15
    assert obs["t"][0] == 1.0


def test_tour_env_reset_options(room):
    env = gait.TourEnv(room, aesthetic_size=64)
    start = room.sample_pose(11)
    obs, info = env.reset(seed=0, options={"start": start, "exclusions": [([0, 0, 0, 0, 0], 0.5)]})
    assert np.allclose(info["world_pose"], start, atol=1e-6)
    assert obs["exclusions"][0][6] == pytest.approx(0.5)
    assert np.all(obs["exclusions"][1:] == 0)
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"begin": start})


def test_geometry_arrays_are_the_scenes_triangles(room):
    g = room.geometry()
    assert g["indices"].shape == (room.triangle_count, 3) and g["indices"].dtype == np.uint32
    v = len(g["positions"])
    assert g["indices"].max() < v and g["normals"].shape == (v, 3) and g["base_color"].shape == (v, 4) and g["instance_id"].shape == (v,)
    lo, hi = room.bounds
    assert np.allclose(g["positions"].min(0), lo, atol=1e-5) and np.allclose(g["positions"].max(0), hi, atol=1e-5)
    assert np.allclose(np.linalg.norm(g["normals"], axis=1), 1.0, atol=1e-3)


def test_observation_levels_of_detail_can_be_switched_off():
    scene = gait.Scene.load(str(LIVING_ROOM), aesthetic_size=32)
    start = scene.sample_pose(3)
    images = {}
    for px in (None, 0.0):
        env = gait.TourEnv(scene, aesthetic_size=32, observation_lod_error_px=px)
        assert env._core.observation_lod_error_px == (0.5 if px is None else 0.0)
        obs, _ = env.reset(seed=0, options={"start": start})
        images[px] = obs["image"].astype(np.int16)
    # Half a pixel of error: the same view, a few pixels apart at most.
    assert np.abs(images[None] - images[0.0]).mean() < 1.0
    with pytest.raises(gait.GaitError, match="observation_lod_error_px"):
        gait.TourEnv(scene, aesthetic_size=32, observation_lod_error_px=-1.0)
    # The renderer's own check names the setting for a direct render too.
    for bad in (-0.5, float("nan")):
        with pytest.raises(gait.GaitError, match="lod_error_px .* must be a finite number of pixels >= 0"):
            scene.render([start], size=16, lod_error_px=bad)


def rollout(env, seed, steps=20):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs["image"].copy()]
    rewards = []
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, size=(env.num_envs, 5)).astype(np.float32))
        out.append(obs["image"].copy())
        rewards.append(r.copy())
    return np.stack(out), np.stack(rewards)


def test_vec_env_api_autoreset_and_determinism(room):
    env = gait.VecTourEnv(room, 4, aesthetic_size=64)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert info["world_pose"].shape == (4, 5)
    for t in range(15):
        obs, rewards, term, trunc, infos = env.step(env.action_space.sample())
        assert rewards.shape == (4,) and rewards.dtype == np.float32
        assert env.observation_space.contains(obs)
        assert not trunc.any()
        assert term.all() == (t == 14)
    # Same-step autoreset: the final observations are in the infos, the new episodes start.
    assert infos["_final_obs"].all()
    assert infos["final_obs"][0]["t"][0] == 1.0
    assert np.all(obs["t"] == 0.0)
    a_images, a_rewards = rollout(gait.VecTourEnv(room, 3, aesthetic_size=64), seed=8)
    b_images, b_rewards = rollout(gait.VecTourEnv(room, 3, aesthetic_size=64), seed=8)
    assert np.array_equal(a_images, b_images) and np.array_equal(a_rewards, b_rewards), "seeded runs repeat bit for bit"
    _, c_rewards = rollout(gait.VecTourEnv(room, 3, aesthetic_size=64), seed=9)
    assert not np.array_equal(a_rewards, c_rewards)


def test_vec_env_releases_the_gil(room):
    # While one thread steps the environment, another thread runs Python code.
    env = gait.VecTourEnv(room, 16, aesthetic_size=64)
    env.reset(seed=0)
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(1)

    t = threading.Thread(target=count)
    t.start()
    try:
        for _ in range(5):
            env.step(np.zeros((16, 5), np.float32))
    finally:
        done.set()
        t.join()
    assert len(ticks) > 1000, f"the counting thread ran only {len(ticks)} times"


def test_stage_camera_matrices_match_the_convention():
    pose = (1.0, 1.5, -2.0, 0.3, -0.2)
    (m,) = gait.camera_matrices([pose])
    assert np.allclose(m[3, :3], pose[:3], atol=1e-6), "translation in the last row"
    forward = -m[2, :3]
    want = [-np.sin(0.3) * np.cos(-0.2), np.sin(-0.2), -np.cos(0.3) * np.cos(-0.2)]
    assert np.allclose(forward, want, atol=1e-6)
    (z,) = gait.camera_matrices([pose], z_up=True, meters_per_unit=0.01)
    assert np.allclose(z[3, :3], [100.0, 200.0, 150.0], atol=1e-4), "(x, y, z) m -> (x, -z, y) cm"
    assert gait.focal_length() == pytest.approx(20.955 / (2 * np.tan(np.pi / 6)))


CUBE = ROOT.parent / "shared/usd-wg/test_assets/schemaTests/usdGeom/primitives/cube.usda"


def test_scene_kinds_are_detected_and_set_and_objects_get_presets_and_moves():
    cube = gait.Scene.load(str(CUBE), aesthetic_size=96)
    assert cube.kind == "object"
    presets = gait.suggest_shots(cube, presets=["hero", "top"])
    assert [p["preset"] for p in presets] == ["hero", "top"]
    assert presets[0]["score"] > presets[1]["score"] > 0  # three-quarter beats straight down
    tour = gait.suggest_tour(cube, camera_move="turntable")
    assert tour["source"] == "ObjectMove" and len(tour["keyframes"]) == 16
    assert all(k["aesthetic"] > 0.2 for k in tour["keyframes"])
    forced = gait.Scene.load(str(CUBE), scene_kind="interior")
    assert forced.kind == "interior"
    with pytest.raises(gait.GaitError, match="no valid camera position"):
        gait.suggest_shots(forced)
    with pytest.raises(gait.GaitError, match="scene_kind"):
        gait.Scene.load(str(CUBE), scene_kind="cave")
    with pytest.raises(gait.GaitError, match="object scene"):
        gait.suggest_tour(gait.Scene.load("builtin:room", aesthetic_size=64), camera_move="orbit")
