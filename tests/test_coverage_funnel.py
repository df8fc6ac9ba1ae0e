"""bench/coverage_funnel.py: the funnel's counts on hand-made targets with known answers."""

from __future__ import annotations

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "bench" / "coverage_funnel.py"
spec = importlib.util.spec_from_file_location("coverage_funnel", SCRIPT)
funnel_mod = importlib.util.module_from_spec(spec)
spec.loader.exec_module(funnel_mod)


def row(hit, right, labelled, conf=0.5, score=-10.0, app=0.9, posed=True):
    return {
        "hit": hit,
        "posed": posed,
        "right": right,
        "labelled": labelled,
        "confidence": conf,
        "score": score,
        "appearance": app,
    }


def test_the_funnel_counts_each_stage_and_the_bars_of_the_right_poses_it_rejected():
    rows = [
        row(True, True, True),  # found, right, labelled
        row(False, True, True),  # right outside the top box, labelled
        row(True, True, False, app=0.5),  # right, rejected by the colour bar alone
        row(True, True, False, score=-30.0, app=0.4),  # rejected by score and colour
        row(False, True, False, conf=0.05),  # rejected by the confidence bar alone
        row(True, False, True),  # a wrong label
        row(True, False, False),  # wrong pose, rejected
        row(False, False, False, posed=False),  # no pose at all
    ]
    out = funnel_mod.funnel(rows, threshold=0.1, score=-25.0, appearance=0.6)
    assert out["targets"] == 8
    assert out["hit"] == 5
    assert out["right"] == 5 and out["right_hit"] == 3 and out["right_miss"] == 2
    assert out["wrong_hit"] == 2
    assert out["labelled"] == 3 and out["labelled_right"] == 2
    assert out["right_rejected"] == 3
    assert out["rejected_by"] == {
        "confidence": 1,
        "score": 1,
        "appearance": 2,
        "appearance_only": 1,
    }
