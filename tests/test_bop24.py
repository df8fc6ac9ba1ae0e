"""BOP 2024 6D-detection AP (:mod:`ossid.evaluation.bop24`): hand-computed answers. The BOP
toolkit's own ``scripts/eval_bop24_pose.py`` scores a simulated run end to end the same way in
``tests/test_bop24_toolkit.py`` (optional: it needs a checkout of the toolkit, ``BOP_TOOLKIT``)."""

from __future__ import annotations

import numpy as np
import pytest

from ossid.evaluation import (
    ErrorBlock,
    ResultRow,
    detection_ap,
    evaluate_pose_detection,
    greedy_matches,
    interpolated_ap,
    pooled_detection_ap,
    write_results_csv,
)
from tests.test_eval_pose import GT_T, toy_dataset  # noqa: F401 (the fixture)


def test_interpolated_ap_reads_the_envelope_at_101_recall_points():
    # the BOP toolkit's own example (score.py): hits F T T F T F of 6 targets
    tp = np.array([False, True, True, False, True, False])
    ctp, cfp = np.cumsum(tp), np.cumsum(~tp)
    # envelope 2/3 up to recall 1/3 (34 points), 0.6 up to 1/2 (17), then nothing (50)
    assert interpolated_ap(ctp / 6, ctp / (ctp + cfp)) == pytest.approx(
        (34 * 2 / 3 + 17 * 0.6) / 101
    )
    assert interpolated_ap([], []) == 0.0


def test_greedy_matching_takes_the_lowest_error_in_score_order():
    errors = np.array([[0.3, 0.1], [0.05, 0.2], [0.4, 0.45]])
    # estimate 1 (score 0.9) first takes GT 0; estimate 0 then GT 1; estimate 2 nothing < 0.35
    assert greedy_matches([0.5, 0.9, 0.1], errors, 0.35).tolist() == [1, 0, -1]


def test_an_estimate_matched_to_a_barely_visible_instance_is_ignored():
    faint = ErrorBlock(1, np.array([0.9]), np.array([[0.0]]), np.array([False]))
    seen = ErrorBlock(1, np.array([0.5]), np.array([[0.0]]), np.array([True]))
    assert detection_ap([faint, seen], [0.1], {1: 1}) == {1: pytest.approx(1.0)}
    absent = ErrorBlock(1, np.array([0.95]), np.zeros((1, 0)), np.zeros(0, bool))
    # an estimate of an object not in its image ranks first: precision 1/2 at recall 1
    assert detection_ap([absent, seen], [0.1], {1: 1}) == {1: pytest.approx(0.5)}


def test_toy_case_with_a_false_positive_and_a_shifted_pose(toy_dataset, tmp_path):  # noqa: F811
    rows = [
        ResultRow(0, 0, 1, 0.95, np.eye(3), GT_T[0] + [200.0, 0.0, 0.0], 0.1),  # nothing there
        ResultRow(0, 0, 1, 0.9, np.eye(3), GT_T[0], 0.1),  # GT 0 exactly
        ResultRow(0, 0, 1, 0.8, np.eye(3), GT_T[1] + [11.0, 0.0, 0.0], 0.1),  # GT 1, 11 mm off
    ]
    write_results_csv(tmp_path / "r.csv", rows)
    out = evaluate_pose_detection(toy_dataset, tmp_path / "r.csv")
    # 11 mm is 0.159 of the cube's diameter (40 sqrt 3 mm): a hit at MSSD 0.2..0.5 (7 of 10
    # thresholds); at most 100 x 11 / 480 = 2.29 px (the cube's nearest corners) at 64 px wide,
    # 22.9 px at 640: a hit at MSPD 25..50 (6 of 10).
    # With the hit: FP, TP, TP of 2 -> 2/3 at every recall point; without: FP, TP, FP ->
    # 1/2 up to recall 1/2 (51 points) and 0 above.
    hit, miss = 2 / 3, 51 * 0.5 / 101
    assert out["map_mssd"] == pytest.approx(100 * (7 * hit + 3 * miss) / 10)
    assert out["map_mspd"] == pytest.approx(100 * (6 * hit + 4 * miss) / 10)
    assert out["map"] == pytest.approx((out["map_mssd"] + out["map_mspd"]) / 2)
    assert out["num_targets"] == 2 and out["num_estimates"] == 3


def test_one_dataset_pooled_gives_its_own_figures(toy_dataset, tmp_path):  # noqa: F811
    rows = [
        ResultRow(0, 0, 1, 0.95, np.eye(3), GT_T[0] + [200.0, 0.0, 0.0], 0.1),
        ResultRow(0, 0, 1, 0.9, np.eye(3), GT_T[0], 0.1),
        ResultRow(0, 0, 1, 0.8, np.eye(3), GT_T[1] + [11.0, 0.0, 0.0], 0.1),
    ]
    write_results_csv(tmp_path / "r.csv", rows)
    out = evaluate_pose_detection(toy_dataset, tmp_path / "r.csv")
    pooled = pooled_detection_ap([out["units"]])
    for k in ("map", "map_mssd", "map_mspd"):
        assert pooled[k] == pytest.approx(out[k])
    # counted twice (a bootstrap draw): the same precision at every recall, the same AP
    assert pooled_detection_ap([out["units"]], [2])["map"] == pytest.approx(out["map"])


def unit(obj, scores, match, n_targets):
    """Units of one error type used for both (thresholds: every column the same)."""
    one = {"obj": [obj] * len(scores), "score": scores, "match": [[m] * 10 for m in match]}
    return {"mssd": one, "mspd": one, "n_targets": n_targets}


def test_an_object_absent_from_one_dataset_gets_its_false_positives_there():
    shown = unit(1, [0.5], [1], {1: 1})  # the object shown once and found
    absent = unit(1, [0.9], [0], {})  # a dataset without it: its estimate is wrong
    assert pooled_detection_ap([shown])["map"] == pytest.approx(100.0)
    # pooled: FP (0.9) then TP (0.5): precision 1/2 at recall 1
    assert pooled_detection_ap([shown, absent])["map"] == pytest.approx(50.0)
    # alone, the absent dataset has no target: nothing to average
    assert np.isnan(pooled_detection_ap([absent])["map"])
    # a draw without the absent dataset; an ignored match (-1) counts for nothing
    assert pooled_detection_ap([shown, absent], [1, 0])["map"] == pytest.approx(100.0)
    assert pooled_detection_ap([shown, unit(1, [0.9], [-1], {})])["map"] == pytest.approx(100.0)
