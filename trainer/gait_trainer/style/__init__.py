"""Camera styles learned from reference shots: the Seq2Seq ConvLSTM imitation of camera
motion of "Learning to Film from Professional Human Motion Videos" (Huang et al., CVPR
2019) in PyTorch, trained on the runtime's reference folders and exported for the
runtime's `StyleModel` (docs/architecture.md § Style imitation). See `gait-train style
--help`.

- `data`: reference folders and their training windows;
- `model`: the network, its loss and the constant-velocity baseline;
- `train`: training, fine-tuning, checkpoints;
- `export`: the model folder and the parity check through the runtime.
"""

from .data import STYLES, ReferenceFolderError, load_references
from .export import ParityError, export_model, load_model
from .model import ModelConfig, StyleNet
from .train import StyleTrainConfig, train_style

__all__ = ["STYLES", "ModelConfig", "ParityError", "ReferenceFolderError", "StyleNet", "StyleTrainConfig", "export_model", "load_model", "load_references", "train_style"]
