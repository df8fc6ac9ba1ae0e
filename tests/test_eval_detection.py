"""Detection metrics against a hand-computed case and against pycocotools."""

from __future__ import annotations

import numpy as np
import pytest

from ossid.evaluation import (
    TargetResult,
    average_precision,
    box_iou,
    coco_ap50,
    mask_iou,
    mean_ap,
    mean_mask_iou,
    voc_ap,
)

GT = (10.0, 10.0, 50.0, 50.0)


def test_box_iou_hand_computed():
    assert box_iou(GT, GT) == 1.0
    assert box_iou(GT, (30.0, 10.0, 70.0, 50.0)) == pytest.approx(800 / 2400)
    assert box_iou(GT, (60.0, 60.0, 70.0, 70.0)) == 0.0


def test_map_of_a_hand_computed_toy_case():
    # object 1: three targets; detections ranked 0.9 (hit), 0.8 (miss: IoU 1/3), 0.7 (hit)
    # P/R after each: (1, 1/3), (1/2, 1/3), (2/3, 2/3): all-point AP = 1/3 * 1 + 1/3 * 2/3 = 5/9
    hit, miss = GT, (30.0, 10.0, 70.0, 50.0)
    results = [
        TargetResult(0, 1, GT, hit, 0.9),
        TargetResult(1, 1, GT, miss, 0.8),
        TargetResult(2, 1, GT, hit, 0.7),
        TargetResult(0, 2, GT, None),  # object 2: its only target got no box
    ]
    assert average_precision(results[:3]) == pytest.approx(5 / 9)
    m = mean_ap(results)
    assert m["per_object"][1] == pytest.approx(500 / 9)
    assert m["per_object"][2] == 0.0
    assert m["map50"] == pytest.approx(250 / 9)


def test_voc_ap_of_a_perfect_ranking_is_one():
    assert voc_ap(np.array([0.5, 1.0]), np.array([1.0, 1.0])) == pytest.approx(1.0)


def test_agrees_with_pycocotools_ap50():
    rng = np.random.default_rng(0)
    results = []
    for obj_id in (1, 2, 3):
        for image_id in range(30):
            x, y = rng.uniform(0, 200, 2)
            w, h = rng.uniform(20, 80, 2)
            gt = (x, y, x + w, y + h)
            if rng.random() < 0.15:
                results.append(TargetResult(image_id, obj_id, gt, None))
                continue
            jitter = rng.normal(0, [8, 8, 8, 8]) * rng.choice([0.3, 1.5])
            box = tuple(np.array(gt) + jitter)
            results.append(TargetResult(image_id, obj_id, gt, box, float(rng.random())))
    ours = mean_ap(results)["map50"]
    theirs = coco_ap50(results)
    # COCO interpolates precision on 101 recall points, VOC all-point is exact: close, not equal
    assert abs(ours - theirs) < 1.5, (ours, theirs)
    assert 10 < ours < 95  # a non-trivial case


def test_mask_iou_and_mean():
    a = np.zeros((10, 10), bool)
    a[:5] = True
    b = np.zeros((10, 10), bool)
    b[:, :5] = True
    assert mask_iou(a, b) == pytest.approx(25 / 75)
    results = [TargetResult(0, 1, GT, GT, 0.5, 0.5), TargetResult(1, 1, GT, None)]
    assert mean_mask_iou(results) == pytest.approx(25.0)
