"""Training on the real environment: a smoke run that learns, resume, the export parity
check through the Rust runtime, and Ray workers."""

import json
import subprocess
from pathlib import Path
import sys

import numpy as np
import pytest
import torch

import gait
from gait_trainer.cli import main
from gait_trainer.config import load_config
from gait_trainer.evaluate import Evaluator
from gait_trainer.export import export, load_checkpoint
from gait_trainer.logs import read_csv
from gait_trainer.train import train

SHARED = Path(__file__).resolve().parents[2].parent / "shared"


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("smoke")
    summary = train(load_config("ci_smoke"), run, progress=False)
    return run, summary


def test_smoke_training_beats_random_on_the_same_starts(smoke_run):
    run, summary = smoke_run
    config = load_config("ci_smoke")
    assert summary["steps"] >= config.total_steps
    assert summary["updates"] == (summary["steps"] - config.seed_steps) // config.env_steps_per_update + 1
    # The deterministic policy against random actions on the same 10 starts, by the share
    # of episodes without a refused move (only those make a return negative). Not means:
    # a deterministic policy that walks into an invalid pose repeats the refused move (its
    # observation does not change), and one such episode (-150) would swamp the mean. Not
    # medians: under the motion term (since reward version 2) a smoke-sized policy that barely
    # moves earns about 0, as does the median random episode.
    scene = gait.Scene.load(config.scene, aesthetic_size=config.aesthetic_size)
    ev = Evaluator(scene, config.eval_episodes, observation_size=config.observation_size, aesthetic_size=config.aesthetic_size)
    agent, _ = load_checkpoint(run / "checkpoint.pt")
    trained = ev.run(lambda image, vector: agent.act(image, vector, 0, evaluate=True)).returns
    random = np.concatenate([ev.random(seed).returns for seed in range(3)])
    assert np.mean(trained >= 0) >= np.mean(random >= 0) + 0.2, (trained, random)
    # The exploring episodes' return rises from the random-action phase.
    rows = read_csv(run / "train.csv")
    early = [r["return"] for r in rows if r["step"] <= config.random_steps]
    late = [r["return"] for r in rows[-20:]]
    assert np.mean(late) > np.mean(early) + 5.0, (early, late)
    assert len(read_csv(run / "eval.csv")) >= 3
    for name in ("train.csv", "eval.csv", "learning_curve.png", "checkpoint.pt", "replay.npz", "best.pt", "config.toml"):
        assert (run / name).exists(), name
    assert any((run / "tensorboard").iterdir())


def test_export_parity_through_the_runtime(smoke_run, tmp_path):
    run, _ = smoke_run
    result = export(run, tmp_path / "policy")
    assert result["observations"] == 100
    assert result["max_abs_diff"] <= 1e-5, result
    manifest = json.loads((tmp_path / "policy" / "policy.json").read_text())
    scene = gait.Scene.load("builtin:room")
    assert manifest["scene_fingerprint"] == scene.fingerprint
    assert manifest["renderer"]["observation_size"] == 48
    # The runtime accepts it for its scene and plans a tour with it.
    policy = gait.Policy.load(str(tmp_path / "policy"))
    tour = gait.suggest_tour(gait.Scene.load("builtin:room", aesthetic_size=64), policy=policy, seed=3)
    assert tour["source"] == "Policy" and len(tour["keyframes"]) == 16
    # On real observations (a PyTorch rollout's), the runtime's actions equal PyTorch's.
    # (Whole rollouts are compared by return only: 1e-7 differences move the camera a
    # little, and later views differ.)
    agent, _ = load_checkpoint(run)
    ev = Evaluator(scene, 4, observation_size=48, aesthetic_size=64)
    eps = ev.run(lambda image, vector: agent.act(image, vector, 0, evaluate=True))
    image = eps.image[:, :-1].reshape(-1, 3, 48, 48)
    vector = eps.vector[:, :-1].reshape(-1, 49)
    n = image.shape[0]
    runtime = policy.act(image, vector[:, :5], vector[:, 5:6], vector[:, 6:34].reshape(n, 4, 7), vector[:, 34:].reshape(n, 3, 5))
    assert np.abs(runtime - eps.action.reshape(-1, 5)).max() <= 1e-5
    assert abs(ev.onnx(policy).returns.mean() - eps.returns.mean()) < 0.5


def test_export_refuses_another_scene(smoke_run, tmp_path):
    run, _ = smoke_run
    export(run, tmp_path / "p", check=False)
    with pytest.raises(gait.GaitError, match="fingerprint"):
        gait.suggest_tour(gait.Scene.load("builtin:apartment", aesthetic_size=64), policy=gait.Policy.load(str(tmp_path / "p")), seed=0)


