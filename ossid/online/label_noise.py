"""Label noise for the oracle: a set fraction of its ground-truth labels made wrong in a
stated way, so the gain of online learning can be measured against label precision
(``adapt.oracle.label_noise``, ``adapt.oracle.noise``).

Which labels: a seeded draw per target (``seed``), the same for every run of a stream, and
independent of ``oracle_fraction``'s draw. How (each makes the label wrong by the project's
precision rule, box IoU < 0.5 with every ground-truth box of the object, except where the
frame leaves no room, see below):

- ``other_object``: the label takes the visible mask and box of another object's
  ground-truth instance in the same frame (a pose estimator that fitted the model onto the
  wrong object); a frame with no other visible object falls back to ``random_box``.
- ``random_box``: a filled box of the true box's size at a uniformly drawn place in the
  frame whose IoU with the true box is below 0.5 (up to 100 draws; then the farthest corner).
- ``dilate``: the true mask dilated by the smallest radius r that makes its box's IoU with
  the true box fall below 0.5 (``(w + 2r)(h + 2r) > 2wh``), a label that covers the object
  and too much around it; at the image border r doubles until it does (at most 4 times).

The label keeps the true label's template (it still claims the target object).
"""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np

from ossid.common import rle, tight_box, unrle
from ossid.evaluation import box_iou
from ossid.online.config import NOISE_KINDS
from ossid.online.labels import Label


def noise_draws(seed: int, fraction: float, n_targets: int) -> np.ndarray:
    """(n_targets,) bool: which of the oracle's labels are corrupted (a draw seeded by
    ``seed``; all False at fraction 0)."""
    if fraction <= 0.0:
        return np.zeros(n_targets, bool)
    return np.random.default_rng([seed, 11]).random(n_targets) < fraction


def dilation_radius(w: float, h: float) -> int:
    """The smallest whole radius r > 0 with (w + 2r)(h + 2r) > 2wh: a box grown by r on every
    side has IoU < 0.5 with the original."""
    # 4r^2 + 2(w + h) r - wh > 0
    r = (-(w + h) + math.sqrt((w + h) ** 2 + 4 * w * h)) / 4.0
    r_int = max(1, math.ceil(r))
    while (w + 2 * r_int) * (h + 2 * r_int) <= 2 * w * h:
        r_int += 1
    return r_int


def box_mask(box: list[float], shape: tuple[int, int]) -> np.ndarray:
    """(H, W) bool: the filled box [x0, y0, x1, y1] (exclusive right/bottom)."""
    m = np.zeros(shape, bool)
    x0, y0, x1, y1 = (int(round(v)) for v in box)
    m[max(y0, 0) : max(y1, 0), max(x0, 0) : max(x1, 0)] = True
    return m


def random_box(true_box: list[float], shape: tuple[int, int], rng) -> list[float]:
    """A box of ``true_box``'s size inside an (H, W) frame, at a uniform place with IoU < 0.5
    against it (100 draws; then the frame corner farthest from it)."""
    h_img, w_img = shape
    w = true_box[2] - true_box[0]
    h = true_box[3] - true_box[1]
    for _ in range(100):
        x0 = float(rng.integers(0, max(int(w_img - w), 0) + 1))
        y0 = float(rng.integers(0, max(int(h_img - h), 0) + 1))
        box = [x0, y0, x0 + w, y0 + h]
        if box_iou(box, true_box) < 0.5:
            return box
    cx, cy = (true_box[0] + true_box[2]) / 2, (true_box[1] + true_box[3]) / 2
    x0 = 0.0 if cx > w_img / 2 else float(max(w_img - w, 0))
    y0 = 0.0 if cy > h_img / 2 else float(max(h_img - h, 0))
    return [x0, y0, x0 + w, y0 + h]


def dilated(mask: np.ndarray, true_box: list[float]) -> np.ndarray:
    """The mask dilated (disc) by :func:`dilation_radius` of its box, doubled at the border
    until the new box's IoU with ``true_box`` is below 0.5 (at most 4 doublings)."""
    r = dilation_radius(true_box[2] - true_box[0], true_box[3] - true_box[1])
    out = mask
    for _ in range(5):
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        out = cv2.dilate(mask.astype(np.uint8), kernel) > 0
        if box_iou(tight_box(out), true_box) < 0.5:
            break
        r *= 2
    return out


def corrupt_label(label: Label, kind: str, gt, shape: tuple[int, int], rng, min_px: int) -> Label:
    """The wrong version of the oracle's ``label`` (see the module docstring); ``gt`` is the
    ground-truth store (``instances``, ``mask_visib``), ``shape`` the frame's (H, W)."""
    if kind not in NOISE_KINDS:
        raise ValueError(f"label noise {kind!r}: not one of {', '.join(NOISE_KINDS)}")
    source = f"oracle_{kind}"
    if kind == "other_object":
        others = [
            g
            for g in gt.instances(label.scene_id, label.im_id)
            if g.obj_id != label.obj_id and (g.visib_fract or 0.0) > 0.0
        ]
        order = rng.permutation(len(others)) if others else []
        for i in order:
            mask = gt.mask_visib(label.scene_id, label.im_id, others[i].gt_index)
            if mask.sum() >= min_px:
                return replace(label, box=tight_box(mask), mask_rle=rle(mask), source=source)
        kind = "random_box"  # no other visible object in the frame
        source = "oracle_random_box"
    if kind == "random_box":
        box = random_box(label.box, shape, rng)
        return replace(label, box=box, mask_rle=rle(box_mask(box, shape)), source=source)
    mask = dilated(unrle(label.mask_rle), label.box)
    return replace(label, box=tight_box(mask), mask_rle=rle(mask), source=source)
