"""An experiment's results: per cell and variant, every metric's mean over the streams
with its 95% bootstrap interval and the per-stream values; the paired differences the
experiment names; ``results.json``, ``results.md`` and a figure per metric (metric against
level, one line per variant, interval bands).

Intervals are percentile intervals of the mean over 2000 resamples of the streams (with
replacement, a fixed seed); a difference resamples the same streams for both variants. With
few streams the interval is coarse (3 streams allow 10 distinct resamples): it says how far
the streams disagree, no more.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ossid.analysis import cell_headline
from ossid.common.bootstrap import N_BOOT, finite, mean_ci
from ossid.experiment.config import Experiment
from ossid.experiment.pooled import POOLED_METRICS, pooled_figures
from ossid.figures import plot_metric
from sim.atomic import atomic_write_text

METRICS = (
    ("det_map50", "Detection mAP@0.5"),
    ("seg_miou", "Mask mIoU"),
    ("pose_ar", "Pose AR"),
    ("pose_det_ap", "6D detection AP (BOP 2024)"),
    ("label_precision", "Label precision (%)"),
    ("labels", "Labels"),
    ("ms_per_frame", "Time per frame (ms)"),
    # the paper's split: inference (detector + pose: what a frame waits for) and training
    # (the rounds, background work in the paper)
    ("inference_ms_per_frame", "Inference time per frame: detector + pose (ms)"),
    ("training_ms_per_frame", "Training time per frame: rounds (ms)"),
    ("pose_ms_per_frame", "Pose time per frame (ms)"),
    ("skipped", "Queries judged absent, skipped (adapt.presence)"),
    ("skipped_shown", "Of those, queries of a shown object (wrong skips)"),
)
#: the metrics a table of milliseconds prints without decimals
MS_METRICS = (
    "ms_per_frame",
    "inference_ms_per_frame",
    "training_ms_per_frame",
    "pose_ms_per_frame",
)
#: the metrics that count things (printed without decimals)
COUNT_METRICS = ("labels", "skipped", "skipped_shown")
RATIO_METRICS = ("ms_per_frame", "inference_ms_per_frame", "pose_ms_per_frame")
DIFF_METRICS = ("det_map50", "seg_miou", "pose_ar", "pose_det_ap")


def mean_interval(values, seed: int = 0) -> dict:
    """Mean of the finite ``values``, its 95% bootstrap interval and the median; ``None``
    entries when no value is finite."""
    v = np.asarray(finite(values), float)
    if not len(v):
        return {"mean": None, "ci95": [None, None], "median": None, "n": 0}
    lo, hi = mean_ci(v, N_BOOT, np.random.default_rng(seed))
    return {
        "mean": float(v.mean()),
        "ci95": [lo, hi],
        "median": float(np.median(v)),
        "n": len(v),
    }


def aggregate(exp: Experiment, executed: dict) -> dict:
    """``results.json``'s content from :func:`ossid.experiment.run.execute`'s output."""
    summaries, plan = executed["summaries"], executed["plan"]
    cells = []
    for cell in exp.cells:
        per_stream = plan[cell.index]
        ks = sorted(per_stream)
        variants = {}
        for v in exp.cfg.variants:
            rows = [summaries[per_stream[k][v]] for k in ks]
            # a figure a summary lacks (one written before the figure existed) is NaN
            values = {key: [r.get(key, math.nan) for r in rows] for key, _ in METRICS}
            variants[v] = {
                key: {**mean_interval(vals), "values": vals} for key, vals in values.items()
            }
            # each stream's run folder, relative to the experiment's
            variants[v]["runs"] = [
                f"runs/{Path(per_stream[k][v][0]).name}/{v}-{per_stream[k][v][2]}" for k in ks
            ]
            variants[v]["targets"] = int(sum(r["targets"] for r in rows))
            variants[v]["frames"] = int(sum(r["frames"] for r in rows))
        diffs = {}
        for d in exp.cfg.differences:
            a, _, b = d.partition("-")
            for key in DIFF_METRICS:
                va = [summaries[per_stream[k][a]].get(key, math.nan) for k in ks]
                vb = [summaries[per_stream[k][b]].get(key, math.nan) for k in ks]
                vals = [x - y for x, y in zip(va, vb)]
                diffs[f"{d}:{key}"] = {**mean_interval(vals), "values": vals}
        ratios = {}
        for r in exp.cfg.ratios:
            a, _, b = r.partition("/")
            for key in RATIO_METRICS:
                va = [summaries[per_stream[k][a]][key] for k in ks]
                vb = [summaries[per_stream[k][b]][key] for k in ks]
                vals = [x / y if y else float("nan") for x, y in zip(va, vb)]
                ratios[f"{r}:{key}"] = {**mean_interval(vals), "values": vals}
        cells.append(
            {
                "id": cell.id,
                "levels": cell.levels,
                "variants": variants,
                "differences": diffs,
                "ratios": ratios,
                # the streams as one test set (an absent object's estimates count false)
                "pooled": pooled_figures(
                    {v: [summaries[per_stream[k][v]] for k in ks] for v in exp.cfg.variants},
                    list(exp.cfg.differences),
                ),
                # the headline: the gap share OSSID closes (baseline, ossid and oracle run)
                # and OSSID's label precision (ossid run); absent otherwise
                **cell_headline(variants),
            }
        )
    task_s = sum(s["wall_s"] for s in summaries.values())
    return {
        "name": exp.cfg.name,
        "description": exp.cfg.description,
        "source": exp.source,
        "factors": [
            {"key": f.key, "levels": list(f.levels), "label": f.axis} for f in exp.cfg.factors
        ],
        "variants": list(exp.cfg.variants),
        "streams": exp.cfg.streams,
        "seeds": exp.seeds(),
        "tasks": len(summaries),
        "task_wall_s": task_s,
        "wall_s": executed["wall_s"],
        "cells": cells,
    }


def pooled_md(results: dict, keys: list, head: str) -> list[str]:
    """The pooled figures' tables (:mod:`ossid.experiment.pooled`); none where no cell has
    them (results written before they existed, or runs without their units)."""
    cells = [c for c in results["cells"] if c.get("pooled")]
    if not any(
        x["mean"] is not None
        for c in cells
        for v in c["pooled"]["variants"].values()
        for x in v.values()
    ):
        return []
    lines = [
        "",
        "## The streams pooled: one test set",
        "",
        "Each object's AP over every stream's frames at once, as BOP scores a dataset of many "
        "scenes: its estimates in streams that do not show it are false positives (a stream's "
        "own AP cannot see them). 95% percentile interval over draws of the streams; "
        "differences paired at the same draws.",
    ]
    for key, title in POOLED_METRICS:
        lines += ["", f"### {title}", "", head + " | ".join(results["variants"]) + " |"]
        lines.append("|---" * (len(keys) + len(results["variants"])) + "|")
        for c in cells:
            lvl = [repr(c["levels"][k]) for k in keys]
            vals = [format_interval(c["pooled"]["variants"][v][key]) for v in results["variants"]]
            lines.append("| " + " | ".join(lvl + vals) + " |")
    diffs = sorted({d for c in cells for d in c["pooled"]["differences"]})
    if diffs:
        lines += ["", "### Paired differences, streams pooled", "", head + " | ".join(diffs) + " |"]
        lines.append("|---" * (len(keys) + len(diffs)) + "|")
        for c in cells:
            lvl = [repr(c["levels"][k]) for k in keys]
            vals = [format_interval(c["pooled"]["differences"].get(d), signed=True) for d in diffs]
            lines.append("| " + " | ".join(lvl + vals) + " |")
    return lines


#: the columns of :func:`side_by_side_md` (the paper's Table I, with the label precision)
SIDE_BY_SIDE = (
    ("det_map50", "detection AP@0.5", 1),
    ("pose_det_ap", "6D AP", 1),
    ("pose_ar", "pose AR", 1),
    ("labels", "labels a stream", 0),
    ("label_precision", "label precision (%)", 1),
    ("inference_ms_per_frame", "inference ms a frame", 0),
    ("training_ms_per_frame", "training ms a frame", 0),
)


def side_by_side_md(results: dict) -> list[str]:
    """Per cell, the variants as rows and :data:`SIDE_BY_SIDE`'s figures as columns (mean
    over the streams [95% interval]), with the frames and targets each variant was scored
    on (a variant run on every N-th frame, ``zephyr_every``, says so here)."""
    lines = [
        "",
        "## The variants side by side",
        "",
        "Per cell: mean over the streams [95% interval]; detection AP counts absent objects' "
        "boxes as false positives outside the `listed` setting; labels on absent objects "
        "count as wrong; inference is detector + pose, training the rounds.",
    ]
    for c in results["cells"]:
        title = ", ".join(f"{k} = {v!r}" for k, v in c["levels"].items())
        lines += ["", f"### {title}", ""]
        lines.append(
            "| variant | " + " | ".join(t for _, t, _ in SIDE_BY_SIDE) + " | frames | targets |"
        )
        lines.append("|---" * (len(SIDE_BY_SIDE) + 3) + "|")
        for v in results["variants"]:
            m = c["variants"][v]
            vals = [format_interval(m.get(k), d) for k, _, d in SIDE_BY_SIDE]
            lines.append(f"| {v} | " + " | ".join(vals) + f" | {m['frames']} | {m['targets']} |")
    return lines


def format_interval(s: dict | None, digits: int = 1, signed: bool = False) -> str:
    """``mean [lo, hi]`` of a summary (``mean``, ``ci95``), ``-`` where it has none."""
    if s is None or s["mean"] is None:
        return "-"
    f = f"{{:{'+' if signed else ''}.{digits}f}}"
    lo, hi = s["ci95"]
    return f"{f.format(s['mean'])} [{f.format(lo)}, {f.format(hi)}]"


def _interval_or_dash(point_ci: tuple | None) -> str:
    """``mean [lo, hi]`` of a (point, [lo, hi]) pair, ``-`` where any of them is None."""
    if point_ci is None or point_ci[0] is None or None in point_ci[1]:
        return "-"
    return format_interval({"mean": point_ci[0], "ci95": point_ci[1]})


def results_md(results: dict) -> str:
    """Tables of every metric (rows: cells, columns: variants) and of the differences."""
    keys = [f["key"] for f in results["factors"]]
    lines = [
        f"# Experiment {results['name']}",
        "",
        *([results["description"], ""] if results["description"] else []),
        f"{results['streams']} stream(s) per cell (seeds {results['seeds'][0]}.."
        f"{results['seeds'][-1]}); mean over the streams and its 95% bootstrap interval. "
        f"{results['tasks']} variant runs, {results['task_wall_s']:.0f} s of task time; "
        f"this invocation {results['wall_s']:.0f} s wall.",
    ]
    head = "| " + " | ".join(keys) + " | "
    for key, title in shown_metrics(results):
        lines += ["", f"## {title}", "", head + " | ".join(results["variants"]) + " | targets |"]
        lines.append("|---" * (len(keys) + len(results["variants"]) + 1) + "|")
        for c in results["cells"]:
            digits = 0 if key in COUNT_METRICS or key in MS_METRICS else 1
            vals = [format_interval(c["variants"][v][key], digits) for v in results["variants"]]
            n = c["variants"][results["variants"][0]]["targets"]
            lvl = [repr(c["levels"][k]) for k in keys]
            lines.append("| " + " | ".join(lvl + vals) + f" | {n} |")
    lines += side_by_side_md(results)
    diffs = sorted({d for c in results["cells"] for d in c["differences"]})
    if diffs:
        lines += ["", "## Paired differences", "", head + " | ".join(diffs) + " |"]
        lines.append("|---" * (len(keys) + len(diffs)) + "|")
        for c in results["cells"]:
            lvl = [repr(c["levels"][k]) for k in keys]
            vals = [format_interval(c["differences"][d], signed=True) for d in diffs]
            lines.append("| " + " | ".join(lvl + vals) + " |")
    lines += pooled_md(results, keys, head)
    if any("gap_share" in c or "label_precision" in c for c in results["cells"]):
        lines += [
            "",
            "## Gap share and OSSID's labels",
            "",
            "Gap share: 100 (OSSID - baseline) / (oracle - baseline) of the streams' mean "
            "detection mAP@0.5, 95% bootstrap interval over the streams (paired); label "
            "precision: OSSID's labels with box IoU >= 0.5, mean over the streams.",
            "",
            head + "gap share (%) | labels a stream | label precision (%) | weighted (%) |",
            "|---" * (len(keys) + 4) + "|",
        ]
        for c in results["cells"]:
            lvl = [repr(c["levels"][k]) for k in keys]
            g, lp = c.get("gap_share"), c.get("label_precision")
            share = _interval_or_dash(g and (g["value"], g["ci95"]))
            prec = _interval_or_dash(lp and (lp["precision"], lp["precision_ci95"]))
            per = "-" if lp is None else f"{lp['per_stream']:.0f}"
            w = (
                "-"
                if lp is None or lp["precision_weighted"] is None
                else f"{lp['precision_weighted']:.1f}"
            )
            lines.append("| " + " | ".join(lvl + [share, per, prec, w]) + " |")
    ratios = sorted({r for c in results["cells"] for r in c.get("ratios", {})})
    if ratios:
        lines += [
            "",
            "## Time ratios (mean [95% interval], median)",
            "",
            head + " | ".join(ratios) + " |",
        ]
        lines.append("|---" * (len(keys) + len(ratios)) + "|")
        for c in results["cells"]:
            lvl = [repr(c["levels"][k]) for k in keys]
            cells = [
                f"{format_interval(c['ratios'][r], 2)}, {c['ratios'][r]['median']:.2f}"
                for r in ratios
            ]
            lines.append("| " + " | ".join(lvl + cells) + " |")
    return "\n".join(lines) + "\n"


#: the metrics of a stage that may be off: tabled and drawn only where some run has them
OPTIONAL_METRICS = ("skipped", "skipped_shown")


def shown_metrics(results: dict) -> list[tuple[str, str]]:
    """:data:`METRICS` less the :data:`OPTIONAL_METRICS` no run of ``results`` counted."""

    def counted(key: str) -> bool:
        return any(
            (v[key].get("mean") or 0) > 0 for c in results["cells"] for v in c["variants"].values()
        )

    return [(k, t) for k, t in METRICS if k not in OPTIONAL_METRICS or counted(k)]


def write_results(results: dict, out: Path) -> list[Path]:
    """``results.json``, ``results.md`` and the figures; returns the figure paths."""
    out = Path(out)
    atomic_write_text(out / "results.json", json.dumps(results, indent=1, default=float))
    atomic_write_text(out / "results.md", results_md(results))
    figures = []
    for key, title in shown_metrics(results):
        figures.append(out / f"{key}.png")
        plot_metric(results, key, title, figures[-1])
    if any(c["differences"] for c in results["cells"]):
        for key in ("det_map50", "pose_ar"):
            figures.append(out / f"difference_{key}.png")
            plot_metric(results, key, dict(METRICS)[key], figures[-1], "differences")
    if any(c.get("ratios") for c in results["cells"]):
        for key in RATIO_METRICS:
            figures.append(out / f"ratio_{key}.png")
            plot_metric(results, key, dict(METRICS)[key], figures[-1], "ratios")
    return figures
