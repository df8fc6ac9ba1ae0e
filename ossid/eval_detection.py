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

from dataclasses import dataclass

import numpy as np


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
    from ossid.masks import tight_box

    inst = [g for g in gt.instances(scene_id, im_id) if g.obj_id == obj_id]
    masks = [gt.mask_visib(scene_id, im_id, g.gt_index) for g in inst]
    boxes = [tight_box(m) or [0.0, 0.0, 0.0, 0.0] for m in masks]
    return inst, boxes, masks


def coco_ap50(results: list[TargetResult]) -> float:
    """COCO AP at IoU 0.5 (percent) via pycocotools: a cross-check of :func:`mean_ap` (it
    interpolates on 101 recall points, so it differs from VOC all-point by a little)."""
    import contextlib
    import io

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


def evaluate_detector(
    data_root,
    weights,
    n_templates: int = 10,
    split: str = "test",
    template_cfg=None,
    max_images: int | None = None,
    progress=None,
) -> dict:
    """Runs a detector over a BOP dataset's targets and scores it.

    For every (image, object) target (``test_targets_bop19.json``, or every annotated object
    with a visible mask when the split has no targets file), the object's ``n_templates``
    templates spread over the view sphere are matched, the top-1 box and its mask are kept.
    The method sees only the image and the templates; ground truth is read by the scorer only.
    Returns ``{"map50", "miou", "coco_ap50", "per_object", "targets", "detections"}``.
    """

    from ossid.detector_infer import ObjectDetector
    from ossid.detector_train import load_detector
    from sim.bop_reader import BopMissingFileError, model_names, open_bop

    det = load_detector(weights)
    detector = ObjectDetector(det.model, n_templates, template_cfg, scale=det.scale)
    obs, gt = open_bop(data_root, split)
    names = model_names(data_root)
    try:
        targets = [(t.scene_id, t.im_id, t.obj_id) for t in obs.targets()]
    except BopMissingFileError:
        targets = sorted(
            {
                (s, i, g.obj_id)
                for s in obs.scene_ids()
                for i in obs.image_ids(s)
                for g in gt.instances(s, i)
                if (g.px_count_visib or 0) > 0
            }
        )
    if max_images is not None:
        keep = sorted({(s, i) for s, i, _ in targets})[:max_images]
        targets = [t for t in targets if (t[0], t[1]) in set(keep)]
    results, detections = [], []
    image_ids = {}
    for n, (s, i, obj_id) in enumerate(targets):
        if obj_id not in names:
            raise ValueError(f"{data_root}: object {obj_id} has no name in models_names.json")
        d = detector.detect(obs.observation(s, i).rgb, obj_id, names[obj_id], top_k=1)
        # ground truth: the visible masks of this object's instances; the best-matching one
        _, gt_boxes, gt_masks = gt_boxes_masks(gt, s, i, obj_id)
        image_id = image_ids.setdefault((s, i), len(image_ids))
        if len(d.boxes) == 0:
            results.append(TargetResult(image_id, obj_id, tuple(gt_boxes[0]), None))
            continue
        box = tuple(float(v) for v in d.boxes[0])
        k = int(np.argmax([box_iou(box, b) for b in gt_boxes]))
        pred_mask = d.masks[0].numpy()
        results.append(
            TargetResult(
                image_id,
                obj_id,
                tuple(gt_boxes[k]),
                box,
                float(d.scores[0]),
                mask_iou(pred_mask, gt_masks[k]),
            )
        )
        x0, y0, x1, y1 = box
        detections.append(
            {
                "image_id": image_id,
                "scene_id": s,
                "im_id": i,
                "category_id": obj_id,
                "bbox": [x0, y0, x1 - x0, y1 - y0],
                "score": float(d.scores[0]),
            }
        )
        if progress:
            progress(n + 1, len(targets))
    m = mean_ap(results)
    return {
        "map50": m["map50"],
        "miou": mean_mask_iou(results),
        "coco_ap50": coco_ap50(results),
        "per_object": m["per_object"],
        "targets": len(results),
        "templates": n_templates,
        "detections": detections,
    }
