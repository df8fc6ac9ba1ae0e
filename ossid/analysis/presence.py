"""Where a run without a target list (``targets: inventory`` or ``library``) goes wrong on
presence: per query (one object asked for in one frame) of finished runs (``records.json``),
whether the object is shown (visible at least 10%), barely shown or absent, and what the
loop made of it: its own labels and carried labels, right or wrong, on shown and absent
objects, and the detector's top-box scores on each.

Right means label box IoU >= 0.5 with a visible ground-truth box of the object, as
:func:`ossid.run.metrics.label_precision` counts it: ground truth, for this analysis
only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ossid.evaluation import VISIB_GT_MIN, box_iou, gt_boxes_masks

#: what a query's object is in its frame
PRESENCE = ("shown", "faint", "absent")


@dataclass(frozen=True)
class QueryRow:
    """One query against the ground truth: ``presence`` (:data:`PRESENCE`: visible >=
    :data:`ossid.evaluation.VISIB_GT_MIN`, visible less, or not in the frame), the top box's
    ``score`` (None without a box) and whether it ``hit`` a visible instance (IoU >= 0.5),
    and the label the loop made, if any: ``label`` ("own", "carried" or None) and whether
    it was ``right``."""

    presence: str
    score: float | None
    hit: bool
    label: str | None
    right: bool


def query_rows(records, gt) -> list[QueryRow]:
    """The :class:`QueryRow` of each record (the loop's ``TargetRecord`` or its dict)."""
    out = []
    for r in records:
        get = r.get if isinstance(r, dict) else lambda k, r=r: getattr(r, k)
        inst, boxes, _ = gt_boxes_masks(gt, get("scene_id"), get("im_id"), get("obj_id"))
        seen = [b for g, b in zip(inst, boxes) if b[2] > b[0]]
        shown = [
            b
            for g, b in zip(inst, boxes)
            if b[2] > b[0] and (g.visib_fract is None or g.visib_fract >= VISIB_GT_MIN)
        ]
        presence = "shown" if shown else "faint" if seen else "absent"
        box = get("box")
        hit = box is not None and any(box_iou(box, b) >= 0.5 for b in shown)
        label, right = None, False
        if get("labelled"):
            label = "carried" if get("carried") else "own"
            right = any(box_iou(get("label_box"), b) >= 0.5 for b in seen)
        out.append(QueryRow(presence, get("score") if box is not None else None, hit, label, right))
    return out


def presence_table(rows: list[QueryRow]) -> dict:
    """Counts per presence class: ``queries``, ``boxes`` and their ``mean_score``,
    ``hits``, and per label source the labels and how many were right; and the overall
    ``label_precision`` (percent) with absent objects' labels counted wrong."""
    table = {}
    for p in PRESENCE:
        mine = [r for r in rows if r.presence == p]
        scores = [r.score for r in mine if r.score is not None]
        entry = {
            "queries": len(mine),
            "boxes": len(scores),
            "mean_score": float(np.mean(scores)) if scores else float("nan"),
            "hits": sum(r.hit for r in mine),
        }
        for src in ("own", "carried"):
            lab = [r for r in mine if r.label == src]
            entry[f"{src}_labels"] = len(lab)
            entry[f"{src}_right"] = sum(r.right for r in lab)
        table[p] = entry
    labels = [r for r in rows if r.label is not None]
    table["label_precision"] = (
        100.0 * sum(r.right for r in labels) / len(labels) if labels else float("nan")
    )
    return table
