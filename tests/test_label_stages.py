"""The label pipeline's stage contracts: the target record in parts and its records.json form,
the own-label rule's pairing of records and labels, and the filters' one table read by the
loop's verdicts and by the tests' ``accepts``."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from ossid.common import rle
from ossid.online import (
    CHECKS,
    RECORD_KEYS,
    AcceptConfig,
    Label,
    LoopState,
    TargetRecord,
    accepts,
    frame_own_labels,
    pose_lists,
    pose_matrix,
    resolve_frame_own,
    verdicts,
)

# the keys of records.json before the record was split into parts, in the order they were
# written (the flat dataclass's fields): a file written now reads as one written then
FLAT_KEYS = (
    "frame scene_id im_id obj_id box score mask_rle R t_mm pose_score pose_confidence "
    "pose_appearance pose_below pose_cached cascade pretrained_detector labelled verdicts "
    "carry_source carry_R carry_t_mm carry_verdicts conflict_dropped carried label_box round "
    "t_detector t_pose t_finetune presence"
).split()


def full_record() -> TargetRecord:
    rec = TargetRecord(7, 1, 3, 5, round=2)
    rec.detection.box, rec.detection.score, rec.detection.pretrained = (
        [1.0, 2.0, 9.0, 8.0],
        0.7,
        True,
    )
    rec.detection.mask_rle = {"size": [4, 4], "counts": "abc"}
    rec.pose.R, rec.pose.t_mm = np.eye(3).reshape(-1).tolist(), [10.0, -20.0, 800.0]
    rec.pose.score, rec.pose.confidence, rec.pose.appearance = -12.5, 0.4, 0.8
    rec.pose.below, rec.pose.cached, rec.pose.cascade = 0.05, True, "top"
    rec.pose.verdicts = {"bar": True, "colour": False}
    rec.carry.source, rec.carry.R, rec.carry.t_mm = [1, 2, 4], [0.0] * 9, [1.0, 2.0, 3.0]
    rec.carry.verdicts, rec.carry.gave_label = {"min_px": True}, True
    rec.labelled, rec.label_box, rec.conflict_dropped = True, [1.0, 1.0, 5.0, 5.0], False
    rec.timing.detector, rec.timing.pose, rec.timing.finetune = 0.1, 0.2, 0.3
    rec.presence = "explored"
    return rec


def test_a_record_writes_the_flat_keys_in_their_old_order_and_reads_back():
    rec = full_record()
    d = rec.to_dict()
    assert list(d) == FLAT_KEYS == list(RECORD_KEYS)
    assert (d["pose_score"], d["pretrained_detector"], d["carried"], d["t_pose"]) == (
        -12.5,
        True,
        True,
        0.2,
    )
    back = TargetRecord.from_dict(json.loads(json.dumps(d)))
    assert back == rec and back.carried and not back.own_label
    # an older file's missing keys read as unset; a key no version wrote is refused
    old = TargetRecord.from_dict({k: d[k] for k in ("frame", "scene_id", "im_id", "obj_id")})
    assert old == TargetRecord(7, 1, 3, 5)
    with pytest.raises(ValueError, match="pose_scroe"):
        TargetRecord.from_dict({**d, "pose_scroe": 1.0})


def test_pose_lists_and_pose_matrix_round_trip_in_metres_and_millimetres():
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    T[:3, 3] = [0.1, -0.02, 0.75]
    R, t_mm = pose_lists(T)
    assert t_mm == pytest.approx([100.0, -20.0, 750.0])
    assert np.allclose(pose_matrix(R, t_mm), T)
    assert pose_matrix(None, t_mm) is None


def own(k: int, obj_id: int, score: float, cols: slice, carried: bool = False):
    """Target k of frame (0, 1), labelled with a 4 x 8 mask over ``cols``."""
    mask = np.zeros((4, 8), np.uint8)
    mask[:, cols] = 1
    rec = TargetRecord(k, 0, 1, obj_id)
    rec.labelled, rec.pose.score, rec.carry.gave_label = True, score, carried
    return rec, Label(k, 0, 1, obj_id, [0.0, 0.0, 8.0, 4.0], rle(mask), 0)


def test_the_own_label_rule_pairs_records_and_labels_by_target_and_keeps_their_order():
    earlier = Label(0, 0, 0, 9, [0.0, 0.0, 1.0, 1.0], rle(np.ones((4, 8), np.uint8)), 0)
    a, b, c = own(3, 1, 5.0, slice(0, 4)), own(4, 2, 1.0, slice(1, 5)), own(5, 3, 2.0, slice(6, 8))
    unlabelled = TargetRecord(6, 0, 1, 4)
    state = LoopState(
        records=[TargetRecord(0, 0, 0, 9), a[0], b[0], unlabelled, c[0]],
        labels=[earlier, a[1], b[1], c[1]],
        new_labels=3,
    )
    assert [lb.frame for _, lb in frame_own_labels(state)] == [3, 4, 5]
    kept = resolve_frame_own(state, 0.5)
    # b overlaps the better-scored a by 3 of its 4 columns: dropped; the rest keep their order
    assert [lb.frame for lb in state.labels] == [0, 3, 5] and len(kept) == 2
    assert (
        not b[0].labelled and b[0].conflict_dropped and b[0].pose.verdicts == {"own_overlap": False}
    )
    assert a[0].pose.verdicts == {"own_overlap": True} and state.new_labels == 2
    # a labelled record whose label is not among the frame's last labels is refused, not
    # paired with another target's label by position
    state = LoopState(records=[a[0], c[0]], labels=[c[1], a[1]])
    assert [lb.frame for _, lb in frame_own_labels(state)] == [3, 5]
    state = LoopState(records=[a[0], c[0]], labels=[c[1], earlier])
    with pytest.raises(ValueError, match="labels are not the last"):
        frame_own_labels(state)


class Support:
    def __init__(self, below):
        self.below = below

    def support_below(self, o, obj_id, T, margin):
        return self.below


def test_the_loops_verdicts_and_accepts_read_one_table():
    assert [c.name for c in CHECKS] == ["bar", "colour", "support"]
    settings = [
        AcceptConfig(quantity=q, threshold=0.3, score_threshold=-20.0, colour=col, support=sup,
                     full_frame_threshold=ff)
        for q, col, sup, ff in itertools.product(
            ("confidence", "score", "joint"), (None, 0.5), (None, 0.2), (None, 0.6)
        )
    ]  # fmt: skip
    measures = itertools.product((0.1, 0.5, 0.7), (-30.0, -10.0), (0.4, 0.9), (0.1, 0.5), (0, 1))
    n = 0
    for acc, (conf, score, app, below, full) in itertools.product(settings, list(measures)):
        got, share = verdicts(acc, Support(below), None, 1, np.eye(4), conf, score, app, bool(full))
        assert list(got) == [c.name for c in CHECKS if c.applies(acc)]
        assert share == (below if acc.support is not None else None)
        assert all(got.values()) == accepts(acc, conf, score, bool(full), app, below)
        n += all(got.values())
    assert 0 < n < len(settings) * 48  # some accepted, some not
