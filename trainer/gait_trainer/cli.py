"""`gait-train`: train, export, evaluate and plot GAIT policies.

    gait-train train --config cpu_small --out runs/room
    gait-train train --out runs/room --resume
    gait-train demos --scene builtin:room --episodes 400 --out demos.npz
    gait-train train --config cpu_small --set demos="demos.npz" --set demo_pretrain_updates=2000 --set bc_encoder=true --out runs/room
    gait-train train --config cpu_small --out runs/ray --workers 2 [--ray-address auto]
    gait-train model-based --config cpu_small --set init_from="runs/room" --out runs/room-mb
    gait-train export runs/room --out policies/room
    gait-train evaluate runs/room --baselines
    gait-train evaluate --policy policies/interior --unseen --baselines
    gait-train finetune --from policies/interior --scene SCENE --minutes 10 --out runs/ft --export policies/ft
    gait-train plot runs/room
    gait-train style train --references refs/ --out runs/style [--style orbit] [--minutes 60]
    gait-train style train --out runs/style --resume
    gait-train style finetune --from runs/style --references mine/ --minutes 10 --out runs/mine
    gait-train style export runs/style --out models/style [--references refs/]
"""

from __future__ import annotations

import argparse
import json
import os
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


def cmd_demos(args) -> dict:
    """Plans greedy CMA-ES tours from fixed training starts and records them as the
    environment sees them (`demos.py`)."""
    from .demos import DemoSpec, collect

    if args.episodes <= 0 or args.popsize < 2 or args.generations <= 0 or args.chunk <= 0 or args.workers <= 0:
        raise ValueError(f"--episodes, --generations, --chunk and --workers must be positive and --popsize at least 2, got {args.episodes}, {args.generations}, {args.chunk}, {args.workers} and {args.popsize}")
    spec = DemoSpec(scene=args.scene, episodes=args.episodes, popsize=args.popsize, generations=args.generations, observation_size=args.observation_size, aesthetic_size=args.aesthetic_size, seed=args.seed)
    report = None if args.no_progress else (lambda line: print(line, file=sys.stderr, flush=True))
    return collect(spec, args.out, chunk=args.chunk, workers=args.workers, progress=report)


def cmd_model_based(args) -> dict:
    from .config import load_config
    from .model_based import run_config, train_model_based

    if args.resume:
        if args.config is not None:
            raise ValueError("--resume continues the run's own config; change it with --set, not --config")
        config = run_config(args.out, _overrides(args.set))
    else:
        config = load_config(args.config, _overrides(args.set))
    return train_model_based(config, args.out, resume=args.resume, progress=not args.no_progress)


def cmd_export(args) -> dict:
    from .export import export

    result = export(args.checkpoint, args.out, any_scene=args.any_scene, check=not args.no_check)
    if "max_abs_diff" in result and result["max_abs_diff"] > args.tolerance:
        raise SystemExit(f"gait-train export: parity check failed: runtime and PyTorch actions differ by {result['max_abs_diff']:.3g} > {args.tolerance:g} over {result['observations']} observations")
    return result


def cmd_evaluate(args) -> dict:
    from .export import load_checkpoint
    from .scenes import unseen_scenes

    agent = None
    specs = list(args.scene)
    if args.unseen:
        specs += unseen_scenes(args.unseen_seeds)
    if args.run is not None:
        agent, _ = load_checkpoint(args.run)
        config = agent.config
        specs = specs or list(config.eval_scenes or [config.scene])
        size, aesthetic = config.render_size, config.aesthetic_size
    else:
        specs = specs or ["builtin:room"]
        size, aesthetic = 84, 240
    policy = None
    if args.policy is not None:
        policy = gait.Policy.load(str(args.policy), any_scene=True)
        size = policy.manifest["renderer"]["observation_size"]
    # A file is named relative to the working directory (the repository root: `../shared/…`).
    shown = {spec: os.path.relpath(spec) if os.path.isfile(spec) else spec for spec in specs}
    results = {shown[spec]: evaluate_scene(gait.Scene.load(spec, aesthetic_size=aesthetic), args, agent, policy, size, aesthetic) for spec in specs}
    if len(results) == 1:
        return {"scene": shown[specs[0]], **next(iter(results.values()))}
    # The mean over scenes of each entry's return (every scene weighs the same).
    mean = {k: float(np.mean([r[k]["return"] for r in results.values()])) for k in next(iter(results.values())) if isinstance(next(iter(results.values()))[k], dict)}
    return {"scenes": results, "mean_return": mean}


