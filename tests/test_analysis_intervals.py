"""The one bootstrap (:mod:`ossid.common.bootstrap`): its draws, the intervals of known
answers, and the experiment's intervals built on it giving the bytes they gave before."""

from __future__ import annotations

import numpy as np
import pytest

from ossid.common import bootstrap, draw_indices, interval_of_mean, mean_ci, ratio_of_differences
from ossid.experiment import mean_interval as results_mean_interval
from ossid.run import scene_draws


def test_draws_are_seeded_and_resample_every_unit_with_replacement():
    a = draw_indices(3, 500, np.random.default_rng(7))
    b = draw_indices(3, 500, np.random.default_rng(7))
    assert a.shape == (500, 3) and a.dtype.kind == "i" and (a == b).all()
    assert set(np.unique(a)) == {0, 1, 2}
    assert any(len(set(r)) < 3 for r in a.tolist())  # some draws repeat a unit
    assert draw_indices(0, 4, np.random.default_rng(0)).shape == (4, 0)
    with pytest.raises(ValueError):
        draw_indices(-1, 4, np.random.default_rng(0))


def test_the_interval_of_two_streams_is_the_analytic_one():
    # two streams 0 and 10: a draw's mean is 0, 5 or 10 with odds 1:2:1, so the 2.5th and
    # 97.5th percentiles of enough draws are the extremes
    lo, hi = mean_ci([0.0, 10.0], 4000, np.random.default_rng(0))
    assert (lo, hi) == (0.0, 10.0)
    s = interval_of_mean([0.0, None, float("nan"), 10.0], 4000, np.random.default_rng(0))
    assert s.value == 5.0 and s.ci95 == (0.0, 10.0) and s.n == 2
    assert interval_of_mean([None], 10, np.random.default_rng(0)).to_dict() == {
        "value": None,
        "ci95": [None, None],
        "n": 0,
    }


def test_a_paired_statistic_reads_every_column_at_the_same_draw():
    # b = a + 3 on every stream: a paired difference is 3 at every draw, however far the
    # streams swing
    a = [1.0, 50.0, 7.0, 90.0]
    b = [x + 3.0 for x in a]
    point, draws = bootstrap(lambda x, y: (y - x).mean(-1), [a, b], 300, np.random.default_rng(1))
    assert point == pytest.approx(3.0) and np.allclose(draws, 3.0)
    with pytest.raises(ValueError, match="length"):
        bootstrap(lambda x, y: x.mean(-1), [a, b[:2]], 10, np.random.default_rng(1))
    # share of the b-to-c gap: (a - b) / (c - b) of the means, in percent
    share = ratio_of_differences(np.array([[16.0]]), np.array([[10.0]]), np.array([[30.0]]))
    assert share.tolist() == [30.0]


def test_the_experiments_intervals_give_the_bytes_of_their_former_draws():
    # the draws results.json and the run intervals made before they shared one bootstrap
    v = [3.0, 8.5, 1.25, 9.0, 4.0]
    rng = np.random.default_rng(0)
    old = np.asarray(v)[rng.integers(0, 5, size=(2000, 5))].mean(axis=1)
    lo, hi = np.percentile(old, [2.5, 97.5])
    assert results_mean_interval(v)["ci95"] == [float(lo), float(hi)]
    rng = np.random.default_rng(4)
    scenes = [11, 3, 7]
    former = []
    for _ in range(50):
        counts = np.bincount(rng.integers(0, 3, 3), minlength=3)
        former.append({s: float(c) for s, c in zip(sorted(scenes), counts) if c})
    assert scene_draws(scenes, 50, seed=4) == former
