"""The report of an ``ossid adapt`` run: the paper's Table I layout (:func:`table_md`), the
table of a run without ground truth (:func:`table_unscored`) and the panels of the qualitative
grid (:func:`qualitative_panels`: the detector's snapshots on a few fixed frames; drawn by
:func:`ossid.figures.qualitative_grid`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ossid.detection import ObjectDetector
from ossid.evaluation import box_iou, gt_boxes_masks
from ossid.online import VARIANTS, GroundTruthStore, Stream
from ossid.run.snapshots import load_snapshot, snapshot_files
from ossid.templates import TemplateConfig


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
    ``intervals`` (:func:`ossid.run.units.bench_intervals`), each mAP and AR with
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
