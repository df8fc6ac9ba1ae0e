"""The oracle's label-noise control (ossid.online.label_noise) and its place in the loop."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest

from ossid.common import rle, tight_box, unrle
from ossid.evaluation import box_iou
from ossid.online import (
    Label,
    corrupt_label,
    dilated,
    dilation_radius,
    noise_draws,
    random_box,
    run_online,
)
from sim.configlib import ConfigError
from tests.helpers import paper_adapt
from tests.test_online import FakeDetector, FakeFinetuner, FakeLabeler, FakeStream, H, W


@dataclass
class Inst:
    obj_id: int
    gt_index: int
    visib_fract: float


class TwoObjectGT:
    """Every frame: object 1 at rows 2-10, cols 2-10; object 2 at rows 14-22, cols 20-30."""

    def __init__(self, other_visible=True):
        self.other_visible = other_visible

    def touch(self):
        pass

    def instances(self, scene_id, im_id):
        return [Inst(1, 0, 1.0), Inst(2, 1, 1.0 if self.other_visible else 0.0)]

    def mask_visib(self, scene_id, im_id, gt_index):
        m = np.zeros((H, W), bool)
        if gt_index == 0:
            m[2:10, 2:10] = True
        else:
            m[14:22, 20:30] = True
        return m


def true_label(obj_id=1):
    m = np.zeros((H, W), bool)
    m[2:10, 2:10] = True
    return Label(0, 0, 0, obj_id, tight_box(m), rle(m), 3, "oracle")


def test_the_dilation_radius_is_the_smallest_that_halves_the_iou():
    for w, h in [(10, 10), (3, 40), (100, 7), (1, 1), (57, 23)]:
        r = dilation_radius(w, h)
        brute = next(k for k in range(1, 1000) if (w + 2 * k) * (h + 2 * k) > 2 * w * h)
        assert r == brute, (w, h, r, brute)
    assert dilation_radius(10, 10) == 3  # 10 + 2r > 10 * sqrt(2): r > 2.07


def test_every_noise_kind_makes_the_label_wrong_by_the_precision_rule():
    gt, rng = TwoObjectGT(), np.random.default_rng(0)
    lb = true_label()
    for kind in ("other_object", "random_box", "dilate"):
        bad = corrupt_label(lb, kind, gt, (H, W), rng, min_px=10)
        assert box_iou(bad.box, lb.box) < 0.5, kind
        assert tight_box(unrle(bad.mask_rle)) == bad.box, kind  # mask and box agree
        assert bad.template == lb.template and bad.obj_id == lb.obj_id
        assert bad.source == f"oracle_{kind}"
    moved = corrupt_label(lb, "other_object", gt, (H, W), rng, min_px=10)
    assert moved.box == [20.0, 14.0, 30.0, 22.0]  # exactly the other object's mask
    grown = unrle(corrupt_label(lb, "dilate", gt, (H, W), rng, min_px=10).mask_rle)
    assert grown[2:10, 2:10].all()  # it still covers the object


def test_other_object_falls_back_to_a_random_box_without_another_visible_object():
    bad = corrupt_label(
        true_label(), "other_object", TwoObjectGT(other_visible=False), (H, W),
        np.random.default_rng(1), min_px=10,
    )  # fmt: skip
    assert bad.source == "oracle_random_box"
    assert box_iou(bad.box, true_label().box) < 0.5
    assert bad.box[2] - bad.box[0] == 8 and bad.box[3] - bad.box[1] == 8  # the true size


def test_a_random_box_with_no_room_goes_to_the_far_corner():
    box = random_box([0, 0, 20, 20], (24, 32), np.random.default_rng(0))
    assert box_iou(box, [0, 0, 20, 20]) < 0.5
    # a box filling the frame has no other place: the corner is the best there is
    full = random_box([0, 0, 32, 24], (24, 32), np.random.default_rng(0))
    assert full == [0.0, 0.0, 32.0, 24.0]


def test_dilation_at_the_border_grows_until_the_label_is_wrong():
    m = np.zeros((H, W), bool)
    m[0:4, 0:4] = True  # in the corner: half of every disc is cut off
    grown = dilated(m, tight_box(m))
    assert box_iou(tight_box(grown), tight_box(m)) < 0.5


def test_noise_draws_are_seeded_and_take_the_stated_fraction():
    a = noise_draws(3, 0.2, 5000)
    assert np.array_equal(a, noise_draws(3, 0.2, 5000))
    assert abs(a.mean() - 0.2) < 0.02
    assert not noise_draws(3, 0.0, 100).any()
    assert not np.array_equal(a, noise_draws(4, 0.2, 5000))


class OracleLabeler(FakeLabeler):
    def gt_label(self, gt, o, obj_id, frame):
        return replace(super().gt_label(gt, o, obj_id, frame), source="oracle")


class CountingPose:
    def __init__(self):
        self.calls = 0

    def estimate(self, o, obj_id, region):
        self.calls += 1
        raise AssertionError("the oracle without poses must not estimate one")


def test_the_noisy_oracle_corrupts_exactly_its_drawn_labels_without_posing():
    cfg = paper_adapt(variant="oracle", seed=5, oracle={"label_noise": 0.4, "noise": "random_box", "pose": False}, rounds={"every": 1000}, accept={"min_px": 10})  # fmt: skip
    pose = CountingPose()
    state = run_online(
        FakeStream(30), cfg, FakeDetector([]), pose, OracleLabeler(), FakeFinetuner([]),
        gt=TwoObjectGT(),
    )  # fmt: skip
    assert pose.calls == 0
    drawn = noise_draws(5, 0.4, 60)
    sources = [lb.source for lb in state.labels]
    assert sources == ["oracle_random_box" if d else "oracle" for d in drawn]
    wrong = [box_iou(lb.box, [2, 2, 10, 10]) < 0.5 for lb in state.labels]
    assert wrong == list(drawn)
    assert all(r.pose.R is None for r in state.records)


@pytest.mark.parametrize(
    "key, value", [("label_noise", 1.5), ("label_noise", -0.1), ("noise", "x")]
)
def test_bad_label_noise_settings_are_rejected_by_name(key, value):
    with pytest.raises(ConfigError, match=f"oracle.{key}"):
        paper_adapt(oracle={key: value})
