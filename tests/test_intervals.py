"""Bootstrap intervals over scenes: the weighted mAP against the plain one (independent
implementation), duplicated scenes, paired differences and the gap share."""

from __future__ import annotations

import numpy as np
import pytest

from ossid.evaluation import TargetResult, ar_from_counts, mean_ap
from ossid.run.units import (
    DetectionUnits,
    bench_intervals,
    scene_draws,
    weighted_map,
)


def random_units(rng, n_scenes=5, per_scene=40, n_obj=4, p_tp=0.6):
    scene = np.repeat(np.arange(n_scenes), per_scene)
    obj = rng.integers(1, n_obj + 1, len(scene))
    score = rng.random(len(scene))
    score[rng.random(len(scene)) < 0.1] = -np.inf  # no box
    tp = (rng.random(len(scene)) < p_tp) & np.isfinite(score)
    return DetectionUnits(scene, obj, score, tp)


def as_results(u: DetectionUnits, copies: dict[int, int]):
    """TargetResults of the units, each scene repeated ``copies[scene]`` times (boxes chosen
    so that IoU with the GT box is 1 for tp and 0 otherwise)."""
    out, gt = [], (0.0, 0.0, 10.0, 10.0)
    for i in range(len(u.scene)):
        for c in range(copies.get(int(u.scene[i]), 0)):
            if not np.isfinite(u.score[i]):
                out.append(TargetResult(i * 10 + c, int(u.obj[i]), gt, None))
                continue
            box = gt if u.tp[i] else (20.0, 20.0, 30.0, 30.0)
            out.append(TargetResult(i * 10 + c, int(u.obj[i]), gt, box, float(u.score[i])))
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_weighted_map_equals_mean_ap_on_expanded_copies(seed):
    rng = np.random.default_rng(seed)
    u = random_units(rng)
    ones = {s: 1 for s in range(5)}
    assert weighted_map(u, ones) == pytest.approx(mean_ap(as_results(u, ones))["map50"])
    draw = {0: 2, 2: 1, 4: 2}
    assert weighted_map(u, {k: float(v) for k, v in draw.items()}) == pytest.approx(
        mean_ap(as_results(u, draw))["map50"]
    )


def test_scene_draws_are_seeded_and_resample_all_scenes():
    a, b = scene_draws([3, 1, 2], 50, seed=4), scene_draws([3, 1, 2], 50, seed=4)
    assert a == b
    assert all(sum(d.values()) == 3 and set(d) <= {1, 2, 3} for d in a)
    assert any(len(d) < 3 for d in a)  # some draws repeat a scene


def test_intervals_contain_the_point_and_a_paired_difference_is_tighter():
    rng = np.random.default_rng(7)
    base = random_units(rng, n_scenes=6, p_tp=0.4)
    # "better": the same targets, the same per-scene difficulty, more of them correct
    better = DetectionUnits(base.scene, base.obj, base.score, base.tp | (rng.random(240) < 0.3))
    better = DetectionUnits(
        better.scene, better.obj, better.score, better.tp & np.isfinite(better.score)
    )
    counts = {
        v: {
            s: {"n": 10, "vsd": [[k] * 10] * 10, "mssd": [k] * 10, "mspd": [k] * 10}
            for s in range(6)
        }
        for v, k in (("a", 5), ("b", 3))
    }
    out = bench_intervals(
        {"a": better, "b": base, "top": better},
        counts,
        [("map50", "a", "b"), ("ar", "a", "b")],
        shares=[("a", "b", "top")],
        n_boot=300,
    )
    for v in ("a", "b"):
        s = out["variants"][v]["map50"]
        assert s["ci95"][0] <= s["value"] <= s["ci95"][1]
        assert s["targets"] == 240 and s["scenes"] == 6
    d = out["differences"]["map50: a - b"]
    assert d["value"] > 0 and d["ci95"][0] > 0
    assert out["differences"]["ar: a - b"]["value"] == pytest.approx(20.0)
    assert out["differences"]["ar: a - b"]["ci95"] == pytest.approx([20.0, 20.0])
    assert out["variants"]["a"]["ar"]["value"] == pytest.approx(
        ar_from_counts(list(counts["a"].values()))
    )
    assert out["shares"]["a of b..top"]["value"] == pytest.approx(100.0)


def test_the_table_shows_each_interval_and_difference():
    from ossid.run import table_md

    metrics = {
        v: {"det_map50": m, "seg_miou": 1.0, "pose_ar": 2.0, "ms_per_frame": 3.0, "labels": 4}
        for v, m in (("baseline", 10.0), ("ossid", 15.0))
    }
    summary = {"value": 0.0, "ci95": [1.25, 2.5], "targets": 7, "scenes": 3}
    intervals = {
        "variants": {v: {"map50": {**summary, "ci95": [8.0, 12.0]}} for v in metrics},
        "differences": {"map50: ossid - baseline": {**summary, "value": 5.0}},
        "shares": {},
    }
    md = table_md(metrics, intervals)
    assert "| Detection mAP@0.5 | 10.0 [8.0, 12.0] | 15.0 [8.0, 12.0] |" in md
    assert "| map50: ossid - baseline | +5.0 | [+1.2, +2.5] | 7 |" in md
    assert "over 3 scenes" in md
    assert "[" not in table_md(metrics).split("Pose AR")[1]  # no intervals: plain figures


def test_detection_units_round_trip_through_json():
    import json

    u = random_units(np.random.default_rng(3))
    back = DetectionUnits.from_dict(json.loads(json.dumps(u.to_dict())))
    for a, b in zip((u.scene, u.obj, u.score, u.tp), (back.scene, back.obj, back.score, back.tp)):
        np.testing.assert_array_equal(a, b)
    assert back.score.dtype == float and back.tp.dtype == bool


def test_malformed_calibration_records_name_the_file(tmp_path, capsys):
    from ossid.cli.main import main

    bad = tmp_path / "records.json"
    for text in ("{not json", '{"a": 1}'):
        bad.write_text(text)
        args = ["calibrate-scorer", "--data", str(tmp_path), "--records", str(bad)]
        args += ["--plot", str(tmp_path / "p.png")]
        assert main(args) == 2
        assert str(bad) in capsys.readouterr().err
        assert not (tmp_path / "p.png").exists()
