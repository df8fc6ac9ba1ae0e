"""How well the colour agreement (``ossid.pose.confidence``, appearance) separates right
pseudo-labels from wrong ones: for the labels of finished runs (``records.json`` of an ossid
variant), the pose's colour agreement recomputed from the recorded pose, the frame and the
object's coloured surface sample (never ground truth), against the label's correctness
(box IoU >= 0.5 with a visible box of the object: ground truth, for this analysis only).
Analysis only; the bar a recipe uses is chosen from its output on development streams.

    python bench/appearance_labels.py RUN_DIR/records.json DATA [RUN_DIR/records.json DATA ...]
        [--tols 0.05,0.08,0.12] [--bars 0.3,0.4,0.5,0.6,0.7] [--every-pose] [--dump F]

Prints, per hue tolerance (``hue_tol``), the labels kept and their precision at each appearance bar,
and the ROC area (right against wrong labels); a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace

import numpy as np
from record_pairs import add_record_pairs, record_pairs

from ossid.common import tight_box
from ossid.evaluation import box_iou, gt_boxes_masks
from ossid.online import GroundTruthStore, Labeler, Stream, TargetRecord
from ossid.pose import ConfidenceConfig, FrameContext, ObjectCache, depth_agreement


def roc_auc(pos: np.ndarray, neg: np.ndarray) -> float:
    """P(a right label's value > a wrong one's), ties counted half."""
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    gt = (pos[:, None] > neg[None, :]).mean()
    eq = (pos[:, None] == neg[None, :]).mean()
    return float(gt + 0.5 * eq)


def label_rows(
    records_path: str, data: str, tols: list[float], every_pose: bool = False
) -> list[dict]:
    """One row per label (``every_pose``: per posed target, with the label its pose would
    give): correctness, confidence, score, whether the run labelled it, and appearance per
    tolerance."""
    records = [TargetRecord(**d) for d in json.loads(open(records_path).read())]
    stream, gt = Stream(data), GroundTruthStore(data)
    labeler = Labeler(stream, bank=None) if every_pose else None
    objects = ObjectCache.for_dataset(data)
    cfgs = [replace(ConfidenceConfig(), hue_tol=t) for t in tols]
    rows, ctx_key, ctx = [], None, None
    for r in records:
        if r.R is None or not (r.labelled or every_pose):
            continue
        o = stream.observation(r.scene_id, r.im_id)
        T = np.eye(4)
        T[:3, :3] = np.reshape(r.R, (3, 3))
        T[:3, 3] = np.asarray(r.t_mm) / 1000.0
        box = r.label_box
        if box is None:
            mask = labeler.visible_mask(o, r.obj_id, T)
            if mask.sum() < labeler.min_px:
                continue
            box = tight_box(mask)
        _, boxes, _ = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
        ok = bool(boxes) and max(box_iou(box, b) for b in boxes) >= 0.5
        if ctx_key != (r.scene_id, r.im_id):
            ctx, ctx_key = FrameContext.from_observation(o), (r.scene_id, r.im_id)
        obj = objects.get(r.obj_id)
        app = [depth_agreement(T, obj, ctx, c).appearance() for c in cfgs]
        rows.append(
            {
                "ok": ok,
                "labelled": r.labelled,
                "frame": r.frame,
                "obj_id": r.obj_id,
                "confidence": r.pose_confidence,
                "score": r.pose_score,
                "appearance": app,
            }
        )
    if labeler is not None:
        labeler.close()
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_record_pairs(ap)
    ap.add_argument("--tols", default="0.05,0.08,0.12")
    ap.add_argument("--bars", default="0.3,0.4,0.5,0.6,0.7,0.8")
    ap.add_argument(
        "--every-pose", action="store_true", help="every posed target, not only the labels"
    )
    ap.add_argument("--dump", help="write the rows to this JSON file")
    args = ap.parse_args()
    tols = [float(v) for v in args.tols.split(",")]
    bars = [float(v) for v in args.bars.split(",")]
    rows = []
    for rec, data in record_pairs(ap, args):
        rows += label_rows(rec, data, tols, args.every_pose)
    if args.dump:
        with open(args.dump, "w") as f:
            json.dump(rows, f)
    ok = np.array([r["ok"] for r in rows], bool)
    n, n_ok = len(rows), int(ok.sum())
    print(f"{n} labels, {n_ok} right ({100.0 * n_ok / max(n, 1):.1f}%)")
    out = {"labels": n, "right": n_ok, "tols": {}}
    conf = np.array([r["confidence"] for r in rows])
    score = np.array([r["score"] for r in rows])
    out["auc_confidence"] = roc_auc(conf[ok], conf[~ok])
    out["auc_score"] = roc_auc(score[ok], score[~ok])
    print(f"ROC area: confidence {out['auc_confidence']:.3f}, score {out['auc_score']:.3f}")
    for j, tol in enumerate(tols):
        a = np.array([r["appearance"][j] for r in rows])
        auc = roc_auc(a[ok], a[~ok])
        entry = {"auc": auc, "bars": {}}
        print(f"hue_tol {tol}: ROC area {auc:.3f}")
        for bar in bars:
            keep = a > bar
            k = int(keep.sum())
            prec = 100.0 * ok[keep].sum() / k if k else float("nan")
            entry["bars"][str(bar)] = {"labels": k, "precision": prec}
            print(f"  appearance > {bar}: {k} labels ({100.0 * k / max(n, 1):.0f}%), {prec:.1f}%")
        out["tols"][str(tol)] = entry
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
