"""`gait-train`: train, export, evaluate and plot GAIT policies.

    gait-train train --config cpu_small --out runs/room
    gait-train train --out runs/room --resume
    gait-train train --config cpu_small --out runs/ray --workers 2 [--ray-address auto]
    gait-train export runs/room --out policies/room
    gait-train evaluate runs/room --baselines
    gait-train plot runs/room
"""

from __future__ import annotations

import argparse
import json
import sys
import tomllib
from pathlib import Path

import numpy as np

import gait


def _overrides(pairs: list[str]) -> dict:
    """--set key=value (TOML values; dotted keys for tables: drqv2.std_duration=5000)."""
    out: dict = {}
    for pair in pairs:
        if "=" not in pair:
            raise ValueError(f"--set {pair!r}: expected KEY=VALUE")
        key, raw = pair.split("=", 1)
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw  # a bare string, e.g. --set scene=builtin:apartment
        node = out
        *tables, last = key.strip().split(".")
        for t in tables:
            node = node.setdefault(t, {})
        node[last] = value
    return out


def cmd_train(args) -> dict:
    from .config import load_config

    config = None if (args.resume and args.config is None and not args.set) else load_config(args.config, _overrides(args.set))
    if args.workers:
        from .distributed import train_distributed

        return train_distributed(config, args.out, workers=args.workers, address=args.ray_address, weights_every=args.weights_every, resume=args.resume, progress=not args.no_progress)
    from .train import train

    return train(config, args.out, resume=args.resume, progress=not args.no_progress)


def cmd_export(args) -> dict:
    from .export import export

    result = export(args.checkpoint, args.out, any_scene=args.any_scene, check=not args.no_check)
    if "max_abs_diff" in result and result["max_abs_diff"] > args.tolerance:
        raise SystemExit(f"gait-train export: parity check failed: runtime and PyTorch actions differ by {result['max_abs_diff']:.3g} > {args.tolerance:g} over {result['observations']} observations")
    return result


def cmd_evaluate(args) -> dict:
    from .evaluate import Evaluator
    from .export import load_checkpoint

    out: dict = {}
    agent = None
    if args.run is not None:
        agent, _ = load_checkpoint(args.run)
        config = agent.config
        scene_spec, size, aesthetic = config.scene, config.render_size, config.aesthetic_size
    else:
        scene_spec, size, aesthetic = args.scene, 84, 240
    if args.policy is not None:
        size = gait.Policy.load(str(args.policy), any_scene=True).manifest["renderer"]["observation_size"]
    scene = gait.Scene.load(scene_spec, aesthetic_size=aesthetic)
    ev = Evaluator(scene, args.episodes, observation_size=size, aesthetic_size=aesthetic)
    out["scene"] = scene_spec
    out["episodes"] = args.episodes
    if agent is not None:
        out["checkpoint"] = ev.run(lambda image, vector: agent.act(image, vector, 0, evaluate=True)).summary()
    if args.policy is not None:
        out["onnx_policy"] = ev.onnx(gait.Policy.load(str(args.policy))).summary()
    if args.baselines:
        randoms = [ev.random(seed).summary() for seed in range(args.random_seeds)]
        out["random"] = {k: float(np.mean([r[k] for r in randoms])) for k in randoms[0]} | {"seeds": args.random_seeds, "returns": [round(r["return"], 4) for r in randoms]}
        out["stand_still"] = ev.stand_still().summary()
        cm, seconds = ev.tours(popsize=args.popsize, generations=args.generations, greedy=False)
        out["cmaes"] = {"return": float(cm.mean()), "popsize": args.popsize, "generations": args.generations, "seconds": seconds, "returns": [round(float(v), 4) for v in cm]}
        if args.greedy_popsize:
            cm, seconds = ev.tours(popsize=args.greedy_popsize, generations=args.generations, greedy=True)
            out["cmaes_greedy"] = {"return": float(cm.mean()), "popsize": args.greedy_popsize, "generations": args.generations, "seconds": seconds, "returns": [round(float(v), 4) for v in cm]}
    if args.policy is not None:
        # The product's policy tour: the same policy through suggest_tour, whose score
        # floor and exclusion repair replace the steps that break them.
        returns, seconds = ev.tours(policy=gait.Policy.load(str(args.policy)))
        out["onnx_policy_tour"] = {"return": float(returns.mean()), "seconds": seconds, "returns": [round(float(v), 4) for v in returns]}
    return out


def cmd_plot(args) -> dict:
    from .logs import plot_curve

    baselines = dict(json.loads(args.baselines)) if args.baselines else None
    path = plot_curve(args.run, args.out or args.run / "learning_curve.png", baselines)
    return {"plot": str(path)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="gait-train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("train", help="train a policy (GAIT-DrQ-v2, GAIT-CURL or SAC+AE)")
    t.add_argument("--config", help="a TOML file or a shipped config name (gait_default, cpu_small, ci_smoke); default: GAIT's settings")
    t.add_argument("--out", type=Path, required=True, help="run folder (logs, checkpoints, curve)")
    t.add_argument("--resume", action="store_true", help="continue the run saved in --out")
    t.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config value (TOML syntax; dotted for tables)")
    t.add_argument("--workers", type=int, default=0, help="Ray data-collection workers (0: collect in this process)")
    t.add_argument("--ray-address", default=None, help="Ray cluster address (default: a local Ray)")
    t.add_argument("--weights-every", type=int, default=50, help="updates between weight pulls by the workers")
    t.add_argument("--no-progress", action="store_true")
    t.set_defaults(func=cmd_train)

    e = sub.add_parser("export", help="write policy.onnx + policy.json and check them through the runtime")
    e.add_argument("checkpoint", type=Path, help="a run folder (its best.pt) or a .pt checkpoint")
    e.add_argument("--out", type=Path, required=True)
    e.add_argument("--any-scene", action="store_true", help='mark the policy multi-scene (fingerprint "any")')
    e.add_argument("--no-check", action="store_true", help="skip the ONNX-vs-PyTorch parity check")
    e.add_argument("--tolerance", type=float, default=1e-5, help="largest allowed |runtime − PyTorch| action difference")
    e.set_defaults(func=cmd_export)

    v = sub.add_parser("evaluate", help="returns on the fixed evaluation starts")
    v.add_argument("run", type=Path, nargs="?", help="a run folder or checkpoint")
    v.add_argument("--policy", type=Path, help="an exported policy folder, run through the runtime")
    v.add_argument("--scene", default="builtin:room", help="scene when no run is given")
    v.add_argument("--episodes", type=int, default=20)
    v.add_argument("--baselines", action="store_true", help="also the random policy and the CMA-ES planner")
    v.add_argument("--random-seeds", type=int, default=5, help="seeds of the random policy (their mean is reported)")
    v.add_argument("--popsize", type=int, default=16, help="population of the sequence CMA-ES baseline (GAIT's)")
    v.add_argument("--greedy-popsize", type=int, default=0, help="also greedy CMA-ES at this population (0: not run)")
    v.add_argument("--generations", type=int, default=20)
    v.set_defaults(func=cmd_evaluate)

    pl = sub.add_parser("plot", help="draw a run's learning curve")
    pl.add_argument("run", type=Path)
    pl.add_argument("--out", type=Path)
    pl.add_argument("--baselines", help='JSON object of horizontal lines, e.g. {"random": -13.8}')
    pl.set_defaults(func=cmd_plot)

    args = p.parse_args(argv)
    try:
        result = args.func(args)
    except (ValueError, FileNotFoundError, FileExistsError, gait.GaitError) as e:
        print(f"gait-train {args.command}: {e}", file=sys.stderr)
        return 2
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
