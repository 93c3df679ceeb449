"""Training a style network on a reference folder, and fine-tuning an exported one on a
user's references (docs/architecture.md § Style imitation).

Run folder (`--out DIR`): config.json, train.csv (one row per epoch, row 0 the
starting weights), checkpoint.pt (weights, optimizer, position in the epoch, the best
holdout weights; written every `checkpoint_seconds`, at each epoch's end and when
Ctrl-C or SIGTERM stops the run after its current step, so `--resume` continues where
it stopped, or after a kill from the last checkpoint), and at the end the exported model
(style_model.onnx, style_model.json, style_model.pt).
"""

from __future__ import annotations

import copy
import datetime as _dt
import json
import math
import signal
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np
import torch

from ..logs import CsvLog
from .data import FUTURE_STEPS, PAST_STEPS, ReferenceFolder, ReferenceFolderError, Windows, check_style, load_references
from .export import CHECKPOINT, PARITY_TOLERANCE, export_model, load_weights
from .model import ModelConfig, StyleNet, aee, constant_velocity, losses, parameters

CONFIG = "config.json"
LOG = "train.csv"
#: Windows per forward pass when validating (no gradients).
EVAL_BATCH = 32


@dataclass
class StyleTrainConfig:
    """A training or fine-tuning run. `styles`: None trains one style-conditioned model
    on every style of the folder (S = their number); one name trains a per-style model
    (S = 1) on that style's references. `init_from`: an exported model folder (or its
    style_model.pt) to fine-tune; its styles and sizes are kept. Budgets: `epochs`,
    `max_minutes` (wall-clock of the run, resumes included; 0: none) and `max_steps`
    (optimizer steps; 0: none), whichever ends first. `threads`: torch threads during
    the run (0: torch's default; 1 by default: on 2 cores busy with other work, a build
    or a second run, 2 threads train about 10× slower than 1)."""

    references: str
    styles: Optional[list[str]] = None
    channels: tuple[int, int] = (16, 32)
    hidden: int = 32
    epochs: int = 30
    max_minutes: float = 0.0
    max_steps: int = 0
    batch_size: int = 16
    lr: float = 1e-3
    seed: int = 0
    threads: int = 1
    checkpoint_seconds: float = 60.0
    init_from: Optional[str] = None

    def to_dict(self) -> dict:
        d = asdict(self)
        d["channels"] = list(self.channels)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "StyleTrainConfig":
        d = dict(d)
        d["channels"] = tuple(d.get("channels", (16, 32)))
        return cls(**d)

    def validate(self) -> None:
        if self.epochs < 1 or self.batch_size < 1 or self.max_steps < 0 or self.max_minutes < 0 or self.lr <= 0:
            raise ValueError(f"epochs {self.epochs}, batch_size {self.batch_size} must be ≥ 1; max_steps {self.max_steps}, max_minutes {self.max_minutes} ≥ 0; lr {self.lr} > 0")
        if self.styles is not None:
            if not self.styles:
                raise ValueError("styles: an empty list (None trains every style of the folder)")
            for s in self.styles:
                check_style(s, "--style")


def _model_styles(folder: ReferenceFolder, config: StyleTrainConfig, fixed: Optional[list[str]]) -> list[str]:
    """The model's style columns: a loaded model's (fine-tuning), the asked ones, or the
    folder's in its order."""
    manifest = folder.path / "references.json"
    if fixed is not None:
        for r in folder.references:
            if r.style not in fixed:
                raise ReferenceFolderError(f"{manifest}: reference {r.name} has style {r.style!r}, which the model being fine-tuned does not know (its styles: {', '.join(fixed)})")
        if config.styles is not None and list(config.styles) != list(fixed):
            raise ValueError(f"--style {config.styles}: a fine-tuned model keeps its styles {fixed}")
        return list(fixed)
    styles = list(config.styles) if config.styles is not None else list(folder.styles)
    for s in styles:
        if not folder.split("train", [s]):
            raise ReferenceFolderError(f"{manifest}: no train reference of style {s!r} (the folder's styles: {', '.join(folder.styles)})")
    return styles


