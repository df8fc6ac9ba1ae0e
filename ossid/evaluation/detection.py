"""Detection metrics as OSSID reports them, and a COCO export to cross-check them.

* mAP@0.5: per object, the detections (one top-1 box per (image, object) target, as OSSID
  evaluates) ranked by score; a detection is a true positive when its IoU with that target's
  ground-truth box (the tight box of the *visible* mask) is >= 0.5; AP is the area under the
  precision-recall curve with VOC all-point interpolation; mAP is the mean over objects.
* mIoU: mean IoU of the predicted mask with the ground-truth visible mask over the targets.

Boxes are ``[x0, y0, x1, y1]`` in pixels (exclusive right/bottom edges: a box of width ``w``
starting at ``x`` is ``[x, ., x + w, .]``, the COCO ``[x, y, w, h]`` convention converted).
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass

import numpy as np

from ossid.common import tight_box


@dataclass(frozen=True)
class TargetResult:
    """One (image, object) target: its ground truth and the top-1 detection (None: no box)."""

    image_id: int
    obj_id: int
    gt_box: tuple[float, float, float, float]
    box: tuple[float, float, float, float] | None
    score: float = 0.0
    mask_iou: float | None = None


def box_iou(a, b) -> float:
    ax0, ay0, ax1, ay1 = a
    bx0, by0, bx1, by1 = b
    iw = max(0.0, min(ax1, bx1) - max(ax0, bx0))
    ih = max(0.0, min(ay1, by1) - max(ay0, by0))
    inter = iw * ih
    union = (ax1 - ax0) * (ay1 - ay0) + (bx1 - bx0) * (by1 - by0) - inter
    return inter / union if union > 0 else 0.0


def voc_ap(recall: np.ndarray, precision: np.ndarray) -> float:
    """VOC all-point interpolated AP: area under the precision envelope."""
    r = np.concatenate([[0.0], recall, [1.0]])
    p = np.concatenate([[0.0], precision, [0.0]])
    for i in range(len(p) - 2, -1, -1):
        p[i] = max(p[i], p[i + 1])
    steps = np.nonzero(r[1:] != r[:-1])[0]
    return float(np.sum((r[steps + 1] - r[steps]) * p[steps + 1]))


def average_precision(results: list[TargetResult], iou_threshold: float = 0.5) -> float:
    """AP of one object's targets (each target has one ground truth and <= 1 detection)."""
    n_gt = len(results)
    dets = sorted((r for r in results if r.box is not None), key=lambda r: -r.score)
    if n_gt == 0:
        return float("nan")
    tp = np.array([box_iou(r.box, r.gt_box) >= iou_threshold for r in dets], float)
    if len(tp) == 0:
        return 0.0
    ctp, cfp = np.cumsum(tp), np.cumsum(1 - tp)
    return voc_ap(ctp / n_gt, ctp / np.maximum(ctp + cfp, 1e-12))


def mean_ap(results: list[TargetResult], iou_threshold: float = 0.5) -> dict:
    """``{"map50": percent, "per_object": {obj_id: percent}}`` over the objects present."""
    per = {}
    for obj_id in sorted({r.obj_id for r in results}):
        per[obj_id] = 100.0 * average_precision(
            [r for r in results if r.obj_id == obj_id], iou_threshold
        )
    return {"map50": float(np.mean(list(per.values()))) if per else float("nan"), "per_object": per}


def mean_mask_iou(results: list[TargetResult]) -> float:
    """Mean mask IoU in percent (a target with no detection counts as 0)."""
    vals = [r.mask_iou if (r.box is not None and r.mask_iou is not None) else 0.0 for r in results]
    return 100.0 * float(np.mean(vals)) if vals else float("nan")


def mask_iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 0.0


def to_coco(results: list[TargetResult]) -> tuple[dict, list[dict]]:
    """(COCO ground truth dict, COCO detection list) of the targets, for pycocotools."""
    images = sorted({r.image_id for r in results})
    gt = {
        "images": [{"id": i} for i in images],
        "categories": [{"id": c} for c in sorted({r.obj_id for r in results})],
        "annotations": [],
    }
    dets = []
    for k, r in enumerate(results):
        x0, y0, x1, y1 = r.gt_box
        gt["annotations"].append(
            {
                "id": k + 1,
                "image_id": r.image_id,
                "category_id": r.obj_id,
                "bbox": [x0, y0, x1 - x0, y1 - y0],
                "area": (x1 - x0) * (y1 - y0),
                "iscrowd": 0,
            }
        )
        if r.box is not None:
            x0, y0, x1, y1 = r.box
            dets.append(
                {
                    "image_id": r.image_id,
                    "category_id": r.obj_id,
                    "bbox": [x0, y0, x1 - x0, y1 - y0],
                    "score": r.score,
                }
            )
    return gt, dets


def gt_boxes_masks(gt, scene_id: int, im_id: int, obj_id: int):
    """(instances, visible boxes [x0, y0, x1, y1], visible masks) of an object in one image;
    an instance with an empty mask gets the box [0, 0, 0, 0]."""

    inst = [g for g in gt.instances(scene_id, im_id) if g.obj_id == obj_id]
    masks = [gt.mask_visib(scene_id, im_id, g.gt_index) for g in inst]
    boxes = [tight_box(m) or [0.0, 0.0, 0.0, 0.0] for m in masks]
    return inst, boxes, masks


def coco_ap50(results: list[TargetResult]) -> float:
    """COCO AP at IoU 0.5 (percent) via pycocotools: a cross-check of :func:`mean_ap` (it
    interpolates on 101 recall points, so it differs from VOC all-point by a little)."""

    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    gt_dict, dets = to_coco(results)
    if not dets:
        return 0.0
    with contextlib.redirect_stdout(io.StringIO()):  # pycocotools prints its progress
        gt = COCO()
        gt.dataset = gt_dict
        gt.createIndex()
        ev = COCOeval(gt, gt.loadRes(dets), "bbox")
        ev.params.iouThrs = np.array([0.5])
        ev.params.maxDets = [1, 10, 100]
        ev.params.areaRng = [[0, 1e10]]
        ev.params.areaRngLbl = ["all"]
        ev.evaluate()
        ev.accumulate()
    precision = ev.eval["precision"][0, :, :, 0, -1]  # (recall, class)
    valid = precision > -1
    per_class = [
        precision[:, c][valid[:, c]].mean() if valid[:, c].any() else 0.0
        for c in range(precision.shape[1])
    ]
    return 100.0 * float(np.mean(per_class))
