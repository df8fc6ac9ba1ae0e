"""The carried pose as a target's output (``adapt.carry.output``): where a target's label is
a carried one, its BOP row is the carried pose scored as its source pose was; off, or without
a carried label, its own pose; a target without either writes no row."""

from __future__ import annotations

import numpy as np
import pytest

from ossid.configs import load_named
from ossid.online import AdaptConfig, TargetRecord
from ossid.online.config import CarryConfig
from ossid.run import RunConfig, output_rows
from sim.configlib import ConfigError, from_dict


def records():
    src = TargetRecord(0, 0, 0, 5)
    src.pose.R, src.pose.t_mm, src.pose.score = np.eye(3).ravel().tolist(), [0, 0, 500], 7.5
    src.labelled = True
    tgt = TargetRecord(1, 0, 1, 5)
    tgt.pose.R, tgt.pose.t_mm, tgt.pose.score = np.eye(3).ravel().tolist(), [90, 0, 700], -40.0
    tgt.carry.source, tgt.carry.gave_label = [0, 0, 0], True
    tgt.carry.R, tgt.carry.t_mm = np.eye(3).ravel().tolist(), [10, 0, 510]
    tgt.labelled = True
    lost = TargetRecord(2, 0, 2, 5)  # carried, no pose of its own
    lost.carry.source, lost.carry.gave_label = [0, 0, 0], True
    lost.carry.R, lost.carry.t_mm = np.eye(3).ravel().tolist(), [20, 0, 520]
    lost.labelled = True
    none = TargetRecord(3, 0, 3, 6)  # nothing
    return [src, tgt, lost, none]


SECONDS = {(0, i): 0.1 * i for i in range(4)}


def test_carried_targets_output_the_carried_pose_scored_as_its_source():
    rows = output_rows(records(), True, SECONDS)
    assert [(r.im_id, r.score) for r in rows] == [(0, 7.5), (1, 7.5), (2, 7.5)]
    assert rows[1].t_mm.tolist() == [10, 0, 510] and rows[2].t_mm.tolist() == [20, 0, 520]
    assert rows[0].t_mm.tolist() == [0, 0, 500] and rows[2].time_s == pytest.approx(0.2)


def test_off_every_target_outputs_its_own_pose():
    rows = output_rows(records(), False, SECONDS)
    assert [(r.im_id, r.score) for r in rows] == [(0, 7.5), (1, -40.0)]
    assert rows[1].t_mm.tolist() == [90, 0, 700]


def test_the_setting_is_a_bool_on_in_the_recipe():
    assert CarryConfig().output is True  # issue 49: adopted on dev5830
    assert load_named(RunConfig, "paper", "recipes").adapt.carry.frames == 0  # nothing carried
    with pytest.raises(ConfigError):
        from_dict(AdaptConfig, {"carry": {"output": "yes"}})