def _tensors(batch: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    return {k: torch.from_numpy(v) for k, v in batch.items()}


def evaluate(model: StyleNet, windows: Windows) -> dict:
    """Mean loss, its parts and AEE over `windows` (each window weighs the same), and
    the constant-velocity baseline's AEE on them, feature pixels."""
    if len(windows) == 0:
        return {}
    sums: dict[str, float] = {}
    model.eval()
    with torch.no_grad():
        for start in range(0, len(windows), EVAL_BATCH):
            rows = range(start, min(start + EVAL_BATCH, len(windows)))
            batch = _tensors(windows.batch(rows))
            for k, v in losses(model, batch).items():
                sums[k] = sums.get(k, 0.0) + float(v) * len(rows)
            cv = aee(constant_velocity(batch["past"], windows.future), batch["flow"])
            sums["constant_velocity_aee"] = sums.get("constant_velocity_aee", 0.0) + float(cv) * len(rows)
    model.train()
    return {k: v / len(windows) for k, v in sums.items()}


@dataclass
class _State:
    epoch: int = 0
    batch: int = 0
    step: int = 0
    samples: int = 0
    train_seconds: float = 0.0
    elapsed: float = 0.0
    best_loss: float = math.inf
    best_epoch: int = 0
    best_step: int = 0
    best_metrics: dict = field(default_factory=dict)
    last_metrics: dict = field(default_factory=dict)
    base_steps: int = 0


class StyleRun:
    """Everything a run holds: data, network, optimizer, counters, best weights."""

    def __init__(self, config: StyleTrainConfig, run_dir: Path, progress: bool = True):
        config.validate()
        self.config, self.run_dir, self.progress = config, Path(run_dir), progress
        torch.manual_seed(config.seed)
        self.folder = load_references(config.references)
        self.base = load_weights(config.init_from) if config.init_from else None
        if self.base is not None:
            model_config = ModelConfig.from_dict(self.base["model"])
            model_config.styles = _model_styles(self.folder, config, model_config.styles)
        else:
            model_config = ModelConfig(styles=_model_styles(self.folder, config, None), channels=config.channels, hidden=config.hidden, past_steps=PAST_STEPS, future_steps=FUTURE_STEPS)
        self.model = StyleNet(model_config)
        if self.base is not None:
            try:
                self.model.load_state_dict(self.base["state_dict"])
            except RuntimeError as e:
                raise ValueError(f"--from {config.init_from}: the weights do not fit their declared sizes: {e}") from None
        columns = {s: i for i, s in enumerate(model_config.styles)}
        styles = model_config.styles
        self.train_windows = Windows(self.folder.split("train", styles), columns, model_config.past_steps, model_config.future_steps)
        self.holdout_windows = Windows(self.folder.split("holdout", styles), columns, model_config.past_steps, model_config.future_steps)
        if len(self.train_windows) == 0:
            raise ReferenceFolderError(f"{self.folder.path / 'references.json'}: no train reference of the styles {styles} has the {model_config.past_steps + model_config.future_steps} steps of one window")
        self.optimizer = torch.optim.Adamax(self.model.parameters(), lr=config.lr)
        self.state = _State(base_steps=int(self.base.get("training", {}).get("steps", 0)) if self.base else 0)
        self.best_state = copy.deepcopy(self.model.state_dict())
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.log = CsvLog(self.run_dir / LOG)
        self.started = time.perf_counter()

    # Counters and budgets.
    def elapsed(self) -> float:
        return self.state.elapsed + time.perf_counter() - self.started

    def budget_spent(self) -> bool:
        c = self.config
        return (c.max_minutes > 0 and self.elapsed() >= 60.0 * c.max_minutes) or (c.max_steps > 0 and self.state.step >= c.max_steps)

    def done(self) -> bool:
        return self.state.epoch >= self.config.epochs or self.budget_spent()

    def samples_per_second(self) -> float:
        return self.state.samples / max(self.state.train_seconds, 1e-9)

    # Checkpoints.
    def save(self) -> None:
        s = self.state
        s.elapsed = self.elapsed()
        self.started = time.perf_counter()
        payload = {"config": self.config.to_dict(), "model_config": self.model.config.to_dict(), "model": self.model.state_dict(), "optimizer": self.optimizer.state_dict(), "state": asdict(s), "best": self.best_state}
        tmp = self.run_dir / (CHECKPOINT + ".tmp")
        torch.save(payload, tmp)
        tmp.replace(self.run_dir / CHECKPOINT)
        self.last_save = time.perf_counter()

    def restore(self) -> None:
        saved = torch.load(self.run_dir / CHECKPOINT, weights_only=False)
        self.model.load_state_dict(saved["model"])
        self.optimizer.load_state_dict(saved["optimizer"])
        self.state = _State(**saved["state"])
        self.best_state = saved["best"]
        self.started = time.perf_counter()

    # Epochs.
    def order(self, epoch: int) -> np.ndarray:
        """The windows of `epoch` in their shuffled order (a function of the seed and the
        epoch, so a resumed run draws the same batches)."""
        return np.random.default_rng([self.config.seed, epoch]).permutation(len(self.train_windows))

    def validate(self, train_metrics: Optional[dict] = None) -> dict:
        """Logs a row of the epoch just ended and keeps the best holdout weights."""
        s = self.state
        row: dict = {"epoch": s.epoch, "step": s.step}
        if train_metrics:
            row.update({f"train_{k}": v for k, v in train_metrics.items()})
        held = evaluate(self.model, self.holdout_windows)
        row.update({f"holdout_{k}" if k != "constant_velocity_aee" else k: v for k, v in held.items()})
        row.update({"samples_per_s": self.samples_per_second(), "elapsed_s": self.elapsed()})
        self.log.write(row)
        s.last_metrics = row
        # The best holdout loss picks the exported weights; without holdout references,
        # the latest.
        if not held or held["loss"] < s.best_loss:
            s.best_loss = held.get("loss", math.inf)
            s.best_epoch, s.best_step, s.best_metrics = s.epoch, s.step, row
            self.best_state = copy.deepcopy(self.model.state_dict())
        if self.progress:
            shown = f"epoch {s.epoch}/{self.config.epochs} step {s.step}"
            if train_metrics:
                shown += f"  train loss {train_metrics['loss']:.4f} AEE {train_metrics['aee']:.3f}"
            if held:
                shown += f"  holdout loss {held['loss']:.4f} AEE {held['aee']:.3f} px (constant velocity {held['constant_velocity_aee']:.3f} px)"
            if s.samples:
                shown += f"  {self.samples_per_second():.1f} samples/s"
            print(shown, file=sys.stderr, flush=True)
        return row

    def run(self) -> None:
        c = self.config
        s = self.state
        self.last_save = time.perf_counter()
        # Ctrl-C and SIGTERM (a `timeout`, a job scheduler) end the run after the current
        # step, checkpointed; a second one interrupts at once.
        self.stop_signal = None

        def stop(signum, frame):
            if self.stop_signal is not None:
                raise KeyboardInterrupt
            self.stop_signal = signum

        handlers = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)} if threading.current_thread() is threading.main_thread() else {}
        try:
            if s.step == 0 and s.batch == 0 and s.epoch == 0:
                self.validate()
                self.save()
            self.model.train()
            batches = math.ceil(len(self.train_windows) / c.batch_size)
            sums: dict[str, float] = {}
            counted = 0
            while not self.done() and self.stop_signal is None:
                order = self.order(s.epoch)
                while s.batch < batches and not self.budget_spent() and self.stop_signal is None:
                    t0 = time.perf_counter()
                    rows = order[s.batch * c.batch_size:(s.batch + 1) * c.batch_size]
                    out = losses(self.model, _tensors(self.train_windows.batch(rows)))
                    self.optimizer.zero_grad(set_to_none=True)
                    out["loss"].backward()
                    self.optimizer.step()
                    s.train_seconds += time.perf_counter() - t0
                    s.samples += len(rows)
                    s.batch += 1
                    s.step += 1
                    for k, v in out.items():
                        sums[k] = sums.get(k, 0.0) + float(v.detach()) * len(rows)
                    counted += len(rows)
                    if time.perf_counter() - self.last_save >= c.checkpoint_seconds:
                        self.save()
                if s.batch >= batches:
                    s.epoch += 1
                    s.batch = 0
                    self.validate({k: v / counted for k, v in sums.items()} if counted else None)
                    sums, counted = {}, 0
                    self.save()
        finally:
            for sig, handler in handlers.items():
                signal.signal(sig, handler)
        if self.stop_signal is not None:
            self.save()
            print(f"stopped by signal {self.stop_signal} at step {s.step}; checkpoint saved in {self.run_dir / CHECKPOINT} (--resume continues)", file=sys.stderr, flush=True)
            if self.stop_signal == signal.SIGINT:
                raise KeyboardInterrupt
            raise SystemExit(128 + self.stop_signal)
        if s.batch > 0 and s.last_metrics.get("step") != s.step:
            # Stopped inside an epoch by a budget: these weights get their row too.
            self.validate({k: v / counted for k, v in sums.items()} if counted else None)
        self.save()

    def training_record(self) -> dict:
        """The manifest's `training` entry of the exported (best) weights."""
        s = self.state
        best = s.best_metrics
        return {
            "steps": s.base_steps + s.best_step,
            "references": len(self.train_windows.refs),
            "holdout_references": len(self.holdout_windows.refs),
            "windows": len(self.train_windows),
            "epochs": s.best_epoch,
            "holdout_loss": best.get("holdout_loss"),
            "holdout_aee": best.get("holdout_aee"),
            "constant_velocity_aee": best.get("constant_velocity_aee"),
            "samples_per_s": round(self.samples_per_second(), 2),
            "parameters": parameters(self.model),
            "fine_tuned": self.base is not None,
            "date": _dt.date.today().isoformat(),
        }

    def best_model(self) -> StyleNet:
        model = StyleNet(self.model.config)
        model.load_state_dict(self.best_state)
        model.eval()
        return model

    def summary(self) -> dict:
        s = self.state
        return {
            "run": str(self.run_dir), "styles": self.model.config.styles, "parameters": parameters(self.model),
            "steps": s.step, "epochs": s.epoch, "samples": s.samples, "samples_per_s": round(self.samples_per_second(), 2),
            "elapsed_s": round(self.elapsed(), 2), "train_windows": len(self.train_windows), "holdout_windows": len(self.holdout_windows),
            "skipped_short": self.train_windows.too_short + self.holdout_windows.too_short,
            "best": {"epoch": s.best_epoch, "step": s.best_step, "holdout_loss": s.best_metrics.get("holdout_loss"), "holdout_aee": s.best_metrics.get("holdout_aee"), "constant_velocity_aee": s.best_metrics.get("constant_velocity_aee")},
            "final": s.last_metrics,
        }


