"""Environment steps per second of gait.VecTourEnv from Python, to set beside
`gait bench env` (the same stepping in Rust): B environments, 15-step episodes with
same-step autoreset, fixed pseudo-random actions.

    python plugin-api/python/benches/vec_env.py --scene builtin:apartment --envs 64 --seconds 20
"""

import argparse
import time

import numpy as np

import gait


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scene", default="builtin:apartment")
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--seconds", type=float, default=20.0)
    p.add_argument("--aesthetic-size", type=int, default=240)
    args = p.parse_args()

    env = gait.VecTourEnv(args.scene, args.envs, aesthetic_size=args.aesthetic_size)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.5, 0.5, size=(15, args.envs, 5)).astype(np.float32)
    env.reset(seed=0)
    env.step(actions[0])  # warm-up: pipelines compiled, buffers sized
    env.reset(seed=1)
    steps = 0
    t0 = time.perf_counter()
    while steps < 15 * args.envs or time.perf_counter() - t0 < args.seconds:
        for a in actions:
            env.step(a)
            steps += args.envs
    wall = time.perf_counter() - t0
    print(f"| python gait.VecTourEnv | {args.scene} | {args.envs} | {steps / wall:.0f} env steps/s | {wall / (steps / args.envs) * 1e3:.2f} ms per batched step |")


if __name__ == "__main__":
    main()
