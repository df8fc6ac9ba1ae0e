"""The domain gap between two cells of one experiment (issue 39): the pretrained detector's
drop from a source rendering to a shifted one, OSSID's gain in each, and the share of the
drop OSSID recovers, each with its 95% bootstrap interval over the streams.

The two cells hold the same streams (the same seeds: the same scene layouts, poses and
camera paths, rendered two ways; :mod:`ossid.experiment.config`). Per stream ``k``, with
``b`` the baseline (the pretrained detector) and ``o`` OSSID, ``s`` the source cell and ``t``
the shifted one:

- ``drop`` = mean(b_s - b_t): what the shift costs the pretrained detector;
- ``gain_source`` = mean(o_s - b_s), ``gain_target`` = mean(o_t - b_t): OSSID's gain in each;
- ``recovered`` = 100 (mean o_t - mean b_t) / (mean b_s - mean b_t): OSSID's gain on the
  shifted streams as a share of the drop (100%: OSSID on the shifted streams is back where
  the pretrained detector was on the source ones);
- ``closed`` = 100 (gain_target - gain_source) / drop: the part of that gain that is the gap
  itself (OSSID also gains on the source streams, from adapting to new objects): 100% means
  the shift costs OSSID nothing; the stricter figure;
- ``residual`` = mean(o_s - o_t): what the shift still costs after OSSID.

Ratios are of means (one ratio per bootstrap draw), undefined (None) when the drop is 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ossid.common.bootstrap import (
    N_BOOT_ANALYSIS,
    Interval,
    bootstrap,
    percentile_ci,
    ratio_of_differences,
)
from ossid.common.plotting import pyplot, save_figure

__all__ = ["ShiftFigures", "level_strength", "plot_shift", "shift_figures", "shift_rows"]


@dataclass(frozen=True)
class ShiftFigures:
    """The gap between cell ``source`` and cell ``target`` of one results file, in ``metric``
    (see the module docstring); ``means`` per variant and cell, each an :class:`Interval`."""

    source: int
    target: int
    source_levels: dict
    target_levels: dict
    metric: str
    streams: int
    drop: Interval
    gain_source: Interval
    gain_target: Interval
    recovered: Interval
    closed: Interval
    residual: Interval
    means: dict

    def to_dict(self) -> dict:
        out = {
            k: getattr(self, k)
            for k in ("source", "target", "source_levels", "target_levels", "metric", "streams")
        }
        for k in ("drop", "gain_source", "gain_target", "recovered", "closed", "residual"):
            out[k] = getattr(self, k).to_dict()
        out["means"] = {k: v.to_dict() for k, v in self.means.items()}
        return out


def _values(cell: dict, variant: str, metric: str) -> np.ndarray:
    try:
        values = np.asarray(cell["variants"][variant][metric]["values"], float)
    except KeyError:
        raise ValueError(
            f"cell {cell.get('id')} has no {variant} {metric} (the shift needs the baseline "
            "and OSSID in both cells)"
        ) from None
    if not np.isfinite(values).all():
        raise ValueError(
            f"cell {cell.get('id')}: {variant} {metric} is undefined on some stream (e.g. "
            "label precision, which the baseline has none of): compare one variant across "
            "the cells with `ossid analyze paired RESULTS.json:J RESULTS.json:I`"
        )
    return values


def _interval(stat, columns, n_boot: int, seed: int) -> Interval:
    point, draws = bootstrap(stat, columns, n_boot, np.random.default_rng(seed))
    draws = draws[np.isfinite(draws)]
    ci = percentile_ci(draws) if len(draws) else (None, None)
    return Interval(point if math.isfinite(point) else None, ci, len(columns[0]))


def _mean(x):
    return x.mean(-1)


def shift_figures(
    results: dict,
    source: int,
    target: int,
    metric: str = "det_map50",
    n_boot: int = N_BOOT_ANALYSIS,
    seed: int = 0,
) -> ShiftFigures:
    """:class:`ShiftFigures` of cells ``source`` and ``target`` of an experiment's results
    (``results.json``); a ValueError when a cell index is out of range or a cell lacks the
    baseline or OSSID."""
    cells = results["cells"]
    if min(source, target) < 0 or max(source, target) >= len(cells) or source == target:
        raise ValueError(
            f"two different cell indices of the {len(cells)} cells, got {source},{target}"
        )
    s, t = cells[source], cells[target]
    bs, os_ = _values(s, "baseline", metric), _values(s, "ossid", metric)
    bt, ot = _values(t, "baseline", metric), _values(t, "ossid", metric)
    cols = [bs, os_, bt, ot]
    if len({len(c) for c in cols}) != 1:
        raise ValueError("the two cells hold different numbers of streams")
    n = len(bs)

    def iv(stat):
        return _interval(stat, cols, n_boot, seed)

    means = {}
    for name, col in (("baseline", (bs, bt)), ("ossid", (os_, ot))):
        for where, c in zip(("source", "target"), col):
            means[f"{name}_{where}"] = _interval(_mean, [c], n_boot, seed)
    with np.errstate(divide="ignore", invalid="ignore"):
        closed = iv(
            lambda bs, os_, bt, ot: (
                100.0 * ((ot - bt).mean(-1) - (os_ - bs).mean(-1)) / (bs - bt).mean(-1)
            )
        )
    return ShiftFigures(
        source=source,
        target=target,
        source_levels=dict(s.get("levels", {})),
        target_levels=dict(t.get("levels", {})),
        metric=metric,
        streams=n,
        drop=iv(lambda bs, os_, bt, ot: (bs - bt).mean(-1)),
        gain_source=iv(lambda bs, os_, bt, ot: (os_ - bs).mean(-1)),
        gain_target=iv(lambda bs, os_, bt, ot: (ot - bt).mean(-1)),
        # (o_t - b_t) / (b_s - b_t): ratio_of_differences(a=o_t, b=b_t, c=b_s)
        recovered=iv(lambda bs, os_, bt, ot: ratio_of_differences(ot, bt, bs)),
        closed=closed,
        residual=iv(lambda bs, os_, bt, ot: (os_ - ot).mean(-1)),
        means=means,
    )


def shift_rows(
    results: dict, source: int = 0, metric: str = "det_map50", n_boot: int = N_BOOT_ANALYSIS
) -> list[ShiftFigures]:
    """:func:`shift_figures` of every other cell against cell ``source``, in cell order."""
    return [
        shift_figures(results, source, j, metric, n_boot)
        for j in range(len(results["cells"]))
        if j != source
    ]


def level_strength(levels: dict) -> tuple[str, float]:
    """(kind, strength) of a cell's levels for the strength plot: a level named
    ``KIND_N`` (a file ``.../KIND_N.yaml`` too) is kind KIND at strength N; any other level
    is its own kind at strength 1."""
    value = str(next(iter(levels.values()))) if levels else "?"
    name = value.rsplit("/", 1)[-1].removesuffix(".yaml")
    kind, _, n = name.rpartition("_")
    if kind and n.isdigit():
        return kind, float(n)
    return name, 1.0


def plot_shift(rows: list[ShiftFigures], path, metric_label: str = "mAP@0.5") -> None:
    """Two panels against shift strength (:func:`level_strength`; the source at 0), one
    line per kind: the pretrained detector's drop, and what the shift still costs OSSID
    (``residual``), each with its 95% interval; written to ``path`` (PNG)."""
    plt = pyplot()
    kinds: dict[str, list[tuple[float, ShiftFigures]]] = {}
    for r in rows:
        kind, x = level_strength(r.target_levels)
        kinds.setdefault(kind, []).append((x, r))
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    for ax, field, title in (
        (axes[0], "drop", "pretrained detector: drop"),
        (axes[1], "residual", "after OSSID: drop left"),
    ):
        for kind, pts in sorted(kinds.items()):
            pts = sorted(pts, key=lambda p: p[0])
            xs = [0.0] + [x for x, _ in pts]
            ivs = [getattr(r, field) for _, r in pts]
            ys = [0.0] + [np.nan if i.value is None else i.value for i in ivs]
            lo = [0.0] + [np.nan if i.ci95[0] is None else i.ci95[0] for i in ivs]
            hi = [0.0] + [np.nan if i.ci95[1] is None else i.ci95[1] for i in ivs]
            (line,) = ax.plot(xs, ys, marker="o", label=kind)
            ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.15)
        ax.axhline(0.0, color="grey", lw=0.8)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("shift strength (0: the source rendering)")
    axes[0].set_ylabel(f"source - shifted, {metric_label}")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
