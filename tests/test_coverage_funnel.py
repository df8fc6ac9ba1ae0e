"""bench/coverage_funnel.py: the funnel's counts on hand-made targets with known answers."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "bench" / "coverage_funnel.py"
sys.path.insert(0, str(SCRIPT.parent))  # its sibling module record_pairs, as when run
spec = importlib.util.spec_from_file_location("coverage_funnel", SCRIPT)
funnel_mod = importlib.util.module_from_spec(spec)
spec.loader.exec_module(funnel_mod)


def row(hit, right, labelled, conf=0.5, score=-10.0, app=0.9, posed=True, below=None):
    return {
        "below": below,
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


def test_the_grid_counts_the_poses_each_pair_of_bars_accepts_and_the_right_ones():
    rows = [
        row(True, True, True, score=-10.0, app=0.9, below=0.0),
        row(True, True, False, score=-28.0, app=0.9, below=0.0),  # passes score -30 only
        row(True, False, False, score=-10.0, app=0.45, below=0.0),  # passes colour 0.4 only
        row(True, False, True, score=-10.0, app=0.9, below=0.5),  # behind the table
        row(True, True, False, conf=0.05, below=0.0),  # under the confidence bar
        row(False, False, False, posed=False),
    ]
    grid = funnel_mod.bar_grid(rows, 0.1, [-25.0, -30.0], [0.5, 0.4], support=None)
    got = {(g["score"], g["appearance"]): (g["accepted"], g["right"]) for g in grid}
    assert got == {
        (-25.0, 0.5): (2, 1),
        (-25.0, 0.4): (3, 1),
        (-30.0, 0.5): (3, 2),
        (-30.0, 0.4): (4, 2),
    }
    # with the support test, the pose behind the table is out; a run without the test
    # recorded no share (None) and is never counted as passing it
    grid = funnel_mod.bar_grid(rows, 0.1, [-30.0], [0.4], support=0.2)
    assert (grid[0]["accepted"], grid[0]["right"]) == (3, 2)
    rows[0]["below"] = None
    grid = funnel_mod.bar_grid(rows, 0.1, [-30.0], [0.4], support=0.2)
    assert (grid[0]["accepted"], grid[0]["right"]) == (2, 1)


def test_record_pairs_name_what_is_missing(tmp_path):
    import argparse

    from record_pairs import add_record_pairs, record_pairs

    data = tmp_path / "data"
    data.mkdir()
    (data / "ossid_dataset.json").write_text("{}")
    rec = tmp_path / "records.json"
    rec.write_text("[]")
    ap = argparse.ArgumentParser()
    add_record_pairs(ap)
    assert record_pairs(ap, ap.parse_args([str(rec), str(data)])) == [(str(rec), str(data))]
    for argv in ([str(rec)], [str(tmp_path / "no.json"), str(data)], [str(rec), str(tmp_path)]):
        with pytest.raises(SystemExit):
            record_pairs(ap, ap.parse_args(argv))
