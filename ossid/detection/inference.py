"""Detector inference on frames: :func:`detect` pools the predictions over an object's
template set (each location keeps its best template), then NMS; :class:`ObjectDetector` holds
the weights and per-object template codes, cached.

The template codes (encoded local and global templates) depend only on the weights and the
object, so they are computed once per object and reused every frame; ``refresh()`` drops
them after the weights change (finetuning).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from ossid.detection.model import (
    STRIDE,
    TemplateCode,
    TemplateDetector,
    decode_boxes,
    nms,
)
from ossid.detection.weights import load_detector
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
        # NHWC: oneDNN's CPU convolutions run faster in this layout: a finetune step 1.22x
        # (bench/finetune_step.py, layout=nchw side by side), a detection ~10-15% in a
        # one-off check; the numbers agree to float rounding (docs/performance.md, issue 48).
        # (``Module.to`` converts in place: a passed model changes too.)
        self.model = self.model.to(memory_format=torch.channels_last)
        self.n_templates = n_templates
        self.template_cfg = template_cfg or TemplateConfig()
        self.templates: dict[int, TemplateSet] = {}
        self._codes: dict[int, object] = {}
        self._scene: tuple[np.ndarray, SceneFeatures] | None = None  # the last frame's

    def template_set(self, obj_id: int, name: str) -> TemplateSet:
        """The object's selected templates (``n_templates`` spread over the sphere)."""
        if obj_id not in self.templates:
            ts = load_templates(load_object(name), self.template_cfg)
            if len(ts) == 0:
                raise ValueError(f"object {obj_id} ({name}): no templates")
            self.templates[obj_id] = ts.subset(ts.select(self.n_templates))
        return self.templates[obj_id]

    def refresh(self) -> None:
        """Forget the template codes and scene features (call after the weights changed)."""
        self._codes.clear()
        self._scene = None

    def frame_features(self, rgb: np.ndarray) -> SceneFeatures:
        """The scene backbone's features of ``rgb``, computed once per frame: the same array
        object asked again (the targets of one frame) reuses them. Frames are not changed in
        place (a stream hands out each frame's array once)."""
        if self._scene is None or self._scene[0] is not rgb:
            scene = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1).float() / 255
            self._scene = (rgb, scene_features(self.model, scene, self.scale))
        return self._scene[1]

    @torch.no_grad()
    def detect(
        self,
        rgb: np.ndarray,
        obj_id: int,
        name: str,
        top_k: int = 10,
        mask_top: int | None = None,
    ) -> Detections:
        """Ranked detections of one object in an (H, W, 3) uint8 frame (input pixels); the
        scene backbone runs once per frame (:meth:`frame_features`), the correlation and
        heads once per object; masks of the first ``mask_top`` detections (None: all)."""
        if obj_id not in self._codes:
            self.model.eval()
            self._codes[obj_id] = self.model.encode_templates(
                self.template_set(obj_id, name).as_tensor()
            )
        feats = self.frame_features(rgb)
        return detect(self.model, feats, self._codes[obj_id], top_k=top_k, mask_top=mask_top)


@dataclass
class Detections:
    """Ranked detections of one object in one image: ``boxes`` (N, 4) ``[x0, y0, x1, y1]``
    pixels, ``scores`` (N,) in [0, 1], ``masks`` (M, H, W) bool of the first M <= N
    detections (all unless fewer were asked for: the mask head is the costly one),
    ``template`` (N,) index of the template that gave each detection."""

    boxes: torch.Tensor
    scores: torch.Tensor
    masks: torch.Tensor
    template: torch.Tensor


@dataclass
class SceneFeatures:
    """The scene backbone's output for one frame, shared by every object detected in it:
    ``f4``, ``f8`` feature maps of the frame resized to ``input_hw``, and the frame's own
    ``frame_hw`` (H, W) pixels."""

    f4: torch.Tensor
    f8: torch.Tensor
    frame_hw: tuple[int, int]
    input_hw: tuple[int, int]