def evaluate_scene(scene: gait.Scene, args, agent, policy, size: int, aesthetic: int) -> dict:
    """Every requested entry on one scene's evaluation set."""
    from .evaluate import Evaluator

    ev = Evaluator(scene, args.episodes, observation_size=size, aesthetic_size=aesthetic)
    out: dict = {"episodes": args.episodes}
    if agent is not None:
        out["checkpoint"] = ev.run(lambda image, vector: agent.act(image, vector, 0, evaluate=True)).summary()
    if policy is not None:
        out["onnx_policy"] = ev.onnx(policy).summary()
    if args.baselines:
        randoms = [ev.random(seed).summary() for seed in range(args.random_seeds)]
        out["random"] = {k: float(np.mean([r[k] for r in randoms])) for k in randoms[0]} | {"seeds": args.random_seeds, "returns": [round(r["return"], 4) for r in randoms]}
        out["stand_still"] = ev.stand_still().summary()
        cm, seconds = ev.cmaes(popsize=args.popsize, generations=args.generations, greedy=False)
        out["cmaes"] = {"return": float(cm.mean()), "popsize": args.popsize, "generations": args.generations, "seconds": seconds, "returns": [round(float(v), 4) for v in cm]}
        if args.greedy_popsize:
            cm, seconds = ev.cmaes(popsize=args.greedy_popsize, generations=args.generations, greedy=True)
            out["cmaes_greedy"] = {"return": float(cm.mean()), "popsize": args.greedy_popsize, "generations": args.generations, "seconds": seconds, "returns": [round(float(v), 4) for v in cm]}
    if policy is not None:
        # The product's policy tour: the same policy through suggest_tour, whose score
        # floor and exclusion repair replace the steps that break them.
        returns, seconds = ev.tours(policy=gait.Policy.load(str(args.policy), any_scene=True))
        out["onnx_policy_tour"] = {"return": float(returns.mean()), "seconds": seconds, "returns": [round(float(v), 4) for v in returns]}
    return out


def cmd_finetune(args) -> dict:
    """Continues a multi-scene policy's training on one scene and exports a policy bound
    to it (docs/architecture.md § Training across scenes)."""
    from .config import _apply, from_dict
    from .export import export
    from .train import AGENT, train

    source = Path(args.source)
    weights = source / AGENT if source.is_dir() else source
    if not weights.exists():
        raise FileNotFoundError(f"--from {source}: {weights} does not exist (a policy folder written by gait-train export holds {AGENT})")
    import torch

    saved = torch.load(weights, weights_only=False)
    values = dict(saved["config"])
    # One scene, evaluated on its own fixed starts; the loaded policy explores at the
    # noise it ended its training with, from the first step (no random actions).
    values.update(scene=args.scene, scenes=[], eval_scenes=[], init_from=str(weights), max_minutes=float(args.minutes), total_steps=10_000_000, random_steps=0, seed_steps=args.seed_steps, eval_episodes=args.episodes, eval_every_episodes=args.eval_every)
    values["drqv2"] = dict(values["drqv2"], std_start=values["drqv2"]["std_end"], std_duration=1)
    config = from_dict(values)
    _apply(config, _overrides(args.set), "--set")
    config.validate()
    summary = train(config, args.out, progress=not args.no_progress)
    if args.export is not None:
        summary["export"] = export(args.out, args.export)
    return summary


#: Fine-tuning's default epochs: enough that --minutes ends it.
FINETUNE_EPOCHS = 1000


def _style_budgets(args) -> dict:
    """The budgets given on the command line (a resumed run keeps its own otherwise)."""
    given = {"epochs": args.epochs, "max_minutes": args.minutes, "max_steps": args.max_steps}
    return {k: v for k, v in given.items() if v is not None}


