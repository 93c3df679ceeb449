"""Distributed data collection with Ray: N collector actors, one learner (this process).

As in GAIT (7 data workers + 1 update worker), workers play episodes with the latest
policy weights they were sent and the learner keeps the 2:1 data:update ratio: after
each batch of episodes arrives it performs the updates the new steps owe. Workers get
fresh weights with their next request once `weights_every` updates have passed since
the weights they hold. `address=None` starts Ray on this machine; a cluster address
("ray://host:10001" or "auto") spreads the workers over its nodes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from .config import TrainConfig
from .train import _bar, _postfix, open_run


def _worker_class():
    import ray

    @ray.remote(num_cpus=1)
    class CollectorWorker:
        """A Collector and a policy copy in its own process."""

        def __init__(self, config_dict: dict, index: int):
            import torch

            from .agents import make_agent
            from .config import from_dict
            from .env import Collector
            from .scenes import Rotation

            torch.set_num_threads(1)
            self.config = from_dict(config_dict)
            c = self.config
            torch.manual_seed(c.seed + 1000 * (index + 1))
            self.rng = np.random.default_rng(c.seed + 1000 * (index + 1))
            # Each worker draws its own scenes (a multi-scene run) from its own stream.
            self.rotation = Rotation(c, np.random.default_rng(c.seed + 1000 * (index + 1) + 7))
            self.collector = Collector(self.rotation.initial(), c.num_envs, observation_size=c.render_size, aesthetic_size=c.aesthetic_size, training_exclusions=True, seed=c.seed + 1000 * (index + 1))
            self.agent = make_agent(c)

        def collect(self, weights: Optional[dict], step: int):
            from .env import random_policy

            if weights is not None:
                self.agent.load_policy_state(weights)
            if step < self.config.random_steps:
                policy = random_policy(self.rng)
            else:
                policy = self.agent.behaviour(step, self.rng)
            eps = self.collector.run(policy)
            self.rotation.advance(self.collector)
            return eps

    return CollectorWorker


def train_distributed(config: Optional[TrainConfig], run_dir: Path, *, workers: int, address: Optional[str] = None, weights_every: int = 50, resume: bool = False, progress: bool = True, tensorboard: bool = True) -> dict:
    """Trains with `workers` Ray collector actors and this process as the learner."""
    import ray

    if workers < 1:
        raise ValueError(f"--workers must be at least 1, got {workers}")
    learner = open_run(config, run_dir, resume, tensorboard)
    c = learner.config
    started_ray = False
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False, num_cpus=None if address else max(workers, 1) + 1)
        started_ray = True
    try:
        Worker = _worker_class()
        pool = [Worker.remote(c.to_dict(), i) for i in range(workers)]
        weights_ref = ray.put(learner.agent.policy_state())
        weights_version = learner.updates
        held = {i: None for i in range(workers)}  # version each worker holds
        pending = {}
        for i, w in enumerate(pool):
            pending[w.collect.remote(weights_ref, learner.step)] = i
            held[i] = weights_version
        bar = _bar(learner, progress)
        while not learner.done():
            (ready,), _ = ray.wait(list(pending), num_returns=1)
            i = pending.pop(ready)
            eps = ray.get(ready)
            n = eps.image.shape[0] * eps.action.shape[1]
            learner.step += n
            bar.update(n)
            learner.add(eps)
            learner.update()
            learner.periodic()
            bar.set_postfix(_postfix(learner, eps))
            if learner.updates - weights_version >= weights_every:
                weights_ref = ray.put(learner.agent.policy_state())
                weights_version = learner.updates
            send = weights_ref if held[i] != weights_version else None
            held[i] = weights_version
            if not learner.done():
                pending[pool[i].collect.remote(send, learner.step)] = i
        bar.close()
        for ref in pending:
            ray.cancel(ref)
        summary = learner.finish()
        summary["workers"] = workers
        return summary
    finally:
        if started_ray:
            ray.shutdown()
