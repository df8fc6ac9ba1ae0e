"""Detection AP with false positives counted (the inventory and library settings): known answers,
and pycocotools as the independent implementation. (pycocotools' COCOeval replaces an
annotation's ``ignore`` by its ``iscrowd``, whose IoU differs, so the rule for barely visible
instances is checked by a known answer instead.)"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass

import numpy as np
import pytest

from ossid.common import rle
from ossid.online import DetectionPart, TargetRecord
from ossid.run import detection_units, weighted_map
from ossid.run.metrics import detection_metrics

H, W = 40, 60


@dataclass
class Inst:
    obj_id: int
    gt_index: int
    visib_fract: float


class FakeGT:
    """Ground truth of rectangles: {(scene, im): [(obj_id, visib_fract, (x0, y0, x1, y1))]}."""

    def __init__(self, table):
        self.table = table

    def instances(self, s, i):
        return [Inst(o, k, v) for k, (o, v, _) in enumerate(self.table.get((s, i), []))]

    def mask_visib(self, s, i, k):
        x0, y0, x1, y1 = self.table[(s, i)][k][2]
        m = np.zeros((H, W), bool)
        m[y0:y1, x0:x1] = True
        return m


def Rec(scene_id, im_id, obj_id, box, score=0.0, mask_rle=None) -> TargetRecord:
    """A recorded detection (the loop's record with its detection part only)."""
    return TargetRecord(0, scene_id, im_id, obj_id, DetectionPart(box, score, mask_rle))


def test_a_box_on_an_absent_object_counts_against_the_variant():
    gt = FakeGT({(0, 0): [(1, 0.9, (10, 10, 30, 30))], (0, 2): [(1, 0.8, (5, 5, 25, 25))]})
    recs = [
        Rec(0, 0, 1, [10, 10, 30, 30], 0.9),  # TP
        Rec(0, 1, 1, [0, 0, 20, 20], 0.8),  # object 1 absent from image 1: FP
        Rec(0, 2, 1, [5, 5, 25, 25], 0.7),  # TP
    ]
    listed = detection_units(recs, gt)
    assert weighted_map(listed, {0: 1.0}) == pytest.approx(100.0)  # the absent one unseen
    u = detection_units(recs, gt, false_positives=True)
    assert u.n_gt.tolist() == [1, 0, 1] and u.tp.tolist() == [True, False, True]
    # precision 1, 1/2, 2/3 at recall 1/2, 1/2, 1: the envelope is 1 up to recall 0.5 (51 of
    # COCO's 101 points) and 2/3 above (50 points)
    assert weighted_map(u, {0: 1.0}) == pytest.approx(100 * (51 + 50 * 2 / 3) / 101)
    assert detection_metrics(recs, gt, false_positives=True)["map50"] == pytest.approx(
        100 * (51 + 50 * 2 / 3) / 101
    )


def test_a_box_on_a_barely_visible_instance_is_ignored_not_false():
    gt = FakeGT({(0, 0): [(1, 0.05, (10, 10, 30, 30))], (0, 1): [(1, 0.9, (0, 0, 20, 20))]})
    recs = [Rec(0, 0, 1, [10, 10, 30, 30], 0.9), Rec(0, 1, 1, [0, 0, 20, 20], 0.5)]
    u = detection_units(recs, gt, false_positives=True)
    assert len(u.scene) == 1 and weighted_map(u, {0: 1.0}) == pytest.approx(100.0)
    # a miss of a present object still counts its ground truth
    u = detection_units([Rec(0, 1, 1, None)], gt, false_positives=True)
    assert u.n_gt.tolist() == [1] and weighted_map(u, {0: 1.0}) == 0.0


def test_mask_iou_is_averaged_over_present_objects_only():
    gt = FakeGT({(0, 0): [(1, 0.9, (10, 10, 30, 30))]})
    m = np.zeros((H, W), np.uint8)
    m[10:30, 10:20] = 1  # half the object
    recs = [Rec(0, 0, 1, [10, 10, 30, 30], 0.9, rle(m)), Rec(0, 0, 2, [0, 0, 5, 5], 0.3, rle(m))]
    assert detection_metrics(recs, gt, false_positives=True)["miou"] == pytest.approx(50.0)


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5])
def test_coco_fp_ap_agrees_with_pycocotools(seed):
    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    rng = np.random.default_rng(seed)
    table, recs = {}, []
    for im in range(12):
        objs = rng.choice([1, 2, 3, 4], int(rng.integers(0, 4)), replace=False)
        rows = []
        for o in objs:
            x0, y0 = (int(v) for v in rng.integers(0, 30, 2))
            w, h = (int(v) for v in rng.integers(8, 25, 2))
            vis = float(rng.choice([0.5, 0.9]))
            rows.append((int(o), vis, (x0, y0, min(x0 + w, W), min(y0 + h, H))))
        table[(0, im)] = rows
        for o in [1, 2, 3, 4]:  # every object queried in every image (the inventory setting)
            if rng.random() < 0.15:
                recs.append(Rec(0, im, o, None))
                continue
            mine = [r for r in rows if r[0] == o]
            if mine and rng.random() < 0.7:  # near its instance, sometimes off
                x0, y0, x1, y1 = mine[0][2]
                d = int(rng.integers(-6, 7))
                box = [x0 + d, y0, x1 + d, y1]
            else:
                x0, y0 = (int(v) for v in rng.integers(0, 30, 2))
                box = [x0, y0, x0 + 15, y0 + 12]
            recs.append(Rec(0, im, o, box, float(rng.random())))
    gt = FakeGT(table)
    ours = weighted_map(detection_units(recs, gt, false_positives=True), {0: 1.0})

    coco_gt = {"images": [{"id": im} for im in range(12)], "annotations": [], "categories": []}
    coco_gt["categories"] = [{"id": c} for c in [1, 2, 3, 4]]
    for (_, im), rows in table.items():
        for o, _vis, (x0, y0, x1, y1) in rows:
            coco_gt["annotations"].append(
                {
                    "id": len(coco_gt["annotations"]) + 1,
                    "image_id": im,
                    "category_id": o,
                    "bbox": [x0, y0, x1 - x0, y1 - y0],
                    "area": (x1 - x0) * (y1 - y0),
                    "iscrowd": 0,
                }
            )
    dets = [
        {
            "image_id": r.im_id,
            "category_id": r.obj_id,
            "bbox": [
                r.detection.box[0],
                r.detection.box[1],
                r.detection.box[2] - r.detection.box[0],
                r.detection.box[3] - r.detection.box[1],
            ],
            "score": r.detection.score,
        }
        for r in recs
        if r.detection.box is not None
    ]
    with contextlib.redirect_stdout(io.StringIO()):
        c = COCO()
        c.dataset = coco_gt
        c.createIndex()
        ev = COCOeval(c, c.loadRes(dets), "bbox")
        ev.params.iouThrs = np.array([0.5])
        ev.params.areaRng, ev.params.areaRngLbl = [[0, 1e10]], ["all"]
        ev.evaluate()
        ev.accumulate()
    prec = ev.eval["precision"][0, :, :, 0, -1]  # (recall points, category)
    theirs = [prec[:, k].mean() for k in range(prec.shape[1]) if (prec[:, k] > -1).all()]
    assert ours == pytest.approx(100.0 * float(np.mean(theirs)), abs=1e-6)