def test_resume_continues_the_saved_run(smoke_run, tmp_path):
    run, summary = smoke_run
    copy = tmp_path / "run"
    subprocess.run(["cp", "-r", str(run), str(copy)], check=True)
    longer = load_config("ci_smoke", {"total_steps": summary["steps"] + 240})
    resumed = train(longer, copy, resume=True, progress=False)
    assert resumed["steps"] == summary["steps"] + 240
    assert resumed["episodes"] == summary["episodes"] + 16
    assert resumed["updates"] == summary["updates"] + 120
    rows = read_csv(copy / "train.csv")
    assert [r["step"] for r in rows] == sorted(r["step"] for r in rows)
    with pytest.raises(FileExistsError, match="--resume"):
        train(load_config("ci_smoke"), copy, progress=False)


def test_cli_reports_bad_input(tmp_path, capsys):
    assert main(["train", "--config", "nope", "--out", str(tmp_path / "r")]) == 2
    assert "nope" in capsys.readouterr().err
    assert main(["train", "--config", "ci_smoke", "--set", "batch_size=0", "--out", str(tmp_path / "r")]) == 2
    assert "batch_size" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "missing"), "--out", str(tmp_path / "p")]) == 2


def test_demonstrations_replay_the_planner_and_train_the_agent(tmp_path, capsys):
    """`gait-train demos` records greedy CMA-ES tours that replay to the planner's
    returns, continues a file it finds, refuses another source's; a run pretrains on
    them and mixes them into its batches."""
    from gait_trainer import demos

    out = tmp_path / "demos.npz"
    args = ["demos", "--scene", "builtin:room", "--popsize", "4", "--generations", "2", "--observation-size", "48", "--aesthetic-size", "64", "--chunk", "2", "--out", str(out), "--no-progress"]
    assert main([*args, "--episodes", "2"]) == 0
    first = demos.load(out)
    assert len(first) == 2 and first.image.shape == (2, 16, 3, 48, 48)
    # The planner's own tours: each step is the planner's action, and its returns are the
    # planner's (collect checks them to 1e-3; here against a fresh plan).
    scene = gait.Scene.load("builtin:room", aesthetic_size=64)
    es = demos.eval_set(scene, 2, start_seed_base=demos.DEMO_SEED_BASE, exclusion_seed=demos.DEMO_EXCLUSION_SEED)
    actions, planned = demos.plan_actions(scene, es.starts[1], es.exclusion_world[1], first.spec, 1)
    assert np.array_equal(first.action[1], actions)
    assert first.returns[1] == pytest.approx(planned, abs=1e-3)
    assert np.all(first.valid) and first.returns.min() > 0.0
    capsys.readouterr()
    assert main([*args, "--episodes", "3"]) == 0
    more = demos.load(out)
    assert len(more) == 3 and np.array_equal(more.image[:2], first.image) and np.array_equal(more.reward[:2], first.reward)
    assert json.loads(capsys.readouterr().out)["planned_this_run"] == 1
    assert main([*args[:-3], "--popsize", "6", "--out", str(out), "--episodes", "3"]) == 2
    assert "another --out" in capsys.readouterr().err

    config = load_config("ci_smoke", {"total_steps": 720, "seed_steps": 480, "eval_every_episodes": 1000, "demos": str(out), "demo_pretrain_updates": 20, "random_steps": 0})
    summary = train(config, tmp_path / "run", progress=False)
    assert summary["updates"] > 0 and np.isfinite(summary["final_eval_return"])
    pretrain = json.loads((tmp_path / "run" / "pretrain.json").read_text())
    assert pretrain["updates"] == 20 and pretrain["demo_episodes"] == 3 and np.isfinite(pretrain["bc_loss"])
    rows = read_csv(tmp_path / "run" / "train.csv")
    assert any(np.isfinite(r.get("bc_kept", np.nan)) for r in rows)
    # Demonstrations of other sizes do not fit the run.
    with pytest.raises(ValueError, match="observation_size"):
        train(load_config("ci_smoke", {"demos": str(out), "observation_size": 32}), tmp_path / "other", progress=False)


@pytest.mark.parametrize("algorithm", ["curl", "sac_ae"])
def test_other_algorithms_train_and_export(algorithm, tmp_path):
    config = load_config("ci_smoke", {"algorithm": algorithm, "total_steps": 1440, "eval_every_episodes": 1000})
    summary = train(config, tmp_path / "run", progress=False)
    assert summary["updates"] > 0 and np.isfinite(summary["final_eval_return"])
    result = export(tmp_path / "run", tmp_path / "policy")
    assert result["max_abs_diff"] <= 1e-5, result
    size = json.loads((tmp_path / "policy" / "policy.json").read_text())["renderer"]["observation_size"]
    assert size == (56 if algorithm == "curl" else 48)


def test_ray_workers_keep_the_data_update_ratio(tmp_path):
    pytest.importorskip("ray")
    from gait_trainer.distributed import train_distributed

    config = load_config("ci_smoke", {"total_steps": 1440, "eval_every_episodes": 1000})
    summary = train_distributed(config, tmp_path / "run", workers=2, weights_every=20, progress=False)
    assert summary["workers"] == 2
    assert summary["steps"] >= 1440
    assert summary["updates"] == (summary["steps"] - config.seed_steps) // config.env_steps_per_update + 1
    assert np.isfinite(summary["final_eval_return"])


