"""The project's one bootstrap: 95% percentile intervals over streams.

Every interval the project reports resamples its independent units (streams, or the scenes
of a run, each one stream) with replacement: a draw picks as many units as there are, and a
statistic of several per-stream columns (OSSID and the baseline on the same streams) reads
every column at the same draw, so stream-to-stream swings cancel in a paired figure. The
interval is the 2.5th to 97.5th percentile of the statistic over the draws.

The generator is passed in, seeded by the caller: the same input and seed give the same
bytes. :func:`draw_indices` is the single place draws are made; ``ossid.experiment``'s scene
draws (:func:`ossid.run.units.scene_draws`) and results' means
(:func:`ossid.experiment.results.mean_interval`) are built on it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

N_BOOT = 2000  # draws of an experiment's results.json intervals
N_BOOT_ANALYSIS = 10000  # draws of ``ossid analyze`` (and of the gap share in results.json)


@dataclass(frozen=True)
class Interval:
    """A statistic over ``n`` streams: ``value`` (its point, None when undefined) and
    ``ci95`` (lo, hi) of its 95% bootstrap interval (None, None when undefined)."""

    value: float | None
    ci95: tuple[float | None, float | None]
    n: int

    def to_dict(self) -> dict:
        """JSON-ready: ``value``, ``ci95`` [lo, hi], ``n``."""
        return {"value": self.value, "ci95": list(self.ci95), "n": self.n}


def draw_indices(n: int, n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """(n_boot, n) int: ``n_boot`` draws of ``n`` units with replacement, each row a draw
    of unit indices in [0, n) ((n_boot, 0) when there are no units)."""
    if n < 0:
        raise ValueError(f"a bootstrap of {n} units")
    return rng.integers(0, n, (n_boot, n))


def percentile_ci(draws: np.ndarray) -> tuple[float, float]:
    """(lo, hi): the 2.5th and 97.5th percentiles of a statistic's (n_boot,) draws."""
    lo, hi = np.percentile(np.asarray(draws, float), [2.5, 97.5])
    return float(lo), float(hi)


def bootstrap(
    stat: Callable[..., np.ndarray],
    columns: Sequence[Sequence[float]],
    n_boot: int,
    rng: np.random.Generator,
) -> tuple[float, np.ndarray]:
    """Paired bootstrap of ``stat`` over per-stream ``columns`` (each (n,), the same
    streams in the same order). ``stat`` takes one (k, n) array per column (k resamples)
    and returns (k,); returns (its point on the streams as given, its (n_boot,) draws)."""
    cols = [np.asarray(c, float) for c in columns]
    n = len(cols[0])
    if any(len(c) != n for c in cols):
        raise ValueError(f"paired columns differ in length: {[len(c) for c in cols]}")
    idx = draw_indices(n, n_boot, rng)
    whole = np.arange(n)[None]
    point = float(np.asarray(stat(*(c[whole] for c in cols)))[0])
    return point, np.asarray(stat(*(c[idx] for c in cols)), float)


def _row_mean(x: np.ndarray) -> np.ndarray:
    return x.mean(-1)


def mean_ci(values: Sequence[float], n_boot: int, rng: np.random.Generator) -> tuple[float, float]:
    """(lo, hi): the 95% bootstrap interval of the mean of per-stream ``values`` (n,)."""
    _, draws = bootstrap(_row_mean, [values], n_boot, rng)
    return percentile_ci(draws)


def finite(values: Sequence[float | None]) -> list[float]:
    """The entries of ``values`` that are numbers and finite (None and NaN dropped)."""
    return [float(x) for x in values if x is not None and math.isfinite(x)]


def interval_of_mean(
    values: Sequence[float | None], n_boot: int, rng: np.random.Generator
) -> Interval:
    """The mean of the finite ``values`` and its 95% interval; value None when none is."""
    v = finite(values)
    if not v:
        return Interval(None, (None, None), 0)
    return Interval(float(np.mean(v)), mean_ci(v, n_boot, rng), len(v))


def ratio_of_differences(a, b, c) -> np.ndarray:
    """100 (mean a - mean b) / (mean c - mean b) per row of (k, n) arrays: the share, in
    percent, of the b-to-c gap that a closes (inf or NaN where c's mean equals b's)."""
    mb = b.mean(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return 100.0 * (a.mean(-1) - mb) / (c.mean(-1) - mb)
