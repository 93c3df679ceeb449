"""Offline trainer of GAIT camera-tour policies on the runtime's own environment.

GAIT-DrQ-v2, GAIT-CURL and SAC+AE in PyTorch, driven through the `gait` module (the
same renderer and reward as the runtime), exported as policy.onnx + policy.json for the
runtime to run with tract. See `gait-train --help`.
"""

try:
    import gait as _gait  # noqa: F401
except ImportError as e:  # pragma: no cover - an installation error
    raise ImportError("gait_trainer needs the runtime's Python module `gait`: build it with `maturin develop --release -m plugin-api/python/Cargo.toml` in this environment") from e

from .config import TrainConfig, load_config

__version__ = "0.1.0"
__all__ = ["TrainConfig", "load_config", "__version__"]
