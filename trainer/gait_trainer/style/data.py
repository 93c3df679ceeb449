"""Reference folders written by the runtime (docs/architecture.md § Style imitation):
`references.json` and, per reference, `NAME.features.npy` [T, 18, 20, 40] float32,
`NAME.camera.npy` [T, 5] and `NAME.step.npy` [T, 5]; and the training windows cut from
them (M past steps, N future steps)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

#: Every style, in style-id order (the runtime's `Style::ALL`, kebab-case).
STYLES = ("follow", "side", "lead", "orbit", "zoom-out", "rise")
#: `references.json`'s `format` and the version read here.
REFERENCES_FORMAT = "gait-references"
REFERENCES_FORMAT_VERSION = 1
REFERENCES_JSON = "references.json"
#: Network steps per second (a step is 3 frames of a 24 fps shot).
STEP_HZ = 8.0
#: M: past steps the network reads; N: future steps it predicts.
PAST_STEPS = 8
FUTURE_STEPS = 8
#: The feature grid: pixels across, pixels down, channels per step.
WIDTH, HEIGHT, CHANNELS = 40, 20, 18
KEYPOINT_CHANNELS = 13
#: Channel slices: keypoint heatmaps (peak 1), background RGB in [0, 1], flow dx, dy
#: (feature pixels, from the previous step to this one; zero at step 0).
KEYPOINTS = slice(0, 13)
BACKGROUND = slice(13, 16)
FLOW = slice(16, 18)
KEYPOINT_NAMES = ("head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle")
CHANNEL_NAMES = tuple(f"heatmap:{k}" for k in KEYPOINT_NAMES) + ("background:r", "background:g", "background:b", "flow:x", "flow:y")
SPLITS = ("train", "holdout")
#: Flow components are clipped to ±this, feature pixels (half the grid's width): a flow
#: past it only says that the point left the view, and the few such pixels of a
#: reference (a surface grazing the camera) would otherwise swamp the L2 loss. The
#: network clips its `past` input the same way, so the runtime feeds it raw features.
FLOW_LIMIT_PX = 20.0


class ReferenceFolderError(ValueError):
    """A reference folder that cannot be read; the message names the file."""


def check_style(name: str, what: str = "style") -> str:
    """`name` if it is a known style, else a ValueError listing them."""
    if name not in STYLES:
        raise ValueError(f"{what}: unknown style {name!r} (known: {', '.join(STYLES)})")
    return name


@dataclass
class Reference:
    """One reference shot: its features [T, 18, 20, 40] and camera steps [T, 5]
    ([dx, dy, dz] meters in the previous camera's heading frame, [dyaw, dpitch] radians;
    row 0 zeros)."""

    name: str
    style: str
    split: str
    features: np.ndarray
    step: np.ndarray

    @property
    def steps(self) -> int:
        return int(self.features.shape[0])


@dataclass
class ReferenceFolder:
    """A loaded reference folder."""

    path: Path
    styles: list[str]
    references: list[Reference]

    def split(self, split: str, styles: Optional[Sequence[str]] = None) -> list[Reference]:
        """The references of `split`, of `styles` only when given."""
        return [r for r in self.references if r.split == split and (styles is None or r.style in styles)]


def _array(path: Path, shape: tuple[int, ...]) -> np.ndarray:
    if not path.is_file():
        raise ReferenceFolderError(f"{path}: no such file (listed in {REFERENCES_JSON})")
    try:
        a = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as e:
        raise ReferenceFolderError(f"{path}: not a .npy array: {e}") from None
    if a.dtype != np.float32:
        raise ReferenceFolderError(f"{path}: dtype {a.dtype}, expected float32")
    if a.shape != shape:
        raise ReferenceFolderError(f"{path}: shape {tuple(a.shape)}, expected {shape} (steps from {REFERENCES_JSON})")
    if not np.isfinite(a).all():
        raise ReferenceFolderError(f"{path}: holds values that are not finite")
    return np.ascontiguousarray(a)


def load_references(folder: Path | str) -> ReferenceFolder:
    """Reads and checks a reference folder: the manifest, then each reference's arrays
    (shape, dtype float32, finite). Errors name the file."""
    folder = Path(folder)
    path = folder / REFERENCES_JSON
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file (a reference folder holds {REFERENCES_JSON} and NAME.features.npy, NAME.camera.npy, NAME.step.npy per reference)")
    try:
        doc = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ReferenceFolderError(f"{path}: not JSON: {e}") from None

    def bad(message: str) -> ReferenceFolderError:
        return ReferenceFolderError(f"{path}: {message}")

    if not isinstance(doc, dict):
        raise bad("expected a JSON object")
    if doc.get("format") != REFERENCES_FORMAT:
        raise bad(f"format is {doc.get('format')!r}, expected {REFERENCES_FORMAT!r}")
    if doc.get("format_version") != REFERENCES_FORMAT_VERSION:
        raise bad(f"format_version {doc.get('format_version')!r} is not {REFERENCES_FORMAT_VERSION}, the version this trainer reads")
    step_hz = doc.get("step_hz")
    if not isinstance(step_hz, (int, float)) or not math.isclose(float(step_hz), STEP_HZ, abs_tol=1e-4):
        raise bad(f"step_hz {step_hz!r} is not {STEP_HZ}")
    feature = doc.get("feature")
    if not isinstance(feature, dict) or (feature.get("width"), feature.get("height"), feature.get("channels")) != (WIDTH, HEIGHT, CHANNELS):
        raise bad(f"feature grid {feature!r} is not width {WIDTH}, height {HEIGHT}, channels {CHANNELS}")
    if "names" in feature and list(feature["names"]) != list(CHANNEL_NAMES):
        raise bad(f"feature names {feature['names']!r} are not the channels {list(CHANNEL_NAMES)!r}")
    styles = doc.get("styles")
    if not isinstance(styles, list) or not styles or not all(isinstance(s, str) for s in styles):
        raise bad("styles must be a non-empty list of style names")
    for s in styles:
        if s not in STYLES:
            raise bad(f"unknown style {s!r} in styles (known: {', '.join(STYLES)})")
    if len(set(styles)) != len(styles):
        raise bad(f"styles {styles!r} lists a style twice")
    entries = doc.get("references")
    if not isinstance(entries, list) or not entries:
        raise bad("references must be a non-empty list")
    refs: list[Reference] = []
    names: set[str] = set()
    for i, e in enumerate(entries):
        if not isinstance(e, dict):
            raise bad(f"references[{i}] is not an object")
        name = e.get("name")
        if not isinstance(name, str) or not name or "/" in name or "\\" in name or name.startswith("."):
            raise bad(f"references[{i}]: name {name!r} is not a plain file stem")
        if name in names:
            raise bad(f"references[{i}]: name {name!r} appears twice")
        names.add(name)
        style = e.get("style")
        if style not in STYLES:
            raise bad(f"reference {name}: unknown style {style!r} (known: {', '.join(STYLES)})")
        if style not in styles:
            raise bad(f"reference {name}: style {style!r} is not in the folder's styles {styles!r}")
        split = e.get("split")
        if split not in SPLITS:
            raise bad(f"reference {name}: split {split!r} is not one of {', '.join(SPLITS)}")
        steps = e.get("steps")
        if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
            raise bad(f"reference {name}: steps {steps!r} is not a positive integer")
        features = _array(folder / f"{name}.features.npy", (steps, CHANNELS, HEIGHT, WIDTH))
        step = _array(folder / f"{name}.step.npy", (steps, 5))
        camera = folder / f"{name}.camera.npy"
        if camera.exists():
            _array(camera, (steps, 5))
        refs.append(Reference(name=name, style=style, split=split, features=features, step=step))
    return ReferenceFolder(path=folder, styles=list(styles), references=refs)


class Windows:
    """Every window of M + N consecutive steps of some references: past =
    features[s:s+M], targets = the flow and heatmap channels and the camera steps of
    [s+M, s+M+N). `columns` maps a style to its column of the model's `style` input."""

    def __init__(self, refs: Sequence[Reference], columns: dict[str, int], past: int = PAST_STEPS, future: int = FUTURE_STEPS):
        self.refs = list(refs)
        self.columns = columns
        self.past, self.future = past, future
        span = past + future
        index = [(r, s) for r, ref in enumerate(self.refs) for s in range(ref.steps - span + 1)]
        self.index = np.array(index, dtype=np.int64).reshape(-1, 2)
        #: References too short for one window (fewer than M + N steps).
        self.too_short = [ref.name for ref in self.refs if ref.steps < span]

    def __len__(self) -> int:
        return int(self.index.shape[0])

    def batch(self, rows: Sequence[int]) -> dict[str, np.ndarray]:
        """Windows `rows` as arrays: past [B, M, 18, 20, 40] (as stored), style [B, S]
        one-hot, flow [B, N, 2, 20, 40] (feature pixels, clipped to ±FLOW_LIMIT_PX),
        keypoints [B, N, 13, 20, 40], step [B, N, 5]."""
        m, n = self.past, self.future
        past, flow, keypoints, step, style = [], [], [], [], np.zeros((len(rows), len(self.columns)), np.float32)
        for b, row in enumerate(rows):
            r, s = self.index[row]
            ref = self.refs[r]
            past.append(ref.features[s:s + m])
            future = ref.features[s + m:s + m + n]
            flow.append(np.clip(future[:, FLOW], -FLOW_LIMIT_PX, FLOW_LIMIT_PX))
            keypoints.append(future[:, KEYPOINTS])
            step.append(ref.step[s + m:s + m + n])
            style[b, self.columns[ref.style]] = 1.0
        return {"past": np.stack(past), "style": style, "flow": np.stack(flow), "keypoints": np.stack(keypoints), "step": np.stack(step)}
