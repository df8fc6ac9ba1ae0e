"""The presence stage (``adapt.presence``): an object searched in ``after`` frames of its
scene without an accepted pose is judged absent there; its queries then run neither the
detector nor the pose search and output nothing, every ``explore``-th searched anyway; an
accepted pose brings it back; the decisions are recorded and survive a resume; the listed
setting, the variants that accept nothing and the stage off skip nothing."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from ossid.online import (
    AdaptConfig,
    PresenceConfig,
    PresenceMemory,
    load_state,
    passed_filters,
    presence_active,
    run_online,
    settings_read,
)
from ossid.pose import EstimateResult
from ossid.run.metrics import presence_decisions
from sim.configlib import ConfigError
from sim.transforms import make_T
from tests.helpers import paper_adapt
from tests.test_online import FakeDetector, FakeFinetuner, FakeLabeler, FakeStream


class LibraryStream(FakeStream):
    """FakeStream in a target setting without a list (objects 1 and 2 queried each frame)."""

    def __init__(self, n_frames, setting="library"):
        super().__init__(n_frames)
        self.setting = setting


class ByObject:
    """Poses whose score is object 1's 30 (accepted) and object 2's from ``two`` (its n-th
    search gets ``two[n]``, the last one repeated; default 0: never accepted); logs the
    objects searched."""

    def __init__(self, two=(0.0,)):
        self.two, self.n, self.log = list(two), 0, []

    def estimate(self, o, obj_id, region):
        self.log.append(obj_id)
        s = 30.0
        if obj_id == 2:
            s, self.n = self.two[min(self.n, len(self.two) - 1)], self.n + 1
        return EstimateResult(make_T(np.eye(3), [0, 0, 1.0]), s, 5, {}, confidence=s)


def run(
    after=2,
    explore=3,
    setting="library",
    variant="ossid",
    n_frames=10,
    pose=None,
    backoff=1.0,
    **kw,
):
    """Object 1 accepted in every frame, object 2 (by default) never: with ``after`` 2,
    object 2 is judged absent from frame 2 on."""
    log = []
    cfg = paper_adapt(
        variant=variant,
        rounds={"every": kw.pop("every", 100)},
        accept={"threshold": 10.0},
        presence={"after": after, "explore": explore, "explore_backoff": backoff},
    )
    pose = pose or ByObject()
    state = run_online(
        LibraryStream(n_frames, setting),
        cfg,
        FakeDetector(log, fail_at=kw.pop("fail_at", None)),
        pose,
        FakeLabeler(),
        FakeFinetuner([]),
        **kw,
    )
    return state, [e for e in log if e[0] == "detect"]


def decisions(state, obj_id):
    return [r.presence for r in state.records if r.obj_id == obj_id]


def test_an_object_never_accepted_is_judged_absent_and_explored_every_third_time():
    pose = ByObject()
    state, detects = run(after=2, explore=3, pose=pose)
    # object 2: searched in frames 0, 1; then judged absent, each third judgment explored
    want = ["searched", "searched", "absent", "absent", "explored", "absent", "absent"]
    assert decisions(state, 2) == want + ["explored", "absent", "absent"]
    assert decisions(state, 1) == ["searched"] * 10  # accepted in its first frame
    # a skipped query runs neither the detector nor the pose search and outputs nothing
    assert detects.count(("detect", 2)) == 4 and detects.count(("detect", 1)) == 10
    assert pose.log.count(2) == 4
    for r in state.records:
        if r.presence == "absent":
            assert r.detection.box is None and r.pose.R is None and not r.labelled
            assert r.timing.detector == 0.0 and r.timing.pose == 0.0


def test_explore_zero_never_searches_a_judged_absent_object():
    state, _ = run(after=3, explore=0)
    assert decisions(state, 2) == ["searched"] * 3 + ["absent"] * 7


def test_an_explored_pose_that_is_accepted_brings_the_object_back():
    # object 2's first two searches score 0, the third (frame 4, explored) 30: accepted
    state, _ = run(after=2, explore=3, pose=ByObject([0.0, 0.0, 30.0]))
    assert (
        decisions(state, 2) == ["searched"] * 2 + ["absent"] * 2 + ["explored"] + ["searched"] * 5
    )
    assert [r.labelled for r in state.records if r.obj_id == 2] == [False] * 4 + [True] * 6


def test_off_listed_and_non_accepting_variants_skip_nothing():
    for kw in ({"after": None}, {"setting": "listed"}, {"variant": "baseline"}):
        state, detects = run(**kw)
        assert len(detects) == 20
        assert all(r.presence is None for r in state.records)


def test_a_resumed_run_makes_the_same_decisions(tmp_path):
    whole, _ = run(after=2, explore=3, every=1)
    ck = tmp_path / "state.pt"
    with pytest.raises(KeyboardInterrupt):  # a round, and a checkpoint, after every frame
        run(after=2, explore=3, every=1, checkpoint=ck, fail_at=9)  # in frame 6
    saved = load_state(ck, None)[0]
    assert saved.next_target == 12  # frames 0-5 done
    searched = sum(r.presence != "absent" and r.obj_id == 2 for r in saved.records)
    pose = ByObject()
    pose.n = searched
    resumed, _ = run(after=2, explore=3, every=1, checkpoint=ck, pose=pose)
    assert [r.presence for r in resumed.records] == [r.presence for r in whole.records]


def test_memory_rebuilt_from_records_equals_the_running_one():
    state, _ = run(after=2, explore=3)
    cfg = PresenceConfig(after=2, explore=3, explore_backoff=1.0)
    mem = PresenceMemory.from_records(cfg, True, state.records)
    assert mem.counts[(0, 2)].searched == 4 and mem.counts[(0, 2)].accepted == 0
    assert mem.counts[(0, 2)].judged_absent == 8
    assert mem.counts[(0, 1)].searched == 10 and mem.counts[(0, 1)].accepted == 10


def test_active_only_when_on_accepting_and_not_listed():
    on = PresenceConfig(after=3)
    assert presence_active(on, "library", True) and presence_active(on, "inventory", True)
    assert not presence_active(on, "listed", True)
    assert not presence_active(on, "library", False)
    assert not presence_active(PresenceConfig(after=None), "library", True)
    assert presence_active(PresenceConfig(), "library", True)  # the shipped recipe: on


def test_bad_settings_are_refused():
    with pytest.raises(ConfigError):
        PresenceConfig(after=0).validate()
    with pytest.raises(ConfigError):
        PresenceConfig(explore=-1).validate()


def test_off_it_is_not_part_of_the_resume_key():
    off, on = AdaptConfig(presence=PresenceConfig(after=None)), AdaptConfig()
    assert not any(k.startswith("presence") for k in settings_read(off, "ossid"))
    assert settings_read(on, "ossid")["presence.after"] == 3
    assert "presence.after" not in settings_read(on, "baseline")


class OneBox:
    """A ground-truth store whose frames show object 1 only (visible box at [0, 0, 8, 8])."""

    def instances(self, scene_id, im_id):
        return [SimpleNamespace(obj_id=1, gt_index=0, visib_fract=0.9)]


def test_decisions_are_scored_against_what_the_frame_shows(monkeypatch):
    import ossid.run.metrics as metrics

    def boxes(gt, s, i, obj_id):
        inst = [g for g in gt.instances(s, i) if g.obj_id == obj_id]
        return inst, [[0, 0, 8, 8]] * len(inst), [None] * len(inst)

    monkeypatch.setattr(metrics, "gt_boxes_masks", boxes)
    state, _ = run(after=2, explore=3)
    out = presence_decisions(state.records, OneBox())
    assert out == {
        "searched": {"shown": 10, "faint": 0, "absent": 2},
        "absent": {"shown": 0, "faint": 0, "absent": 6},
        "explored": {"shown": 0, "faint": 0, "absent": 2},
    }


def record(obj_id, verdicts, presence="searched"):
    return SimpleNamespace(
        scene_id=0, obj_id=obj_id, presence=presence, pose=SimpleNamespace(verdicts=verdicts)
    )


def test_a_pose_that_lost_only_to_the_frame_resolver_counts_as_there():
    mem = PresenceMemory(PresenceConfig(after=1, explore=0), True)
    mem.end_frame(
        [
            record(1, {"bar": True, "colour": True, "min_px": True, "own_overlap": False}),
            record(2, {"bar": True, "colour": False}),  # a filter failed
            record(3, {"bar": True, "colour": True}),  # no label rendered (min_px)
            record(4, None),  # no pose
        ]
    )
    assert [mem.judge(0, o) for o in (1, 2, 3, 4)] == ["searched", "absent", "absent", "absent"]
    assert passed_filters(record(5, {"bar": True, "min_px": True}))
    assert not passed_filters(record(5, {"bar": True, "min_px": False}))


def test_explorations_back_off_by_explore_backoff():
    from ossid.online import explores

    assert [n for n in range(1, 70) if explores(n, 4, 2.0)] == [4, 12, 28, 60]
    assert [n for n in range(1, 20) if explores(n, 4)] == [4, 8, 12, 16]
    assert not any(explores(n, 0, 2.0) for n in range(1, 20))
    # in the loop: object 2 judged absent from frame 2 on; explored at its 2nd and 6th
    # judgment (every 2, backoff 2: 2, 2 + 4) with after 2 and 10 frames
    cfg = paper_adapt(
        rounds={"every": 100},
        accept={"threshold": 10.0},
        presence={"after": 2, "explore": 2, "explore_backoff": 2.0},
    )
    state = run_online(
        LibraryStream(10), cfg, FakeDetector([]), ByObject(), FakeLabeler(), FakeFinetuner([])
    )
    judged = [d for d in decisions(state, 2) if d != "searched"]
    assert [k + 1 for k, d in enumerate(judged) if d == "explored"] == [2, 6]
    with pytest.raises(ConfigError, match="explore_backoff"):
        PresenceConfig(explore_backoff=0.5).validate()
