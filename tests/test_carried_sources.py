"""bench/carried_sources.py: its grouping, the two-frame confirmation and the bins, on
hand-made poses and rows with known answers."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np

from ossid.online import TargetRecord

SCRIPT = Path(__file__).resolve().parents[1] / "bench" / "carried_sources.py"
sys.path.insert(0, str(SCRIPT.parent))  # its sibling module record_pairs, as when run
spec = importlib.util.spec_from_file_location("carried_sources", SCRIPT)
mod = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mod)


def T(x, y, z):
    out = np.eye(4)
    out[:3, 3] = [x, y, z]
    return out


def test_records_are_grouped_by_frame_in_stream_order():
    recs = [TargetRecord(k, 0, im, obj) for k, (im, obj) in enumerate([(0, 1), (0, 2), (1, 1)])]
    recs.append(TargetRecord(3, 1, 0, 1))  # the next scene's first frame
    frames = mod.frames_of(recs)
    assert [[(r.im_id, r.obj_id) for r in f] for f in frames] == [
        [(0, 1), (0, 2)],
        [(1, 1)],
        [(0, 1)],
    ]


def test_a_pose_is_confirmed_only_when_two_frames_agree_on_it():
    # the camera moves 5 cm along x between the frames; objects 1 and 2 fix the motion
    shift = T(0.05, 0.0, 0.0)
    f0 = {1: T(0.0, 0.0, 1.0), 2: T(0.2, 0.0, 1.0), 3: T(-0.2, 0.1, 1.0)}
    f1 = {k: shift @ v for k, v in f0.items()}
    assert mod.confirmed([(f1, None), (f0, None)], 3, tol=0.02, agree=2)
    wrong = {**f1, 3: T(0.3, 0.3, 1.0)}  # object 3 posed elsewhere in the later frame
    assert not mod.confirmed([(wrong, None), (f0, None)], 3, tol=0.02, agree=2)
    # a single frame, or too few other objects to fix the motion, confirms nothing
    assert not mod.confirmed([(f0, None)], 3, tol=0.02, agree=2)
    assert not mod.confirmed([(f1, None), (f0, None)], 3, tol=0.02, agree=3)


def test_the_bins_count_rows_and_right_ones_and_skip_rows_without_the_key():
    rows = [
        {"right": True, "gap": 1},
        {"right": False, "gap": 1},
        {"right": True, "gap": 4},
        {"right": True},  # no source found: no gap
    ]
    bins = mod.split(rows, "gap", [1, 3])
    assert [(b["from"], b["to"], b["n"], b["right"]) for b in bins] == [
        (1, 3, 2, 1),
        (3, np.inf, 1, 1),
    ]


def test_the_source_is_the_latest_earlier_frame_with_the_object_and_an_agreed_motion():
    shift = T(0.05, 0.0, 0.0)
    f0 = {1: T(0.0, 0.0, 1.0), 2: T(0.2, 0.0, 1.0), 3: T(-0.2, 0.1, 1.0)}
    own = {k: shift @ v for k, v in f0.items() if k != 3}  # this frame: object 3 not accepted
    only_one = {1: own[1]}  # a later frame with too few shared objects to fix the motion
    without = {1: own[1], 2: own[2]}  # a later frame that did not accept object 3
    r = TargetRecord(9, 0, 3, 3)
    history = [(without, "w"), (only_one, "o"), (f0, "f0")]  # the most recent first
    gap, poses, f, motion = mod.source_of(r, own, history, tol=0.02, agree=2)
    assert (gap, f) == (3, "f0") and poses is f0
    assert np.allclose(motion, shift)
    assert mod.source_of(r, own, history[:2], tol=0.02, agree=2) is None
    # the frames with carried labels come with their scene's earlier frames, latest first
    recs = [TargetRecord(k, 0, im, obj) for k, (im, obj) in enumerate([(0, 1), (1, 1), (2, 1)])]
    recs[0].labelled, recs[0].R, recs[0].t_mm = True, list(np.eye(3).ravel()), [0.0, 0.0, 900.0]
    recs[2].labelled, recs[2].carried = True, True
    ((frame, carried, own2, hist),) = list(mod.carried_frames(recs, window=5))
    assert carried == [recs[2]] and own2 == {}
    assert [f[0].im_id for _, f in hist] == [1, 0] and list(hist[1][0]) == [1]
