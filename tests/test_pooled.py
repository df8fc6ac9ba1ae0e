"""The streams of an experiment cell pooled as one test set (:mod:`ossid.experiment.pooled`):
an object's estimates in a stream that does not show it become false positives; hand-made
units with known answers; the percentile interval holds the point; missing units give None."""

from __future__ import annotations

import numpy as np
import pytest

from ossid.experiment import pooled_figures, pooled_md


def pose_units(obj, score, match, n_targets):
    one = {"obj": [obj], "score": [score], "match": [[match] * 10]}
    return {"mssd": one, "mspd": one, "n_targets": n_targets}


def det_units(obj, score, tp, n_gt):
    return {
        "scene": [0],
        "obj": [obj],
        "score": [score],
        "tp": [tp],
        "n_gt": [n_gt],
        "interp": "coco",
    }


def summary(shown: bool, score: float):
    """A stream: object 1 shown and found at ``score``, or absent with a wrong estimate."""
    if shown:
        return {
            "_det_units": det_units(1, score, True, 1.0),
            "_pose_det_units": pose_units(1, score, 1, {1: 1}),
        }
    return {
        "_det_units": det_units(1, score, False, 0.0),
        "_pose_det_units": pose_units(1, score, 0, {}),
    }


def test_an_absent_stream_s_estimate_is_a_false_positive_of_the_pooled_set():
    # a: the absent stream's estimate outranks the true one (0.9 > 0.5): precision 1/2 at
    # recall 1; b: it ranks below (0.1): AP 1
    per_variant = {
        "a": [summary(True, 0.5), summary(False, 0.9)],
        "b": [summary(True, 0.5), summary(False, 0.1)],
    }
    out = pooled_figures(per_variant, ["b-a"], n_boot=50)
    for key in ("det_ap_fp", "pose_det_ap"):
        assert out["variants"]["a"][key]["mean"] == pytest.approx(50.0)
        assert out["variants"]["b"][key]["mean"] == pytest.approx(100.0)
        assert out["differences"][f"b-a:{key}"]["mean"] == pytest.approx(50.0)
        lo, hi = out["variants"]["a"][key]["ci95"]
        assert lo <= 50.0 <= hi and hi <= 100.0  # draws without the absent stream: 100
    # each stream alone: the absent one has no target (NaN draws are left out)
    alone = pooled_figures({"a": per_variant["a"][:1]}, [], n_boot=10)
    assert alone["variants"]["a"]["det_ap_fp"]["mean"] == pytest.approx(100.0)


def test_runs_without_units_give_none_and_no_table():
    out = pooled_figures({"a": [{}, {}]}, [], n_boot=10)
    assert out["variants"]["a"]["pose_det_ap"] == {"mean": None, "ci95": [None, None]}
    results = {"cells": [{"levels": {}, "pooled": out}], "variants": ["a"]}
    assert pooled_md(results, [], "| ") == []
    with_units = pooled_figures({"a": [summary(True, 0.5)]}, [], n_boot=10)
    results["cells"][0]["pooled"] = with_units
    text = "\n".join(pooled_md(results, [], "| "))
    assert "streams pooled" in text and "100.0" in text


def test_the_same_draws_pair_the_variants():
    per_variant = {"a": [summary(True, 0.5), summary(False, 0.9), summary(True, 0.7)]}
    per_variant["b"] = list(per_variant["a"])
    out = pooled_figures(per_variant, ["b-a"], n_boot=100)
    d = out["differences"]["b-a:pose_det_ap"]
    assert d["mean"] == 0.0 and d["ci95"] == [0.0, 0.0]
    assert np.isfinite(out["variants"]["a"]["pose_det_ap"]["ci95"][0])
