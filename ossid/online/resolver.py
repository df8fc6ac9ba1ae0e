"""The frame resolver of the label pipeline: one pixel belongs to one object
(``adapt.resolve``).

At a frame end, the frame's labels are admitted in rank order: its own labels first (the
poses found in this frame), then the labels carried into it (:mod:`ossid.online.sources`),
in turn. A carried label whose visible mask overlaps an admitted label of the frame by
``resolve.overlap`` of the smaller mask or more (intersection over the smaller: a small
object's pose inside a larger neighbour's mask is caught, which IoU would miss) is dropped:
a pose found in this frame outranks one carried into it.

With ``resolve.own``, the frame's own labels are first judged against each other
(:func:`resolve_own`): in the order of their poses' scores, best first, one that overlaps a
kept own label by ``resolve.own`` or more is dropped. Two correct poses cannot both see one
pixel, so one of the two is on the wrong object; without a target list it is most often the
pose of an inventory object the frame does not show, fitted onto a shown one (issue 38).

Uses only the labels' own masks, never ground truth.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FrameResolver", "mask_overlap", "resolve_own"]


def mask_overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over the smaller of two (H, W) bool masks (0 when one is empty)."""
    smaller = min(int(a.sum()), int(b.sum()))
    return float(np.logical_and(a, b).sum() / smaller) if smaller else 0.0


class FrameResolver:
    """One frame's admitted label masks; ``overlap`` None admits every label unchecked."""

    def __init__(self, overlap: float | None, own_masks=()):
        """``own_masks``: the frame's own labels' (H, W) bool masks, admitted first."""
        self.overlap = overlap
        self.kept: list[np.ndarray] = list(own_masks) if overlap is not None else []

    def admit(self, mask: np.ndarray) -> bool:
        """Whether a carried label of (H, W) bool ``mask`` claims no admitted label's pixels
        (then it is admitted, and later ones are checked against it too)."""
        if self.overlap is None:
            return True
        if any(mask_overlap(mask, m) >= self.overlap for m in self.kept):
            return False
        self.kept.append(mask)
        return True


def resolve_own(masks, scores, overlap: float) -> list[bool]:
    """Which of a frame's own labels are kept: ``masks`` their (H, W) bool visible masks,
    ``scores`` their poses' scores (higher is better). In score order (ties: the earlier
    first), a label whose mask overlaps an already kept one by ``overlap`` of the smaller
    mask or more (:func:`mask_overlap`) is dropped. Returns one bool per label, in order."""
    keep = [False] * len(masks)
    kept: list[np.ndarray] = []
    for i in sorted(range(len(masks)), key=lambda i: (-scores[i], i)):
        if not any(mask_overlap(masks[i], m) >= overlap for m in kept):
            keep[i] = True
            kept.append(masks[i])
    return keep