def open_style_run(config: Optional[StyleTrainConfig], run_dir: Path, *, resume: bool = False, budgets: Optional[dict] = None, progress: bool = True) -> StyleRun:
    """A new run in `run_dir`, or (resume) the one saved there with its config, its
    budgets (epochs, max_minutes, max_steps) replaced by those in `budgets`."""
    run_dir = Path(run_dir)
    checkpoint = run_dir / CHECKPOINT
    if resume:
        if not checkpoint.exists():
            raise FileNotFoundError(f"--resume: {checkpoint} does not exist")
        saved = StyleTrainConfig.from_dict(torch.load(checkpoint, weights_only=False)["config"])
        for k, v in (budgets or {}).items():
            if k not in ("epochs", "max_minutes", "max_steps"):
                raise ValueError(f"budgets: {k!r} is not a budget (epochs, max_minutes, max_steps)")
            setattr(saved, k, v)
        run = StyleRun(saved, run_dir, progress)
        run.restore()
        return run
    if checkpoint.exists():
        raise FileExistsError(f"{run_dir} already holds a run; pass --resume to continue it or choose another --out")
    if config is None:
        raise ValueError("a new run needs a config")
    run = StyleRun(config, run_dir, progress)
    (run_dir / CONFIG).write_text(json.dumps(config.to_dict(), indent=2) + "\n")
    return run


def train_style(config: Optional[StyleTrainConfig], run_dir: Path, *, resume: bool = False, budgets: Optional[dict] = None, progress: bool = True, export: bool = True, check: bool = True, tolerance: float = PARITY_TOLERANCE) -> dict:
    """Trains (or fine-tunes, with `config.init_from`) until a budget ends, then exports
    the best holdout weights into `run_dir` and runs the parity check on the folder's
    windows. Returns the run's summary (with the export's result)."""
    threads = torch.get_num_threads()
    try:
        run = open_style_run(config, run_dir, resume=resume, budgets=budgets, progress=progress)
        if run.config.threads:
            torch.set_num_threads(run.config.threads)
        run.run()
        summary = run.summary()
        if export:
            summary["export"] = export_model(run.best_model(), run.run_dir, run.training_record(), references=run.folder, check=check, tolerance=tolerance)
        return summary
    finally:
        torch.set_num_threads(threads)  # the process's setting, as it was
