"""The demo's figures: the online learning curve (prefix mAP@0.5 over frames seen, its band
over streams) on hand-made records with known answers, and both figures written."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from ossid.figures.before_after import (
    BeforeAfter,
    FrameBox,
    display_name,
    frame_boxes,
    plot_before_after,
)
from ossid.figures.learning_curve import (
    frame_grid,
    frame_order,
    online_map,
    plot_learning_curve,
    runs_learning_curve,
    stream_band,
)
from ossid.online import TargetRecord
from ossid.run.metrics import detection_metrics

H, W = 40, 60
# each object's ground-truth box in every frame (x0, y0, x1, y1), exclusive right/bottom
GT_BOX = {1: (2.0, 3.0, 12.0, 13.0), 2: (30.0, 10.0, 50.0, 30.0)}
WRONG = (40.0, 0.0, 60.0, 5.0)  # IoU 0 with both


class FakeTruth:
    """A ground-truth store (``instances``, ``mask_visib``) of ``n_frames`` images of scene
    0, each with one instance of every object of ``objs`` at its :data:`GT_BOX`."""

    def __init__(self, n_frames: int, objs=(1,)):
        self.n_frames, self.objs = n_frames, tuple(objs)
        self.reads = 0

    def instances(self, scene_id, im_id):
        if scene_id != 0 or not 0 <= im_id < self.n_frames:
            return []
        return [SimpleNamespace(obj_id=o, gt_index=k) for k, o in enumerate(self.objs)]

    def mask_visib(self, scene_id, im_id, gt_index):
        self.reads += 1
        x0, y0, x1, y1 = (int(v) for v in GT_BOX[self.objs[gt_index]])
        m = np.zeros((H, W), bool)
        m[y0:y1, x0:x1] = True
        return m


def rec(im_id: int, obj_id: int, box, score: float) -> dict:
    """One ``records.json`` entry (the fields the scoring reads, and some it does not)."""
    return {
        "frame": im_id,
        "scene_id": 0,
        "im_id": im_id,
        "obj_id": obj_id,
        "box": None if box is None else list(box),
        "score": score,
        "labelled": False,
        "round": 0,
    }


def right_on_every_frame(n: int, obj: int = 1) -> list[dict]:
    return [rec(i, obj, GT_BOX[obj], 0.5) for i in range(n)]


def right_on_first_half() -> list[dict]:
    # 4 frames: right (score 0.9) on frames 1-2, then a wrong box and no box (lower scores)
    return [
        rec(0, 1, GT_BOX[1], 0.9),
        rec(1, 1, GT_BOX[1], 0.9),
        rec(2, 1, WRONG, 0.1),
        rec(3, 1, None, 0.0),
    ]


def test_the_grid_runs_every_few_frames_and_ends_on_the_last():
    assert frame_grid(4).tolist() == [1, 2, 3, 4]
    assert frame_grid(7, 3).tolist() == [1, 4, 7]
    assert frame_grid(8, 3).tolist() == [1, 4, 7, 8]
    assert frame_grid(0).tolist() == []
    with pytest.raises(ValueError):
        frame_grid(5, 0)


def test_frames_are_counted_in_the_order_the_records_show_them():
    recs = [rec(5, 1, None, 0), rec(5, 2, None, 0), rec(2, 1, None, 0), rec(9, 1, None, 0)]
    assert frame_order(recs) == [(0, 5), (0, 2), (0, 9)]


def test_a_variant_right_on_every_frame_scores_100_at_every_n():
    gt = FakeTruth(5)
    assert online_map(right_on_every_frame(5), gt, frame_grid(5)).tolist() == [100.0] * 5


def test_right_on_the_first_half_only_decreases_by_known_values():
    # n=3: 2 right of 3 ground truths ranked first -> AP 2/3; n=4: 2 of 4 -> 1/2
    got = online_map(right_on_first_half(), FakeTruth(4), frame_grid(4))
    np.testing.assert_allclose(got, [100.0, 100.0, 200.0 / 3, 50.0])


def test_a_wrong_box_ranked_above_the_right_ones_costs_more():
    # n=3: the wrong box first (precision 0), then two right: envelope 2/3 over recall 2/3
    recs = [rec(0, 1, GT_BOX[1], 0.5), rec(1, 1, GT_BOX[1], 0.5), rec(2, 1, WRONG, 0.9)]
    got = online_map(recs, FakeTruth(3), [1, 2, 3])
    np.testing.assert_allclose(got, [100.0, 100.0, 100.0 * 4 / 9])


def test_the_map_is_the_mean_over_objects_and_the_last_point_is_the_run_s_map():
    gt = FakeTruth(3, objs=(1, 2))
    recs = []
    for i in range(3):  # object 1 always right, object 2 always wrong
        recs += [rec(i, 1, GT_BOX[1], 0.4), rec(i, 2, WRONG, 0.8)]
    curve = online_map(recs, gt, [1, 2, 3])
    np.testing.assert_allclose(curve, [50.0, 50.0, 50.0])
    # the whole stream's point is what the run's metrics.json reports (detection_metrics)
    mixed = right_on_first_half()
    whole = detection_metrics([TargetRecord.from_dict(r) for r in mixed], FakeTruth(4))
    assert online_map(mixed, FakeTruth(4), [4])[0] == pytest.approx(whole["map50"])


def test_undefined_prefixes_are_nan_not_zero():
    gt = FakeTruth(3)
    recs = [rec(7, 1, GT_BOX[1], 0.5)] + right_on_every_frame(2)  # frame 1 has no instance
    got = online_map(recs, gt, [1, 2, 3, 4])
    assert np.isnan(got[0]) and got[1:3].tolist() == [100.0, 100.0] and np.isnan(got[3])


def test_the_band_over_identical_streams_has_zero_width():
    per = np.array([[100.0, 100.0, 200.0 / 3, 50.0]] * 3)
    mean, lo, hi = stream_band(per, n_boot=500)
    np.testing.assert_allclose(mean, per[0])
    np.testing.assert_allclose(lo, per[0])
    np.testing.assert_allclose(hi, per[0])


def test_the_band_over_differing_streams_holds_the_mean_and_skips_nan():
    per = np.array([[100.0, 0.0, np.nan], [0.0, 0.0, np.nan], [50.0, 0.0, 20.0]])
    mean, lo, hi = stream_band(per, n_boot=2000, seed=3)
    assert mean[0] == pytest.approx(50.0) and lo[0] < 50.0 < hi[0]
    assert 0.0 <= lo[0] and hi[0] <= 100.0
    assert (mean[1], lo[1], hi[1]) == (0.0, 0.0, 0.0)
    assert (mean[2], lo[2], hi[2]) == (20.0, 20.0, 20.0)  # one stream defined: no spread
    # reproducible: the same seed gives the same band
    again = stream_band(per, n_boot=2000, seed=3)
    np.testing.assert_array_equal(lo, again[1])


def test_the_learning_curve_of_variants_over_streams():
    truths = [FakeTruth(4), FakeTruth(4), FakeTruth(4)]
    runs = {
        "oracle": [right_on_every_frame(4)] * 3,
        "ossid": [right_on_first_half()] * 3,
    }
    lc = runs_learning_curve(runs, truths, n_boot=300)
    assert lc.frames.tolist() == [1, 2, 3, 4] and lc.streams == 3
    assert [c.variant for c in lc.curves] == ["oracle", "ossid"]
    assert lc.curve("oracle").mean.tolist() == [100.0] * 4
    ossid = lc.curve("ossid")
    assert ossid.per_stream.shape == (3, 4)
    np.testing.assert_allclose(ossid.mean, [100.0, 100.0, 200.0 / 3, 50.0])
    np.testing.assert_allclose(ossid.hi - ossid.lo, 0.0)  # identical streams
    d = lc.to_dict()
    assert d["variants"]["ossid"]["mean"][3] == pytest.approx(50.0)
    with pytest.raises(KeyError):
        lc.curve("baseline")
    with pytest.raises(ValueError, match="2 streams of records, 3 ground truths"):
        runs_learning_curve({"ossid": runs["ossid"][:2]}, truths)


def test_the_learning_curve_figure_is_written(tmp_path):
    truths = [FakeTruth(4), FakeTruth(4)]
    runs = {
        "baseline": [right_on_first_half(), right_on_every_frame(4)],
        "ossid": [right_on_every_frame(4)] * 2,
    }
    lc = runs_learning_curve(runs, truths, n_boot=200)
    path = plot_learning_curve(lc, tmp_path / "learning_curve.png", {"ossid": "OSSID"})
    data = path.read_bytes()
    assert path == tmp_path / "learning_curve.png" and data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 5000


def test_display_names_of_objects():
    assert display_name("ycb/006_mustard_bottle", 5) == "mustard bottle"
    assert display_name("ycb/wood_block", 16) == "wood block"
    assert display_name("bop//data/x/models/7", 7) == "obj 7"


def test_frame_boxes_match_each_object_to_its_ground_truth():
    gt = FakeTruth(2, objs=(1, 2))
    recs = [rec(1, 2, WRONG, 0.3), rec(1, 1, GT_BOX[1], 0.7), rec(0, 1, None, 0.0)]
    boxes = frame_boxes(recs, (0, 1), gt, {1: "can", 2: "box"})
    assert [b.obj_id for b in boxes] == [1, 2]
    assert boxes[0].correct and boxes[0].iou == pytest.approx(1.0) and boxes[0].name == "can"
    assert not boxes[1].correct and boxes[1].gt_box == GT_BOX[2] and boxes[1].iou == 0.0


def test_the_before_after_figure_is_written(tmp_path):
    rgb = (np.arange(H * W * 3) % 251).astype(np.uint8).reshape(H, W, 3)
    before = (
        FrameBox(1, "can", WRONG, 0.2, GT_BOX[1], 0.0),
        FrameBox(2, "box", None, 0.0, GT_BOX[2], 0.0),
    )
    after = (
        FrameBox(1, "can", GT_BOX[1], 0.9, GT_BOX[1], 1.0),
        FrameBox(2, "box", GT_BOX[2], 0.8, GT_BOX[2], 1.0),
    )
    fig = BeforeAfter(rgb, 0, 3, 3, 4, before, after, after_rounds=2)
    path = plot_before_after(fig, tmp_path / "before_after.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
