"""The GAIT camera-tour MDP (docs/architecture.md § The MDP) with the Gymnasium API.

An episode is a start pose and T = 15 steps. The observation is a Dict:

- "image": (3, 84, 84) uint8, the view (channels first, as the policy's ONNX input);
- "pose": (5,) float32, the normalized pose (domain to [-1, 1], yaw/pi, pitch/(pi/2));
- "t": (1,) float32, t / T;
- "exclusions": (4, 7) float32, per slot the normalized exclusion pose, the current
  distance to it and its radius (zeros for an empty slot);
- "recent_actions": (3, 5) float32, the last actions, most recent first.

The action is a Box [-1, 1]^5 scaled by the step size (0.25 normalized units). The
reward is A * S * D while the camera is valid, else -10. `terminated` is True after the
T-th step (t is part of the observation, so the horizon is part of the state);
`truncated` is always False. `info` holds the reward parts "aesthetic", "smoothness",
"diversity", "valid", the refusal reason "invalid" (None or e.g. "InsideGeometry") and
the camera's "world_pose" (meters, radians).

Reset options: {"start": (x, y, z, yaw, pitch) world pose, "exclusions": [(normalized
pose (5 floats), radius), ...] at most 4}.

Observations are rendered with simplified levels of detail whose error spans at most
`observation_lod_error_px` pixels (None: the runtime's default, half a pixel; 0: full
detail); aesthetic views always at full detail.
"""

from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._gait import OBSERVATION_LAYOUT, Scene, VecEnvCore

_MAX_SEED = 2**63 - 1
# Per exclusion slot: a normalized pose, the distance to it (at most sqrt(17) in the 5-D
# normalized space) and its radius (any positive number a caller chooses).
_L = OBSERVATION_LAYOUT
_POSE, _SLOTS, _HISTORY, _ACTION = _L["pose_dim"], _L["exclusion_slots"], _L["action_history"], _L["action_dim"]
assert _L["exclusion_features"] == _POSE + 2, "per slot: pose, distance, radius"
_EXCLUSION_LOW = np.tile(np.array([-1] * _POSE + [0, 0], np.float32), (_SLOTS, 1))
_EXCLUSION_HIGH = np.tile(np.array([1] * _POSE + [4.2, np.inf], np.float32), (_SLOTS, 1))


def observation_space(size: int = 84) -> spaces.Dict:
    """The Dict observation space of one environment."""
    return spaces.Dict(
        {
            "image": spaces.Box(0, 255, (_L["image_channels"], size, size), np.uint8),
            "pose": spaces.Box(-1.0, 1.0, (_POSE,), np.float32),
            "t": spaces.Box(0.0, 1.0, (_L["t_dim"],), np.float32),
            "exclusions": spaces.Box(_EXCLUSION_LOW, _EXCLUSION_HIGH, dtype=np.float32),
            "recent_actions": spaces.Box(-1.0, 1.0, (_HISTORY, _ACTION), np.float32),
        }
    )


def action_space() -> spaces.Box:
    """The action space: 5 components in [-1, 1] (x, y, z, yaw, pitch steps)."""
    return spaces.Box(-1.0, 1.0, (_ACTION,), np.float32)


def _scene(scene, aesthetic_size: int) -> Scene:
    if isinstance(scene, Scene):
        return scene
    return Scene.load(str(scene), aesthetic_size=aesthetic_size)


def _options(options: Optional[dict]):
    options = options or {}
    unknown = set(options) - {"start", "exclusions"}
    if unknown:
        raise ValueError(f"unknown reset options {sorted(unknown)}; expected 'start' and/or 'exclusions'")
    start = options.get("start")
    exclusions = options.get("exclusions")
    if start is not None:
        start = tuple(float(v) for v in start)
    if exclusions is not None:
        exclusions = [([float(v) for v in pose], float(radius)) for pose, radius in exclusions]
    return start, exclusions


def _row(batch: dict, i: int) -> dict:
    return {k: v[i] for k, v in batch.items()}


def _info_row(info: dict, i: int) -> dict:
    return {
        "aesthetic": float(info["aesthetic"][i]),
        "smoothness": float(info["smoothness"][i]),
        "diversity": float(info["diversity"][i]),
        "valid": bool(info["valid"][i]),
        "invalid": info["invalid"][i],
        "world_pose": info["world_pose"][i],
    }


