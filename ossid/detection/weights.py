"""Detector weights files: what ``ossid pretrain-detector`` writes, loaded for inference."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch

from ossid.detection.model import (
    DetectorConfig,
    TemplateDetector,
)


@dataclass
class LoadedDetector:
    """Weights written by ``ossid pretrain-detector`` (or a finetune): the model in eval mode,
    the input ``scale`` it was trained for, and the file's metadata."""

    model: TemplateDetector
    scale: float
    meta: dict


def load_detector(path) -> LoadedDetector:
    """Loads detector weights; raises ValueError naming the file for anything else."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such weights file")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # a truncated or foreign file
        raise ValueError(f"{path}: not a torch weights file ({err})") from None
    if not isinstance(state, dict) or "model" not in state or "detector_config" not in state:
        raise ValueError(f"{path}: not detector weights written by `ossid pretrain-detector`")
    cfg = DetectorConfig(
        **{k: tuple(v) if isinstance(v, list) else v for k, v in state["detector_config"].items()}
    )
    model = TemplateDetector(cfg)
    try:
        model.load_state_dict(state["model"])
    except RuntimeError as err:
        raise ValueError(f"{path}: weights of another architecture ({str(err)[:200]})") from None
    model.eval()
    pc = state.get("pretrain_config", {})
    scale = float(pc.get("infer_scale", 1.0))
    return LoadedDetector(model, scale, {k: v for k, v in state.items() if k != "model"})
