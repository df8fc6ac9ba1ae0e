"""The figures of one ``ossid adapt`` run (matplotlib, written atomically as PNG through
:func:`ossid.common.save_figure`): detection mAP against images seen (:func:`map_vs_images`),
pose error against the acceptance quantity (:func:`score_vs_error`), the time a frame by stage
(:func:`time_breakdown`) and the qualitative grid of the detector's snapshots
(:func:`qualitative_grid`; its panels: :func:`ossid.run.qualitative_panels`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ossid.common.plotting import pyplot, save_figure

__all__ = ["map_vs_images", "qualitative_grid", "score_vs_error", "time_breakdown"]


def map_vs_images(curves: dict[str, list[dict]], path: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.5), dpi=120)
    for v, c in curves.items():
        if c:
            ax.plot(
                [p["frames_seen"] for p in c], [p["map50"] for p in c], marker="o", ms=3, label=v
            )
    ax.set_xlabel("images seen")
    ax.set_ylabel("detection mAP@0.5 (whole stream)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def score_vs_error(
    points: dict[str, list[dict]], threshold, path: Path, key: str = "confidence"
) -> None:
    """Pose error against the acceptance quantity ``key`` (confidence or score)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.5), dpi=120)
    for v, pts in points.items():
        if pts:
            ax.scatter(
                [p[key] for p in pts],
                [max(p["mssd_frac"], 1e-3) for p in pts],
                s=5,
                label=v,
                alpha=0.6,
            )
    if threshold is not None:
        ax.axvline(threshold, color="k", ls="--", lw=1, label="threshold")
    ax.axhline(0.1, color="grey", ls=":", lw=1)
    ax.set_yscale("log")
    ax.set_xlabel("pose " + key)
    ax.set_ylabel("MSSD / diameter")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def time_breakdown(metrics: dict, path: Path) -> None:
    plt = pyplot()
    vs = list(metrics)
    fig, ax = plt.subplots(figsize=(5, 3.5), dpi=120)
    bottom = np.zeros(len(vs))
    for k in ("detector", "pose", "finetune"):
        vals = np.array([metrics[v]["ms_breakdown"][k] for v in vs])
        ax.bar(vs, vals, bottom=bottom, label=k)
        bottom += vals
    ax.set_ylabel("ms per frame (CPU)")
    ax.tick_params(axis="x", labelsize=7, rotation=20)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def qualitative_grid(panels: list[tuple[str, list[tuple[np.ndarray, list]]]], path: Path) -> None:
    """``panels``: (title, [(rgb, [(box, gt_box, correct)...]) per frame]) per column:
    green = correct detection, blue = false detection, red = the missed ground truth."""
    plt = pyplot()
    n_col, n_row = len(panels), max(len(p[1]) for p in panels)
    fig, axes = plt.subplots(
        n_row, n_col, figsize=(2.6 * n_col, 2.0 * n_row), dpi=110, squeeze=False
    )
    for c, (title, frames) in enumerate(panels):
        for r in range(n_row):
            ax = axes[r][c]
            ax.axis("off")
            if r >= len(frames):
                continue
            rgb, dets = frames[r]
            ax.imshow(rgb)
            for box, gt_box, ok in dets:
                if box is not None:
                    x0, y0, x1, y1 = box
                    ax.add_patch(
                        plt.Rectangle(
                            (x0, y0),
                            x1 - x0,
                            y1 - y0,
                            fill=False,
                            lw=1,
                            ec="lime" if ok else "blue",
                        )
                    )
                if not ok and gt_box is not None:
                    x0, y0, x1, y1 = gt_box
                    ax.add_patch(
                        plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1, ec="red")
                    )
            if r == 0:
                ax.set_title(title, fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
