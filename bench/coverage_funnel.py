"""Where OSSID's pseudo-labels are lost: per target of finished runs (``records.json`` of an
ossid variant), whether the detector's top box found the target, whether the pose in its
region was right, and whether the loop accepted it; for the right poses it rejected, the
bars that rejected them. Right means box IoU >= 0.5 with a visible ground-truth box of the
object (the pose's box: its rendered visible mask's tight box, as a label's): ground truth,
for this analysis only. The bars are the run's (``--threshold``, ``--score``,
``--appearance``: the object-guard recipe's by default).

    python bench/coverage_funnel.py RUN/ossid-*/records.json DATA [RECORDS DATA ...]
        [--threshold 0.1] [--score -25] [--appearance 0.6]
        [--support 0.2 --grid-scores -25 -30 --grid-appearances 0.4 0.5]

With ``--grid-scores`` and ``--grid-appearances``, also the poses each pair of bars would
accept on the run's own trajectory (and ``--support``: with the support test) and their
precision.

Prints the funnel and a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
from record_pairs import add_record_pairs, record_pairs

from ossid.common import tight_box
from ossid.evaluation import box_iou, gt_boxes_masks
from ossid.online import GroundTruthStore, Labeler, Stream, TargetRecord


def best_iou(box, boxes) -> float:
    return max((box_iou(box, b) for b in boxes), default=0.0)


def target_rows(records_path: str, data: str) -> list[dict]:
    """One row per target: ``hit`` (top box IoU >= 0.5), ``posed``, ``right`` (the pose's
    box IoU >= 0.5), ``labelled``, the pose's confidence, score and appearance, and whether
    the pretrained weights detected it (the object guard)."""
    records = [TargetRecord(**d) for d in json.loads(open(records_path).read())]
    stream, gt = Stream(data), GroundTruthStore(data)
    labeler = Labeler(stream, bank=None)
    rows = []
    for r in records:
        _, boxes, _ = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
        row = {
            "hit": r.box is not None and best_iou(r.box, boxes) >= 0.5,
            "posed": r.R is not None,
            "right": False,
            "labelled": bool(r.labelled),
            "carried": bool(getattr(r, "carried", False)),
            "confidence": r.pose_confidence,
            "score": r.pose_score,
            "appearance": r.pose_appearance,
            "below": getattr(r, "pose_below", None),
            "pretrained": bool(getattr(r, "pretrained_detector", False)),
            "round": r.round,
        }
        # a label's box when there is one (a carried label's record: the carried pose's),
        # else the target's own pose's
        box = r.label_box
        if box is None and r.R is not None:
            o = stream.observation(r.scene_id, r.im_id)
            T = np.eye(4)
            T[:3, :3] = np.reshape(r.R, (3, 3))
            T[:3, 3] = np.asarray(r.t_mm) / 1000.0
            mask = labeler.visible_mask(o, r.obj_id, T)
            box = tight_box(mask) if mask.sum() >= labeler.min_px else None
        row["right"] = box is not None and best_iou(box, boxes) >= 0.5
        rows.append(row)
    labeler.close()
    return rows


def funnel(rows: list[dict], threshold: float, score: float, appearance: float) -> dict:
    """Counts of the funnel (see the module docstring)."""
    n = len(rows)

    def count(pred) -> int:
        return sum(1 for r in rows if pred(r))

    right_rejected = [r for r in rows if r["right"] and not r["labelled"]]
    out = {
        "targets": n,
        "hit": count(lambda r: r["hit"]),
        "right": count(lambda r: r["right"]),
        "right_hit": count(lambda r: r["right"] and r["hit"]),
        "right_miss": count(lambda r: r["right"] and not r["hit"]),
        "wrong_hit": count(lambda r: r["posed"] and not r["right"] and r["hit"]),
        "labelled": count(lambda r: r["labelled"]),
        "labelled_right": count(lambda r: r["labelled"] and r["right"]),
        "carried": count(lambda r: r.get("carried") and r["labelled"]),
        "carried_right": count(lambda r: r.get("carried") and r["labelled"] and r["right"]),
        "right_rejected": len(right_rejected),
        "rejected_by": {
            "confidence": sum(1 for r in right_rejected if r["confidence"] <= threshold),
            "score": sum(1 for r in right_rejected if r["score"] <= score),
            "appearance": sum(1 for r in right_rejected if r["appearance"] <= appearance),
            "appearance_only": sum(
                1
                for r in right_rejected
                if r["appearance"] <= appearance
                and r["confidence"] > threshold
                and r["score"] > score
            ),
        },
    }
    return out


def bar_grid(
    rows: list[dict], threshold: float, scores, appearances, support: float | None
) -> list[dict]:
    """Offline, on the run's own trajectory: the poses each pair of score and colour bars
    accepts (confidence above ``threshold``; with ``support``, at most that share of the
    model behind the support plane, ``pose_below``, recorded by runs made with the test),
    and how many of them are right."""
    out = []
    for s in scores:
        for a in appearances:
            ok = [
                r
                for r in rows
                if r["posed"]
                and r["confidence"] > threshold
                and r["score"] > s
                and r["appearance"] > a
                and (support is None or (r["below"] is not None and r["below"] <= support))
            ]
            right = sum(1 for r in ok if r["right"])
            out.append({"score": s, "appearance": a, "accepted": len(ok), "right": right})
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_record_pairs(ap)
    ap.add_argument("--threshold", type=float, default=0.1)
    ap.add_argument("--score", type=float, default=-25.0)
    ap.add_argument("--appearance", type=float, default=0.6)
    ap.add_argument(
        "--support", type=float, default=None, help="the support bar of --grid (runs with it)"
    )
    ap.add_argument("--grid-scores", type=float, nargs="*", default=[])
    ap.add_argument("--grid-appearances", type=float, nargs="*", default=[])
    args = ap.parse_args()
    rows = []
    for rec, data in record_pairs(ap, args):
        rows += target_rows(rec, data)
    out = funnel(rows, args.threshold, args.score, args.appearance)
    n = max(out["targets"], 1)
    for k, v in out.items():
        if isinstance(v, int):
            print(f"{k:>15}: {v:5d} ({100.0 * v / n:5.1f}% of targets)")
    print(f"right poses rejected, by bar: {out['rejected_by']}")
    if args.grid_scores and args.grid_appearances:
        out["grid"] = bar_grid(
            rows, args.threshold, args.grid_scores, args.grid_appearances, args.support
        )
        for g in out["grid"]:
            share = 100.0 * g["right"] / max(g["accepted"], 1)
            print(
                f"score > {g['score']:g}, appearance > {g['appearance']:g}: "
                f"{g['accepted']} accepted, {share:.1f}% right"
            )
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
