"""Export of a style network as a model folder (docs/architecture.md § Style imitation):
style_model.onnx (opset 17; inputs past, style; outputs flow, keypoints, step; batch
"B"), style_model.json (the manifest `StyleModel::load_dir` reads) and style_model.pt
(the weights and sizes fine-tuning starts from); and the parity check of the ONNX file
run by the runtime (tract, through `gait.StyleModel`) against PyTorch."""

from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path
from typing import Optional

import numpy as np
import torch

from .data import CHANNELS, HEIGHT, KEYPOINT_CHANNELS, KEYPOINTS, STEP_HZ, WIDTH, ReferenceFolder, Windows
from .model import ModelConfig, StyleNet

MODEL_ONNX = "style_model.onnx"
MODEL_JSON = "style_model.json"
MODEL_PT = "style_model.pt"
#: A training run's checkpoint (written by `train.StyleRun`).
CHECKPOINT = "checkpoint.pt"
MODEL_FORMAT = "gait-style-model"
MODEL_FORMAT_VERSION = 1
INPUTS = ("past", "style")
OUTPUTS = ("flow", "keypoints", "step")
#: Largest allowed |runtime − PyTorch| of any output value.
PARITY_TOLERANCE = 1e-4
#: Inputs the parity check runs.
PARITY_SAMPLES = 16


class ParityError(ValueError):
    """The runtime's outputs differ from PyTorch's by more than the tolerance."""


def manifest(config: ModelConfig, training: dict) -> dict:
    """style_model.json for a network of `config`."""
    return {
        "format": MODEL_FORMAT,
        "format_version": MODEL_FORMAT_VERSION,
        "past_steps": config.past_steps,
        "future_steps": config.future_steps,
        "step_hz": STEP_HZ,
        "feature": {"width": WIDTH, "height": HEIGHT, "channels": CHANNELS},
        "styles": list(config.styles),
        "training": {"date": _dt.date.today().isoformat(), **training},
    }


