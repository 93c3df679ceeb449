"""Environment steps per second of gait.VecTourEnv from Python, to set beside
`gait bench env` (the same stepping in Rust): B environments, 15-step episodes with
same-step autoreset, the same actions as `gait bench env` (so both render the same views).

    python plugin-api/python/benches/vec_env.py --scene builtin:apartment --envs 64 --seconds 20
"""

import argparse
import time

import numpy as np

import gait


def bench_poses(scene, n):
    """`gait bench env`'s poses (cli/src/bench.rs): a splitmix64 stream from 0x6A17."""
    mask = (1 << 64) - 1
    state = 0x6A17

    def nxt():
        nonlocal state
        state = (state + 0x9E3779B97F4A7C15) & mask
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        return np.float32(((z ^ (z >> 31)) >> 40) / float(1 << 24))

    lo, hi = (np.array(v, np.float32) for v in scene.camera_domain)
    out = []
    for _ in range(n):
        p = lo + (hi - lo) * np.array([nxt(), nxt(), nxt()], np.float32)
        out.append((p, (nxt() * 2 - 1) * np.pi, (nxt() * 2 - 1) * 0.5))
    return out


def bench_actions(scene, n):
    """The actions `gait bench env` steps with, so that both benches render the same views."""
    lo, hi = (np.array(v, np.float32) for v in scene.camera_domain)
    center, half = (lo + hi) / 2, (hi - lo) / 2
    acts = np.zeros((15, n, 5), np.float32)
    for i, (p, yaw, _pitch) in enumerate(bench_poses(scene, n)):
        x, y, z = (p - center) / half
        yaw_n = (yaw / np.pi + 1) % 2 - 1
        for t in range(15):
            acts[t, i] = [x * 0.5, y * 0.2, z * 0.5, yaw_n * 0.3, 0.1 * (t - 7) / 7]
    return acts


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scene", default="builtin:apartment")
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--seconds", type=float, default=20.0)
    p.add_argument("--aesthetic-size", type=int, default=240)
    args = p.parse_args()

    env = gait.VecTourEnv(args.scene, args.envs, aesthetic_size=args.aesthetic_size)
    actions = bench_actions(env.scene, args.envs)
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
