"""Crops, multi-instance picking, score calibration and the pose CLI's error handling."""

from __future__ import annotations

import numpy as np
import pytest

from ossid.cli import main
from ossid.pose import choose_threshold, distinct_top, enlarge, load_scorer, ossid_crop
from sim.transforms import make_T
from tests.helpers import paper_adapt


def test_enlarge_about_the_centre_and_clip():
    assert enlarge((10, 20, 30, 60), 1.2) == pytest.approx((8, 16, 32, 64))
    assert enlarge((0, 0, 10, 10), 2.0, (8, 100)) == pytest.approx((0, 0, 15, 8))


def test_ossid_crop_is_the_union_of_confident_boxes_and_the_top_one():
    boxes = np.array([[10, 10, 20, 20], [50, 50, 60, 60], [80, 0, 90, 10]], float)
    m = ossid_crop(boxes, np.array([0.3, 0.7, 0.2]), (100, 100))
    # the top box (first, even at 0.3) and the 0.7 box, each 1.2x: 12 x 12 pixels
    assert m[9:21, 9:21].all() and m[49:61, 49:61].all()
    assert not m[:, 75:].any()
    assert m.sum() == 2 * 12 * 12


def test_ossid_crop_keeps_at_most_max_boxes_best_first():
    boxes = np.array([[10, 10, 20, 20], [50, 50, 60, 60], [80, 20, 90, 30]], float)
    scores = np.array([0.9, 0.7, 0.6])
    assert ossid_crop(boxes, scores, (100, 100), 0.5).sum() == 3 * 12 * 12
    two = ossid_crop(boxes, scores, (100, 100), 0.5, max_boxes=2)
    assert two.sum() == 2 * 12 * 12 and not two[:, 75:].any()
    one = ossid_crop(boxes, scores, (100, 100), 0.5, max_boxes=1)
    assert one.sum() == 12 * 12 and one[15, 15]


def test_distinct_top_skips_poses_of_the_same_instance():
    T = np.stack([make_T(np.eye(3), [x, 0, 1]) for x in (0.0, 0.01, 0.2, 0.5)])
    picked = distinct_top(T, np.array([4.0, 3.0, 2.0, 1.0]), 3, diameter_m=0.1)
    assert picked == [0, 2, 3]


def test_threshold_is_the_lowest_score_meeting_the_precision_bar():
    # scores 10..1; the top 6 are correct, then wrong, correct, wrong, wrong
    ok = [1, 1, 1, 1, 1, 1, 0, 1, 0, 0]
    recs = [
        {"score": float(10 - k), "mssd_frac": 0.02 if c else 0.5, "t_err_mm": 5.0}
        for k, c in enumerate(ok)
    ]
    c = choose_threshold(recs, min_precision=0.85, min_accepted=3)
    # accepting 8 gives 7/8 = 0.875 >= 0.85; 9 gives 7/9 < 0.85
    assert c["threshold"] == 3.0 and c["accepted"] == 8
    assert c["precision"] == pytest.approx(7 / 8)
    assert choose_threshold(recs, min_precision=0.99, min_accepted=7)["threshold"] is None
    big_err = [dict(r, t_err_mm=50.0) for r in recs]
    assert choose_threshold(big_err, min_precision=0.5)["threshold"] is None


def test_threshold_on_the_confidence_with_translation_correctness():
    # confidence ranks the other way round from the score; the two wrong-rotation poses
    # (MSSD 0.5) have right translations (0.02 d), so they count as correct labels
    recs = [
        {
            "score": float(k),
            "confidence": 1.0 - 0.1 * k,
            "mssd_frac": 0.5 if k in (1, 2) else (0.02 if k < 6 else 0.5),
            "t_err_frac": 0.02 if k < 6 else 0.5,
            "t_err_mm": 5.0,
        }
        for k in range(10)
    ]
    by_conf = choose_threshold(recs, 0.99, min_accepted=3, key="confidence", correct="translation")
    assert by_conf["threshold"] == pytest.approx(0.5) and by_conf["accepted"] == 6
    assert by_conf["on"] == "confidence"
    # with MSSD correctness the top-3 hold 2 wrong poses: no set reaches 0.99 precision
    assert choose_threshold(recs, 0.99, min_accepted=3, key="confidence")["threshold"] is None


def test_bad_scorer_files_are_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such scorer"):
        load_scorer(tmp_path / "missing.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not torch")
    with pytest.raises(ValueError, match="bad.pt"):
        load_scorer(bad)


def test_cli_reports_bad_region_and_missing_data(tmp_path, capsys):
    bad = ["estimate-poses", "--data", str(tmp_path), "--region", "diagonal"]
    assert main([*bad, "--out", str(tmp_path / "r.csv")]) == 2
    err = capsys.readouterr().err
    assert "--region" in err and "diagonal" in err and not (tmp_path / "r.csv").exists()
    assert (
        main(["estimate-poses", "--data", str(tmp_path / "none"), "--out", str(tmp_path / "r.csv")])
        == 2
    )
    assert "error" in capsys.readouterr().err
    assert (
        main(
            [
                "eval-pose",
                "--data",
                str(tmp_path / "none"),
                "--results",
                str(tmp_path / "r.csv"),
                "--out",
                str(tmp_path / "o.json"),
            ]
        )
        == 2
    )


