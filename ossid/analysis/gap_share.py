"""The share of the baseline-to-oracle gap OSSID closes, and OSSID's label precision, from an
experiment's ``results.json`` (:func:`ossid.experiment.results.aggregate`).

The gap share of a cell is 100 (mean OSSID - mean baseline) / (mean oracle - mean baseline)
of a metric (detection mAP@0.5 by default) over the cell's streams, in percent, with a 95%
bootstrap interval over the streams, paired: one draw of streams for all three variants.
Draws where the oracle's mean equals the baseline's (no gap to close) are left out of the
interval; the point is None when there is no gap on the streams themselves.

Each figure draws from a fresh ``numpy.random.default_rng(seed)``: figures over the same
streams share their draws, and the same input gives the same bytes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ossid.common.bootstrap import (
    N_BOOT_ANALYSIS,
    bootstrap,
    finite,
    mean_ci,
    percentile_ci,
    ratio_of_differences,
)


@dataclass(frozen=True)
class GapShare:
    """``value`` (percent; None when the oracle's mean equals the baseline's), ``ci95``
    (lo, hi) over ``streams`` streams and ``draws`` bootstrap draws, of ``metric``."""

    value: float | None
    ci95: tuple[float | None, float | None]
    streams: int
    draws: int
    metric: str = "det_map50"

    def to_dict(self) -> dict:
        return {
            "metric": self.metric,
            "value": self.value,
            "ci95": list(self.ci95),
            "streams": self.streams,
            "draws": self.draws,
        }


@dataclass(frozen=True)
class LabelSummary:
    """A variant's pseudo-labels over streams: ``per_stream`` (labels, mean over streams),
    ``precision`` (percent, mean over the streams with labels) and its ``precision_ci95``,
    ``precision_weighted`` (each stream weighted by its label count), ``targets`` (all
    streams), ``streams`` (those with a precision)."""

    per_stream: float
    precision: float | None
    precision_ci95: tuple[float | None, float | None]
    precision_weighted: float | None
    targets: int
    streams: int

    def to_dict(self) -> dict:
        return {
            "per_stream": self.per_stream,
            "precision": self.precision,
            "precision_ci95": list(self.precision_ci95),
            "precision_weighted": self.precision_weighted,
            "targets": self.targets,
            "streams": self.streams,
        }


def gap_share(
    base: Sequence[float],
    ossid: Sequence[float],
    oracle: Sequence[float],
    n_boot: int = N_BOOT_ANALYSIS,
    seed: int = 0,
    metric: str = "det_map50",
) -> GapShare:
    """The gap share of per-stream values (each (n,), the same streams in order)."""
    point, draws = bootstrap(
        lambda b, o, r: ratio_of_differences(o, b, r),
        [base, ossid, oracle],
        n_boot,
        np.random.default_rng(seed),
    )
    draws = draws[np.isfinite(draws)]
    ci = percentile_ci(draws) if len(draws) else (None, None)
    return GapShare(point if math.isfinite(point) else None, ci, len(base), n_boot, metric)


def label_summary(
    variants: Sequence[dict], n_boot: int = N_BOOT_ANALYSIS, seed: int = 0
) -> LabelSummary | None:
    """Pooled labels of one variant over results cells (``variants``: that variant's entry
    of each cell, with ``label_precision`` and ``labels`` per-stream ``values``); None when
    the results hold no label figures. A stream without labels (precision None) counts in
    ``per_stream`` and weighs nothing in the precision."""
    if not variants or not all("label_precision" in v and "labels" in v for v in variants):
        return None
    prec = [x for v in variants for x in v["label_precision"]["values"]]
    count = [x for v in variants for x in v["labels"]["values"]]
    targets = int(sum(v.get("targets", 0) for v in variants))
    per_stream = float(np.mean([c or 0 for c in count])) if count else 0.0
    kept = [
        (float(p), float(c or 0)) for p, c in zip(prec, count) if p is not None and math.isfinite(p)
    ]
    if not kept:
        return LabelSummary(per_stream, None, (None, None), None, targets, 0)
    p = np.asarray([k[0] for k in kept])
    c = np.asarray([k[1] for k in kept])
    lo, hi = mean_ci(p, n_boot, np.random.default_rng(seed))
    weighted = float((p * c).sum() / c.sum()) if c.sum() else None
    return LabelSummary(per_stream, float(p.mean()), (lo, hi), weighted, targets, len(p))


def cell_headline(
    variants: dict,
    metric: str = "det_map50",
    n_boot: int = N_BOOT_ANALYSIS,
    seed: int = 0,
    names: tuple[str, str, str] = ("baseline", "ossid", "oracle"),
) -> dict:
    """A results cell's headline figures from its ``variants`` (each a metric ->
    {"values": per stream} mapping): ``gap_share`` (:class:`GapShare` as a dict) when the
    baseline, OSSID and the oracle all ran, over the streams where all three have a finite
    value; ``label_precision`` (:class:`LabelSummary` of OSSID's labels) when OSSID ran.
    Keys whose variants are missing are absent."""
    base, ossid, oracle = names
    out: dict = {}
    if all(v in variants and metric in variants[v] for v in names):
        rows = list(zip(*(variants[v][metric]["values"] for v in names)))
        rows = [r for r in rows if len(finite(r)) == 3]
        if rows:
            b, o, r = (list(c) for c in zip(*rows))
            out["gap_share"] = gap_share(b, o, r, n_boot, seed, metric).to_dict()
    if ossid in variants:
        labels = label_summary([variants[ossid]], n_boot, seed)
        if labels is not None:
            out["label_precision"] = {"variant": ossid, **labels.to_dict()}
    return out


def merge_oracle(files: list[dict], oracles: list[dict]) -> None:
    """Give each results file (``files``, changed in place) without an oracle in every cell
    the oracle of the ``oracles`` file of the same seeds (its first cell holding the
    oracle), for each of its cells lacking one; a ValueError when no oracle file has its
    seeds."""
    if not oracles:
        return
    for f in files:
        if all("oracle" in c["variants"] for c in f["cells"]):
            continue  # a file with its own oracle keeps it
        other = next((o for o in oracles if o["seeds"] == f["seeds"]), None)
        if other is None:
            seeds = "; ".join(str(o["seeds"]) for o in oracles)
            raise ValueError(f"--oracle: seeds {seeds} are not those of {f['seeds']}")
        source = next(c for c in other["cells"] if "oracle" in c["variants"])
        for c in f["cells"]:
            c["variants"].setdefault("oracle", source["variants"]["oracle"])


def cell_gap_shares(
    files: list[dict], metric: str = "det_map50", n_boot: int = N_BOOT_ANALYSIS, seed: int = 0
) -> list[dict]:
    """Per cell of every file, in order: ``levels``, ``gap_share`` (percent, None without a
    gap), ``ci95`` and ``streams``; a KeyError naming the variant a cell lacks."""
    out = []
    for cell in (c for f in files for c in f["cells"]):
        v = {k: cell["variants"][k][metric]["values"] for k in ("baseline", "ossid", "oracle")}
        g = gap_share(v["baseline"], v["ossid"], v["oracle"], n_boot, seed, metric)
        out.append(
            {
                "levels": cell.get("levels"),
                "gap_share": g.value,
                "ci95": list(g.ci95),
                "streams": g.streams,
            }
        )
    return out


def pooled(
    files: list[dict],
    picks: list[int],
    metric: str = "det_map50",
    n_boot: int = N_BOOT_ANALYSIS,
    seed: int = 0,
) -> dict:
    """One cell per file (``picks``: its index), their streams pooled (independent streams
    of one recipe): ``streams``, OSSID - baseline (``difference``, ``difference_ci95``), the
    ``gap_share`` and its ``ci95`` when every pooled cell has the oracle, each variant's
    pooled ``means`` ({mean, ci95}) and OSSID's ``labels`` (:class:`LabelSummary`) where the
    results hold them."""
    if len(picks) != len(files):
        raise ValueError("--pool needs one cell index per results file")
    cells = [f["cells"][k] for f, k in zip(files, picks)]
    names = ("baseline", "ossid") + (
        ("oracle",) if all("oracle" in c["variants"] for c in cells) else ()
    )
    v = {k: sum((c["variants"][k][metric]["values"] for c in cells), []) for k in names}
    d = np.subtract(v["ossid"], v["baseline"])
    dlo, dhi = mean_ci(d, n_boot, np.random.default_rng(seed))
    out: dict = {"streams": len(d), "difference": float(d.mean()), "difference_ci95": [dlo, dhi]}
    if "oracle" in v:  # the gap share needs the oracle in every pooled cell
        g = gap_share(v["baseline"], v["ossid"], v["oracle"], n_boot, seed, metric)
        out.update(gap_share=g.value, ci95=list(g.ci95))
    out["means"] = {}
    for k in names:
        m = np.asarray(v[k], float)
        lo, hi = mean_ci(m, n_boot, np.random.default_rng(seed))
        out["means"][k] = {"mean": float(m.mean()), "ci95": [lo, hi]}
    labels = label_summary([c["variants"]["ossid"] for c in cells], n_boot, seed)
    if labels is not None:
        out["labels"] = labels.to_dict()
    return out
