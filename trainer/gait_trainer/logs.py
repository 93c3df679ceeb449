"""Run logs: CSV files (always), TensorBoard events (when tensorboard is installed) and
the learning-curve PNG."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any


class CsvLog:
    """Appends rows to a CSV file; the header is the first row's keys (or the file's)."""

    def __init__(self, path: Path):
        self.path = path
        self.fields: list[str] | None = None
        if path.exists() and path.stat().st_size:
            with path.open() as f:
                self.fields = next(csv.reader(f))

    def write(self, row: dict[str, Any]) -> None:
        if self.fields is not None and any(k not in self.fields for k in row):
            # New columns (the losses appear once updates start): rewrite with the wider header.
            with self.path.open() as f:
                old = list(csv.DictReader(f))
            self.fields += [k for k in row if k not in self.fields]
            with self.path.open("w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=self.fields)
                w.writeheader()
                w.writerows(old)
        new = self.fields is None
        if new:
            self.fields = list(row)
        with self.path.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.fields)
            if new:
                w.writeheader()
            w.writerow(row)


def read_csv(path: Path) -> list[dict[str, float]]:
    with Path(path).open() as f:
        return [{k: float(v) for k, v in row.items() if v != ""} for row in csv.DictReader(f)]


class Logger:
    """train.csv (per batch of episodes), eval.csv (per evaluation) and TensorBoard."""

    def __init__(self, run_dir: Path, tensorboard: bool = True):
        self.train = CsvLog(run_dir / "train.csv")
        self.eval = CsvLog(run_dir / "eval.csv")
        self.tb = None
        if tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter
            except ImportError:  # tensorboard is optional; the CSVs hold everything
                self.tb = None
            else:
                self.tb = SummaryWriter(str(run_dir / "tensorboard"))

    def log(self, kind: str, row: dict[str, Any]) -> None:
        (self.train if kind == "train" else self.eval).write(row)
        if self.tb is not None:
            step = int(row["step"])
            for k, v in row.items():
                if k != "step" and isinstance(v, (int, float)):
                    self.tb.add_scalar(f"{kind}/{k}", v, step)

    def close(self) -> None:
        if self.tb is not None:
            self.tb.close()


def plot_curve(run_dir: Path, out: Path, baselines: dict[str, float] | None = None) -> Path:
    """Evaluation return against environment steps, with the training episodes' mean
    return and horizontal baselines (e.g. {"random": -13.8, "CMA-ES": 7.1})."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    train_path, eval_path = run_dir / "train.csv", run_dir / "eval.csv"
    if train_path.exists():
        rows = read_csv(train_path)
        ax.plot([r["step"] for r in rows], [r["return"] for r in rows], color="0.7", lw=0.8, label="training episodes (exploring)")
    if eval_path.exists():
        rows = read_csv(eval_path)
        ax.plot([r["step"] for r in rows], [r["return"] for r in rows], "o-", color="C0", lw=1.6, ms=3, label="evaluation (deterministic)")
    for i, (name, value) in enumerate((baselines or {}).items()):
        ax.axhline(value, ls="--", color=f"C{i + 1}", lw=1.0, label=f"{name} ({value:.2f})")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode return (15 steps)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
