"""Where the pose search looks: a region of the frame, and OSSID's crop rule."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ossid.common import tight_box


@dataclass
class Region:
    """``box`` [x0, y0, x1, y1] pixels (exclusive right/bottom) and/or ``mask`` (H, W) bool."""

    box: tuple[float, float, float, float] | None = None
    mask: np.ndarray | None = None

    def pixel_mask(self, shape: tuple[int, int]) -> np.ndarray:
        h, w = shape
        m = np.ones((h, w), bool) if self.mask is None else self.mask.astype(bool).copy()
        if self.box is not None:
            x0, y0, x1, y1 = self.box
            b = np.zeros((h, w), bool)
            b[
                max(0, int(y0)) : min(h, int(np.ceil(y1))),
                max(0, int(x0)) : min(w, int(np.ceil(x1))),
            ] = True
            m &= b
        return m


def enlarge(box, factor: float, shape: tuple[int, int] | None = None):
    """Box [x0, y0, x1, y1] scaled about its centre (clipped to ``shape`` (H, W) if given)."""
    x0, y0, x1, y1 = (float(v) for v in box)
    cx, cy, hw, hh = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) * factor / 2, (y1 - y0) * factor / 2
    out = [cx - hw, cy - hh, cx + hw, cy + hh]
    if shape is not None:
        h, w = shape
        out = [max(0.0, out[0]), max(0.0, out[1]), min(float(w), out[2]), min(float(h), out[3])]
    return tuple(out)


def region_box(region: Region | None, shape: tuple[int, int], factor: float):
    """The region's box (or the mask's tight box) enlarged about its centre, clipped."""
    h, w = shape
    if region is None:
        return (0, 0, w, h)
    box = region.box if region.box is not None else tight_box(region.mask)
    return (0, 0, 0, 0) if box is None else enlarge(box, factor, shape)


REGION_MODES = ("full", "gt-box", "detector")


def ossid_crop(
    boxes,
    scores,
    shape,
    score_threshold: float = 0.5,
    factor: float = 1.2,
    max_boxes: int | None = None,
):
    """OSSID's pose region: mask (H, W) bool, union of every box with score >= threshold and
    the top box (boxes ranked by score), each enlarged ``factor`` about its centre; the first
    ``max_boxes`` of them only (None: all)."""
    h, w = shape
    m = np.zeros((h, w), bool)
    for k, (b, s) in enumerate(zip(boxes, scores)):
        if max_boxes is not None and k >= max_boxes:
            break
        if k == 0 or s >= score_threshold:
            x0, y0, x1, y1 = enlarge(b, factor, shape)
            m[int(y0) : int(np.ceil(y1)), int(x0) : int(np.ceil(x1))] = True
    return m


def xywh_to_xyxy(b):
    x, y, w, h = b
    return (x, y, x + w, y + h)
