"""The figures of a multi-stream experiment (``ossid experiment``): each metric against the
first factor's levels, per variant, per difference or per time ratio, with the 95% interval
over the streams as a band (:func:`plot_metric`; ``results`` is
:func:`ossid.experiment.aggregate`'s)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ossid.common.plotting import pyplot, save_figure

__all__ = ["plot_metric"]


def _positions(levels: list):
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in levels):
        return [float(v) for v in levels], None
    # config files (a whole-file factor) by their names
    names = [Path(v).stem if str(v).endswith((".yaml", ".yml")) else str(v) for v in levels]
    return list(range(len(levels))), names


def plot_metric(results: dict, key: str, title: str, path: Path, kind: str = "variants"):
    """Metric against the first factor's levels, one line per variant (``kind`` variants),
    per named difference of it (differences) or per time ratio (ratios), with interval bands;
    one panel per level of a second factor."""
    plt = pyplot()
    f1 = results["factors"][0]
    f2 = results["factors"][1] if len(results["factors"]) > 1 else None
    panels = f2["levels"] if f2 else [None]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.4), squeeze=False)
    xs, ticks = _positions(f1["levels"])
    names = (
        sorted({d.split(":")[0] for c in results["cells"] for d in c.get(kind, {})})
        if kind != "variants"
        else results["variants"]
    )
    for ax, p in zip(axes[0], panels):
        for name in names:
            mean, lo, hi = [], [], []
            for level in f1["levels"]:
                c = next(
                    c
                    for c in results["cells"]
                    if c["levels"][f1["key"]] == level
                    and (f2 is None or c["levels"][f2["key"]] == p)
                )
                s = c[kind][f"{name}:{key}"] if kind != "variants" else c["variants"][name][key]
                nan = s["mean"] is None
                mean.append(np.nan if nan else s["mean"])
                lo.append(np.nan if nan else s["ci95"][0])
                hi.append(np.nan if nan else s["ci95"][1])
            (line,) = ax.plot(xs, mean, marker="o", label=name)
            ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.2)
        if kind != "variants":
            ax.axhline(0.0 if kind == "differences" else 1.0, color="grey", lw=0.8)
        if ticks:
            ax.set_xticks(xs, ticks)
        ax.set_xlabel(f1["label"])
        ax.set_ylabel({"differences": "difference: ", "ratios": "ratio: "}.get(kind, "") + title)
        if f2:
            ax.set_title(f"{f2['label']} = {p}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{results['name']}: {results['streams']} streams per cell, 95% intervals")
    fig.tight_layout()
    save_figure(fig, path, dpi=110, format="png")