@torch.no_grad()
def scene_features(model: TemplateDetector, scene: torch.Tensor, scale: float = 1.0):
    """Runs the scene backbone once on ``scene`` (3, H, W) in [0, 1], resized by ``scale`` to
    multiples of 16 (the shipped weights are trained for 0.5: 640x480 frames run at 320x240)."""
    model.eval()
    H, W = scene.shape[-2:]
    h_in = max(16, round(H * scale / STRIDE) * STRIDE)
    w_in = max(16, round(W * scale / STRIDE) * STRIDE)
    x = scene[None]
    if (h_in, w_in) != (H, W):
        x = F.interpolate(
            x, size=(h_in, w_in), mode="bilinear", align_corners=False, antialias=True
        )
    f4, f8 = model.scene_features(x)
    return SceneFeatures(f4, f8, (H, W), (h_in, w_in))


@torch.no_grad()
def detect(
    model: TemplateDetector,
    scene: torch.Tensor | SceneFeatures,
    templates: torch.Tensor | TemplateCode,
    top_k: int = 10,
    nms_iou: float = 0.5,
    batch: int = 32,
    scale: float = 1.0,
    mask_top: int | None = None,
) -> Detections:
    """Detects one object in ``scene`` (3, H, W), or in its :func:`scene_features` (computed
    once per frame, shared by its objects), given the object's templates (N, 4, S, S) or their
    :meth:`~TemplateDetector.encode_templates` code (cache it per object): heads per template,
    per-location best template, NMS, then masks of the winners.

    The network sees the scene resized by ``scale`` (see :func:`scene_features`); boxes and
    masks are returned in the input's pixels. ``mask_top``: masks of the first detections
    only (None: all)."""
    model.eval()
    code = templates if isinstance(templates, TemplateCode) else model.encode_templates(templates)
    feats = scene if isinstance(scene, SceneFeatures) else scene_features(model, scene, scale)
    f4, f8 = feats.f4, feats.f8
    (H, W), (h_in, w_in) = feats.frame_hw, feats.input_hw
    best_score = best_t = boxes = None
    fused = []  # per template: the masks of the winners reuse them (no second heads pass)
    for start in range(0, len(code), batch):
        out = model.heads(f4, f8, code[start : start + batch], with_mask=False, with_fused=True)
        fused.append(out["fused"])
        # Ranked by objectness alone: with OSSID's L1 loss the centre heatmap learns to stay
        # near 0 for many steps (its Gaussians cover a few cells), which zeroed a product score.
        score = torch.sigmoid(out["objectness"])  # (b, h, w)
        sc, idx = score.max(0)  # best template of this batch, per location
        bx = decode_boxes(out["box_ltrb"])  # (b, h, w, 4)
        bx = bx.gather(0, idx[None, ..., None].expand(1, -1, -1, 4))[0]
        if best_score is None:
            best_score, best_t, boxes = sc, idx + start, bx
        else:
            better = sc > best_score
            best_score = torch.where(better, sc, best_score)
            best_t = torch.where(better, idx + start, best_t)
            boxes = torch.where(better[..., None], bx, boxes)
    flat = best_score.flatten()
    top = flat.topk(min(top_k * 4, flat.numel())).indices
    keep = nms(boxes.reshape(-1, 4)[top], flat[top], nms_iou)[:top_k]
    sel = top[keep]
    chosen_t = best_t.flatten()[sel]
    to_input = torch.tensor([W / w_in, H / h_in, W / w_in, H / h_in])
    masked = chosen_t.tolist()[: len(chosen_t) if mask_top is None else mask_top]
    winners = sorted(set(masked))
    masks = torch.zeros((0, H, W), dtype=torch.bool)
    if winners:
        logits = model.mask_logits(torch.cat(fused)[winners], f4)
        full = F.interpolate(logits[:, None], size=(H, W), mode="bilinear", align_corners=False)
        row = {w: i for i, w in enumerate(winners)}
        masks = full[:, 0][[row[t] for t in masked]] > 0
    return Detections(boxes.reshape(-1, 4)[sel] * to_input, flat[sel], masks, chosen_t)
