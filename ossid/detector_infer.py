"""Detector inference on frames: weights + per-object template codes, cached.

The template codes (encoded local and global templates) depend only on the weights and the
object, so they are computed once per object and reused every frame; ``refresh()`` drops
them after the weights change (finetuning).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from ossid.detector import TemplateDetector
from ossid.detector_train import Detections, detect, load_detector
from ossid.templates import TemplateConfig, TemplateSet, load_templates
from sim.assets import load_object


class ObjectDetector:
    """``detect(rgb, obj_id, name)`` with ``n_templates`` templates spread over the sphere."""

    def __init__(
        self,
        weights: str | Path | TemplateDetector,
        n_templates: int = 10,
        template_cfg: TemplateConfig | None = None,
        scale: float | None = None,
    ):
        if isinstance(weights, TemplateDetector):
            self.model, self.scale = weights, 1.0 if scale is None else scale
        else:
            loaded = load_detector(weights)
            self.model = loaded.model
            self.scale = loaded.scale if scale is None else scale
        self.n_templates = n_templates
        self.template_cfg = template_cfg or TemplateConfig()
        self.templates: dict[int, TemplateSet] = {}
        self._codes: dict[int, object] = {}

    def template_set(self, obj_id: int, name: str) -> TemplateSet:
        """The object's selected templates (``n_templates`` spread over the sphere)."""
        if obj_id not in self.templates:
            ts = load_templates(load_object(name), self.template_cfg)
            if len(ts) == 0:
                raise ValueError(f"object {obj_id} ({name}): no templates")
            self.templates[obj_id] = ts.subset(ts.select(self.n_templates))
        return self.templates[obj_id]

    def refresh(self) -> None:
        """Forget the template codes (call after the weights changed)."""
        self._codes.clear()

    @torch.no_grad()
    def detect(self, rgb: np.ndarray, obj_id: int, name: str, top_k: int = 10) -> Detections:
        """Ranked detections of one object in an (H, W, 3) uint8 frame (input pixels)."""
        if obj_id not in self._codes:
            self.model.eval()
            self._codes[obj_id] = self.model.encode_templates(
                self.template_set(obj_id, name).as_tensor()
            )
        scene = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1).float() / 255
        return detect(self.model, scene, self._codes[obj_id], top_k=top_k, scale=self.scale)