def test_multi_scene_run_trains_across_scenes_and_finetunes_on_one(tmp_path):
    """A short multi-scene run: its collector holds several scenes at once and draws new
    ones, its policy is exported for interior scenes (not one fingerprint), and
    fine-tuning from the export continues on one scene and exports a policy bound to it."""
    overrides = dict(
        scenes=["builtin:room?seed=1..799999", "builtin:apartment?seed=1..799999"],
        scenes_at_once=2,
        eval_scenes=["builtin:room?seed=800000", "builtin:apartment?seed=800000"],
        total_steps=1200, seed_steps=480, random_steps=480, eval_episodes=2, eval_every_episodes=40, checkpoint_every_episodes=40,
    )
    run = tmp_path / "multi"
    summary = train(load_config("ci_smoke", overrides), run, progress=False)
    assert summary["steps"] >= 1200
    loaded = (run / "scenes.txt").read_text().split()
    # 2 at the start, then one fresh draw per round of 8 episodes (120 steps).
    assert len(loaded) >= 2 + 1200 // 120 - 1, loaded
    assert len(set(loaded)) >= 5 and {s.split("?")[0] for s in loaded} == {"builtin:room", "builtin:apartment"}, loaded
    assert all(int(s.split("seed=")[1]) < 800_000 for s in loaded), loaded
    policy_dir = tmp_path / "interior"
    result = export(run, policy_dir)
    assert result["max_abs_diff"] <= 1e-5, result
    manifest = json.loads((policy_dir / "policy.json").read_text())
    assert (manifest["scene_fingerprint"], manifest["scene_kind"]) == ("any", "interior")
    assert (policy_dir / "agent.pt").exists()
    # The exported interior policy plans on a scene it never saw (an interior) ...
    office = gait.Scene.load("builtin:office?seed=900000", aesthetic_size=64)
    tour = gait.suggest_tour(office, policy=gait.Policy.load(str(policy_dir)), seed=0)
    assert len(tour["keyframes"]) == manifest["steps"] + 1
    # ... and is refused on an object, naming the kinds.
    sphere = gait.Scene.load(str(SHARED / "usd-wg/test_assets/schemaTests/usdGeom/primitives/sphere.usda"), aesthetic_size=64)
    with pytest.raises(gait.GaitError, match="trained for interior scenes, this scene is detected as object"):
        gait.suggest_tour(sphere, policy=gait.Policy.load(str(policy_dir)), seed=0)

    tuned = tmp_path / "tuned"
    code = main(["finetune", "--from", str(policy_dir), "--scene", "builtin:room?seed=3", "--minutes", "0.3", "--out", str(tmp_path / "ft"), "--export", str(tuned), "--episodes", "2", "--eval-every", "16", "--seed-steps", "240", "--no-progress"])
    assert code == 0
    ft_config = load_config(None)
    state = torch.load(tmp_path / "ft" / "checkpoint.pt", weights_only=False)
    assert state["config"]["scene"] == "builtin:room?seed=3" and state["config"]["scenes"] == [] and state["counters"]["updates"] > 0
    assert ft_config.scene == "builtin:room"  # the defaults are untouched
    bound = json.loads((tuned / "policy.json").read_text())
    assert "scene_kind" not in bound
    assert bound["scene_fingerprint"] == gait.Scene.load("builtin:room?seed=3", aesthetic_size=64).fingerprint


def test_a_distribution_that_reaches_held_out_scenes_is_refused():
    with pytest.raises(ValueError, match="training seeds end below 800000"):
        load_config("ci_smoke", {"scenes": ["builtin:room?seed=1..900000"]})
    with pytest.raises(ValueError, match="held out for evaluation"):
        load_config("ci_smoke", {"scenes": ["builtin:room?seed=7"], "eval_scenes": ["builtin:room?seed=7"]})
    with pytest.raises(ValueError, match="held out for evaluation"):
        load_config("ci_smoke", {"scenes": [str(SHARED / "scenes/living-room/furnished_living_room.gltf")]})
    with pytest.raises(ValueError, match="unknown built-in kind"):
        load_config("ci_smoke", {"scenes": ["builtin:castle?seed=1..5"]})


def test_cmaes_baseline_plans_with_cmaes_not_the_built_in_policy():
    """On builtin:room `suggest_tour` rolls out the built-in policy unless told not to;
    the CMA-ES baseline must be CMA-ES's own tour."""
    scene = gait.Scene.load("builtin:room", aesthetic_size=64)
    ev = Evaluator(scene, 1, observation_size=32, aesthetic_size=64)
    returns, _ = ev.cmaes(popsize=4, generations=1, greedy=True)
    scene.clear_exclusions()
    planned = gait.suggest_tour(scene, start=ev.set.starts[0], seed=0, no_policy=True, greedy=True, popsize=4, generations=1)
    rolled = gait.suggest_tour(scene, start=ev.set.starts[0], seed=0)
    assert planned["policy"] is None and rolled["policy"] is not None
    assert returns[0] == pytest.approx(planned["total_return"], abs=1e-6)
