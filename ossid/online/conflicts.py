"""One pixel belongs to one object: pseudo-labels of a frame that claim the same pixels.

A pose of the target fitted onto a neighbouring object of a similar shape and colour passes
every per-pose test, but if that neighbour is itself a target of the frame, its own label
claims the same pixels. At each frame end, before any finetune round (the loop's rounds
start between frames), labels of *different* objects of the frame whose visible masks
overlap by ``conflict_overlap`` or more of the smaller mask (intersection over the smaller:
a small object's pose fitted inside a larger neighbour's mask is caught, which IoU would
miss) are in conflict; ``conflict_keep`` decides:

- ``best``: the label whose pose has the highest colour agreement (then confidence) keeps
  its place, the others of its conflict group are dropped;
- ``none``: every label of a conflict group is dropped.

Uses only the labels' own masks and the poses' agreement figures, never ground truth.
"""

from __future__ import annotations

import numpy as np

from ossid.common import unrle

CONFLICT_KEEP = ("best", "none")


def mask_overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over the smaller of two (H, W) bool masks (0 when one is empty)."""
    smaller = min(int(a.sum()), int(b.sum()))
    return float(np.logical_and(a, b).sum() / smaller) if smaller else 0.0


def conflicting_labels(
    masks: list[dict], obj_ids: list[int], ranks: list[tuple], overlap: float, keep: str
) -> list[int]:
    """Indices of the labels to drop among one frame's labels: ``masks`` COCO RLE, their
    ``obj_ids``, ``ranks`` (higher is better: (appearance, confidence) of each pose).
    Conflict groups are the connected components of the overlap graph."""
    if keep not in CONFLICT_KEEP:
        raise ValueError(f"conflict_keep {keep!r}: not one of {', '.join(CONFLICT_KEEP)}")
    n = len(masks)
    if n < 2:
        return []
    dense = [unrle(m).astype(bool) for m in masks]
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    in_conflict = [False] * n
    for i in range(n):
        for j in range(i + 1, n):
            if obj_ids[i] != obj_ids[j] and mask_overlap(dense[i], dense[j]) >= overlap:
                parent[root(i)] = root(j)
                in_conflict[i] = in_conflict[j] = True
    groups: dict[int, list[int]] = {}
    for i in range(n):
        if in_conflict[i]:
            groups.setdefault(root(i), []).append(i)
    drop = []
    for members in groups.values():
        if keep == "best":
            best = max(members, key=lambda i: (ranks[i], -i))
            drop += [i for i in members if i != best]
        else:
            drop += members
    return sorted(drop)
