"""The adapted detector's top box searched alone (``crop.trust``, ``presence.explore_region``
top): an object whose top box gave accepted poses in ``trust`` frames, its last one too,
searches the top box only; one failure brings the whole region (the cascade) back until the
next confirmation; the pretrained weights' boxes are never trusted; an explored query
searches the top box only; the memory survives a resume; off, nothing changes."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import torch

from ossid.detection import Detections
from ossid.online import (
    TOP_ONLY,
    AdaptConfig,
    CropConfig,
    PresenceConfig,
    TrustMemory,
    confirms,
    run_online,
    settings_read,
)
from ossid.pose import EstimateResult
from sim.configlib import ConfigError
from sim.transforms import make_T
from tests.helpers import paper_adapt
from tests.test_online import FakeFinetuner, FakeLabeler, H, W
from tests.test_presence import LibraryStream

TOP = (2.0, 2.0, 10.0, 10.0)  # the top box; a second box scoring over crop.score far off
SECOND = (20.0, 12.0, 30.0, 22.0)


class TwoBoxes:
    """Every query's detections: the top box (0.9) and a second one (0.6)."""

    def __init__(self):
        self.calls = 0

    def detect(self, rgb, obj_id):
        self.calls += 1
        boxes = torch.tensor([TOP, SECOND])
        masks = torch.zeros(2, H, W, dtype=torch.bool)
        return Detections(boxes, torch.tensor([0.9, 0.6]), masks, torch.tensor([0, 0]))

    def refresh(self):
        pass


class RegionPose:
    """Scores by region and search: a search whose region is the top box's alone scores
    ``top[n]`` (its n-th such search; the last repeated), a wider one 30 (accepted); logs
    ("top" | "wide", obj_id) per search."""

    def __init__(self, top=(30.0,), obj=1):
        self.top, self.obj, self.n, self.log = list(top), obj, 0, []

    def estimate(self, o, obj_id, region):
        wide = bool(region.pixel_mask((H, W))[17, 25])  # a pixel of the second box only
        self.log.append(("wide" if wide else "top", obj_id))
        s = 30.0
        if not wide and obj_id == self.obj:
            s, self.n = self.top[min(self.n, len(self.top) - 1)], self.n + 1
        return EstimateResult(make_T(np.eye(3), [0, 0, 1.0]), s, 5, {}, confidence=s)


def run(trust=2, n_frames=8, pose=None, explore_region="region", setting="listed", **kw):
    cfg = paper_adapt(
        variant=kw.pop("variant", "ossid"),
        rounds={"every": kw.pop("every", 100)},
        accept={"threshold": 10.0},
        crop={"score": 0.5, "cascade": True, "trust": trust},
        presence={"after": kw.pop("after", None), "explore": 2, "explore_region": explore_region},
    )
    pose = pose or RegionPose()
    state = run_online(
        LibraryStream(n_frames, setting),
        cfg,
        TwoBoxes(),
        pose,
        FakeLabeler(),
        FakeFinetuner([]),
        **kw,
    )
    return state, pose


def cascades(state, obj_id):
    return [r.pose.cascade for r in state.records if r.obj_id == obj_id]


def test_an_object_confirmed_in_trust_frames_searches_its_top_box_alone():
    state, pose = run(trust=2)
    # frames 0 and 1: the cascade's top box gives accepted poses (2 confirmations); then alone
    assert cascades(state, 1) == ["top", "top"] + [TOP_ONLY] * 6
    assert [s for s in pose.log if s[1] == 1] == [("top", 1)] * 8  # never the wide region
    assert all(r.labelled for r in state.records)


def test_a_failed_top_box_brings_the_region_back_until_the_next_confirmation():
    # object 1's top-box searches: accepted twice, failed once (its 3rd: frame 2, alone),
    # then accepted again
    state, pose = run(trust=2, pose=RegionPose(top=(30.0, 30.0, 0.0, 30.0)))
    assert cascades(state, 1) == ["top", "top", TOP_ONLY, "top"] + [TOP_ONLY] * 4
    # frame 2's failure was not searched wider (trusted), and it made no label
    one = [r for r in state.records if r.obj_id == 1]
    assert not one[2].labelled and one[3].labelled
    assert [s for s in pose.log if s[1] == 1] == [("top", 1)] * 8


def test_a_pose_the_wide_region_gave_confirms_nothing():
    # object 1's top box never passes: the cascade's wide region answers (accepted) each time
    state, pose = run(trust=1, pose=RegionPose(top=(0.0,)))
    assert cascades(state, 1) == ["region"] * 8
    assert all(r.labelled for r in state.records if r.obj_id == 1)


def test_the_pretrained_weights_top_box_is_never_trusted():
    rec = SimpleNamespace(
        detection=SimpleNamespace(pretrained=True),
        pose=SimpleNamespace(cascade="top", verdicts={"bar": True, "min_px": True}),
    )
    assert not confirms(rec)
    rec.detection.pretrained = False
    assert confirms(rec)
    rec.pose.cascade = "region"
    assert not confirms(rec)


def test_off_and_non_accepting_variants_always_cascade():
    for kw in ({"trust": None}, {"variant": "baseline"}):
        state, pose = run(**kw)
        assert TOP_ONLY not in [r.pose.cascade for r in state.records]


def test_explored_queries_search_the_top_box_alone():
    # object 2 never passes in the top box... nor anywhere: RegionPose scores it 30 wide, so
    # make it fail everywhere with a pose that scores object 2 at 0
    class Absent(RegionPose):
        def estimate(self, o, obj_id, region):
            est = super().estimate(o, obj_id, region)
            return est if obj_id == 1 else EstimateResult(est.T_cam_obj, 0.0, 5, {}, confidence=0.0)

    for where, want in (("top", TOP_ONLY), ("region", "region")):
        state, _ = run(trust=None, setting="library", after=2, explore_region=where, pose=Absent())
        two = [r for r in state.records if r.obj_id == 2]
        explored = [r.pose.cascade for r in two if r.presence == "explored"]
        assert explored and set(explored) == {want}
        assert [r.pose.cascade for r in two if r.presence == "searched"] == ["region"] * 2


def test_memory_rebuilt_from_records_equals_the_running_one(tmp_path):
    whole, _ = run(trust=2, pose=RegionPose(top=(30.0, 30.0, 0.0, 30.0)), every=1)
    mem = TrustMemory.from_records(2, whole.records[:6])  # frames 0-2
    assert mem.objects[(0, 1)].confirmed == 2 and not mem.objects[(0, 1)].last_passed
    assert not mem.trusted(0, 1) and mem.trusted(0, 2)


def test_trust_and_explore_region_are_validated_and_neutral_in_resume_keys():
    with pytest.raises(ConfigError, match="trust"):
        CropConfig(trust=0).validate()
    with pytest.raises(ConfigError, match="explore_region"):
        PresenceConfig(explore_region="wide").validate()
    cfg = AdaptConfig()
    assert "crop.trust" not in settings_read(cfg, "ossid")
    assert "presence.explore_region" not in settings_read(cfg, "ossid")
    from dataclasses import replace

    on = replace(cfg, crop=replace(cfg.crop, trust=3))
    assert settings_read(on, "ossid")["crop.trust"] == 3
    assert settings_read(on, "baseline") == settings_read(cfg, "baseline")
