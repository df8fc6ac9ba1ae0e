"""How well the support-plane test (``ossid.pose.support``: the share of the posed model behind
the frame's largest depth plane, inside the table) separates right pseudo-labels from wrong
ones: for the labels of finished runs (``records.json`` of an ossid variant), the share
recomputed from the recorded pose, the frame's depth and the object's surface sample (never
ground truth), against the label's correctness (box IoU >= 0.5 with a visible box of the
object: ground truth, for this analysis only). Analysis only; the bar a recipe uses is
chosen from its output on development streams.

    python bench/support_replay.py RUN_DIR/records.json DATA [RECORDS DATA ...]
        [--bars 0.05,0.1,0.2,0.3] [--margins 0.005,0.01,0.02]

Prints, per margin, the labels kept and their precision at each bar (a label is kept when
its share is at most the bar), and the wrong labels' objects it catches; a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
from record_pairs import add_record_pairs, record_pairs

from ossid.evaluation import box_iou, gt_boxes_masks
from ossid.online import GroundTruthStore, LoopPose, Stream, TargetRecord
from ossid.pose import ObjectCache


def label_rows(records_path: str, data: str, margins: list[float]) -> list[dict]:
    """One row per label of a run: correctness, the stream (``records_path``), frame,
    object, and the share behind the support plane per margin."""
    records = [TargetRecord(**d) for d in json.loads(open(records_path).read())]
    stream, gt = Stream(data), GroundTruthStore(data)
    # the loop's own test: the frame's plane fitted once, as the loop fits it
    support = LoopPose(None, ObjectCache.for_dataset(data))
    rows = []
    for r in records:
        if r.R is None or not r.labelled or r.label_box is None:
            continue
        o = stream.observation(r.scene_id, r.im_id)
        T = np.eye(4)
        T[:3, :3] = np.reshape(r.R, (3, 3))
        T[:3, 3] = np.asarray(r.t_mm) / 1000.0
        _, boxes, _ = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
        ok = bool(boxes) and max(box_iou(r.label_box, b) for b in boxes) >= 0.5
        below = [support.support_below(o, r.obj_id, T, m) for m in margins]
        rows.append(
            {
                "ok": ok,
                "stream": records_path,
                "frame": r.frame,
                "obj_id": r.obj_id,
                "plane": support.plane is not None,
                "below": below,
            }
        )
    return rows


def summary(rows: list[dict], margins: list[float], bars: list[float]) -> dict:
    """Labels kept and precision per margin and bar; the right labels a bar drops."""
    ok = np.array([r["ok"] for r in rows], bool)
    out = {"labels": len(rows), "right": int(ok.sum()), "margins": {}}
    for j, margin in enumerate(margins):
        below = np.array([r["below"][j] for r in rows])
        entry = {}
        for bar in bars:
            keep = below <= bar
            k = int(keep.sum())
            entry[str(bar)] = {
                "labels": k,
                "precision": 100.0 * ok[keep].sum() / k if k else float("nan"),
                "right_dropped": int((ok & ~keep).sum()),
                "wrong_dropped": int((~ok & ~keep).sum()),
            }
        out["margins"][str(margin)] = entry
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_record_pairs(ap)
    ap.add_argument("--bars", default="0.05,0.1,0.2,0.3,0.5")
    ap.add_argument("--margins", default="0.005,0.01,0.02")
    args = ap.parse_args()
    margins = [float(v) for v in args.margins.split(",")]
    bars = [float(v) for v in args.bars.split(",")]
    rows = []
    for rec, data in record_pairs(ap, args):
        rows += label_rows(rec, data, margins)
    out = summary(rows, margins, bars)
    n = max(out["labels"], 1)
    print(f"{out['labels']} labels, {out['right']} right ({100.0 * out['right'] / n:.1f}%)")
    print(f"frames with a support plane: {sum(r['plane'] for r in rows)} of {len(rows)} labels")
    for margin, entry in out["margins"].items():
        print(f"margin {margin} m:")
        for bar, e in entry.items():
            print(
                f"  share behind <= {bar}: {e['labels']} labels at {e['precision']:.1f}%"
                f" (drops {e['wrong_dropped']} wrong, {e['right_dropped']} right)"
            )
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
