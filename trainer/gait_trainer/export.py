"""Export: a checkpoint's deterministic policy as policy.onnx + policy.json
(docs/architecture.md § Policies), and the parity check of the ONNX actor run by the
Rust runtime (tract, through `gait.Policy`) against PyTorch."""

from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path
from typing import Optional

import numpy as np
import torch

import gait

from .agents import Agent, make_agent
from .config import from_dict
from .train import AGENT

INPUTS = ("image", "pose", "t", "exclusions", "recent_actions")
SHAPES = {"pose": [5], "t": [1], "exclusions": [4, 7], "recent_actions": [3, 5]}


def load_checkpoint(path: Path) -> tuple[Agent, dict]:
    """The agent saved in a run's checkpoint.pt or best.pt (or a run folder: its best.pt
    when there is one, else checkpoint.pt)."""
    path = Path(path)
    if path.is_dir():
        path = path / "best.pt" if (path / "best.pt").exists() else path / "checkpoint.pt"
    if not path.exists():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    state = torch.load(path, weights_only=False)
    config = from_dict(state["config"])
    agent = make_agent(config)
    agent.load_state_dict(state["agent"])
    return agent, state


def example_inputs(batch: int, size: int, seed: int = 0) -> tuple[torch.Tensor, ...]:
    """Random observations in the input ranges (images 0..255 as float)."""
    g = torch.Generator().manual_seed(seed)
    image = torch.randint(0, 256, (batch, 3, size, size), generator=g).float()
    pose = torch.rand(batch, 5, generator=g) * 2 - 1
    t = torch.randint(0, 16, (batch, 1), generator=g).float() / 15
    excl = torch.rand(batch, 4, 7, generator=g)
    excl[..., :5] = excl[..., :5] * 2 - 1
    excl[..., 5] *= 4
    excl[..., 6] = excl[..., 6] + 0.3
    recent = torch.rand(batch, 3, 5, generator=g) * 2 - 1
    return image, pose, t, excl, recent


def manifest(agent: Agent, scene: gait.Scene, *, steps: int, evaluation_return: float, date: Optional[str] = None, any_scene: bool = False) -> dict:
    """The manifest of `agent`'s policy, probing `scene` for the environment's settings.
    A multi-scene run's policy (`config.scenes`) declares the kind of scene it was
    trained for (interior) instead of a fingerprint; `any_scene` marks a single-scene
    policy as usable anywhere."""
    c = agent.config
    size = c.render_size
    probe = gait.VecEnvCore(scene, 1, observation_size=size, aesthetic_size=c.aesthetic_size)
    return {
        "format_version": gait.POLICY_FORMAT_VERSION,
        "algorithm": c.algorithm,
        "observation": {
            "image": {"width": size, "height": size, "channel_order": "rgb", "pixel_scale": 1.0, "channels": ["rgb"]},
            "vectors": [{"name": k, "shape": SHAPES[k]} for k in INPUTS[1:]],
        },
        "action_step_sizes": [float(v) for v in probe.action_scale],
        "steps": probe.steps,
        "exclusion_slots": 4,
        "renderer": {"observation_size": size, "vertical_fov": gait.VERTICAL_FOV, "shading_version": gait.SHADING_VERSION},
        "scene_fingerprint": "any" if (any_scene or c.scenes) else scene.fingerprint,
        **({"scene_kind": "interior"} if c.scenes else {}),
        "reward_version": gait.REWARD_VERSION,
        "training": {"steps": int(steps), "evaluation_return": float(evaluation_return), "date": date or _dt.date.today().isoformat()},
    }


def fine_tuning_weights(agent: Agent) -> dict:
    """The networks fine-tuning starts from, in float16 (half the size; the rounding is
    far below what training moves): every module but the target copies, which start as
    copies again. No optimizer state."""
    return {k: {n: t.detach().half() if t.is_floating_point() else t for n, t in m.state_dict().items()} for k, m in agent.modules().items() if not k.endswith("_target")}


def export_onnx(agent: Agent, path: Path) -> None:
    """The deterministic policy with a symbolic batch dimension "B"."""
    module = agent.policy_module()
    args = example_inputs(2, agent.config.render_size)
    dynamic = {name: {0: "B"} for name in (*INPUTS, "action")}
    torch.onnx.export(module, args, str(path), input_names=list(INPUTS), output_names=["action"], dynamic_axes=dynamic, opset_version=17, dynamo=False)


def export(checkpoint: Path, out: Path, *, any_scene: bool = False, check: bool = True) -> dict:
    """Writes out/policy.onnx and out/policy.json; with `check`, runs the parity check and
    returns its result."""
    agent, state = load_checkpoint(checkpoint)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    c = agent.config
    scene = gait.Scene.load(c.eval_scenes[0] if c.scenes and c.eval_scenes else c.scene, aesthetic_size=c.aesthetic_size)
    export_onnx(agent, out / "policy.onnx")
    # The weights and config fine-tuning starts from (`gait-train finetune --from OUT`).
    torch.save({"modules": fine_tuning_weights(agent), "config": c.to_dict(), "step": state.get("step", state.get("counters", {}).get("step", 0))}, out / AGENT)
    m = manifest(agent, scene, steps=state.get("step", state.get("counters", {}).get("step", 0)), evaluation_return=state.get("evaluation_return", state.get("eval_return") or 0.0), any_scene=any_scene)
    (out / "policy.json").write_text(json.dumps(m, indent=2) + "\n")
    result = {"onnx": str(out / "policy.onnx"), "manifest": str(out / "policy.json"), "weights": str(out / AGENT)}
    if check:
        result.update(parity(agent, out))
    return result


def parity(agent: Agent, policy_dir: Path, observations: int = 100, seed: int = 1) -> dict:
    """Max |a_runtime − a_torch| over `observations` random observations."""
    policy = gait.Policy.load(str(policy_dir), any_scene=True)
    image, pose, t, excl, recent = example_inputs(observations, agent.config.render_size, seed)
    with torch.no_grad():
        expected = agent.policy_module()(image, pose, t, excl, recent).numpy()
    got = policy.act(image.numpy().astype(np.uint8), pose.numpy(), t.numpy(), excl.numpy(), recent.numpy())
    diff = float(np.abs(got - expected).max())
    return {"observations": observations, "max_abs_diff": diff}