def random_inputs(config: ModelConfig, samples: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Inputs in the features' ranges: heatmaps and background in [0, 1] (heatmaps
    mostly near 0), flow N(0, 2 px); style columns 0, 1, … in turn."""
    g = torch.Generator().manual_seed(seed)
    past = torch.rand(samples, config.past_steps, CHANNELS, HEIGHT, WIDTH, generator=g)
    past[:, :, KEYPOINTS] **= 4
    past[:, :, 16:18] = torch.randn(samples, config.past_steps, 2, HEIGHT, WIDTH, generator=g) * 2
    return past.numpy(), np.arange(samples, dtype=np.int64) % len(config.styles)


def parity_inputs(config: ModelConfig, references: Optional[ReferenceFolder], samples: int = PARITY_SAMPLES) -> tuple[np.ndarray, np.ndarray, str]:
    """`samples` inputs: windows spread over the folder's references of the model's
    styles (holdout first) when a folder is given, topped up with random ones."""
    past, style, source = np.zeros((0, config.past_steps, CHANNELS, HEIGHT, WIDTH), np.float32), np.zeros(0, np.int64), "random"
    if references is not None:
        columns = {s: i for i, s in enumerate(config.styles)}
        refs = references.split("holdout", config.styles) + references.split("train", config.styles)
        windows = Windows(refs, columns, config.past_steps, config.future_steps)
        if len(windows):
            rows = np.unique(np.linspace(0, len(windows) - 1, samples).round().astype(np.int64))
            batch = windows.batch(rows)
            past, style, source = batch["past"], batch["style"].argmax(1).astype(np.int64), "references"
    if len(style) < samples:
        extra_past, extra_style = random_inputs(config, samples - len(style))
        past, style = np.concatenate([past, extra_past]), np.concatenate([style, extra_style])
    return np.ascontiguousarray(past, np.float32), style, source


def write_onnx(model: StyleNet, path: Path) -> None:
    """The network with a symbolic batch dimension "B" (the time loops unrolled)."""
    cfg = model.config
    model.eval()
    past, style = random_inputs(cfg, 2)
    onehot = torch.nn.functional.one_hot(torch.from_numpy(style), len(cfg.styles)).float()
    dynamic = {name: {0: "B"} for name in (*INPUTS, *OUTPUTS)}
    torch.onnx.export(model, (torch.from_numpy(past), onehot), str(path), input_names=list(INPUTS), output_names=list(OUTPUTS), dynamic_axes=dynamic, opset_version=17, dynamo=False)
    # The exporter loses the maps' static height and width through the transposed
    # convolutions; declare the outputs' shapes as they are.
    import onnx

    proto = onnx.load(str(path))
    n = cfg.future_steps
    shapes = {"flow": [n, 2, HEIGHT, WIDTH], "keypoints": [n, KEYPOINT_CHANNELS, HEIGHT, WIDTH], "step": [n, 5]}
    for output in proto.graph.output:
        dims = output.type.tensor_type.shape.dim
        del dims[:]
        dims.add().dim_param = "B"
        for d in shapes[output.name]:
            dims.add().dim_value = d
    onnx.checker.check_model(proto)
    onnx.save(proto, str(path))


def export_model(model: StyleNet, out: Path, training: dict, *, references: Optional[ReferenceFolder] = None, check: bool = True, tolerance: float = PARITY_TOLERANCE) -> dict:
    """Writes out/style_model.{onnx,json,pt}; with `check`, runs the parity check (on the
    folder's windows when given) and raises ParityError past `tolerance`."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    model.eval()
    write_onnx(model, out / MODEL_ONNX)
    m = manifest(model.config, training)
    (out / MODEL_JSON).write_text(json.dumps(m, indent=2) + "\n")
    torch.save({"model": model.config.to_dict(), "state_dict": model.state_dict(), "training": m["training"]}, out / MODEL_PT)
    result: dict = {"onnx": str(out / MODEL_ONNX), "manifest": str(out / MODEL_JSON), "weights": str(out / MODEL_PT), "styles": list(model.config.styles)}
    if check:
        result["parity"] = parity(model, out, references, tolerance=tolerance)
    return result


def parity(model: StyleNet, model_dir: Path, references: Optional[ReferenceFolder] = None, samples: int = PARITY_SAMPLES, *, tolerance: float = PARITY_TOLERANCE) -> dict:
    """Max |runtime − PyTorch| of each output over `samples` inputs; ParityError when any
    exceeds `tolerance`."""
    import gait

    cfg = model.config
    runtime = gait.StyleModel.load(str(model_dir))
    if list(runtime.styles) != list(cfg.styles):
        raise ParityError(f"{model_dir}: the runtime reads the styles {runtime.styles}, PyTorch has {cfg.styles}")
    past, style, source = parity_inputs(cfg, references, samples)
    onehot = torch.nn.functional.one_hot(torch.from_numpy(style), len(cfg.styles)).float()
    model.eval()
    with torch.no_grad():
        expected = [t.numpy() for t in model(torch.from_numpy(past), onehot)]
    got = runtime.predict(past, style)
    diffs = {}
    for name, e, g in zip(OUTPUTS, expected, got):
        if g.shape != e.shape:
            raise ParityError(f"{model_dir / MODEL_ONNX}: the runtime's {name} has shape {g.shape}, PyTorch's {e.shape}")
        diffs[name] = float(np.abs(g - e).max())
    worst = max(diffs, key=diffs.get)
    if not diffs[worst] <= tolerance:
        raise ParityError(f"parity check failed: {model_dir / MODEL_ONNX} through the runtime and PyTorch differ by {diffs[worst]:.3g} in {worst} (> {tolerance:g}) over {samples} {source} inputs; all: {diffs}")
    return {"samples": samples, "inputs": source, "max_abs_diff": diffs, "tolerance": tolerance}


def load_weights(path: Path | str) -> dict:
    """An exported model's style_model.pt (a model folder or the file): {"model": its
    ModelConfig as a dict, "state_dict", "training"}."""
    path = Path(path)
    file = path / MODEL_PT if path.is_dir() else path
    if not file.is_file():
        raise FileNotFoundError(f"{file}: no such file (an exported style model folder holds {MODEL_PT})")
    saved = torch.load(file, weights_only=False)
    if not isinstance(saved, dict) or "state_dict" not in saved or "model" not in saved:
        raise ValueError(f"{file}: not a style model's weights (expected the keys model and state_dict)")
    return saved


def load_model(source: Path | str) -> tuple[StyleNet, dict]:
    """A network and its training record from a model folder or its style_model.pt, or
    from a run folder's checkpoint.pt (its best holdout weights)."""
    source = Path(source)
    file = source
    if source.is_dir():
        file = source / MODEL_PT if (source / MODEL_PT).exists() else source / CHECKPOINT
        if not file.is_file():
            raise FileNotFoundError(f"{source}: holds neither {MODEL_PT} (a model folder) nor {CHECKPOINT} (a run folder)")
    if not file.is_file():
        raise FileNotFoundError(f"{file}: no such file")
    saved = torch.load(file, weights_only=False)
    if isinstance(saved, dict) and "best" in saved and "model_config" in saved:
        model = StyleNet(ModelConfig.from_dict(saved["model_config"]))
        model.load_state_dict(saved["best"])
        st = saved["state"]
        best = st.get("best_metrics", {})
        record = {"steps": st.get("base_steps", 0) + st.get("best_step", 0), "epochs": st.get("best_epoch", 0), "holdout_loss": best.get("holdout_loss"), "holdout_aee": best.get("holdout_aee"), "constant_velocity_aee": best.get("constant_velocity_aee")}
        return model, record
    saved = load_weights(file)
    model = StyleNet(ModelConfig.from_dict(saved["model"]))
    model.load_state_dict(saved["state_dict"])
    return model, {k: v for k, v in saved.get("training", {}).items() if k != "date"}
