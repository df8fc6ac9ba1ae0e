"""Pseudo-label precision by pose source: full-frame (warm-up) against detector-crop labels,
at several confidence bars, from a run's ``VARIANT/state.pt`` scored against the dataset's
ground truth (box IoU >= 0.5 with a visible box of the object). Analysis only.

    python bench/label_sources.py runs/bench21_all/ossid/state.pt data/bench7000 [--warmup 128]

Prints a table and a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import sys

import torch

from ossid.evaluation import box_iou, gt_boxes_masks
from ossid.online import GroundTruthStore, TargetRecord

BARS = (0.5, 0.55, 0.6, 0.65, 0.7)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("state")
    ap.add_argument("data")
    ap.add_argument("--split", default="test")
    ap.add_argument("--warmup", type=int, default=128, help="targets posed on the full frame")
    args = ap.parse_args()
    state = torch.load(args.state, weights_only=True)["state"]
    gt = GroundTruthStore(args.data, args.split)
    rows = {"full_frame": [], "crop": []}
    for d in state["records"]:
        r = TargetRecord(**d)
        if not r.labelled:
            continue
        _, boxes, _ = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
        ok = bool(boxes) and max(box_iou(r.label_box, b) for b in boxes) >= 0.5
        rows["full_frame" if r.frame < args.warmup else "crop"].append((r.pose_confidence, ok))
    out = {}
    for source, labs in rows.items():
        out[source] = {}
        for bar in BARS:
            kept = [ok for c, ok in labs if c > bar]
            prec = 100.0 * sum(kept) / len(kept) if kept else None
            out[source][str(bar)] = {"labels": len(kept), "precision": prec}
            shown = f"{prec:.1f}%" if prec is not None else "-"
            print(f"{source:10s} confidence > {bar}: {len(kept)} labels, {shown}")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
