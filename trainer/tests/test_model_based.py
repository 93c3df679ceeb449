"""The model-based actor (gait_trainer/model_based.py) on the real environment."""

import csv

import numpy as np
import pytest
import torch

import gait
from gait_trainer.cli import main
from gait_trainer.config import load_config
from gait_trainer.env import Collector
from gait_trainer.evaluate import eval_set
from gait_trainer.export import export
from gait_trainer.model_based import ModelBasedLearner, ModelReturn, PoseField, box_pose, diversity, smoothness

TINY = {
    "model_based": {"episodes": 4, "random_poses": 512, "fit_steps": 30, "refit_steps": 5, "validity_poses": 4000, "validity_fit_steps": 30, "frequencies": 16, "hidden": 32, "layers": 2, "eval_every": 1, "iterations": 2},
    "eval_episodes": 2,
}


def test_the_replay_with_the_judge_is_the_environments_reward():
    """The differentiable replay, given the environment's own scores and validity, gives
    back every episode's return and end pose: kinematics, clamp, wrap, S, M, D and B."""
    scene = gait.Scene.load("builtin:room", aesthetic_size=64)
    n = 12
    collector = Collector(scene, n, observation_size=32, aesthetic_size=64, training_exclusions=False, seed=0)
    starts = eval_set(scene, n, start_seed_base=5_000, exclusion_seed=3)
    rng = np.random.default_rng(0)

    def act(image, vector):
        a = rng.uniform(-1, 1, (image.shape[0], 5)).astype(np.float32)
        # Half the episodes climb into the ceiling and turn slowly: commanded motion the
        # domain's clamp cancels, which M must not count (reward version 3).
        a[n // 2 :] = [0.0, 1.0, 0.0, 0.05, 0.0]
        return a

    eps = collector.run(act, starts=starts.starts, exclusions=starts.exclusions)
    assert (~eps.valid).any() and eps.valid.any(), "the episodes must hold valid and invalid steps"
    assert (eps.vector[:, 0, 6:34].reshape(n, 4, 7)[..., 6] > 0).any(), "and exclusions"
    moved = np.diff(eps.vector[:, :, 1], axis=1)
    assert (eps.valid & (np.abs(moved) < 1e-6) & (eps.action[..., 1] == 1.0)).any(), "and steps pushed against the domain's side"
    replay = ModelReturn(PoseField(8, 1.0, 8, 1), PoseField(8, 1.0, 8, 1), collector.cores[0].action_scale)
    ret, end, tried = replay(torch.from_numpy(eps.action), eps, judge=True)
    np.testing.assert_allclose(ret.numpy(), eps.returns, atol=1e-4)
    np.testing.assert_allclose(end.numpy(), eps.vector[:, -1, :5], atol=1e-5)
    # A valid move reached the pose it tried.
    np.testing.assert_allclose(tried.numpy()[eps.valid], eps.vector[:, 1:, :5][eps.valid], atol=1e-5)


def test_reward_terms_by_hand():
    a = torch.tensor([[0.5, -0.2, 0.1, 0.3, 0.0]])
    assert torch.allclose(smoothness(a, a.unsqueeze(1).repeat(1, 3, 1)), torch.ones(1))
    # Translation kernel width c = max(‖a_i‖ / 2, 0.1) = 0.1 for a still history.
    still = torch.zeros(1, 3, 5)
    step = torch.tensor([[0.1, 0.0, 0.0, 0.0, 0.0]])
    assert torch.allclose(smoothness(step, still), torch.tensor([(np.exp(-0.5) + 1.0) / 2.0], dtype=torch.float32))
    # D: only filled slots count (radius 0 marks an empty one), the yaw difference wraps.
    excl = torch.zeros(1, 4, 7)
    excl[0, 0, :5] = torch.tensor([0.0, 0.0, 0.0, 0.95, 0.0])
    excl[0, 0, 6] = 0.5
    pose = torch.tensor([[0.0, 0.0, 0.0, -0.95, 0.0]])
    assert torch.allclose(diversity(pose, excl), torch.tensor([0.2]), atol=1e-6)


def test_uniform_validity_samples_map_back_into_the_domain():
    scene = gait.Scene.load("builtin:room")
    n = np.array([[-1, -1, -1, 0.5, 0.0], [1, 1, 1, -0.25, 0.5]], np.float32)
    world = box_pose(scene, n)
    for p, q in zip(world, n):
        np.testing.assert_allclose(scene.normalize(tuple(float(v) for v in p)), q, atol=1e-5)


def test_a_step_raises_the_model_return_of_its_episodes(tmp_path):
    config = load_config("ci_smoke", TINY)
    learner = ModelBasedLearner(config, tmp_path / "run")
    eps = learner.play()
    with torch.no_grad():
        noise = torch.from_numpy(eps.action) - learner.actions(eps, torch.zeros(1))
        before = learner.model_return(learner.actions(eps, noise), eps)[0].mean()
    learner.improve(eps)
    with torch.no_grad():
        after = learner.model_return(learner.actions(eps, noise), eps)[0].mean()
    assert after > before


def test_cli_trains_resumes_and_exports(tmp_path, capsys):
    run = tmp_path / "mb"
    sets = [f"model_based.{k}={v}" for k, v in TINY["model_based"].items()] + [f"eval_episodes={TINY['eval_episodes']}"]
    args = ["model-based", "--config", "ci_smoke", "--out", str(run), "--no-progress"] + [x for s in sets for x in ("--set", s)]
    assert main(args) == 0
    assert main(["model-based", "--out", str(run), "--resume", "--no-progress", "--set", "model_based.iterations=3"]) == 0
    with (run / "train.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3]
    assert [int(r["step"]) for r in rows] == [60, 120, 180]  # 4 episodes of 15 steps each
    assert main(["plot", str(run)]) == 0 and (run / "learning_curve.png").exists()
    with (run / "eval.csv").open() as f:
        assert [int(r["iteration"]) for r in csv.DictReader(f)] == [0, 1, 2, 3]
    out = tmp_path / "policy"
    export(run, out)
    assert (out / "policy.onnx").exists()
    # Resuming a folder without a run is an error that names what is missing.
    assert main(["model-based", "--out", str(tmp_path / "none"), "--resume"]) == 2
    assert "nothing to resume" in capsys.readouterr().err
    # A new run on the same scene starts from this run's fitted models and their data.
    config = load_config("ci_smoke", TINY | {"model_based": TINY["model_based"] | {"fields_from": str(run)}})
    learner = ModelBasedLearner(config, tmp_path / "next")
    saved = torch.load(run / "fields.pt", weights_only=False)["aesthetic"]
    assert all(torch.equal(v, learner.aesthetic.state_dict()[k]) for k, v in saved.items())
    with np.load(run / "poses.npz") as z:
        assert len(learner.poses.x) == len(z["x"])
    other = load_config("ci_smoke", TINY | {"scene": "builtin:office", "model_based": TINY["model_based"] | {"fields_from": str(run)}})
    with pytest.raises(ValueError, match="its models are of scene 'builtin:room', this run's is 'builtin:office'"):
        ModelBasedLearner(other, tmp_path / "office")
