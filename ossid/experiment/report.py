"""The report of an ``ossid adapt`` run: the paper's Table I layout (:func:`table_md`) and the
figures (matplotlib, written atomically as PNG): mAP against images seen, pose error against
score, the time breakdown and the qualitative grid of the detector's snapshots."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ossid.detection import ObjectDetector
from ossid.evaluation import box_iou, gt_boxes_masks
from ossid.experiment.snapshots import load_snapshot, snapshot_files
from ossid.online import VARIANTS, GroundTruthStore, Stream
from ossid.templates import TemplateConfig
from sim.atomic import atomic_path


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp)


def map_vs_images(curves: dict[str, list[dict]], path: Path) -> None:
    plt = _plt()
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
    _save(fig, path)
    plt.close(fig)


def score_vs_error(
    points: dict[str, list[dict]], threshold, path: Path, key: str = "confidence"
) -> None:
    """Pose error against the acceptance quantity ``key`` (confidence or score)."""
    plt = _plt()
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
    _save(fig, path)
    plt.close(fig)


def time_breakdown(metrics: dict, path: Path) -> None:
    plt = _plt()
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
    _save(fig, path)
    plt.close(fig)


def qualitative_grid(panels: list[tuple[str, list[tuple[np.ndarray, list]]]], path: Path) -> None:
    """``panels``: (title, [(rgb, [(box, gt_box, correct)...]) per frame]) per column:
    green = correct detection, blue = false detection, red = the missed ground truth."""
    plt = _plt()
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
    _save(fig, path)
    plt.close(fig)


def _ci(intervals: dict | None, v: str, metric: str) -> str:
    s = (intervals or {}).get("variants", {}).get(v, {}).get(metric)
    return f" [{s['ci95'][0]:.1f}, {s['ci95'][1]:.1f}]" if s else ""


def table_unscored(metrics: dict) -> str:
    """The table of a run on a stream without ground truth: what was measured (time, labels,
    rounds) and how to score it."""
    vs = [v for v in VARIANTS if v in metrics]
    lines = ["| | " + " | ".join(vs) + " |", "|---" * (len(vs) + 1) + "|"]
    for key, label, fmt in (
        ("ms_per_frame", "Time per frame (ms, CPU)", "{:.0f}"),
        ("labels", "Pseudo-labels", "{:d}"),
        ("rounds", "Finetune rounds", "{:d}"),
    ):
        lines.append(f"| {label} | " + " | ".join(fmt.format(metrics[v][key]) for v in vs) + " |")
    lines += [
        "",
        "No ground truth in the stream: mAP, mIoU and AR need it. Score the run later with "
        "`ossid evaluate RUN_DIR --data DATASET_WITH_GROUND_TRUTH`.",
    ]
    return "\n".join(lines) + "\n"


def _missing(value) -> bool:
    return isinstance(value, float) and math.isnan(value)


def table_md(metrics: dict, intervals: dict | None = None) -> str:
    """The paper's Table I layout: rows are metrics, columns the variants; with
    ``intervals`` (:func:`ossid.experiment.intervals.bench_intervals`), each mAP and AR with
    its 95% interval over scenes, then the differences and gap shares with theirs."""
    names = {
        "baseline": "DTOID-like (pretrained)",
        "zephyr": "ZePHyR-like (full frame)",
        "ossid": "OSSID",
        "ossid_conf_filter": "OSSID conf. filter",
        "oracle": "Oracle",
        "transductive": "Transductive",
    }
    vs = [v for v in VARIANTS if v in metrics]
    lines = ["| | " + " | ".join(names[v] for v in vs) + " |", "|---" * (len(vs) + 1) + "|"]
    for key, label, fmt, metric in (
        ("det_map50", "Detection mAP@0.5", "{:.1f}", "map50"),
        ("seg_miou", "Mask mIoU", "{:.1f}", None),
        ("pose_ar", "Pose AR", "{:.1f}", "ar"),
        ("ms_per_frame", "Time per frame (ms, CPU)", "{:.0f}", None),
        ("labels", "Labels (pseudo or oracle)", "{:d}", None),
    ):
        cells = [
            "-"
            if _missing(metrics[v][key])
            else fmt.format(metrics[v][key]) + (_ci(intervals, v, metric) if metric else "")
            for v in vs
        ]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    if intervals:
        first = next(iter(intervals["variants"].values()), {}).get("map50", {})
        lines += [
            "",
            f"95% bootstrap intervals over {first.get('scenes', '?')} scenes (streams); "
            "differences resample the same scenes for both variants.",
            "",
            "| difference | value | 95% interval | targets |",
            "|---|---|---|---|",
        ]
        rows = list(intervals["differences"].items()) + [
            (f"gap share (%): {k}", s) for k, s in intervals["shares"].items()
        ]
        for k, s in rows:
            lo, hi = s["ci95"]
            lines.append(f"| {k} | {s['value']:+.1f} | [{lo:+.1f}, {hi:+.1f}] | {s['targets']} |")
    return "\n".join(lines) + "\n"


def qualitative_panels(exp, out: Path, n_frames: int = 3):
    """Initial, 1/3, 2/3 and final detectors of the ossid run on a few fixed frames."""
    stream = Stream(exp.data, exp.split, exp.max_frames, exp.targets)
    gt = GroundTruthStore(exp.data, exp.split)
    frames = stream.frames()
    picks = [frames[int(k)] for k in np.linspace(0, len(frames) - 1, n_frames)]
    snaps = snapshot_files(out)
    chosen = [("initial", None)]
    for frac, label in ((1 / 3, "after 1/3"), (2 / 3, "after 2/3"), (1.0, "after all")):
        if snaps:
            chosen.append((label, snaps[min(len(snaps) - 1, int(round(frac * len(snaps))) - 1)]))
    od = ObjectDetector(
        exp.detector, exp.adapt.n_templates, TemplateConfig(n_inplane=exp.adapt.n_inplane)
    )
    panels = []
    for title, path in chosen:
        if path is not None:
            load_snapshot(od, path)
        cells = []
        for s, i in picks:
            rgb = stream.rgb(s, i)
            dets = []
            for t in [t for t in stream.targets() if (t.scene_id, t.im_id) == (s, i)]:
                d = od.detect(rgb, t.obj_id, stream.names[t.obj_id], 1, mask_top=1)
                _, boxes, _ = gt_boxes_masks(gt, s, i, t.obj_id)
                box = [float(v) for v in d.boxes[0]] if len(d.boxes) else None
                best = (
                    max(boxes, key=lambda b: box_iou(box, b))
                    if (boxes and box)
                    else (boxes or [None])[0]
                )
                ok = box is not None and best is not None and box_iou(box, best) >= 0.5
                dets.append((box, best, ok))
            cells.append((rgb, dets))
        panels.append((title, cells))
    return panels