def test_presence_rows_split_labels_by_what_the_frame_shows():
    from ossid.analysis import presence_table, query_rows

    gt = FakeGT({(0, 0): [(1, 0.9, (10, 10, 30, 30)), (2, 0.05, (40, 5, 50, 15))]})
    recs = [
        {"scene_id": 0, "im_id": 0, "obj_id": 1, "box": [10, 10, 30, 30], "score": 0.9,
         "labelled": True, "carried": False, "label_box": [10, 10, 30, 30]},
        {"scene_id": 0, "im_id": 0, "obj_id": 2, "box": [40, 5, 50, 15], "score": 0.4,
         "labelled": False, "carried": False, "label_box": None},
        {"scene_id": 0, "im_id": 0, "obj_id": 3, "box": [0, 0, 9, 9], "score": 0.6,
         "labelled": True, "carried": True, "label_box": [0, 0, 9, 9]},
    ]  # fmt: skip
    t = presence_table(query_rows(recs, gt))
    assert [t[p]["queries"] for p in ("shown", "faint", "absent")] == [1, 1, 1]
    assert t["shown"]["own_right"] == 1 and t["shown"]["hits"] == 1
    assert t["absent"]["carried_labels"] == 1 and t["absent"]["carried_right"] == 0
    assert t["absent"]["mean_score"] == pytest.approx(0.6)
    assert t["label_precision"] == pytest.approx(50.0)