class TourEnv(gym.Env):
    """One GAIT episode at a time on a scene (a `gait.Scene`, a file path or a
    `builtin:` name), rendered by the runtime's renderer."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, scene="builtin:room", *, observation_size: int = 84, aesthetic_size: int = 240, training_exclusions: bool = False, render_mode: Optional[str] = None, render_size: int = 240, observation_lod_error_px: Optional[float] = None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: only 'rgb_array' is supported")
        self.scene = _scene(scene, aesthetic_size)
        self._core = VecEnvCore(self.scene, 1, observation_size=observation_size, aesthetic_size=aesthetic_size, training_exclusions=training_exclusions, observation_lod_error_px=observation_lod_error_px)
        self.observation_space = observation_space(observation_size)
        self.action_space = action_space()
        self.render_mode = render_mode
        self.render_size = render_size
        self.steps = self._core.steps

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        start, exclusions = _options(options)
        episode_seed = int(self.np_random.integers(_MAX_SEED))
        obs = self._core.reset([0], [episode_seed], [start], [exclusions])
        return _row(obs, 0), {"world_pose": self._core.poses()[0]}

    def step(self, action):
        action = np.asarray(action, dtype=np.float32).reshape(1, _ACTION)
        obs, rewards, done, info = self._core.step(action)
        return _row(obs, 0), float(rewards[0]), bool(done[0]), False, _info_row(info, 0)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self.scene.render(self._core.poses(), self.render_size)["rgb"][0]


class VecTourEnv(VectorEnv):
    """`num_envs` GAIT episodes stepped together: one batched render per step for the
    observations and one for the aesthetic views, with the GIL released. Environments
    reset in the same step they finish (Gymnasium's SAME_STEP autoreset): the returned
    observation starts the next episode and infos["final_obs"] / ["final_info"] hold the
    last one."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, scene="builtin:room", num_envs: int = 8, *, observation_size: int = 84, aesthetic_size: int = 240, training_exclusions: bool = False, observation_lod_error_px: Optional[float] = None):
        self.scene = _scene(scene, aesthetic_size)
        self._core = VecEnvCore(self.scene, num_envs, observation_size=observation_size, aesthetic_size=aesthetic_size, training_exclusions=training_exclusions, observation_lod_error_px=observation_lod_error_px)
        self.num_envs = num_envs
        self.single_observation_space = observation_space(observation_size)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.steps = self._core.steps
        self._rng = np.random.default_rng()

    def reset(self, *, seed=None, options: Optional[dict] = None):
        """`seed`: an int (environment i gets a stream derived from seed and i) or a
        list of per-environment seeds; `options` apply to every environment."""
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(f"seed: {len(seed)} seeds for {self.num_envs} environments")
            seeds = [None if s is None else int(s) for s in seed]
            self._rng = np.random.default_rng(seeds[0])
        else:
            if seed is not None:
                self._rng = np.random.default_rng(seed)
            seeds = [int(s) for s in self._rng.integers(_MAX_SEED, size=self.num_envs)]
        start, exclusions = _options(options)
        n = self.num_envs
        obs = self._core.reset(list(range(n)), seeds, [start] * n, [exclusions] * n)
        return obs, {"world_pose": self._core.poses()}

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, _ACTION)
        obs, rewards, done, info = self._core.step(actions)
        infos: dict[str, Any] = {k: info[k] for k in ("aesthetic", "smoothness", "diversity", "valid", "world_pose")}
        infos["invalid"] = np.array(info["invalid"], dtype=object)
        finished = np.flatnonzero(done)
        if finished.size:
            final_obs = np.empty(self.num_envs, dtype=object)
            final_info = np.empty(self.num_envs, dtype=object)
            for i in finished:
                final_obs[i] = {k: v[i].copy() for k, v in obs.items()}
                final_info[i] = _info_row(info, i)
            idx = [int(i) for i in finished]
            seeds = [int(s) for s in self._rng.integers(_MAX_SEED, size=len(idx))]
            fresh = self._core.reset(idx, seeds, [None] * len(idx), [None] * len(idx))
            for k in obs:
                obs[k][finished] = fresh[k]
            mask = np.zeros(self.num_envs, dtype=bool)
            mask[finished] = True
            infos.update({"final_obs": final_obs, "_final_obs": mask, "final_info": final_info, "_final_info": mask.copy()})
        terminated = np.asarray(done, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        return obs, np.asarray(rewards, dtype=np.float32), terminated, truncated, infos
