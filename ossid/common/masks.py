"""Mask helpers shared by the online loop, its labels and its evaluation."""

from __future__ import annotations

import numpy as np


def rle(mask: np.ndarray) -> dict:
    """COCO RLE of an (H, W) bool mask, JSON-ready (counts as ASCII)."""
    from pycocotools import mask as mask_utils

    r = mask_utils.encode(np.asfortranarray(mask.astype(np.uint8)))
    return {"size": list(r["size"]), "counts": r["counts"].decode("ascii")}


def unrle(r: dict) -> np.ndarray:
    from pycocotools import mask as mask_utils

    return mask_utils.decode({"size": r["size"], "counts": r["counts"].encode("ascii")}) > 0


def tight_box(mask: np.ndarray) -> list[float] | None:
    """[x0, y0, x1, y1] (exclusive right/bottom) of a mask's pixels; None when empty."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return None
    return [float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1)]