def test_adapt_rejects_bad_settings_and_inputs_before_writing(tmp_path, capsys):
    out = tmp_path / "run"
    cfg = "ossid"  # the shipped recipe, by name
    for args, needle in (
        (["variants=[bogus]"], "key 'variants'"),
        (["adapt.lr=0"], "key 'adapt.lr'"),
        (["--data", str(tmp_path / "none")], "models_names.json"),
    ):
        assert main(["adapt", cfg, "--out", str(out), *args]) == 2
        assert needle in capsys.readouterr().err
        assert not out.exists()


def _brute_joint(recs, min_precision, min_accepted=10):
    """Every (confidence, score) pair of thresholds just below a record's value, by hand."""
    best = (0, None)
    cs = [-np.inf] + [np.nextafter(r["confidence"], -np.inf) for r in recs]
    ss = [-np.inf] + [np.nextafter(r["score"], -np.inf) for r in recs]
    for tc in cs:
        for ts in ss:
            acc = [r for r in recs if r["confidence"] > tc and r["score"] > ts]
            if len(acc) < min_accepted:
                continue
            prec = sum(r["t_err_frac"] < 0.1 for r in acc) / len(acc)
            if prec >= min_precision and np.mean([r["t_err_mm"] for r in acc]) < 20.0:
                if len(acc) > best[0]:
                    best = (len(acc), prec)
    return best


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_joint_thresholds_accept_the_most_at_the_precision_bar(seed):
    from ossid.pose import check_thresholds, choose_joint

    rng = np.random.default_rng(seed)
    recs = []
    for _ in range(60):
        right = rng.random() < 0.5
        # right poses: higher confidence and score on average; some wrong ones fool one of them
        c = rng.normal(0.6 if right else 0.4, 0.15)
        s = rng.normal(4.0 if right else 2.0, 1.0)
        e = rng.uniform(0.0, 0.09) if right else rng.uniform(0.15, 1.0)
        recs.append(
            {"confidence": c, "score": s, "t_err_frac": e, "t_err_mm": 5.0 if right else 12.0}
        )
    got = choose_joint(recs, min_precision=0.9)
    n_best, _ = _brute_joint(recs, 0.9)
    assert got["accepted"] == n_best
    check = check_thresholds(recs, {k: got[k] for k in ("confidence", "score")})
    assert check["accepted"] == got["accepted"]
    assert check["precision"] == pytest.approx(got["precision"]) and got["precision"] >= 0.9
    assert choose_joint(recs, min_precision=1.01)["confidence"] is None


def test_a_calibration_that_finds_only_the_joint_pair_has_found_a_bar():
    from ossid.pose import any_bar_found

    none = {"score": {"threshold": None}, "confidence": {"threshold": None}}
    assert not any_bar_found({**none, "joint": {"confidence": None, "score": None}})
    assert any_bar_found({**none, "joint": {"confidence": 0.52, "score": 2.9}})
    assert any_bar_found({**none, "confidence": {"threshold": 0.6}, "joint": {"confidence": None}})
    assert not any_bar_found({})


def test_a_full_frame_calibration_is_stored_apart_and_used_for_full_frame_poses(tmp_path):
    """``calibrate-scorer --region full`` stores its confidence bar as full_frame_threshold
    and leaves the crop thresholds; the loop takes it when its config leaves it unset."""
    from ossid.pose import PointScorer, save_scorer, write_threshold
    from ossid.run import calibrated_thresholds

    path = tmp_path / "s.pt"
    save_scorer(PointScorer(), path, {})
    crop = {
        "score": {"threshold": -16.7},
        "confidence": {"threshold": 0.6},
        "joint": {"confidence": 0.6, "score": -16.7},
    }
    write_threshold(path, crop, [{"n": 1}])
    full = {
        "score": {"threshold": -3.0},
        "confidence": {"threshold": None},
        "joint": {"confidence": 0.8, "score": -18.0},
    }
    write_threshold(path, full, [{"n": 2}], {"sampling": "coarse"})
    meta = load_scorer(path).meta
    assert meta["confidence_threshold"] == 0.6 and meta["threshold"] == -16.7
    assert meta["joint_threshold"] == {"confidence": 0.6, "score": -16.7}
    assert meta["full_frame_threshold"] == {"score": -3.0, "confidence": None, "joint": 0.8}
    assert meta["full_frame_calibration"]["sampling"] == "coarse"
    got = calibrated_thresholds(paper_adapt(accept={"quantity": "joint"}), meta)
    assert (got.threshold, got.score_threshold, got.full_frame_threshold) == (0.6, -16.7, 0.8)
    mine = calibrated_thresholds(
        paper_adapt(accept={"quantity": "joint", "full_frame_threshold": 0.7}), meta
    )
    assert mine.full_frame_threshold == 0.7
    score = calibrated_thresholds(paper_adapt(accept={"quantity": "score"}), meta)
    assert score.full_frame_threshold == -3
    assert calibrated_thresholds(paper_adapt(), meta).full_frame_threshold is None  # none met
    assert calibrated_thresholds(paper_adapt(), {}).full_frame_threshold is None
