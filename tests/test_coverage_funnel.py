"""``ossid analyze funnel`` (:mod:`ossid.analysis.funnel`): the funnel's counts on hand-made
targets with known answers, the bar grid and the records/DATA arguments."""

from __future__ import annotations

from dataclasses import replace

import pytest

from ossid.analysis import TargetRow, bar_grid, check_record_pairs, funnel
from ossid.cli.main import main
from ossid.online import AcceptConfig, AdaptConfig, searched_full_frame

# the bars of these tests: confidence 0.1, score -25, colour 0.6, no support test
BARS = AcceptConfig(threshold=0.1, score_threshold=-25.0, colour=0.6, support=None)


def row(
    hit,
    right,
    labelled,
    conf=0.5,
    score=-10.0,
    app=0.9,
    posed=True,
    below=None,
    carried=False,
    full_frame=False,
):
    return TargetRow(
        hit=hit,
        posed=posed,
        right=right,
        labelled=labelled,
        confidence=conf,
        score=score,
        appearance=app,
        below=below,
        carried=carried,
        full_frame=full_frame,
    )


def test_the_funnel_counts_each_stage_and_the_bars_of_the_right_poses_it_rejected():
    rows = [
        row(True, True, True),  # found, right, labelled
        row(False, True, True, carried=True),  # right outside the top box, a carried label
        row(True, True, False, app=0.5),  # right, rejected by the colour bar alone
        row(True, True, False, score=-30.0, app=0.4),  # rejected by score and colour
        row(False, True, False, conf=0.05),  # rejected by the confidence bar alone
        row(True, False, True, carried=True),  # a wrong (carried) label
        row(True, False, False),  # wrong pose, rejected
        row(False, False, False, posed=False),  # no pose at all
    ]
    out = funnel(rows, BARS)
    assert out["targets"] == 8
    assert out["hit"] == 5
    assert out["right"] == 5 and out["right_hit"] == 3 and out["right_miss"] == 2
    assert out["wrong_hit"] == 2
    assert out["labelled"] == 3 and out["labelled_right"] == 2
    assert out["carried"] == 2 and out["carried_right"] == 1
    assert out["right_rejected"] == 3
    # the loop's filters by name: the joint bar (confidence and score) and the colour bar
    assert out["rejected_by"] == {"bar": 2, "colour": 2, "only": {"bar": 1, "colour": 1}}
    # with the support test on, a row without a recorded share fails it too
    with_support = funnel(rows, replace(BARS, support=0.2))["rejected_by"]
    assert with_support["support"] == 3 and with_support["only"]["support"] == 0


def test_the_grid_counts_the_poses_each_pair_of_bars_accepts_and_the_right_ones():
    rows = [
        row(True, True, True, score=-10.0, app=0.9, below=0.0),
        row(True, True, False, score=-28.0, app=0.9, below=0.0),  # passes score -30 only
        row(True, False, False, score=-10.0, app=0.45, below=0.0),  # passes colour 0.4 only
        row(True, False, True, score=-10.0, app=0.9, below=0.5),  # behind the table
        row(True, True, False, conf=0.05, below=0.0),  # under the confidence bar
        row(False, False, False, posed=False),
    ]
    grid = bar_grid(rows, BARS, [-25.0, -30.0], [0.5, 0.4])
    got = {(g["score"], g["appearance"]): (g["accepted"], g["right"]) for g in grid}
    assert got == {
        (-25.0, 0.5): (2, 1),
        (-25.0, 0.4): (3, 1),
        (-30.0, 0.5): (3, 2),
        (-30.0, 0.4): (4, 2),
    }
    # with the support test, the pose behind the table is out; a run without the test
    # recorded no share (None) and is never counted as passing it
    supported = replace(BARS, support=0.2)
    grid = bar_grid(rows, supported, [-30.0], [0.4])
    assert (grid[0]["accepted"], grid[0]["right"]) == (3, 2)
    rows[0] = row(True, True, True, score=-10.0, app=0.9, below=None)
    grid = bar_grid(rows, supported, [-30.0], [0.4])
    assert (grid[0]["accepted"], grid[0]["right"]) == (2, 1)


def test_the_grid_applies_the_full_frame_bar_to_full_frame_poses():
    rows = [
        row(True, True, False, conf=0.15, full_frame=True),  # above 0.1, under 0.2
        row(True, True, False, conf=0.15),  # the same pose in a crop
        row(True, False, False, conf=0.25, full_frame=True),  # above both
    ]
    grid = bar_grid(rows, BARS, [-25.0], [0.6])
    assert (grid[0]["accepted"], grid[0]["right"]) == (3, 2)
    grid = bar_grid(rows, replace(BARS, full_frame_threshold=0.2), [-25.0], [0.6])
    assert (grid[0]["accepted"], grid[0]["right"]) == (2, 1)
    assert funnel(rows, replace(BARS, full_frame_threshold=0.2))["rejected_by"]["bar"] == 1


def test_which_targets_a_finished_run_searched_on_the_full_frame():
    ossid = AdaptConfig(variant="ossid")
    warm = ossid.policy.warmup_targets
    assert searched_full_frame(ossid, 0, 0.9) == (warm > 0)
    assert searched_full_frame(ossid, warm, None)  # no box: the full frame
    assert not searched_full_frame(ossid, warm, 0.9)
    conf = AdaptConfig(variant="ossid_conf_filter")
    bar = conf.policy.conf_filter
    assert searched_full_frame(conf, warm, bar) and not searched_full_frame(conf, warm, bar + 0.1)
    assert searched_full_frame(AdaptConfig(variant="zephyr"), 5, None)


def test_record_pairs_name_what_is_missing(tmp_path, capsys):
    data = tmp_path / "data"
    data.mkdir()
    (data / "ossid_dataset.json").write_text("{}")
    rec = tmp_path / "records.json"
    rec.write_text("[]")
    assert check_record_pairs([str(rec), str(data)]) == [(str(rec), str(data))]
    for argv, named in (
        ([str(rec)], "pairs"),
        ([str(tmp_path / "no.json"), str(data)], "no.json"),
        ([str(rec), str(tmp_path)], "ossid_dataset.json"),
    ):
        with pytest.raises(ValueError, match=named):
            check_record_pairs(argv)
        # the command refuses them the same way, before any work: exit code 2, named
        with pytest.raises(SystemExit) as exc:
            main(["analyze", "funnel", *argv])
        assert exc.value.code == 2 and named in capsys.readouterr().err
