"""Scene distributions: what a multi-scene run trains on, and the scenes it never sees.

A distribution is a list of entries, each a scene spec `gait.Scene.load` understands (a
glTF/USD path or `builtin:NAME?seed=N`) or a seed range of a built-in kind,
`builtin:NAME?seed=A..B` (A and B inclusive). A draw picks an entry uniformly, then a
seed uniformly within its range, so each built-in kind is equally likely whatever the
width of its range.

The built-in seeds are split once for every run (docs/architecture.md § Training across
scenes): training ranges stay below [`VALIDATION_SEED`]; the seeds from there up to
[`TEST_SEED`] are the validation scenes a run evaluates on while it trains (and picks
`best.pt` with); the seeds from [`TEST_SEED`] up, and the living room under
`../shared/scenes`, are the unseen scenes of the final evaluation, which no run trains
or selects on. `check_disjoint` refuses a distribution that reaches into them.
"""

from __future__ import annotations

import re
from pathlib import Path
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

import gait

#: First seed of the validation scenes; training ranges must end below it.
VALIDATION_SEED = 800_000
#: First seed of the unseen test scenes.
TEST_SEED = 900_000
#: The built-in kinds.
KINDS = ("room", "apartment", "office")

#: The training distribution of the shipped interior policy: every kind, seeds 1..799999.
INTERIOR_TRAINING = tuple(f"builtin:{k}?seed=1..{VALIDATION_SEED - 1}" for k in KINDS)
#: Validation scenes of a multi-scene run: one per kind.
INTERIOR_VALIDATION = tuple(f"builtin:{k}?seed={VALIDATION_SEED}" for k in KINDS)
#: The furnished living room (glTF) in the shared data folder beside the repository;
#: never trained on.
LIVING_ROOM = str(Path(__file__).resolve().parents[2].parent / "shared" / "scenes" / "living-room" / "furnished_living_room.gltf")


def unseen_scenes(seeds_per_kind: int = 2, living_room: bool = True) -> list[str]:
    """The unseen evaluation scenes: `seeds_per_kind` test seeds of each kind, and the
    living room."""
    out = [f"builtin:{k}?seed={TEST_SEED + i}" for k in KINDS for i in range(seeds_per_kind)]
    return out + ([LIVING_ROOM] if living_room else [])


_RANGE = re.compile(r"^builtin:(?P<kind>[a-z]+)\?seed=(?P<lo>\d+)\.\.(?P<hi>\d+)$")


@dataclass(frozen=True)
class Entry:
    """One entry of a distribution: a fixed spec, or a built-in kind over a seed range."""

    spec: str
    kind: Optional[str] = None
    lo: int = 0
    hi: int = 0

    def draw(self, rng: np.random.Generator) -> str:
        if self.kind is None:
            return self.spec
        return f"builtin:{self.kind}?seed={int(rng.integers(self.lo, self.hi + 1))}"

    def contains(self, spec: str) -> bool:
        """Whether a draw can give `spec` (a fixed spec, or a seed in the range)."""
        if self.kind is None:
            return self.spec == spec or (Path(self.spec).is_file() and Path(spec).is_file() and Path(self.spec).resolve() == Path(spec).resolve())
        m = re.fullmatch(r"builtin:([a-z]+)(?:\?seed=(\d+))?", spec)
        return m is not None and m.group(1) == self.kind and self.lo <= int(m.group(2) or 0) <= self.hi


def parse_entry(text: str) -> Entry:
    """An entry of a distribution (see the module's doc)."""
    m = _RANGE.match(text.strip())
    if m is None:
        if ".." in text:
            raise ValueError(f"scenes: {text!r}: a seed range is written builtin:NAME?seed=A..B")
        return Entry(text.strip())
    kind, lo, hi = m.group("kind"), int(m.group("lo")), int(m.group("hi"))
    if kind not in KINDS:
        raise ValueError(f"scenes: {text!r}: unknown built-in kind {kind!r} (valid: {', '.join(KINDS)})")
    if lo > hi:
        raise ValueError(f"scenes: {text!r}: the range {lo}..{hi} is empty")
    return Entry(text.strip(), kind, lo, hi)


def check_disjoint(training: Sequence[str], held_out: Sequence[str]) -> None:
    """Refuses a training distribution that can draw a held-out scene, or that reaches
    into the validation and test seeds."""
    entries = [parse_entry(t) for t in training]
    for e in entries:
        if e.kind is not None and e.hi >= VALIDATION_SEED:
            raise ValueError(f"scenes: {e.spec!r} reaches seed {e.hi}; training seeds end below {VALIDATION_SEED} (validation and test scenes start there)")
    for spec in held_out:
        for e in entries:
            if e.contains(spec):
                raise ValueError(f"scenes: {e.spec!r} can draw {spec!r}, which is held out for evaluation")


class SceneSampler:
    """Draws scenes from a distribution with the run's generator."""

    def __init__(self, entries: Sequence[str], *, aesthetic_size: int):
        if not entries:
            raise ValueError("scenes: the distribution is empty")
        self.entries = [parse_entry(t) for t in entries]
        self.aesthetic_size = aesthetic_size

    def draw_spec(self, rng: np.random.Generator) -> str:
        return self.entries[int(rng.integers(len(self.entries)))].draw(rng)

    def draw(self, rng: np.random.Generator) -> gait.Scene:
        return load(self.draw_spec(rng), self.aesthetic_size)


def load(spec: str, aesthetic_size: int) -> gait.Scene:
    """A scene of a distribution or an evaluation set."""
    return gait.Scene.load(spec, aesthetic_size=aesthetic_size)


class Rotation:
    """The scenes a training collector holds: `config.scene` alone, or (multi-scene)
    `config.scenes_at_once` draws from `config.scenes`, the oldest replaced by a fresh
    draw after every round of episodes. Draws use `rng` (the run's generator, saved in
    its checkpoints); `log`, when given, gets one line per scene loaded."""

    def __init__(self, config, rng: np.random.Generator, log=None):
        self.rng = rng
        self.log = log
        self.aesthetic_size = config.aesthetic_size
        self.sampler = SceneSampler(config.scenes, aesthetic_size=config.aesthetic_size) if config.scenes else None
        self.fixed = None if self.sampler else config.scene
        self.count = config.scenes_at_once if self.sampler else 1
        self.rounds = 0

    def _draw(self) -> gait.Scene:
        spec = self.fixed or self.sampler.draw_spec(self.rng)
        if self.log is not None:
            self.log(spec)
        return load(spec, self.aesthetic_size)

    def initial(self) -> list[gait.Scene]:
        return [self._draw() for _ in range(self.count)]

    def advance(self, collector) -> None:
        """After a round: replaces the collector's oldest scene (multi-scene only)."""
        if self.sampler is None:
            return
        collector.replace(self.rounds % self.count, self._draw())
        self.rounds += 1
