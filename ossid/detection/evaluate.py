"""``ossid eval-detector``: a detector's mAP@0.5 and mask mIoU on a BOP dataset."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ossid.detection.inference import ObjectDetector
from ossid.detection.weights import load_detector
from ossid.evaluation import (
    TargetResult,
    box_iou,
    coco_ap50,
    gt_boxes_masks,
    mask_iou,
    mean_ap,
    mean_mask_iou,
)
from sim.bop import BopFormatError, BopMissingFileError, model_names, open_bop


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
        d = detector.detect(obs.observation(s, i).rgb, obj_id, names[obj_id], top_k=1, mask_top=1)
        # ground truth: the visible masks of this object's instances; the best-matching one
        _, gt_boxes, gt_masks = gt_boxes_masks(gt, s, i, obj_id)
        if not gt_boxes:
            raise BopFormatError(
                Path(data_root) / split / f"{s:06d}" / "scene_gt.json",
                f"im_id {i}: test target object {obj_id} has no ground-truth instance",
            )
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
