"""Paired differences over streams: one variant's per-stream difference between two recipes
run in different experiments on the same streams (matched by seed), pooled over several such
pairs; and each variant's difference between two cells of one experiment (the same streams).
Intervals are 95% bootstrap intervals of the mean difference over the (pooled) streams
(:func:`ossid.common.bootstrap.mean_ci`, a fresh ``default_rng(seed)`` per figure).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ossid.common.bootstrap import N_BOOT_ANALYSIS, mean_ci


@dataclass(frozen=True)
class PairDifference:
    """One pair of files: ``b_ref`` minus ``a_ref`` (``FILE:CELL`` each), per stream in seed
    order (``seeds``, ``differences``: the metric's units)."""

    b_ref: str
    a_ref: str
    seeds: list[int]
    differences: list[float]


@dataclass(frozen=True)
class PooledDifference:
    """The pairs' differences pooled: ``streams``, their mean ``difference`` and its
    ``ci95``, the streams that went ``up`` and ``down``, and each ``pairs`` entry."""

    streams: int
    difference: float
    ci95: tuple[float, float]
    up: int
    down: int
    pairs: list[PairDifference]

    def to_dict(self) -> dict:
        """The JSON line of ``ossid analyze paired`` (without the per-pair entries)."""
        return {
            "streams": self.streams,
            "difference": self.difference,
            "ci95": list(self.ci95),
            "up": self.up,
            "down": self.down,
        }


def per_seed(ref: str, variant: str, metric: str) -> dict[int, float]:
    """``FILE:CELL`` -> {seed: the variant's metric on that stream}; a ValueError naming the
    reference when it is not ``FILE:CELL`` or the file has no such cell."""
    path, _, cell = ref.rpartition(":")
    if not path or not cell.isdigit():
        raise ValueError(f"{ref!r}: give FILE:CELL (a cell index of the results file)")
    results = json.loads(Path(path).read_text())
    cells = results["cells"]
    if int(cell) >= len(cells):
        raise ValueError(f"{ref!r}: the file has {len(cells)} cells")
    values = cells[int(cell)]["variants"][variant][metric]["values"]
    return dict(zip(results["seeds"], values))


def pair_differences(refs: list[str], variant: str, metric: str) -> list[PairDifference]:
    """Per pair (B, A) of ``refs`` (B1, A1, B2, A2, ...): B - A per stream, by seed; a
    ValueError when the count is odd or a pair holds different streams."""
    if len(refs) % 2:
        raise ValueError("give the files in pairs: B.json:CELL A.json:CELL")
    out = []
    for b_ref, a_ref in zip(refs[::2], refs[1::2]):
        b, a = per_seed(b_ref, variant, metric), per_seed(a_ref, variant, metric)
        if sorted(a) != sorted(b):
            raise ValueError(f"{b_ref} and {a_ref} hold different streams (seeds)")
        seeds = sorted(a)
        out.append(PairDifference(b_ref, a_ref, seeds, [b[s] - a[s] for s in seeds]))
    return out


def pooled_difference(
    refs: list[str],
    variant: str = "ossid",
    metric: str = "det_map50",
    n_boot: int = N_BOOT_ANALYSIS,
    seed: int = 0,
) -> PooledDifference:
    """:func:`pair_differences` of ``refs`` pooled over all their streams."""
    pairs = pair_differences(refs, variant, metric)
    d = np.array([v for p in pairs for v in p.differences], float)
    lo, hi = mean_ci(d, n_boot, np.random.default_rng(seed))
    return PooledDifference(
        len(d), float(d.mean()), (lo, hi), int((d > 0).sum()), int((d < 0).sum()), pairs
    )


def paired_cells(
    results: dict,
    i: int,
    j: int,
    metric: str = "det_map50",
    n_boot: int = N_BOOT_ANALYSIS,
    seed: int = 0,
) -> dict:
    """Per variant in both cells, cell ``j`` minus cell ``i`` of one results file over the
    same streams: {variant: {difference, ci95, streams}}; a ValueError when ``i`` or ``j``
    is not a cell index (negative ones included)."""
    cells = results["cells"]
    if min(i, j) < 0 or max(i, j) >= len(cells):
        raise ValueError(f"two cell indices I,J of the {len(cells)} cells, got {i},{j}")
    a, b = cells[i]["variants"], cells[j]["variants"]
    out = {}
    for name in (v for v in a if v in b):
        d = np.subtract(b[name][metric]["values"], a[name][metric]["values"])
        lo, hi = mean_ci(d, n_boot, np.random.default_rng(seed))
        out[name] = {"difference": float(d.mean()), "ci95": [lo, hi], "streams": len(d)}
    return out
