"""The object guard (``adapt.policy.min_object_labels``): objects the finetuned weights have trained
on too few labels of are detected by the pretrained weights; counts follow the rounds that
trained (not the labels made since), survive a resume, and the setting off changes nothing."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import torch

from ossid.online import LoopState, load_state, pose_region, run_online, trained_object
from sim.configlib import ConfigError
from tests.helpers import paper_adapt
from tests.test_online import (
    FakeDetector,
    FakeFinetuner,
    FakeLabeler,
    FakeStream,
    PermissiveGT,
    ScriptedPose,
)


def run(k=3, variant="ossid", n_frames=8, every=2, checkpoint=None, fail_at=None, pose=None):
    """Two targets a frame (objects 1 then 2); poses of object 1 accepted, of 2 never: one
    label a frame, a round after every 2 frames."""
    fine, pre = [], []
    cfg = paper_adapt(
        variant=variant,
        rounds={"every": every},
        accept={"threshold": 10.0},
        policy={"min_object_labels": k},
    )
    state = run_online(
        FakeStream(n_frames),
        cfg,
        FakeDetector(fine, fail_at=fail_at),
        pose or ScriptedPose([30.0, 0.0]),
        FakeLabeler(),
        FakeFinetuner([]),
        gt=PermissiveGT() if variant == "oracle" else None,
        checkpoint=checkpoint,
        pretrained=FakeDetector(pre),
    )
    return state, [e for e in fine if e[0] == "detect"], [e for e in pre if e[0] == "detect"]


def flags(state):
    return [(r.frame, r.obj_id, r.detection.pretrained) for r in state.records]


def test_objects_with_too_few_trained_labels_use_the_pretrained_weights():
    state, fine, pre = run(k=3)
    # rounds after frames 1, 3, 5 (2 new labels each) train on 2, 4, 6 labels of object 1:
    # its targets of frames 0-3 (0 or 2 trained) use the pretrained weights, 4-7 the finetuned
    want = [(2 * f + i, o, o == 2 or f < 4) for f in range(8) for i, o in enumerate((1, 2))]
    assert flags(state) == want
    assert fine == [("detect", 1)] * 4
    assert pre == [("detect", 1), ("detect", 2)] * 4 + [("detect", 2)] * 4
    assert state.trained_labels == 8 and state.trained_counts() == {1: 8}  # + frame 7's round


def test_counts_are_of_trained_labels_not_of_labels_made():
    # k = 2: object 1 has 2 labels after frame 1; they train in the round after it, so its
    # frame-1 target still used the pretrained weights and frame 2's the finetuned
    state, _, _ = run(k=2)
    assert [f for f, o, p in flags(state) if o == 1 and p] == [0, 2]


def test_off_the_pretrained_detector_is_never_asked():
    for variant in ("ossid", "oracle", "baseline"):
        state, fine, pre = run(k=0, variant=variant)
        assert pre == [] and len(fine) == 16
        assert not any(p for _, _, p in flags(state))


def test_the_baseline_never_uses_the_guard():
    state, fine, pre = run(k=3, variant="baseline")
    assert pre == [] and len(fine) == 16


def test_the_oracle_is_guarded_by_its_own_labels():
    # the oracle labels both objects every frame; a round per 4 labels (after frames 1, 3, 5,
    # 7) trains on 2 more of each: 2 each after the first round, 4 after the second
    state, fine, pre = run(k=3, variant="oracle", every=4)
    pretrained_frames = sorted({f // 2 for f, _, p in flags(state) if p})
    assert pretrained_frames == [0, 1, 2, 3]
    assert state.trained_counts() == {1: 8, 2: 8}


def test_a_resumed_run_keeps_its_trained_counts(tmp_path):
    whole, _, _ = run(k=3)
    ck = tmp_path / "state.pt"
    with pytest.raises(KeyboardInterrupt):
        run(k=3, checkpoint=ck, fail_at=3)  # the 4th finetuned detection: frame 5
    saved = load_state(ck, None)[0]
    assert saved.trained_labels == 6 and saved.next_target == 12
    pose = ScriptedPose([30.0, 0.0])
    pose.k = saved.next_target
    resumed, _, _ = run(k=3, checkpoint=ck, pose=pose)
    assert flags(resumed) == flags(whole)


def test_the_guard_needs_the_pretrained_detector():
    cfg = paper_adapt(
        rounds={"every": 2}, accept={"threshold": 10.0}, policy={"min_object_labels": 1}
    )
    with pytest.raises(ValueError, match="pretrained"):
        run_online(
            FakeStream(2),
            cfg,
            FakeDetector([]),
            ScriptedPose([30.0]),
            FakeLabeler(),
            FakeFinetuner([]),
        )


def test_a_negative_setting_is_rejected():
    with pytest.raises(ConfigError, match="policy.min_object_labels"):
        paper_adapt(policy={"min_object_labels": -1})


def test_trained_counts_read_the_trained_prefix_only():
    state, _, _ = run(k=3, n_frames=3)  # labels of frames 0-2, one round after frame 1
    assert len(state.labels) == 3 and state.trained_labels == 2
    assert state.trained_counts() == {1: 2}
    assert LoopState().trained_counts() == {}


def test_the_runner_builds_a_separate_pretrained_detector_only_when_asked():
    from dataclasses import replace
    from types import SimpleNamespace

    from ossid.run import RunConfig, pretrained_detector

    exp = RunConfig(detector="weights/detector_pretrain.pt")
    stream = SimpleNamespace(names={}, targets=lambda: [])
    on = replace(exp.adapt, policy=replace(exp.adapt.policy, min_object_labels=3))
    off = replace(exp.adapt, policy=replace(exp.adapt.policy, min_object_labels=0))
    assert pretrained_detector(exp, replace(off, variant="ossid"), stream) is None
    for variant in ("baseline", "zephyr", "transductive"):
        assert pretrained_detector(exp, replace(on, variant=variant), stream) is None
    a = pretrained_detector(exp, replace(on, variant="ossid"), stream)
    b = pretrained_detector(exp, replace(on, variant="oracle"), stream)
    assert a is not None and b is not None and a.od.model is not b.od.model


def test_a_crop_box_cap_below_one_is_refused():
    with pytest.raises(ConfigError, match="boxes"):
        paper_adapt(crop={"boxes": 0}).validate()


def test_a_trained_object_gets_the_trained_box_cap():
    cfg = paper_adapt(variant="ossid", crop={"score": 0.1, "boxes": 3, "trained_boxes": 1})
    boxes = torch.tensor([[10, 10, 20, 20], [50, 50, 60, 60], [80, 20, 90, 30], [0, 80, 10, 90]])
    dets = SimpleNamespace(boxes=boxes.float(), scores=torch.tensor([0.9, 0.8, 0.7, 0.6]))
    wide = pose_region(cfg, dets, 0.9, (100, 100), False, trained=False)
    narrow = pose_region(cfg, dets, 0.9, (100, 100), False, trained=True)
    assert wide.mask.sum() == 3 * 12 * 12 and narrow.mask.sum() == 12 * 12
    # trained: the finetuned weights answer and trained on a label of the object
    assert trained_object({5: 2}, 5, pretrained_answers=False)
    assert not trained_object({5: 2}, 5, pretrained_answers=True)
    assert not trained_object({5: 2}, 6, pretrained_answers=False)