def _style_config(args, **extra):
    from .style import StyleTrainConfig

    values = dict(references=str(args.references), styles=list(getattr(args, "style", [])) or None, batch_size=args.batch_size, lr=args.lr, seed=args.seed, threads=args.threads, checkpoint_seconds=args.checkpoint_seconds)
    if hasattr(args, "hidden"):
        try:
            channels = tuple(int(c) for c in args.channels.split(","))
        except ValueError:
            raise ValueError(f"--channels {args.channels!r}: expected the encoder's two widths, e.g. 16,32") from None
        values.update(channels=channels, hidden=args.hidden)
    values.update(_style_budgets(args))
    values.update(extra)
    return StyleTrainConfig(**values)


def cmd_style_train(args) -> dict:
    """Trains a style network on a reference folder (docs/architecture.md § Style
    imitation) and exports it into --out."""
    from .style import train_style

    if args.resume:
        return train_style(None, args.out, resume=True, budgets=_style_budgets(args), progress=not args.no_progress, check=not args.no_check, tolerance=args.tolerance)
    if args.references is None:
        raise ValueError("--references is required (unless --resume)")
    return train_style(_style_config(args), args.out, progress=not args.no_progress, check=not args.no_check, tolerance=args.tolerance)


def cmd_style_finetune(args) -> dict:
    """Continues an exported style network's training on a user's references for a time
    budget and exports it into --out."""
    from .style import train_style

    if args.resume:
        return train_style(None, args.out, resume=True, budgets=_style_budgets(args), progress=not args.no_progress, check=not args.no_check, tolerance=args.tolerance)
    extra = {"init_from": str(args.source)} | ({} if args.epochs is not None else {"epochs": FINETUNE_EPOCHS})
    return train_style(_style_config(args, **extra), args.out, progress=not args.no_progress, check=not args.no_check, tolerance=args.tolerance)


def cmd_style_export(args) -> dict:
    """Writes a model folder from a run folder, checkpoint or model and runs the parity
    check through the runtime."""
    from .style import export_model, load_model, load_references

    model, record = load_model(args.source)
    references = load_references(args.references) if args.references is not None else None
    return export_model(model, args.out, record, references=references, check=not args.no_check, tolerance=args.tolerance)


def _style_budget(parser, epochs: int, minutes_help: str, minutes_required: bool = False) -> None:
    parser.add_argument("--epochs", type=int, default=None, help=f"passes over the train windows (default {epochs})")
    parser.add_argument("--minutes", type=float, default=None, required=minutes_required, help=minutes_help)
    parser.add_argument("--max-steps", type=int, default=None, help="stop after this many optimizer steps (default: no limit)")
    parser.add_argument("--batch-size", type=int, default=16, help="windows per step (default 16)")
    parser.add_argument("--lr", type=float, default=1e-3, help="Adamax learning rate (default 1e-3, the paper's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1; 0: torch's default; on 2 cores busy with other work, 2 threads train about 10× slower than 1)")
    parser.add_argument("--checkpoint-seconds", type=float, default=60.0, help="seconds between checkpoints inside an epoch (default 60)")
    parser.add_argument("--resume", action="store_true", help="continue the run saved in --out")
    parser.add_argument("--no-check", action="store_true", help="skip the runtime-vs-PyTorch parity check of the export")
    parser.add_argument("--tolerance", type=float, default=1e-4, help="largest allowed |runtime − PyTorch| output difference (default 1e-4)")
    parser.add_argument("--no-progress", action="store_true", help="no per-epoch lines on stderr")


#: Rows of `gait-train table`, in order: (key in an evaluation, label).
TABLE_ROWS = (
    ("onnx_policy_tour", "policy through suggest_tour (score floor and repair)"),
    ("onnx_policy", "policy, raw rollout (ONNX through the runtime)"),
    ("checkpoint", "policy, raw rollout (PyTorch)"),
    ("cmaes_greedy", "greedy CMA-ES"),
    ("cmaes", "sequence CMA-ES"),
    ("stand_still", "still camera"),
    ("random", "random actions"),
)


