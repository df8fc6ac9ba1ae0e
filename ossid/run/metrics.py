"""Scoring an online run against the simulation's ground truth (after the loop, never in it).

Detection: mAP@0.5 and mask mIoU of the recorded top-1 detections (the ones made before any
finetune that included their frame). Pose: BOP AR of the recorded poses. Labels: per finetune
round, how many were accepted and their precision (label box IoU >= 0.5 with the visible box
of the best-matching instance). Pose error against score for every recorded pose.
"""

from __future__ import annotations

import numpy as np

from ossid.common import unrle
from ossid.evaluation import (
    VISIB_GT_MIN,
    TargetResult,
    box_iou,
    gt_boxes_masks,
    mask_iou,
    mean_ap,
    mean_mask_iou,
    mssd,
    symmetry_transforms,
)
from ossid.run.units import detection_units, unit_aps


def detection_metrics(records, gt, false_positives: bool = False) -> dict:
    """``map50``, ``miou`` (percent) and the per-object AP of recorded detections. With
    ``false_positives`` (the inventory and library settings): AP@0.5 with every query's box
    counted, an absent object's as a false positive, COCO-interpolated
    (:func:`ossid.run.units.detection_units`), and mIoU over the queries of
    objects visible at least :data:`ossid.evaluation.VISIB_GT_MIN`."""
    if false_positives:
        return _detection_metrics_fp(records, gt)
    results, image_ids = [], {}
    for r in records:
        _, boxes, masks = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
        if not boxes:
            continue
        image_id = image_ids.setdefault((r.scene_id, r.im_id), len(image_ids))
        d = r.detection
        if d.box is None:
            results.append(TargetResult(image_id, r.obj_id, tuple(boxes[0]), None))
            continue
        k = int(np.argmax([box_iou(d.box, b) for b in boxes]))
        m_iou = mask_iou(unrle(d.mask_rle), masks[k]) if d.mask_rle else 0.0
        results.append(
            TargetResult(image_id, r.obj_id, tuple(boxes[k]), tuple(d.box), d.score, m_iou)
        )
    m = mean_ap(results)
    return {"map50": m["map50"], "miou": mean_mask_iou(results), "per_object": m["per_object"]}


def _detection_metrics_fp(records, gt) -> dict:
    units = detection_units(records, gt, false_positives=True)
    aps = unit_aps(units, {int(sc): 1.0 for sc in set(units.scene.tolist())})
    ious = []
    for r in records:
        inst, boxes, masks = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
        seen = [
            k
            for k, g in enumerate(inst)
            if (g.visib_fract is None or g.visib_fract >= VISIB_GT_MIN)
            and boxes[k][2] > boxes[k][0]
        ]
        if not seen:
            continue
        d = r.detection
        if d.box is None or not d.mask_rle:
            ious.append(0.0)
            continue
        k = max(seen, key=lambda j: box_iou(d.box, boxes[j]))
        ious.append(mask_iou(unrle(d.mask_rle), masks[k]))
    return {
        "map50": 100.0 * float(np.mean(list(aps.values()))) if aps else float("nan"),
        "miou": 100.0 * float(np.mean(ious)) if ious else float("nan"),
        "per_object": {o: 100.0 * a for o, a in aps.items()},
    }


def label_precision(records, gt, round_log) -> list[dict]:
    """Per finetune round: labels accepted since the previous round and their precision."""
    bounds = [r.get("after_target", -1) for r in round_log]
    rows, start = [], 0
    for rnd, end in enumerate(bounds + [len(records) - 1]):
        span = [r for r in records[start : end + 1] if r.labelled]
        ok = 0
        for r in span:
            _, boxes, _ = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
            ok += bool(boxes) and max(box_iou(r.label_box, b) for b in boxes) >= 0.5
        if span or rnd < len(bounds):
            rows.append(
                {
                    "round": rnd + 1,
                    "targets": [start, end],
                    "labels": len(span),
                    "precision": 100.0 * ok / len(span) if span else float("nan"),
                    "trained": rnd < len(bounds),
                }
            )
        start = end + 1
    return rows


def pose_error_vs_score(records, gt, models) -> list[dict]:
    """(score, MSSD / diameter) of each recorded pose against the nearest instance."""
    out, syms = [], {}
    for r in records:
        if r.pose.R is None:
            continue
        inst = [g for g in gt.instances(r.scene_id, r.im_id) if g.obj_id == r.obj_id]
        if not inst:
            continue
        m = models[r.obj_id]
        if r.obj_id not in syms:
            syms[r.obj_id] = symmetry_transforms(m.info)
        pts = m.vertices_mm[:: max(1, len(m.vertices_mm) // 500)]
        R, t = np.reshape(r.pose.R, (3, 3)), np.asarray(r.pose.t_mm)
        g = min(inst, key=lambda g: np.linalg.norm(g.t_mm - t))
        e = mssd(R, t, g.R, g.t_mm, pts, syms[r.obj_id]) / float(m.info["diameter"])
        out.append(
            {
                "score": r.pose.score,
                "confidence": r.pose.confidence,
                "mssd_frac": e,
                "frame": r.frame,
            }
        )
    return out


def timing(records, n_frames: int) -> dict:
    """Milliseconds per frame of each stage (finetune charged to the frame that ran it)."""
    tot = {
        k: 1000.0 * sum(getattr(r.timing, k) for r in records) / max(n_frames, 1)
        for k in ("detector", "pose", "finetune")
    }
    tot["total"] = sum(tot.values())
    return tot


def presence_decisions(records, gt) -> dict:
    """The presence stage's decisions (``adapt.presence``) against the ground truth: per
    decision (searched, absent: skipped, explored), how many queries were of an object the
    frame shows (visible at least :data:`ossid.evaluation.VISIB_GT_MIN`), barely shows, or
    does not show. A skip of a shown object is a wrong skip. Empty when nothing was judged."""
    out: dict[str, dict[str, int]] = {}
    for r in records:
        if r.presence is None:
            continue
        inst, boxes, _ = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
        seen = [g for g, b in zip(inst, boxes) if b[2] > b[0]]
        shown = any(g.visib_fract is None or g.visib_fract >= VISIB_GT_MIN for g in seen)
        cls = "shown" if shown else "faint" if seen else "absent"
        row = out.setdefault(r.presence, {"shown": 0, "faint": 0, "absent": 0})
        row[cls] += 1
    return out
