"""A carried label's visible share (``carry.min_visib``): the labeler's visible mask over
the model's silhouette, on a hand-made depth case, and the loop asking for it only for
carried labels and only where it is set."""

from __future__ import annotations

import types

import numpy as np
import pytest

from ossid.online import Labeler, run_online
from tests.helpers import paper_adapt
from tests.test_online import FakeDetector
from tests.test_propagate import MaskLabeler, StaticScene, stream


class FlatRenderer:
    """Renders every model as a 10 x 10 px square at 500 mm (rows and columns 0-9)."""

    def render(self, obj_id, R, t_mm, K, shape):
        d = np.zeros(shape, np.float32)
        d[:10, :10] = 500.0
        return d


class Bank:
    def nearest(self, obj_id, R, t):
        return 3


def labeler(min_px=10):
    lab = Labeler.__new__(Labeler)
    lab.bank, lab.delta_mm, lab.min_px, lab.renderer = Bank(), 15.0, min_px, FlatRenderer()
    return lab


def observation(hidden_cols):
    """Observed depth 500 mm, but 300 mm (an occluder in front) on the first ``hidden_cols``
    columns of the square."""
    depth = np.full((20, 20), 500.0, np.float32)
    depth[:10, :hidden_cols] = 300.0
    return types.SimpleNamespace(depth_mm=depth, K=np.eye(3), scene_id=0, im_id=4)


@pytest.mark.parametrize("hidden, share", [(0, 1.0), (3, 0.7), (7, 0.3), (10, 0.0)])
def test_the_visible_share_is_the_visible_mask_over_the_silhouette(hidden, share):
    mask, got = labeler().visibility(observation(hidden), 1, np.eye(4))
    assert mask.sum() == 100 - 10 * hidden
    assert got == pytest.approx(share)


def test_a_label_below_the_visible_share_is_not_made():
    o = observation(7)  # 30 of 100 px visible
    lab = labeler()
    made = lab.label(o, 1, np.eye(4), frame=2)
    assert made is not None and int(np.asarray(made.box)[0]) == 7
    assert lab.label(o, 1, np.eye(4), frame=2, min_visib=0.3) is not None
    assert lab.label(o, 1, np.eye(4), frame=2, min_visib=0.31) is None
    assert labeler(min_px=31).label(o, 1, np.eye(4), frame=2) is None  # min_px still holds


class AskLabeler(MaskLabeler):
    """Records the ``min_visib`` each label was asked with; refuses carried labels whose
    share bar is above 0.5 (as a real carried pose onto a hidden object would be)."""

    def __init__(self, cols):
        super().__init__(cols)
        self.asked = []

    def label(self, o, obj_id, T, frame, **kw):
        self.asked.append((o.im_id, obj_id, kw.get("min_visib")))
        if (kw.get("min_visib") or 0.0) > 0.5:
            return None
        return super().label(o, obj_id, T, frame)


@pytest.mark.parametrize("min_visib, carried", [(None, 1), (0.4, 1), (0.6, 0)])
def test_the_loop_asks_the_share_of_carried_labels_only(min_visib, carried):
    cfg = paper_adapt(
        variant="ossid",
        accept={"threshold": 0.5, "quantity": "confidence"},
        carry={"frames": 1, "filters": False, "min_visib": min_visib},
    )
    lab = AskLabeler({1: 0, 2: 10, 3: 20})
    state = run_online(stream(2), cfg, FakeDetector([]), StaticScene(rejected=[(1, 3)]), lab, None)
    assert sum(r.carried for r in state.records) == carried
    own = [a for a in lab.asked if a[:2] != (1, 3)]
    assert len(own) == 5 and all(a[2] is None for a in own)
    assert [a for a in lab.asked if a[:2] == (1, 3)] == [(1, 3, min_visib)]  # the carried one
