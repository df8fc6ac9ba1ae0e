"""Online detection gain against measured pseudo-label precision, from an experiment's
results.json (e.g. `ossid experiment scenes/experiments/label_noise.yaml`).

    python bench/gain_vs_precision.py runs/exp_label_noise/results.json --out docs/x.png \
        [--variant oracle] [--baseline baseline] [--also ossid]

x: the variant's label precision (box IoU >= 0.5, per stream), y: its online mAP minus the
baseline's (paired, per stream); one small dot per stream, a large one per cell with its 95%
bootstrap intervals on both axes. ``--also`` adds another variant's points (e.g. OSSID's own
labels in an experiment that runs it). Each cell's gain is also compared with the first
cell's on the same streams (``loss_vs_first``: paired over streams, the sharper test of what
the noise costs). Last line: one JSON line with the per-cell figures.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from ossid.experiment import mean_interval


def points(results: dict, variant: str, baseline: str) -> list[dict]:
    rows = []
    first = None
    for c in results["cells"]:
        v, b = c["variants"][variant], c["variants"][baseline]
        prec = v["label_precision"]["values"]
        gain = [x - y for x, y in zip(v["det_map50"]["values"], b["det_map50"]["values"])]
        first = gain if first is None else first
        rows.append(
            {
                "levels": c["levels"],
                "variant": variant,
                "precision": mean_interval(prec),
                "gain": mean_interval(gain),
                "loss_vs_first": mean_interval([a - g for a, g in zip(first, gain)]),
                "per_stream": list(zip(prec, gain)),
                "labels": v["labels"]["mean"],
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results")
    p.add_argument("--out", required=True)
    p.add_argument("--variant", default="oracle")
    p.add_argument("--baseline", default="baseline")
    p.add_argument("--also", action="append", default=[])
    args = p.parse_args(argv)
    results = json.loads(Path(args.results).read_text())
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    every = []
    for k, variant in enumerate([args.variant, *args.also]):
        rows = points(results, variant, args.baseline)
        every += rows
        color = f"C{k}"
        for r in rows:
            if r["precision"]["mean"] is None:  # no labels in any stream: no precision
                continue
            xs, ys = zip(*r["per_stream"])
            ax.scatter(xs, ys, s=10, color=color, alpha=0.4)
            px, py = r["precision"], r["gain"]
            ax.errorbar(
                px["mean"],
                py["mean"],
                xerr=[[px["mean"] - px["ci95"][0]], [px["ci95"][1] - px["mean"]]],
                yerr=[[py["mean"] - py["ci95"][0]], [py["ci95"][1] - py["mean"]]],
                fmt="o",
                color=color,
                capsize=3,
            )
            ax.annotate(
                ", ".join(f"{v}" for v in r["levels"].values()),
                (px["mean"], py["mean"]),
                textcoords="offset points",
                xytext=(5, 5),
                fontsize=7,
            )
        ax.plot([], [], "o", color=color, label=variant)
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_xlabel("pseudo-label precision (%, box IoU >= 0.5)")
    ax.set_ylabel(f"online mAP gain over {args.baseline}")
    ax.set_title(f"{results['name']}: {results['streams']} streams per cell, 95% intervals")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    out = [
        {
            "levels": r["levels"],
            "variant": r["variant"],
            "precision": r["precision"]["mean"],
            "precision_ci95": r["precision"]["ci95"],
            "gain": r["gain"]["mean"],
            "gain_ci95": r["gain"]["ci95"],
            "loss_vs_first": r["loss_vs_first"]["mean"],
            "loss_vs_first_ci95": r["loss_vs_first"]["ci95"],
            "labels": r["labels"],
        }
        for r in every
    ]
    print(json.dumps({"cells": out}, default=float))
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