def cmd_table(args) -> None:
    """A Markdown table of mean returns per scene (columns) and entry (rows) from the JSON
    that `gait-train evaluate` printed, several files merged (later ones win)."""
    scenes: dict[str, dict] = {}
    for path in args.files:
        data = json.loads(Path(path).read_text())
        for spec, entries in (data["scenes"].items() if "scenes" in data else [(data["scene"], data)]):
            scenes.setdefault(spec, {}).update({k: v for k, v in entries.items() if isinstance(v, dict)})
    names = {spec: Path(spec).stem if "/" in spec else spec.removeprefix("builtin:").replace("?seed=", " ") for spec in scenes}
    lines = ["| | " + " | ".join(names[s] for s in scenes) + " | mean |", "| --- |" + " ---: |" * (len(scenes) + 1)]
    for key, label in TABLE_ROWS:
        values = [scenes[s].get(key, {}).get("return") for s in scenes]
        if all(v is None for v in values):
            continue
        extra = ""
        if key in ("cmaes_greedy", "cmaes"):
            extra = f", popsize {next(scenes[s][key]['popsize'] for s in scenes if key in scenes[s])}"
        shown = ["" if v is None else f"{v:.2f}" for v in values]
        mean = f"{np.mean([v for v in values if v is not None]):.2f}" if None not in values else ""
        lines.append(f"| {label}{extra} | " + " | ".join(shown) + f" | {mean} |")
    seconds = [(label, [scenes[s][key]["seconds"] for s in scenes if "seconds" in scenes[s].get(key, {})]) for key, label in TABLE_ROWS]
    lines.append("")
    lines += [f"- {label}: {np.mean(v):.2f} s planning per tour" for label, v in seconds if v]
    print("\n".join(lines))
    return None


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

    d = sub.add_parser("demos", help="record greedy CMA-ES tours as demonstrations for training (continues a file it finds)")
    d.add_argument("--scene", default="builtin:room", help="the scene (the training run's)")
    d.add_argument("--episodes", type=int, required=True, help="demonstrated episodes in the file when done")
    d.add_argument("--out", type=Path, required=True, help="the demonstration file (.npz), rewritten after every chunk")
    d.add_argument("--popsize", type=int, default=32, help="greedy CMA-ES population per step (default 32)")
    d.add_argument("--generations", type=int, default=10, help="CMA-ES generations per step (default 10)")
    d.add_argument("--observation-size", type=int, default=64, help="observation side, pixels: the training run's (default 64, cpu_small's)")
    d.add_argument("--aesthetic-size", type=int, default=240, help="aesthetic view side, pixels: the training run's (default 240)")
    d.add_argument("--seed", type=int, default=0, help="planner seed (episode i plans with seed + i)")
    d.add_argument("--chunk", type=int, default=8, help="episodes planned and saved together (default 8)")
    d.add_argument("--workers", type=int, default=2, help="tours planned at once, in threads (default 2)")
    d.add_argument("--no-progress", action="store_true")
    d.set_defaults(func=cmd_demos)

    mb = sub.add_parser("model-based", help="train DrQ-v2's actor by the gradient of the return through the camera's kinematics and fitted judge and validity models ([model_based])")
    mb.add_argument("--config", help="a TOML file or a shipped config name (as `train`); start weights with --set init_from=…")
    mb.add_argument("--out", type=Path, required=True, help="run folder (checkpoint.pt, best.pt, fields.pt, poses.npz, train.csv, eval.csv)")
    mb.add_argument("--resume", action="store_true", help="continue the run saved in --out (its config, updated by --set)")
    mb.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config value (TOML syntax; dotted for tables, e.g. model_based.step=0.01)")
    mb.add_argument("--no-progress", action="store_true", help="no per-iteration JSON lines")
    mb.set_defaults(func=cmd_model_based)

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
    v.add_argument("--scene", action="append", default=[], help="a scene to evaluate on (repeatable; default: the run's evaluation scenes, or builtin:room)")
    v.add_argument("--unseen", action="store_true", help="also the unseen test scenes (test seeds of each built-in kind and the living room)")
    v.add_argument("--unseen-seeds", type=int, default=2, help="test seeds per built-in kind with --unseen")
    v.add_argument("--episodes", type=int, default=20)
    v.add_argument("--baselines", action="store_true", help="also the random policy and the CMA-ES planner")
    v.add_argument("--random-seeds", type=int, default=5, help="seeds of the random policy (their mean is reported)")
    v.add_argument("--popsize", type=int, default=16, help="population of the sequence CMA-ES baseline (GAIT's)")
    v.add_argument("--greedy-popsize", type=int, default=0, help="also greedy CMA-ES at this population (0: not run)")
    v.add_argument("--generations", type=int, default=20)
    v.set_defaults(func=cmd_evaluate)

    f = sub.add_parser("finetune", help="continue a policy's training on one scene; export a policy bound to it")
    f.add_argument("--from", dest="source", type=Path, required=True, help="a policy folder holding agent.pt (e.g. policies/interior) or a .pt checkpoint")
    f.add_argument("--scene", required=True, help="the scene to fine-tune on")
    f.add_argument("--minutes", type=float, required=True, help="training time, minutes")
    f.add_argument("--out", type=Path, required=True, help="run folder")
    f.add_argument("--export", type=Path, help="also export the best evaluation's policy here")
    f.add_argument("--episodes", type=int, default=20, help="evaluation starts on the scene")
    f.add_argument("--eval-every", type=int, default=80, help="training episodes between evaluations")
    f.add_argument("--seed-steps", type=int, default=1000, help="steps collected before the first update")
    f.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config value")
    f.add_argument("--no-progress", action="store_true")
    f.set_defaults(func=cmd_finetune)

    tb = sub.add_parser("table", help="a Markdown table of mean returns from `evaluate` JSON files")
    tb.add_argument("files", nargs="+", type=Path)
    tb.set_defaults(func=cmd_table)

    pl = sub.add_parser("plot", help="draw a run's learning curve")
    pl.add_argument("run", type=Path)
    pl.add_argument("--out", type=Path)
    pl.add_argument("--baselines", help='JSON object of horizontal lines, e.g. {"random": -13.8}')
    pl.set_defaults(func=cmd_plot)

    st = sub.add_parser("style", help="learn a camera style from reference shots (Seq2Seq ConvLSTM): train, finetune, export")
    ss = st.add_subparsers(dest="style_command", required=True)
    s_t = ss.add_parser("train", help="train a style network on a reference folder; export it into --out")
    s_t.add_argument("--references", type=Path, help="reference folder (references.json and the .npy arrays)")
    s_t.add_argument("--out", type=Path, required=True, help="run folder (train.csv, checkpoint.pt) and the exported model")
    s_t.add_argument("--style", action="append", default=[], help="train on this style only (a per-style model, S = 1); repeat for a model of those styles; default: every style of the folder")
    s_t.add_argument("--channels", default="16,32", help="the encoder's two widths (default 16,32)")
    s_t.add_argument("--hidden", type=int, default=32, help="ConvLSTM channels (default 32)")
    _style_budget(s_t, 30, "stop after this many minutes, wall-clock, resumes included (default: no limit)")
    s_t.set_defaults(func=cmd_style_train, command="style train")

    s_f = ss.add_parser("finetune", help="continue an exported style network's training on a user's references; export it into --out")
    s_f.add_argument("--from", dest="source", type=Path, required=True, help="an exported model folder (holding style_model.pt) or the .pt file")
    s_f.add_argument("--references", type=Path, required=True, help="the user's reference folder")
    s_f.add_argument("--out", type=Path, required=True, help="run folder and the exported model")
    _style_budget(s_f, FINETUNE_EPOCHS, "training time, minutes, wall-clock (the export and its check add seconds)", minutes_required=True)
    s_f.set_defaults(func=cmd_style_finetune, command="style finetune")

    s_e = ss.add_parser("export", help="write style_model.onnx + .json + .pt and check them through the runtime")
    s_e.add_argument("source", type=Path, help="a run folder (its best holdout weights), checkpoint.pt, or a model folder / style_model.pt")
    s_e.add_argument("--out", type=Path, required=True, help="the model folder")
    s_e.add_argument("--references", type=Path, help="check parity on this folder's windows (default: random inputs)")
    s_e.add_argument("--no-check", action="store_true", help="skip the parity check")
    s_e.add_argument("--tolerance", type=float, default=1e-4, help="largest allowed |runtime − PyTorch| output difference (default 1e-4)")
    s_e.set_defaults(func=cmd_style_export, command="style export")

    args = p.parse_args(argv)
    try:
        result = args.func(args)
    except (ValueError, OSError, gait.GaitError) as e:
        print(f"gait-train {args.command}: {e}", file=sys.stderr)
        return 2
    if result is not None:
        print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
